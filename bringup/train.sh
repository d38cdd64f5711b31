#!/usr/bin/env bash
# Builds the trainer (feature `train`, libtorch from the project's PyTorch
# environment) and runs `uavreg train` with the arguments given, e.g.
#   bringup/train.sh --scenario bringup/scenarios/quit-n5.toml --out policies/quit-n5
set -euo pipefail
cd "$(dirname "$0")/.."
bash bringup/setup.sh --torch
# shellcheck source=torch-env.sh
source bringup/torch-env.sh
cargo build --release --locked --features train --quiet
exec target/release/uavreg train "$@"
