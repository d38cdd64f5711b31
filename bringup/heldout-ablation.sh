#!/usr/bin/env bash
# The held-out ablation of the family recipe (docs/training.md, "The RL
# stage over a family"): per family and seed, the recipe's stages added one
# at a time, each stage's result taken as it is (no validation step), and
# every variant scored on the same held-out days in one `eval --draws` run.
# Writes results/heldout-ablation/FAMILY.json, which `uavreg report` puts on
# the results page. Two trainings run at a time.
#   bringup/heldout-ablation.sh [-n DAYS] [-e RL_EPISODES] "FAMILIES" "SEEDS"
#   e.g. bringup/heldout-ablation.sh -n 100 -e 400 "quit-n5 join-n4" "1 2 3"
# Variants (policies in target/heldout-ablation/FAMILY/VARIANT-sSEED.toml):
#   clone         the untrained residual policy: its base, planner:1 seeing
#                 the users (the planner's clone)
#   rl            plus the RL stage: TD3 in the APC structure over 16
#                 training days (its trained actor, rl_search-sSEED-rl.toml)
#   rl_search     plus the direct search over the same days (from the
#                 trained actor if it beats the clone there, else the clone)
#   search        the direct search alone, from the clone
#   blind         the earlier recipe on the paper's blind state: planner
#                 clones and DAgger, then the direct search on the file's
#                 one episode
set -euo pipefail
cd "$(dirname "$0")/.."
days=100
episodes=400
while [ $# -gt 0 ]; do
  case $1 in
    -n) days=${2:?-n needs a number}; shift 2 ;;
    -e) episodes=${2:?-e needs a number}; shift 2 ;;
    *) break ;;
  esac
done
families=${1:?families, e.g. "quit-n5 join-n4"}
seeds=${2:-1 2 3}
bash bringup/setup.sh --torch
# shellcheck source=torch-env.sh
source bringup/torch-env.sh
cargo build --release --locked --features train --quiet
out=target/heldout-ablation
mkdir -p "$out" results/heldout-ablation
# A copy, so that a later build cannot change the binary under the runs.
cp target/release/uavreg "$out/uavreg"
bin=$PWD/$out/uavreg
common=(--days 16 --first-day 1 --validation-days 0 --lead 1 --scale 0.2
  --hidden 64,64 --directions 8 --sigma 0.0002 --max-minutes 0)
job() { # family variant seed
  local f=$1 v=$2 s=$3 dir=$out/$1
  local p=$dir/$v-s$s scenario=bringup/scenarios/$1.toml
  mkdir -p "$dir"
  case $v in
    clone) "$bin" tune --scenario "$scenario" --out "$p" --seed "$s" "${common[@]}" --generations 0 ;;
    rl_search) "$bin" tune --scenario "$scenario" --out "$p" --seed "$s" "${common[@]}" --generations 150 --rl-episodes "$episodes" ;;
    search) "$bin" tune --scenario "$scenario" --out "$p" --seed "$s" "${common[@]}" --generations 150 ;;
    blind) "$bin" train --scenario "$scenario" --out "$p" --seed "$s" --set search_threads=1 ;;
    *) echo "heldout-ablation: unknown variant $v" >&2; return 2 ;;
  esac >"$p.out" 2>&1 || { echo "heldout-ablation: $f $v seed $s failed (see $p.out)" >&2; return 1; }
  echo "heldout-ablation: $f $v seed $s done"
}
export -f job
export bin out episodes
export common_str="${common[*]}"
# The long runs (the RL stage) first, so that two at a time keep both
# cores busy to the end.
for v in rl_search blind search clone; do
  for f in $families; do
    for s in $seeds; do echo "$f $v $s"; done
  done
done | xargs -P 2 -L 1 bash -c 'common=($common_str); job "$@"' _
for f in $families; do
  start=$(date +%s)
  first="" with=()
  for v in clone rl rl_search search blind; do
    for s in $seeds; do
      c=policy:$out/$f/$v-s$s.toml
      [ "$v" = rl ] && c=policy:$out/$f/rl_search-s$s-rl.toml
      if [ -z "$first" ]; then first=$c; else with+=(--with "$c"); fi
    done
  done
  "$bin" eval --scenario "bringup/scenarios/$f.toml" --controller "$first" "${with[@]}" \
    --draws "$days" --json >"results/heldout-ablation/$f.json.part"
  mv "results/heldout-ablation/$f.json.part" "results/heldout-ablation/$f.json"
  echo "heldout-ablation: $f scored on $days held-out days in $(( $(date +%s) - start )) s"
done
