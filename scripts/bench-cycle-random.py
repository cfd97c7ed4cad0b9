#!/usr/bin/env python
"""The movej time budget on random target sets (README, "Cycle time").

Seeded random sets of six targets inside the joint limits (10 % to 90 % of each range), on both
presets; each set optimised with pathopt's defaults (every segment within its own MoveJ time) and,
for comparison, on the pure length (``time_budget="none"``), under the same budget. Prints one line
per set: length and cycle time (toppra) of both, against MoveJ's; then the worst cases.

    python scripts/bench-cycle-random.py [--sets 4] [--maxtime 3] [--maxeval 0] [--seed 7]
"""
import argparse

import numpy as np

import pathopt
from pathopt.optimize import optimize_path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=4, help="random sets per preset (default 4)")
    ap.add_argument("--maxtime", type=float, default=3.0, help="budget per run [s] (default 3)")
    ap.add_argument("--maxeval", type=int, default=0, help="evaluation budget per run instead (default 0: off)")
    ap.add_argument("--seed", type=int, default=7, help="seed of the target sets (default 7)")
    args = ap.parse_args()
    budget = dict(maxeval=args.maxeval) if args.maxeval > 0 else dict(maxtime=args.maxtime)
    rng = np.random.default_rng(args.seed)
    worst_time, worst_length = 0.0, 0.0
    for preset in ("irb140", "irb140-paper"):
        arm = pathopt.robot(preset)
        lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
        for k in range(args.sets):
            q = lo + (hi - lo) * (0.1 + 0.8 * rng.random((6, arm.dof)))
            timed = optimize_path(arm, q, **budget).summary()
            free = optimize_path(arm, q, time_budget="none", **budget).summary()
            worst_time = max(worst_time, timed["cycle_time_vs_movej"])
            worst_length = max(worst_length, timed["length_vs_movej"])
            print(f"{preset} set {k}: MoveJ {timed['linear']:.3f} m in {timed['movej_time_s']:.3f} s; "
                  f"movej budget {100 * timed['length_vs_movej']:.1f} % of its length in "
                  f"{100 * timed['cycle_time_vs_movej']:.2f} % of its time; pure length "
                  f"{100 * free['length_vs_movej']:.1f} % in {100 * free['cycle_time_vs_movej']:.1f} %", flush=True)
    print(f"worst: cycle time {100 * worst_time:.2f} % of MoveJ's, length {100 * worst_length:.1f} % of MoveJ's")


if __name__ == "__main__":
    main()
