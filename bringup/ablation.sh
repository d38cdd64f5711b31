#!/usr/bin/env bash
# The learning ablation and the network-size comparison behind the results
# page: each variant trained at the same wall-time budget, two runs at a
# time, one row per run appended to results/ablation.csv or
# results/network-size.csv (scenario, variant, seed, wall_s, score,
# passive_score). Then `uavreg report` puts them on the page.
#   bringup/ablation.sh ablation MINUTES "SCENARIOS" "SEEDS" [VARIANTS]
#   bringup/ablation.sh sizes MINUTES "SCENARIOS" "SEEDS"
# e.g. bringup/ablation.sh ablation 2 "static-n5 quit-n5 join-n4 dyn-n5" "1"
# Variants (cumulative, as the results page lists them):
#   paper      the paper's DDPG/APC from scratch (polar, 400-300, --paper)
#   before     the recipe before the direct search: planner warm start,
#              DAgger, DDPG/APC fine-tuning (polar, 400-300)
#   cartesian  the same with the cartesian decoding
#   td3        plus the TD3 fine-tune (n-step 3, critic warm-up, Q-filter)
#   search     plus the direct search for the second half of the budget
#   shipped    the shipped recipe: DAgger clones and the direct search, no
#              fine-tuning, the rest of the budget searching
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:?ablation or sizes}
minutes=${2:?wall-time budget in minutes}
scenarios=${3:?scenarios}
seeds=${4:-1}
variants=${5:-paper before cartesian td3 search shipped}
bash bringup/setup.sh --torch
# shellcheck source=torch-env.sh
source bringup/torch-env.sh
cargo build --release --locked --features train --quiet
bin=target/release/uavreg
out=target/ablation
mkdir -p "$out" results
half=$(python3 -c "print($minutes / 2)")
# Settings of the recipe before this comparison's additions.
before=(--set 'decoding="polar"' --set 'hidden=[400, 300]' --set batch=512
  --set 'teachers=["planner:1"]' --set dagger_rounds=2 --set bc_updates=3000
  --set bc_weight=5 --set noise_variance=0.1 --set episodes=1000000
  --set search_generations=0 --set workers=1 --set "max_minutes=$minutes")
td3=(--set td3=true --set n_step=3 --set critic_warmup=1000 --set q_filter=true --set bc_decay=0.9995)
args_for() { # variant -> uavreg train arguments
  case $1 in
    paper) echo --paper --set workers=1 --set "max_minutes=$minutes" --set episodes=1000000 ;;
    before) printf '%q ' "${before[@]}" ;;
    cartesian) printf '%q ' "${before[@]}" --set 'decoding="cartesian"' ;;
    td3) printf '%q ' "${before[@]}" --set 'decoding="cartesian"' "${td3[@]}" ;;
    search) printf '%q ' "${before[@]}" --set 'decoding="cartesian"' "${td3[@]}" \
      --set "max_minutes=$half" --set "search_max_minutes=$half" --set search_generations=1000000 --set search_threads=1 ;;
    shipped) echo --set "max_minutes=$minutes" --set search_generations=1000000 --set search_threads=1 ;;
    128-128) echo --set "'hidden=[128, 128]'" --set batch=256 --set "max_minutes=$minutes" --set search_generations=1000000 --set search_threads=1 ;;
    256-256) echo --set "'hidden=[256, 256]'" --set batch=256 --set "max_minutes=$minutes" --set search_generations=1000000 --set search_threads=1 ;;
    400-300) echo --set "'hidden=[400, 300]'" --set batch=512 --set "max_minutes=$minutes" --set search_generations=1000000 --set search_threads=1 ;;
    *) echo "ablation: unknown variant $1" >&2; exit 2 ;;
  esac
}
case $what in
  ablation) table=results/ablation.csv ;;
  sizes) table=results/network-size.csv; variants="128-128 256-256 400-300" ;;
  *) echo "ablation: expected ablation or sizes, got $what" >&2; exit 2 ;;
esac
[ -f "$table" ] || echo "scenario,variant,seed,wall_s,score,passive_score" >"$table"
one() { # scenario variant seed
  local s=$1 v=$2 seed=$3 name="$1-$2-s$3"
  local args
  args=$(args_for "$v")
  if eval "$bin train --scenario bringup/scenarios/$s.toml --out $out/$name --seed $seed $args" >"$out/$name.out" 2>&1; then
    local side=$out/$name.toml
    local wall score passive
    wall=$(sed -n 's/^wall_time_s = //p' "$side")
    score=$(sed -n 's/^score = //p' "$side")
    passive=$(sed -n 's/^passive_score = //p' "$side")
    echo "$s,$v,$seed,$wall,$score,$passive" >>"$table"
    echo "ablation: $s $v seed $seed: SC $score (passive $passive) in $wall s"
  else
    echo "ablation: $s $v seed $seed FAILED, see $out/$name.out" >&2
  fi
}
running=0
for seed in $seeds; do
  for s in $scenarios; do
    for v in $variants; do
      one "$s" "$v" "$seed" &
      running=$((running + 1))
      if [ "$running" -ge 2 ]; then
        wait -n || true
        running=$((running - 1))
      fi
    done
  done
done
wait
