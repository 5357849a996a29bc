#!/usr/bin/env python3
"""Where a warehouse run's emergency stops (Safe violations of the Move stages)
happened, from its violations.csv: which leg of its route the forklift was driving
(its velocity: along x, a leg into the first shelf column; along y, the
cross-aisle; still, a pause or a turn) and where the base was. The base position
is observation 31-33 (position / 18, scaled to length 1 when longer), so it is
exact only within 18 m of the origin; rows beyond are counted apart.

  python3 scripts/warehouse-stops.py RUN [--last FRACTION]   (default: the last 0.25 of each stage's steps)
"""
import argparse
import collections
import csv
import math
import sys


def zone(x):
    if x < 4.5:
        return "west of the shelves (x < 4.5)"
    if x < 13:
        return "first shelf column (4.5-13)"
    if x < 17:
        return "cross-aisle (13-17)"
    return "second shelf column and east (x >= 17)"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run")
    p.add_argument("--last", type=float, default=0.25, help="the share of each stage's steps to look at (1: all)")
    a = p.parse_args()
    if not 0 < a.last <= 1:
        sys.exit("--last must be in (0, 1]")
    path = f"{a.run}/violations.csv"
    try:
        rows = [r for r in csv.DictReader(open(path)) if r["blamed"] == "Safe" and r["controller"].startswith("Move")]
    except (OSError, KeyError) as e:
        sys.exit(f"{path}: not a warehouse run's violations ({e})")
    for stage in sorted({r["controller"] for r in rows}):
        of = [r for r in rows if r["controller"] == stage]
        steps = [int(r["env_steps"]) for r in of]
        first = min(steps) + (1 - a.last) * (max(steps) - min(steps))
        of = [r for r in of if int(r["env_steps"]) >= first]
        leg, where = collections.Counter(), collections.Counter()
        for r in of:
            vx, vy = float(r["obs_forklift_vel_x"]), float(r["obs_forklift_vel_y"])
            leg["still" if math.hypot(vx, vy) < 0.05 else "along x (a leg into the first column)" if abs(vx) > abs(vy)
                else "along y (the cross-aisle)"] += 1
            px, py, pz = (float(r[f"obs_base_pos_{c}"]) for c in "xyz")
            where["beyond 18 m of the origin (not exact)" if math.hypot(px, py, pz) >= 0.99 else zone(18 * px)] += 1
        print(f"{stage}: {len(of)} stops in the last {a.last:g} of its steps")
        for title, counts in (("the forklift moving", leg), ("the base", where)):
            for k, v in counts.most_common():
                print(f"  {title} {k}: {v} ({100 * v / len(of):.0f}%)")


if __name__ == "__main__":
    main()
