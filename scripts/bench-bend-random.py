#!/usr/bin/env python
"""The bend search against the straight start on random target sets (README, "Beyond one basin").

Seeded random sets of six targets inside the joint limits (10 % to 90 % of each range), on both
presets; each set optimised with pathopt's defaults and with ``global_starts=0`` under the same
budget. Prints one line per set: both lengths and their difference.

    python scripts/bench-bend-random.py [--sets 4] [--maxtime 2] [--maxeval 0] [--seed 42]
"""
from bench_random_sets import budget, parser, random_sets
from pathopt.optimize import optimize_path


def main() -> None:
    ap = parser(__doc__, maxtime=2.0, seed=42)
    ap.add_argument("--time-budget", default="none",
                    help="time budget of both runs (default none: the pure length the README's figures measure)")
    args = ap.parse_args()
    run = dict(budget(args), time_budget=args.time_budget)
    for preset, arm, k, q in random_sets(args.sets, args.seed):
        bent = optimize_path(arm, q, **run).summary()
        straight = optimize_path(arm, q, global_starts=0, **run).summary()
        print(f"{preset} set {k}: bend search {bent['length_m']:.4f} m, straight start "
              f"{straight['length_m']:.4f} m, difference {1000 * (bent['length_m'] - straight['length_m']):+.1f} mm "
              f"(cubic {bent['cubic']:.3f} m)", flush=True)


if __name__ == "__main__":
    main()
