"""Obstacles on the shortened path: for each seed a target set (seed 0: set 1; others: set 1 moved by
N(0, 0.25 rad) inside the limits), its optimum without a cell, then up to two obstacles (a sphere or a box,
random but seeded) placed on that path where it leaves the program's TCP path by more than 30 mm and
where the program's own motion stays clear, then the optimum with that cell. One JSON line per seed.

    python scripts/bench-cell-placements.py --seeds 1,3,4 --maxeval 1500 [--time-budget none]
"""
import argparse
import json
import os
import tempfile
import time

import numpy as np

import pathopt
from pathopt import _core
from pathopt.cell import build_cell, check_path, linear_rows, program_tcp_paths
from pathopt.optimize import optimize_path

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,3,4", help="comma-separated seeds (default 1,3,4)")
    ap.add_argument("--maxeval", type=int, default=1500, help="evaluation budget per run (default 1500)")
    ap.add_argument("--time-budget", default="movej", help="time budget (default movej)")
    args = ap.parse_args()
    robot = _core.Robot.preset("irb140")
    q1 = np.asarray(pathopt.read_program(os.path.join(ROOT, "examples", "irb140_set1_targets.csv"), robot=robot))
    opts = dict(maxeval=args.maxeval, threads=1, time_budget=args.time_budget)
    tmp = tempfile.mkdtemp()
    head = "units: {length: mm, angle: deg}\nclearance: 10\nobstacles:\n"
    for seed in (int(s) for s in args.seeds.split(",")):
        t0 = time.time()
        rng = np.random.default_rng(1000 + seed)
        q = q1 if seed == 0 else np.clip(q1 + np.random.default_rng(seed).normal(0, 0.25, q1.shape),
                                         np.asarray(robot.lower) + 0.1, np.asarray(robot.upper) - 0.1)
        free = optimize_path(robot, q, **opts)
        Q, seg, _ = free.problem.samples(free.result.x)
        P, seg = robot.tcp_positions(np.asarray(Q)), np.asarray(seg)
        own = program_tcp_paths(robot, q, 200)
        pts = [P[i] for i in range(0, len(P), 10) if np.min(np.linalg.norm(own[seg[i]] - P[i], axis=1)) > 0.03]
        rng.shuffle(pts)
        obs = []
        path = os.path.join(tmp, f"cell{seed}.yaml")
        for p in pts:
            if len(obs) >= 2:
                break
            mm = [round(1000 * float(v), 1) for v in p]
            if rng.random() < 0.5:
                o = "{name: o%d, sphere: {radius: %d}, pose: %s}" % (len(obs), rng.integers(30, 80), mm)
            else:
                o = "{name: o%d, box: {size: %s}, pose: %s}" % (len(obs), [int(v) for v in rng.integers(40, 160, 3)],
                                                                 mm + [int(v) for v in rng.integers(0, 90, 3)])
            with open(path, "w") as f:
                f.write(head + "".join("  - " + x + "\n" for x in obs + [o]))
            if check_path(build_cell(robot, path, robot_spec="irb140"), *linear_rows(q)).closest.distance > 0.012:
                obs.append(o)
        with open(path, "w") as f:
            f.write(head + "".join("  - " + x + "\n" for x in obs))
        cell = build_cell(robot, path, robot_spec="irb140")
        fc = check_path(cell, *(np.asarray(a) for a in free.problem.samples(free.result.x))).closest.distance
        s = optimize_path(robot, q, cell=cell, **opts).summary()
        print(json.dumps(dict(seed=seed, obstacles=len(obs), free_min_clearance_mm=round(1000 * fc, 1),
                              clear=s["clear"], min_clearance_mm=s["min_clearance_mm"],
                              closest=(s["closest"] or {}).get("obstacle"), length_m=round(s["length_m"], 4),
                              free_length_m=round(free.summary()["length_m"], 4), program_m=round(s["linear"], 4),
                              kept_program_motion=s["kept_program_motion"],
                              continued=s.get("cleared_by_continuation"),
                              cycle_vs_program=s.get("cycle_time_vs_program"), seconds=round(time.time() - t0, 1))),
              flush=True)


if __name__ == "__main__":
    main()
