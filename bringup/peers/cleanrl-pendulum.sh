#!/usr/bin/env bash
# CleanRL's DDPG or TD3 (vendor/cleanrl, unmodified) on Gymnasium's
# Pendulum-v1, on the CPU, with the trainer's torch; writes each episode's
# return as `uavreg pendulum` does (global_step,episodic_return).
#
#   bringup/peers/cleanrl-pendulum.sh ddpg|td3 SEED STEPS LEARNING_STARTS OUT.csv
set -euo pipefail
[ $# -eq 5 ] || { echo "usage: $0 ddpg|td3 SEED STEPS LEARNING_STARTS OUT.csv" >&2; exit 2; }
algo=$1 seed=$2 steps=$3 starts=$4 out=$5
case $algo in ddpg|td3) ;; *) echo "$0: ddpg or td3, not $algo" >&2; exit 2 ;; esac
root=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$(dirname "$out")"
out=$(cd "$(dirname "$out")" && pwd)/$(basename "$out")
bash "$root/bringup/setup.sh" --cleanrl
# shellcheck source=../torch-env.sh
source "$root/bringup/torch-env.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" # CleanRL writes its TensorBoard runs/ here
# One torch thread, as the trainer's host uses.
OMP_NUM_THREADS=1 PYTHONPATH="$root/vendor/cleanrl" python -u \
  "$root/vendor/cleanrl/cleanrl/${algo}_continuous_action.py" \
  --env-id Pendulum-v1 --seed "$seed" --total-timesteps "$steps" \
  --learning-starts "$starts" --no-cuda >"$work/stdout.txt"
{
  echo "global_step,episodic_return"
  sed -n 's/^global_step=\([0-9]*\), episodic_return=\[\(.*\)\]$/\1,\2/p' "$work/stdout.txt"
} >"$out"
rows=$(($(wc -l <"$out") - 1))
[ "$rows" -gt 0 ] || { echo "$0: no episodic_return in CleanRL's output" >&2; tail -5 "$work/stdout.txt" >&2; exit 1; }
echo "cleanrl $algo seed $seed: $rows episodes; wrote $out"
