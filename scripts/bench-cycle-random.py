#!/usr/bin/env python
"""The movej time budget on random target sets (README, "Cycle time").

Seeded random sets of six targets inside the joint limits (10 % to 90 % of each range), on both
presets; each set optimised with pathopt's defaults (every segment within its own MoveJ time) and,
for comparison, on the pure length (``time_budget="none"``), under the same budget. Prints one line
per set: length and cycle time (toppra) of both, against MoveJ's; then the worst cases.

    python scripts/bench-cycle-random.py [--sets 4] [--maxtime 3] [--maxeval 0] [--seed 7]
"""
from bench_random_sets import budget, parser, random_sets
from pathopt.optimize import optimize_path


def main() -> None:
    args = parser(__doc__, maxtime=3.0, seed=7).parse_args()
    run = budget(args)
    worst_time, worst_length = 0.0, 0.0
    for preset, arm, k, q in random_sets(args.sets, args.seed):
        timed = optimize_path(arm, q, **run).summary()
        free = optimize_path(arm, q, time_budget="none", **run).summary()
        worst_time = max(worst_time, timed["cycle_time_vs_movej"])
        worst_length = max(worst_length, timed["length_vs_movej"])
        print(f"{preset} set {k}: MoveJ {timed['linear']:.3f} m in {timed['movej_time_s']:.3f} s; "
              f"movej budget {100 * timed['length_vs_movej']:.1f} % of its length in "
              f"{100 * timed['cycle_time_vs_movej']:.2f} % of its time; pure length "
              f"{100 * free['length_vs_movej']:.1f} % in {100 * free['cycle_time_vs_movej']:.1f} %", flush=True)
    print(f"worst: cycle time {100 * worst_time:.2f} % of MoveJ's, length {100 * worst_length:.1f} % of MoveJ's")


if __name__ == "__main__":
    main()
