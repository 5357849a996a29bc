#!/usr/bin/env bash
# The main job: a short CBTRL training run on goal-reach-2d with the distributed
# system (about 15 s on 2 cores once built): `cbtrl launch` starts a learner, a
# feasibility trainer and two actors as separate processes on one Fast DDS domain
# (this host only: shared memory + UDP on 127.0.0.1). pi_1 (Safety), then the
# feasibility estimator of C_Goal from its data, then pi_2 (Goal) under the BT with
# the progress-constraint mask, then a 1000-episode evaluation. Prints the table
# and where the run directory is. Extra arguments go to `cbtrl launch`
# (e.g. --seed 3, --actors 1, --domain 7).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)" --target cbtrl
./build/apps/cbtrl analyze trees/goal_reach_2d.xml
echo
rm -rf runs/main/goal_reach_2d-cbtrl
./build/apps/cbtrl launch configs/goal_reach_2d/cbtrl.yaml --actors 2 --out runs/main/goal_reach_2d-cbtrl "$@"
