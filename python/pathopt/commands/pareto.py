"""``pathopt pareto TARGETS --out DIR``: the front of TCP length against cycle time (:mod:`pathopt.pareto`)."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

from pathopt._io import InputError
from pathopt.options import (TARGETS_HELP, add_cell_options, add_command, add_program_options, add_robot_options,
                             cell_from_args, command_inputs, flag, print_program, read_command_targets)
from pathopt.pareto import ParetoPoint, front_rows, pareto_front, write_front


def _check_pareto_out(out: str, inputs=(), locked: bool = False) -> None:
    """--out: a new or empty folder, or one pathopt wrote (it is replaced whole); never a link, the current
    directory, a folder holding an input or one with files pathopt did not write
    (:func:`pathopt.result_folder.check_out_dir`)."""
    from pathopt.result_folder import check_out_dir
    check_out_dir(out, kind="result", inputs=inputs, locked=locked)


def _pct(x: Optional[float]) -> str:
    return "" if x is None else f"{100.0 * x:.2f} %"


def run(args) -> int:
    """The ``pathopt pareto`` subcommand (see :func:`add_parser`)."""
    from pathopt.optimize import check_options
    from pathopt.targets import check_limits

    if args.points < 2:
        raise InputError(f"must be at least 2 (MoveJ's time and the pure-length optimum), got {args.points}",
                         field="--points")
    job = read_command_targets(args)  # one tool resolution, as optimize
    arm, targets, program = job.robot, job.targets, job.program
    if not arm.max_velocity.size:
        raise InputError(f"robot '{arm.name}' has no max_velocity (axis speeds): a front of length against "
                         "cycle time needs them", field="--robot")
    if program is not None:
        print_program(program)
    check_limits(arm, targets, path=args.targets)
    opts = dict(shape=args.shape, nodes=args.nodes, density=args.density, seed=args.seed,
                maxeval=args.maxeval, maxtime=args.maxtime, vel_scale=args.vel_scale, acc_scale=args.acc_scale)
    check_options(opts, {k: flag(k) for k in opts})
    if args.corridor is not None and not (args.corridor > 0 and args.corridor < float("inf")):
        raise InputError(f"must be a positive number of mm, got {args.corridor!r}", field="--corridor")
    cell = cell_from_args(args, arm)  # every point keeps clear of the cell (checked, as pathopt optimize)
    guard = dict(cell=cell, corridor_mm=args.corridor, allow_program_contact=args.allow_program_contact)
    _check_pareto_out(args.out, command_inputs(args))
    from pathopt.result_folder import folder_lock
    with folder_lock(args.out, "pathopt pareto"):
        _check_pareto_out(args.out, command_inputs(args), locked=True)
        if not (args.maxeval or args.maxtime):
            opts["maxtime"] = 5.0  # per point, as pathopt optimize
        show = sys.stderr.isatty() and not args.quiet

        def on_point(p: ParetoPoint) -> None:
            if show:
                s = p.run.summary()
                print(f"\r  point {p.point} ({p.budget}): cycle {s['cycle_time_s']:.4f} s, length "
                      f"{s['length_m']:.4f} m" + " " * 20, file=sys.stderr, flush=True)

        set_name = Path(args.targets).stem
        if show:
            print(f"  {args.points} points, the pure-length optimum first", file=sys.stderr, flush=True)
        title = f"Length against cycle time: {arm.name}, {set_name} ({len(targets)} targets)"
        try:
            front = pareto_front(arm, targets, args.points, on_point=on_point, **guard, **opts)
            out = write_front(front, args.out, title, extra=job.choice.record())
        except KeyboardInterrupt:
            print(f"pathopt: interrupted: {args.out} not written", file=sys.stderr)
            return 130
        rows = front_rows(front)
        r0 = rows[0]
        print(f"{targets.path}: {len(targets)} targets, robot {arm.name}, {args.shape}, {args.points} points; "
              f"MoveJ {r0['movej_time_s']:.4f} s, {r0['movej_length_m']:.4f} m; cubic spline "
              + ("not timed" if r0["cubic_time_s"] is None else f"{r0['cubic_time_s']:.4f} s")
              + f", {r0['cubic_length_m']:.4f} m")
        print(f"{'point':>5}  {'measured':>8}  {'cycle [s]':>9}  {'length [m]':>10}  {'length/MoveJ':>12}  "
              f"{'budget':>8}  {'budget [s]':>10}  dominated")
        for r in rows:
            budget_s = "" if r["time_budget_s"] is None else f"{r['time_budget_s']:.4f}"
            print(f"{r['point']:>5}  {_pct(r['cycle_time_vs_movej']):>8}  {r['cycle_time_s']:9.4f}  "
                  f"{r['length_m']:10.4f}  {_pct(r['length_vs_movej']):>12}  {r['time_budget']:>8}  {budget_s:>10}  "
                  + (f"by {r['dominated_by']}" if r["dominated"] else "-"))
        print("  measured: the cycle time of the point's path (reference timing) against MoveJ's; budget: what the "
              "search was given")
        if any(r["dominated"] for r in rows):
            print("  some points are longer than a point with a tighter budget or no longer cycle: local minima "
                  "(a longer --maxtime may fix them)")
        if cell is not None:
            worst = min(front, key=lambda p: p.run.summary().get("min_clearance_mm") or float("inf")).run.summary()
            print(f"  cell {args.scene}: every point checked (FCL, 1 mm step); smallest clearance "
                  f"{worst.get('min_clearance_mm')} mm (required {worst.get('clearance_mm'):g} mm)"
                  + ("" if all(p.run.summary().get("clear") for p in front) else " -- SOME POINT IS BELOW IT"))
        print(f"files: {out}/pareto.csv, {out}/pareto.png, {out}/pareto.svg, {out}/points/<k>-<budget>/")
        return 0


#: What ``pathopt pareto --help`` says the command does (argparse refills it).
DESCRIPTION = """\
Run the pure-length optimum (time budget none), then POINTS points with budgets evenly spaced in time from
MoveJ's time (movej) to the pure-length optimum's cycle (the last point is that run). Writes OUT/pareto.csv
(one row per point; MoveJ and the cubic spline as reference columns), OUT/pareto.png and .svg (length [m]
against cycle time [s]) and OUT/points/<k>-<budget>/ (each point's result folder). OUT is complete or absent;
an existing pareto folder is replaced. The robot needs axis speeds (max_velocity)."""


def add_parser(sub) -> None:
    """Register ``pathopt pareto`` on the subparsers ``sub`` of the pathopt command line."""
    p = add_command(sub, "pareto", help="the front of TCP length against cycle time, MoveJ's time to pure length",
                    description=DESCRIPTION)
    p.add_argument("targets", metavar="TARGETS", help=TARGETS_HELP)
    p.add_argument("--robot", default="irb140", help="preset or YAML robot file with max_velocity (default irb140)")
    p.add_argument("--points", type=int, default=5, help="points of the front, >= 2, both ends included (default 5)")
    p.add_argument("--out", required=True, help="output folder")
    budget = p.add_mutually_exclusive_group()
    budget.add_argument("--maxtime", type=float, default=0.0, help="NLopt time budget per point [s] (default 5)")
    budget.add_argument("--maxeval", type=int, default=0, help="NLopt evaluation budget per point")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--vel-scale", type=float, default=1.0, help="scale of the axis speeds, in (0, 1] (default 1)")
    p.add_argument("--acc-scale", type=float, default=1.0,
                   help="scale of the axis accelerations, in (0, 1] (default 1)")
    p.add_argument("--shape", default="per_segment", choices=["per_segment", "global"],
                   help="per_segment (stop at every target, default) or global")
    p.add_argument("--nodes", type=int, default=20, help="internal nodes per segment (default 20)")
    p.add_argument("--density", type=int, default=320, help="samples per station interval (default 320)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_robot_options(p)
    add_program_options(p)
    add_cell_options(p)
    p.set_defaults(func=run)
