#!/usr/bin/env bash
# Retrains shipped policies with the command recorded in each sidecar
# (policies/NAME.toml, [training] command: `uavreg train` or `uavreg tune`),
# JOBS at a time, printing a line as each run starts and finishes (its log:
# target/train-all/NAME.log) and, at the end, each policy's score and wall
# time.
#   bringup/train-all.sh                    all shipped policies, two at a time
#   bringup/train-all.sh -j 1 quit-n5 ...   the named ones, one at a time
#   bringup/train-all.sh -o DIR quit-n5     write to DIR/NAME instead of over
#                                           the shipped files (a reproduction
#                                           check: says whether the weights
#                                           equal the shipped ones)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=2
outdir=
while [ $# -gt 0 ]; do
  case $1 in
    -j) jobs=${2:?-j needs a number}; shift 2 ;;
    -o) outdir=${2:?-o needs a folder}; shift 2 ;;
    *) break ;;
  esac
done
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in policies/*.toml; do
    # Schedules are no policy; NAME-rl is NAME's RL stage, made by NAME's run.
    case $f in *.schedule.toml | *-rl.toml) continue ;; esac
    names+=("$(basename "$f" .toml)")
  done
fi
bash bringup/setup.sh --torch
# shellcheck source=torch-env.sh
source bringup/torch-env.sh
cargo build --release --locked --features train --quiet
mkdir -p target/train-all
total=${#names[@]}
finished=0
running=0
report() { # wait for one run and say so
  wait -n || true
  running=$((running - 1))
  finished=$((finished + 1))
  echo "train-all: $finished of $total finished"
}
for name in "${names[@]}"; do
  sidecar=policies/$name.toml
  # A command with double quotes in it is a TOML """…""" string; else "…".
  cmd=$(sed -n 's/^command = """\(.*\)"""$/\1/p' "$sidecar")
  [ -n "$cmd" ] || cmd=$(sed -n 's/^command = "\(.*\)"$/\1/p' "$sidecar" | sed 's/\\"/"/g')
  case $cmd in
    "uavreg train "* | "uavreg tune "*) ;;
    *) echo "train-all: $sidecar: no \`uavreg train\` or \`uavreg tune\` command in [training]" >&2; exit 1 ;;
  esac
  if [ -n "$outdir" ]; then
    mkdir -p "$outdir"
    cmd=${cmd/--out policies\/$name/--out $outdir\/$name}
  fi
  echo "train-all: $name: $cmd"
  # The command starts with `uavreg`: run the binary just built.
  eval "target/release/$cmd" >"target/train-all/$name.log" 2>&1 &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    report
  fi
done
while [ "$running" -gt 0 ]; do
  report
done
status=0
for name in "${names[@]}"; do
  log=target/train-all/$name.log
  made=${outdir:-policies}/$name
  if grep -q "wrote " "$log"; then
    line="$name: SC $(sed -n 's/^score = //p' "$made.toml") on the file, $(sed -n 's/^wall_time_s = //p' "$made.toml") s"
    if [ -n "$outdir" ]; then
      if cmp -s "$made.safetensors" "policies/$name.safetensors"; then
        line="$line; the same weights as the shipped policy"
      else
        line="$line; weights differ from the shipped policy's (shipped SC $(sed -n 's/^score = //p' "policies/$name.toml"))"
      fi
    fi
    echo "$line"
  else
    echo "$name: FAILED, see $log" >&2
    status=1
  fi
done
exit $status
