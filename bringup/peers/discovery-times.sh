#!/usr/bin/env bash
# discovery-times.sh [RUNS]: how long after it starts a writer matches the
# readers of an rclpy echo that was already on the graph, RUNS times (50):
#   fleet_sim (RustDDS) -> rclpy echo (Fast DDS): "the last at X s" of
#     fleet_sim's "epoch 0 at …" line, with discovery_settle 3 s so that
#     every match is seen;
#   rclpy writer (Fast DDS) -> rclpy echo (Fast DDS): rclpy_peer.py match.
# Prints p50, p99 and the largest of each. Needs bringup/setup.sh --rclpy
# and a release build; each run takes some 5 s.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-50}
# shellcheck source=../rclpy-env.sh
source bringup/rclpy-env.sh
bin=target/release/uavreg
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"; kill "${gc:-}" 2>/dev/null || true' EXIT
stats() {
  sort -n | awk '{a[NR]=$1} END {i=int(NR*0.99+0.999); if (i>NR) i=NR;
    printf "n %d  p50 %.3f s  p99 %.3f s  max %.3f s\n", NR, a[int((NR+1)/2)], a[i], a[NR]}'
}
wait_ready() { # the echo prints "ready" once its readers exist
  for _ in $(seq 1 200); do grep -q ready "$1" 2>/dev/null && return 0; sleep 0.05; done
  echo "discovery-times: the echo did not start" >&2; exit 1
}
for i in $(seq 1 "$runs"); do
  export ROS_DOMAIN_ID=$((150 + i % 50))
  "$UAVREG_RCLPY_PYTHON" tests/py/rclpy_peer.py echo "$tmp/e.json" --uavs 5 --timeout 30 >"$tmp/echo.out" 2>&1 &
  echo_pid=$!
  wait_ready "$tmp/echo.out"
  "$bin" ground-control --policy tests/data/blind-quit-n5.toml --use-sim-time --quiet &
  gc=$!
  sleep 1
  "$bin" fleet-sim --scenario bringup/scenarios/quit-n5.toml --discovery-settle 3 2>&1 >/dev/null |
    sed -n 's/.*readers matched on the state topics, the last at \([0-9.]*\) s.*/\1/p' >>"$tmp/rustdds"
  wait "$echo_pid" || true
  kill "$gc"; wait "$gc" 2>/dev/null || true
  "$UAVREG_RCLPY_PYTHON" tests/py/rclpy_peer.py echo "$tmp/e.json" --uavs 5 --timeout 30 >"$tmp/echo.out" 2>&1 &
  echo_pid=$!
  wait_ready "$tmp/echo.out"
  "$UAVREG_RCLPY_PYTHON" tests/py/rclpy_peer.py match --uavs 5 >>"$tmp/fastdds"
  kill "$echo_pid"; wait "$echo_pid" 2>/dev/null || true
done
echo "fleet_sim (RustDDS) to an rclpy echo started first: $(stats <"$tmp/rustdds")"
echo "rclpy (Fast DDS) to an rclpy echo started first:    $(stats <"$tmp/fastdds")"
