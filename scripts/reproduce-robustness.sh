#!/usr/bin/env bash
# Robustness of CBTRL on goal-reach-2d over seeds, in both schedules: `cbtrl train`
# (one process, two runs side by side) and `cbtrl launch --actors 2` (one launch at
# a time, each on its own domain). `cbtrl summarize` of each prints the table with
# "seeds at the target, 0 pi_2 violations" (issue 16's target: 19 of seeds 1-20).
# About 8 minutes a schedule for 20 seeds here.
# Usage: bash scripts/reproduce-robustness.sh [OUT=runs/robustness]
#        SEEDS="1 2 3" MODES="train launch" CONFIG=configs/goal_reach_2d/cbtrl.yaml
#        CBTRL_CLI=path/to/cbtrl (a copy, so that build/ can be rebuilt meanwhile)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/robustness}
seeds=${SEEDS:-$(seq 1 20)}
modes=${MODES:-train launch}
config=${CONFIG:-configs/goal_reach_2d/cbtrl.yaml}
cli=${CBTRL_CLI:-./build/apps/cbtrl}
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build; }
method=$(basename "$config" .yaml)

for mode in $modes; do
  mkdir -p "$out/$mode/$method"
  case $mode in
    train)
      pids=()
      for seed in $seeds; do
        dir="$out/$mode/$method/seed$seed"
        "$cli" train "$config" --seed "$seed" --out "$dir" --quiet > "$dir.log" 2>&1 &
        pids+=($!)
        if (( ${#pids[@]} == 2 )); then wait "${pids[@]}" || true; pids=(); fi
      done
      if (( ${#pids[@]} > 0 )); then wait "${pids[@]}" || true; fi
      ;;
    launch)
      for seed in $seeds; do
        dir="$out/$mode/$method/seed$seed"
        rm -rf "$dir"  # a launch refuses a used run directory
        "$cli" launch "$config" --actors 2 --domain $((150 + seed % 80)) --seed "$seed" --out "$dir" > "$dir.log" 2>&1 ||
          echo "launch of seed $seed failed: see $dir.log" >&2
      done
      ;;
    *) echo "unknown mode $mode (train or launch)" >&2; exit 2 ;;
  esac
  echo "== $mode"
  "$cli" summarize "$out/$mode" | tee "$out/$mode/summary.md"
done
