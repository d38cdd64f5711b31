#!/usr/bin/env bash
# The main job: the headless quit scenario over ROS 2 — ground_control runs
# the shipped quit-n5 policy, fleet_sim emulates the fleet and its users in
# lockstep over DDS — printing the run's score, served users per epoch and
# lineup change, and its score and transition gain against passive reaction.
# Usage: bringup/run.sh [SCENARIO POLICY]
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-bringup/scenarios/quit-n5.toml}
policy=${2:-policies/quit-n5.toml}
echo "== $policy driving $scenario over ROS 2 (ground_control + fleet_sim, lockstep)"
bash bringup/headless.sh "$scenario" "$policy"
