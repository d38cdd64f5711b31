#!/usr/bin/env bash
# The whole test suite: formatting, lints, and every test (release profile,
# sharing the build of bringup/run.sh). .ci/run calls this.
set -euo pipefail
cd "$(dirname "$0")/.."
bash bringup/setup.sh
cargo fmt --all --check
cargo clippy --release --locked --all-targets -- -D warnings
cargo test --release --locked
