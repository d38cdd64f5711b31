#!/usr/bin/env bash
# The whole test suite: formatting, lints and every test of both builds (the
# default one, without libtorch, and the trainer's, feature `train`). Release
# profile, one target directory. .ci/run calls this.
set -euo pipefail
cd "$(dirname "$0")/.."
bash bringup/setup.sh --torch --ros-py --rclpy --fastdds --security --gym
# shellcheck source=ros-py-env.sh
source bringup/ros-py-env.sh
# shellcheck source=rclpy-env.sh
source bringup/rclpy-env.sh
# Every peer is set up above: a test whose peer is missing fails here,
# where the light `cargo test --release` would skip it.
export UAVREG_REQUIRE_PEERS=1
cargo fmt --all --check
cargo clippy --release --locked --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --release --locked --no-deps
cargo test --release --locked
# The DDS-Security build (SROS2 enclaves): a valid enclave starts, Enforce
# refuses invalid credentials, and the secured loop scores as the unsecured
# one while a stranger on the domain neither commands nor reads.
cargo test --release --locked --features security --test ros_secure
# The Humble build (24-byte GIDs): it builds and its unit tests pass.
cargo test --release --locked --no-default-features --features humble --lib
# shellcheck source=torch-env.sh
source bringup/torch-env.sh
cargo clippy --release --locked --all-targets --features train -- -D warnings
cargo test --release --locked --features train --lib --test training
