"""``pathopt length TARGETS``: the TCP path length of an interpolated path through the targets."""
from __future__ import annotations

import argparse
import json
import math

from pathopt._core import interpolation_names
from pathopt._io import InputError
from pathopt.options import (ASSUMED, add_cell_options, add_program_inputs, cell_from_args,
                             check_interpolation, positive, print_cell, print_program,
                             read_command_targets, robot_names, warn)
from pathopt.targets import check_limits
from pathopt.tool_path import check_density, tool_path_length
from pathopt.usecases import PROGRAM_MOTION, program_motion_length, program_motion_samples


def _default_why(interp: str, program) -> str:
    """Why ``pathopt length`` measures ``interp`` when no --interp is given."""
    if interp == PROGRAM_MOTION:
        return "the default for a robot program; --interp cubic: the paper's spline"
    if program is not None:
        return "the default for a program on a robot without axis speeds; --interp cubic: the paper's spline"
    return "the default for joint targets: MoveJ, stopping at every target; --interp cubic: the paper's spline"


#: How the table names the path it measures.
_WHAT = {PROGRAM_MOTION: "the program's own motion: its joint moves at its speeds, blended at its zones"}


def add_parser(sub) -> None:
    """Register the command on the subparsers ``sub`` of the pathopt command line."""
    robots = robot_names()
    p = sub.add_parser("length", help="TCP path length of an interpolated path through targets",
                       description="Interpolate the targets in joint space and print the length of the "
                                   "TCP path per segment, the total, the straight-line bound and their "
                                   "ratio (metres), and the largest joint-limit violation (degrees).")
    add_program_inputs(p, robots)
    p.add_argument("--interp", default=None,
                   help=f"{PROGRAM_MOTION} (the program's own motion: its joint moves at its speeds, blended at its "
                        f"zones), or a joint interpolation through the targets: {', '.join(interpolation_names())} "
                        f"(cubic: the paper's); default: {PROGRAM_MOTION} for a robot program on a robot with axis "
                        "speeds, else linear (MoveJ: joint-linear, stopping at every target)")
    p.add_argument("--density", type=int, default=320, help="samples per segment, >= 1 (default 320)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    add_cell_options(p, search=False)
    p.add_argument("--allow-out-of-limits", action="store_true",
                   help="warn instead of failing when a target is outside the joint limits")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    density = positive(args.density, "--density")
    asked = None if args.interp is None else args.interp.strip().lower()
    interp = None if asked in (None, PROGRAM_MOTION) else check_interpolation(args.interp)
    job = read_command_targets(args)
    arm, targets, program = job.robot, job.targets, job.program
    check_density(density, arm.dof, "--density")
    try:
        check_limits(arm, targets)
    except InputError as e:
        if not args.allow_out_of_limits:
            raise InputError(e.reason + " (use --allow-out-of-limits to proceed anyway)",
                             path=e.path, line=e.line, field=e.field) from None
        warn(f"{e} (proceeding: --allow-out-of-limits)")
    # the program as its controller runs it (speeds, zones, time per move): a refused speed or zone fails
    # here, before anything is printed
    own = job.motion()
    if interp is None:  # the program's own motion: asked for, or the default for a program that has one
        if own is None and asked == PROGRAM_MOTION:
            raise InputError("the program's own motion needs a robot program (RAPID, KRL, FANUC TP, URScript) "
                             "and a robot with axis speeds" + ("" if program is None else
                                                                f" (robot '{arm.name}' has none)"), field="--interp")
        interp = PROGRAM_MOTION if own is not None else "linear"
    why = _default_why(interp, program) if asked is None else "--interp"
    if interp == PROGRAM_MOTION:
        result = program_motion_length(arm, targets, own, density)
    else:
        result = tool_path_length(arm, targets, interp, density)
    cart = {}
    segments = list(result.segments)
    total = result.total
    if program is not None:
        from pathopt.programs.cartesian import program_motion
        cart = program_motion(program, arm)
        for k, c in cart.items():  # a Cartesian segment is its TCP line (arc), whatever the interpolation
            segments[k] = c.length_m
        total = float(sum(segments))
        for c in cart.values():
            for problem in c.problems:
                warn(f"{targets.path}:{c.move_line}: {problem}")
    cell = cell_from_args(args, arm)
    cell_record = None
    if cell is not None:
        import numpy as np
        from pathopt.cell import check_path, clearance_record, linear_rows
        q = np.asarray(targets, dtype=float)
        if interp == PROGRAM_MOTION:
            rows, seg, u = program_motion_samples(own, density)
        elif interp == "linear":
            rows, seg, u = linear_rows(q)
        else:
            from pathopt._core import JointSpline, parse_interpolation
            sp = JointSpline(parse_interpolation(interp), q)
            parts = [np.asarray(sp.sample_segment(s, density)) for s in range(len(q) - 1)]
            rows = np.vstack(parts)
            seg = [s for s, p in enumerate(parts) for _ in range(len(p))]
            u = [s + f for s, p in enumerate(parts) for f in np.linspace(0, 1, len(p))]
        cell_record = clearance_record(check_path(cell, rows, seg, u), cell.clearance_m)
    if args.json:
        out = result.to_dict()
        if cell_record is not None:
            out.update(cell_record)
        out["targets"] = targets.path
        out["interp_chosen_by"] = why
        if program is not None:
            from pathopt.optimize import program_moves
            from pathopt.programs import tool_record
            out["segments"] = segments
            out["total"] = total
            out["moves"] = program_moves(program)
            out.update(tool_record(program.tool))
            out["cartesian_segments"] = {str(k): {"kind": c.kind, "line": c.move_line, "length_m": c.length_m,
                                                  "problems": list(c.problems)} for k, c in cart.items()}
            if own is not None:  # the program as its controller runs it: speeds, zones, time per move
                for entry, timed in zip(out["moves"], own.to_moves_json(program)):
                    entry.update({k: v for k, v in timed.items() if k not in entry})
                out["program_time_s"] = own.time_s
                out["program_length_m"] = own.length_m
                out["program_motion"] = ("joint moves as the controller runs them: each move's speed, zones flown by "
                                         "on parabolic blends (capped at half of each neighbouring move), stops at "
                                         "fine targets; time-optimal under every move's limits")
        out["convention"] = arm.convention.name.lower() if arm.is_dh else "urdf"
        print(json.dumps(out, indent=2))
        return 0
    kind = f"{arm.convention.name.lower()} DH" if arm.is_dh else "URDF"
    print(f"{targets.path}: {len(targets)} targets, robot {arm.name} ({kind}), "
          f"{_WHAT.get(interp, interp + ' joint interpolation')} ({why}), {density} samples per segment")
    if program is not None:
        print_program(program)
    print(f"{'segment':>7}  {'targets':>8}  {'length [m]':>12}  {'straight [m]':>12}")
    for s, (length, straight) in enumerate(zip(segments, result.straight_segments)):
        how = f"  {cart[s].instruction or cart[s].kind} (TCP {cart[s].kind})" if s in cart else ""
        print(f"{s + 1:>7}  {f'{s + 1}->{s + 2}':>8}  {length:12.6f}  {straight:12.6f}{how}")
    print(f"{'total':>7}  {'':>8}  {total:12.6f}  {result.straight_line_bound:12.6f}")
    ratio_v = total / result.straight_line_bound if result.straight_line_bound > 0 else math.inf
    ratio = "inf" if not math.isfinite(ratio_v) else f"{ratio_v:.4f}"
    blends = " (the blends pass the zoned targets by)" if interp == PROGRAM_MOTION else ""
    print(f"straight-line bound {result.straight_line_bound:.6f} m; length / bound = {ratio}{blends}")
    travel = ", ".join(f"{n} {t:.1f}" for n, t in zip(targets.joints, result.joint_travel_deg))
    print(f"joint travel [deg]: {travel}")
    viol = result.max_limit_violation_deg
    note = ("the sampled path stays inside the joint limits" if viol == 0.0
            else "the sampled path leaves the joint limits between the targets")
    print(f"largest joint-limit violation of the sampled path: {viol:.2f} deg ({note})")
    if result.cycle_time_s is not None:
        how = {"linear": "stopping at every target", PROGRAM_MOTION: "each move's speed, zones flown by, stops at "
               "fine targets"}.get(interp, "flying through the targets")
        assumed = f", accelerations {ASSUMED}" if result.acceleration_assumed else ""
        print(f"cycle time {result.cycle_time_s:.4f} s (time-optimal at the axis limits, {how}{assumed})")
    else:
        why = "the path cannot be timed" if arm.max_velocity.size else "the robot has no axis speeds"
        print(f"cycle time: not timed ({why})")
    if own is not None:
        pm = own
        print(f"the program's own motion: {pm.time_s:.4f} s, {pm.length_m:.6f} m (each move's speed, zones flown by, "
              "stops at fine targets)")
        print(f"{'move':>5}  {'line':>5}  {'speed':>14}  {'zone [mm]':>9}  {'time [s]':>9}")
        for k, (mv, m) in enumerate(zip(program.moves, pm.moves)):
            zone = "fine" if m.zone.fine else f"{1000 * m.zone_m:.1f}"
            print(f"{k + 1:>5}  {mv.move_line:>5}  {str(mv.speed or ''):>14}  {zone:>9}  {m.time_s:9.4f}")
    if cell_record is not None:
        print_cell(cell, cell_record, f"{'program motion' if interp == PROGRAM_MOTION else interp} path in {args.scene}")
    return 0

