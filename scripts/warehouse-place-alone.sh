#!/usr/bin/env bash
# The warehouse's Place controller alone, for BTRL and then CBTRL (whose Place
# estimator is pretrained on BTRL's Place dataset), each 4·10^6 steps (STEPS, the configs') in the Place
# set-up with the other controllers scripted; then each evaluated alone in its
# set-up, greedy and sampled (200 episodes). Change 15's two 4·10^6-step runs took 4 and 8 min. What
# docs/results/warehouse ("Place alone") reports.
#
# Usage: bash scripts/warehouse-place-alone.sh [OUT=runs/place-alone]
#   SEED=1; STEPS=4000000 Place steps a method; CBTRL_CLI=path runs that cbtrl binary instead of building ./build/apps/cbtrl
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/place-alone}
seed=${SEED:-1}
steps=${STEPS:-4000000}
cli=${CBTRL_CLI:-./build/apps/cbtrl}
if [[ -z ${CBTRL_CLI:-} ]]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build build --target cbtrl >/dev/null
fi
rm -rf "$out" && mkdir -p "$out"
# The table's configs with Place's stage alone: the other controllers stand still
# (all levels 0, suction off), and the task's evaluation is skipped in effect (it
# needs them); Place's set-up evaluation is what counts.
place_alone=(--set "stages=[{controller: Place, setup: Place, under_tree: false, steps: $steps}]"
             --set 'scripted={SelectNewItem: 1562, Move: 1562, Grasp: 1562}'
             --set evaluation.final_episodes=1)
"$cli" train configs/warehouse/btrl.yaml "${place_alone[@]}" --seed "$seed" --out "$out/btrl" --quiet
"$cli" train configs/warehouse/cbtrl.yaml "${place_alone[@]}" --set "feasibility.prior_dataset=$out/btrl/feasibility/transitions.log" \
  --seed "$seed" --out "$out/cbtrl" --quiet
for method in btrl cbtrl; do
  for mode in greedy sampled; do
    dir="$out/$method-$mode"
    rm -rf "$dir" && mkdir -p "$dir"
    cp -r "$out/$method/checkpoints" "$dir/"
    deterministic=$([[ $mode == greedy ]] && echo true || echo false)
    sed "s|^  deterministic: .*|  deterministic: $deterministic|" "$out/$method/config.yaml" > "$dir/config.yaml"
    "$cli" eval "$dir" --setup Place --episodes 200 > /dev/null
  done
done
# Training success over the stage (every 10^5 steps) and each evaluation's line.
for method in btrl cbtrl; do
  echo "== $method: training success and violations every 10^5 Place steps"
  awk -F, 'NR > 1 { n++; e += $6; s += $6 * $8; if (n % 49 == 0) { printf "%d steps: %.1f%% success, %d violations\n", $4, 100 * s / e, $9; e = 0; s = 0 } }' "$out/$method/metrics.csv"
  for mode in greedy sampled; do
    echo "-- $method alone in Place's set-up, $mode:"
    grep -A2 '^| method' "$out/$method-$mode/eval_Place.md" | tail -1
  done
done
