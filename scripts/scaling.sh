#!/usr/bin/env bash
# Scaling figures of docs/deploy.md: the goal-reach-2d CBTRL launch with 1, 2 and 4
# actors over shared memory (a local launch) and over the network path (UDP on
# 127.0.0.1, no shared memory: `cbtrl launch --no-shared-memory`), one at a time.
# Per launch: wall time, env steps/s, batches/s per actor (the message rate), each
# process's CPU microseconds per transition, and the actors one learner serves
# before it is the bottleneck (its CPU per transition against an actor's).
#   bash scripts/scaling.sh [OUT=runs/scaling]      (about 3 min here, once built)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/scaling}
cli=${CBTRL_CLI:-./build/apps/cbtrl}
command -v python3 >/dev/null || { echo "scaling: needs python3 (apt-get install python3)" >&2; exit 2; }
[[ -x $cli ]] || { cmake -S . -B build -G Ninja >/dev/null && cmake --build build; }
if [[ "${SCALING_REPORT_ONLY:-0}" != 1 ]]; then  # 1: only the table, from the runs already in OUT
rm -rf "$out"
mkdir -p "$out"
for path in shm udp; do
  for n in 1 2 4; do
    dir="$out/$path-$n"
    extra=()
    [[ $path == udp ]] && extra=(--no-shared-memory)
    "$cli" launch configs/goal_reach_2d/cbtrl.yaml --actors "$n" --quiet --out "$dir" "${extra[@]}" >"$dir.log" 2>&1 \
      || { echo "scaling: launch $path-$n failed: $dir.log" >&2; exit 1; }
  done
done
fi
python3 - "$out" <<'EOF' | tee "$out/scaling.md"
import json, sys
out = sys.argv[1]
print("| path | actors | wall s | env steps/s | batches/s per actor | success | CPU µs per transition: learner | trainer | an actor |")
print("|---|---|---|---|---|---|---|---|---|")
rows = []
for path in ("shm", "udp"):
    for n in (1, 2, 4):
        d = f"{out}/{path}-{n}"
        s = json.load(open(f"{d}/train_summary.json"))
        launch = json.load(open(f"{d}/launch.json"))["processes"]
        delivery = json.load(open(f"{d}/delivery/learner.json"))["actors"]
        ev = json.load(open(f"{d}/eval.json"))
        wall, steps = s["wall_seconds"], s["env_steps"]
        per_actor = sum(v["received"] for v in delivery.values()) / len(delivery) / wall
        cpu = lambda name: launch[name].get("cpu_seconds", 0.0)
        actor_cpu = sum(cpu(f"actor-{i}") for i in range(n)) / n
        us = lambda c, transitions: 1e6 * c / max(1, transitions)
        learner_us, trainer_us, actor_us = us(cpu("learner"), steps), us(cpu("feasibility"), steps), us(actor_cpu, steps / n)
        rows.append((path, n, learner_us, actor_us))
        print(f"| {path} | {n} | {wall:.1f} | {steps / wall:.0f} | {per_actor:.1f} | {100 * ev['success_rate']:.1f}% | "
              f"{learner_us:.1f} | {trainer_us:.1f} | {actor_us:.1f} |")
print()
for path, n, learner_us, actor_us in rows:
    if n != 1:
        continue
    served = actor_us / learner_us
    line = (f"{path}: the learner takes at most {1e6 / learner_us:.0f} transitions/s (its CPU per transition), "
            f"an actor makes {1e6 / actor_us:.0f}/s on a core of its own: ")
    if served < 1:
        line += f"one actor already outpaces the learner {1 / served:.1f}x, so on goal-reach-2d the learner bounds the run with one actor"
    else:
        line += f"one learner serves about {served:.1f} actors before it is the bottleneck"
    print(line + " (the feasibility trainer, on a core of its own, bounds it sooner where its CPU per transition is larger)")
EOF
