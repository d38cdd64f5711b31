#!/usr/bin/env bash
# The paper's recipe with one change at a time, at the paper's budget
# (docs/training.md, "The paper's recipe"): `uavreg train --paper` plus the
# variant's one setting, up to 10,000 episodes or 200 greedy tests without a
# better one, into results/paper/ablation/VARIANT/SCENARIO-sSEED (its
# output: target/paper-ablation/). A run that was stopped is resumed from
# its checkpoint; a finished one is left as it is.
#   bringup/paper-ablation.sh VARIANT [SCENARIO] [SEED] [MINUTES]
#   e.g. bringup/paper-ablation.sh warm static-n5 1
# VARIANT is one change, or changes joined by '+' (warm+cartesian: the
# warm start and cartesian actions). MINUTES, when given, is a wall-time
# budget: the run stops there as finished (`max_minutes`), so that it can
# end within a session on a machine that may not keep its checkpoint. A
# run its time budget stopped, whose checkpoint is still here, goes on from
# it when run again with a larger MINUTES (the budget counts the run's
# whole elapsed time, not the time since the resume).
# Variants (each the paper's settings but one):
#   cartesian  cartesian actions instead of polar
#   small      a 128-128 network instead of 400-300
#   td3        TD3 (twin critics, target smoothing, delayed actor) for DDPG
#   warm       a warm start: the actor cloned from planner:1 (16
#              demonstrations, 4 DAgger rounds) before the paper's training
#   shorten    the shorten edge rule (a move that would leave the area is
#              cut at the edge) instead of ending the episode
#   critic     a critic warm-up: the actor is held for the first 5,000
#              updates while the critic learns (with warm: the clone's)
#   decay      the exploration variance decays x0.998 per episode, not
#              x0.9995: the paper's final sigma^2 (0.004 at episode
#              10,000) is reached at 2,500, before the patience rule can
#              end a run with the noise still large
set -euo pipefail
cd "$(dirname "$0")/.."
variant=${1:?variant: cartesian, small, td3, warm, shorten, critic or decay, or several joined by +}
scenario=${2:-static-n5}
seed=${3:-1}
minutes=${4:-100000}
change=()
IFS=+ read -r -a parts <<<"$variant"
for part in "${parts[@]}"; do
  case $part in
    cartesian) change+=(--set 'decoding="cartesian"') ;;
    small) change+=(--set 'hidden=[128, 128]') ;;
    td3) change+=(--set td3=true) ;;
    warm) change+=(--set demo_episodes=16 --set bc_updates=10000 --set dagger_rounds=4) ;;
    shorten) change+=(--set 'edge="shorten"') ;;
    critic) change+=(--set critic_warmup=5000) ;;
    decay) change+=(--set noise_decay=0.998) ;;
    *) echo "paper-ablation: unknown change '$part' in $variant (cartesian, small, td3, warm, shorten, critic, decay)" >&2; exit 2 ;;
  esac
done
out=results/paper/ablation/$variant/$scenario-s$seed
log=target/paper-ablation/$variant-$scenario-s$seed.out
mkdir -p "$(dirname "$out")" target/paper-ablation
# A run writes its sidecar when it ends, interrupted too. With its
# checkpoint here, it has finished when its last summary does not say
# "(interrupted)"; without one (a fresh clone: only finished runs are
# committed), a sidecar means it has finished.
last=$(grep -h ' episodes, .* updates, ' "$log" 2>/dev/null | tail -1 || true)
budget=$(sed -n 's/^max_minutes = \([0-9]*\).*/\1/p' "$out.toml" 2>/dev/null | head -1)
more=()
if [ -n "${4:-}" ] && [ -d "$out.ckpt" ] && [[ $last == *"(time budget)"* ]] && [ "$minutes" -gt "${budget:-0}" ]; then
  echo "paper-ablation: $out stopped at its ${budget}-min budget; going on to $minutes min"
  more=(--set "max_minutes=$minutes")
elif [ -f "$out.toml" ] && { [ ! -d "$out.ckpt" ] || { [ -n "$last" ] && [[ $last != *"(interrupted)"* ]]; }; }; then
  echo "paper-ablation: $out has finished${last:+: $last}"
  exit 0
fi
bash bringup/setup.sh --torch
# shellcheck source=torch-env.sh
source bringup/torch-env.sh
cargo build --release --locked --features train --quiet
bin=${CARGO_TARGET_DIR:-target}/release/uavreg
if [ -d "$out.ckpt" ]; then
  "$bin" train --resume "$out.ckpt" "${more[@]}" | tee -a "$log"
else
  "$bin" train --scenario "bringup/scenarios/$scenario.toml" --out "$out" \
    --seed "$seed" --paper --set "max_minutes=$minutes" --set patience=200 "${change[@]}" | tee -a "$log"
fi
