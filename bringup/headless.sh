#!/usr/bin/env bash
# The whole loop, headless, over ROS 2 (DDS on this machine's ROS_DOMAIN_ID,
# default 0): starts ground_control with POLICY (a policy sidecar, or a
# policy schedule `*.schedule.toml`), runs fleet_sim on SCENARIO
# to the end of the episode in lockstep on simulated time, and prints the
# run's accumulated score, the served users per epoch, the lineup changes
# and the transition gain over passive reaction (run in-process).
# While it runs, `ros2 topic echo /uav1/cmd` (with uavreg_msgs built from
# msg/) or any DDS tool sees every topic.
# Usage: bringup/headless.sh SCENARIO POLICY|SCHEDULE [fleet-sim options...]
#   e.g. bringup/headless.sh bringup/scenarios/quit-n5.toml policies/quit-n5.toml
#        bringup/headless.sh bringup/scenarios/chain-n5.toml policies/chain-n5.schedule.toml
#        ... --record /tmp/quit-run       (a rosbag2 MCAP recording)
#        ... --lockstep false             (10 s of wall time per epoch)
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: bringup/headless.sh SCENARIO POLICY|SCHEDULE [fleet-sim options...]" >&2
  exit 2
fi
scenario=$(realpath "$1")
policy=$(realpath "$2")
shift 2
cd "$(dirname "$0")/.."
bash bringup/setup.sh
cargo build --release --locked --quiet
bin=$PWD/target/release/uavreg
case "$policy" in
  *.schedule.toml) pilot=(--schedule "$policy") ;;
  *) pilot=(--policy "$policy") ;;
esac
"$bin" ground-control "${pilot[@]}" --use-sim-time --quiet &
gc=$!
stop_gc() {
  kill -INT "$gc" 2>/dev/null || true
  wait "$gc" 2>/dev/null || true
}
trap stop_gc EXIT
# A policy that does not load stops ground_control at once: say so and stop.
sleep 0.5
if ! kill -0 "$gc" 2>/dev/null; then
  wait "$gc" || exit $?
fi
"$bin" fleet-sim --scenario "$scenario" --compare passive --quiet "$@"
