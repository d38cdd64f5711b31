#!/usr/bin/env bash
# The main job: builds uavreg (release) and replays the quit scenario quit-n5,
# printing passive reaction's score and hold's score against it.
# Usage: bringup/run.sh [SCENARIO]   (default bringup/scenarios/quit-n5.toml)
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-bringup/scenarios/quit-n5.toml}
bash bringup/setup.sh
cargo build --release --locked --quiet
bin=target/release/uavreg
echo "== passive reaction on $scenario"
"$bin" eval --scenario "$scenario" --controller passive
echo
echo "== hold (every UAV hovers) against passive reaction"
"$bin" eval --scenario "$scenario" --controller hold --compare passive
