#!/usr/bin/env python
"""The bend search against the straight start on random target sets (README, "Beyond one basin").

Seeded random sets of six targets inside the joint limits (10 % to 90 % of each range), on both
presets; each set optimised with pathopt's defaults and with ``global_starts=0`` under the same
budget. Prints one line per set: both lengths and their difference.

    python scripts/bench-bend-random.py [--sets 4] [--maxtime 2] [--maxeval 0] [--seed 42]
"""
import argparse

import numpy as np

import pathopt
from pathopt.optimize import optimize_path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=4, help="random sets per preset (default 4)")
    ap.add_argument("--maxtime", type=float, default=2.0, help="budget per run [s] (default 2)")
    ap.add_argument("--maxeval", type=int, default=0, help="evaluation budget per run instead (default 0: off)")
    ap.add_argument("--seed", type=int, default=42, help="seed of the target sets (default 42)")
    ap.add_argument("--time-budget", default="none",
                    help="time budget of both runs (default none: the pure length the README's figures measure)")
    args = ap.parse_args()
    budget = dict(maxeval=args.maxeval) if args.maxeval > 0 else dict(maxtime=args.maxtime)
    budget["time_budget"] = args.time_budget
    rng = np.random.default_rng(args.seed)
    for preset in ("irb140", "irb140-paper"):
        arm = pathopt.robot(preset)
        lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
        for k in range(args.sets):
            q = lo + (hi - lo) * (0.1 + 0.8 * rng.random((6, arm.dof)))
            bent = optimize_path(arm, q, **budget).summary()
            straight = optimize_path(arm, q, global_starts=0, **budget).summary()
            print(f"{preset} set {k}: bend search {bent['length_m']:.4f} m, straight start "
                  f"{straight['length_m']:.4f} m, difference {1000 * (bent['length_m'] - straight['length_m']):+.1f} mm "
                  f"(cubic {bent['cubic']:.3f} m)", flush=True)


if __name__ == "__main__":
    main()
