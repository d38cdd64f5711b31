#!/usr/bin/env bash
# Scores each shipped policy on held-out days of its family (docs/model.md,
# "Families of days, and held-out evaluation"): DRAWS days from the first
# held-out seed, with and without the runtime guard, beside passive reaction
# and planner:1 on the same days. Writes results/heldout/NAME.json, which
# `uavreg report` turns into the results page's first section.
#   bringup/heldout.sh                 every family, 100 days each
#   bringup/heldout.sh -n 20 quit-n5   the named ones, 20 days each
set -euo pipefail
cd "$(dirname "$0")/.."
draws=100
while [ $# -gt 0 ]; do
  case $1 in
    -n) draws=${2:?-n needs a number}; shift 2 ;;
    *) break ;;
  esac
done
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  names=(static-n3 static-n4 static-n5 static-n6 quit-n4 quit-n5 quit-n6
    join-n3 join-n4 join-n5 dyn-n4 dyn-n5 dyn-quit-n5 dyn-join-n4 chain-n5)
fi
cargo build --release --locked --quiet
bin=$PWD/target/release/uavreg
mkdir -p results/heldout
for n in "${names[@]}"; do
  start=$(date +%s)
  pilot=policy:policies/$n.toml
  [ -e "policies/$n.schedule.toml" ] && pilot=schedule:policies/$n.schedule.toml
  "$bin" eval --scenario "bringup/scenarios/$n.toml" --controller "$pilot" \
    --draws "$draws" --guard --json > "results/heldout/$n.json.part"
  mv "results/heldout/$n.json.part" "results/heldout/$n.json"
  echo "heldout: $n, $draws days, $(( $(date +%s) - start )) s"
done
