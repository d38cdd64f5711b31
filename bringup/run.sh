#!/usr/bin/env bash
# The main job: builds uavreg (release, no libtorch needed) and replays the
# quit scenario quit-n5 with the shipped trained policy, printing its score,
# served users per epoch and lineup change, and its transition gain against
# passive reaction; then passive reaction itself for comparison.
# Usage: bringup/run.sh [SCENARIO POLICY]
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-bringup/scenarios/quit-n5.toml}
policy=${2:-policies/quit-n5.toml}
bash bringup/setup.sh
cargo build --release --locked --quiet
bin=target/release/uavreg
echo "== trained policy $policy on $scenario, against passive reaction"
"$bin" eval --scenario "$scenario" --controller "policy:$policy" --compare passive
echo
echo "== passive reaction on $scenario"
"$bin" eval --scenario "$scenario" --controller passive
