#!/usr/bin/env bash
# echo-series.sh [RUNS]: the headless quit-n5 loop with an rclpy echo
# started first, RUNS times (50), each with the nodes' defaults (fleet_sim's
# discovery_settle 2.5 s): how many runs the echo got every epoch of every
# state, command, status and marker topic. Prints one line per run that lost
# something, then "K of RUNS runs complete". Needs bringup/setup.sh --rclpy
# and a release build (UAVREG_BIN names another uavreg binary); each run
# takes some 7 s.
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-50}
# shellcheck source=../rclpy-env.sh
source bringup/rclpy-env.sh
bin=${UAVREG_BIN:-target/release/uavreg}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"; kill "${gc:-}" 2>/dev/null || true' EXIT
wait_ready() { # the echo prints "ready" once its readers exist
  for _ in $(seq 1 200); do grep -q ready "$1" 2>/dev/null && return 0; sleep 0.05; done
  echo "echo-series: the echo did not start" >&2; exit 1
}
complete=0
for i in $(seq 1 "$runs"); do
  export ROS_DOMAIN_ID=$((150 + i % 50))
  "$UAVREG_RCLPY_PYTHON" tests/py/rclpy_peer.py echo "$tmp/e.json" --uavs 5 --timeout 60 >"$tmp/echo.out" 2>&1 &
  echo_pid=$!
  wait_ready "$tmp/echo.out"
  "$bin" ground-control --policy policies/quit-n5.toml --use-sim-time --quiet &
  gc=$!
  "$bin" fleet-sim --scenario bringup/scenarios/quit-n5.toml --quiet >/dev/null
  wait "$echo_pid" || true
  kill "$gc"; wait "$gc" 2>/dev/null || true
  lost=$("$UAVREG_RCLPY_PYTHON" - "$tmp/e.json" <<'PY'
import json, sys
g = json.load(open(sys.argv[1]))["got"]
want = set(range(101))
lost = []
def check(topic, epochs, expect):
    miss = sorted(expect - set(epochs))
    if miss:
        lost.append(f"{topic} {len(miss)} epochs (first {miss[0]})")
for k in range(1, 6):
    for leaf in ["pose", "battery"]:
        check(f"/uav{k}/{leaf}", [r[0] // 10 for r in g[f"/uav{k}/{leaf}"]], want)
    check(f"/uav{k}/cmd", [r[0] for r in g[f"/uav{k}/cmd"]], set(range(100)))
    if len(g[f"/uav{k}/altitude"]) != 101:
        lost.append(f"/uav{k}/altitude {101 - len(g[f'/uav{k}/altitude'])} epochs")
check("/fleet/status", [s["epoch"] for s in g["/fleet/status"]], want)
check("/fleet/markers", [r[0] // 10 for r in g["/fleet/markers"]], want)
print("; ".join(lost))
PY
)
  if [ -z "$lost" ]; then complete=$((complete + 1)); else echo "run $i lost: $lost"; fi
done
echo "$complete of $runs runs complete"
