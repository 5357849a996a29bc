#!/usr/bin/env bash
# Reproduces the distributed figures of docs/distributed.md: `cbtrl launch` of the
# goal-reach-2d CBTRL config with 2 actors, seeds 1-5, one launch at a time (each
# uses both cores), each on its own domain id. About 80 s once built.
# Usage: bash scripts/reproduce-distributed.sh [OUT=runs/distributed] [ACTORS=2]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/distributed}
actors=${2:-2}
cli=./build/apps/cbtrl
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build; }
mkdir -p "$out/cbtrl"
for seed in 1 2 3 4 5; do
  dir="$out/cbtrl/seed$seed"
  rm -rf "$dir"  # a launch refuses a used run directory
  "$cli" launch configs/goal_reach_2d/cbtrl.yaml --actors "$actors" --domain $((200 + seed)) --seed "$seed" --out "$dir" \
    > "$dir.log" 2>&1 || { echo "launch of seed $seed failed: see $dir.log" >&2; exit 1; }
done
"$cli" summarize "$out" > "$out/summary.md"
cat "$out/summary.md"
