#!/usr/bin/env bash
# Mutation fuzzing (tests/fuzz.rs): every target — the scenario TOML, the
# policy sidecar, safetensors, CDR of every message type, --ros-args and
# parameter files — for SECONDS each (default 600), two at a time. Prints
# each target's cases; a panic or a 10-s case fails, its input kept in
# target/fuzz-failures/. CI runs the same targets for 3 s each.
# Usage: bringup/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
bash bringup/setup.sh
UAVREG_FUZZ_SECONDS=${1:-600} cargo test --release --locked --test fuzz -- \
  --nocapture --test-threads 2 2>&1 | grep --line-buffered -E '^fuzz |test result|panicked'
