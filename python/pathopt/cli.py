"""The ``pathopt`` command line (also ``python -m pathopt``).

Subcommands::

    pathopt length TARGETS [--robot irb140|ROBOT.yaml|ROBOT.urdf] [--interp cubic] [--density 320] [--json]
                           [--allow-out-of-limits] [--tool X,Y,Z[,RX,RY,RZ]] [--base LINK] [--tip LINK]
    pathopt bench fk [--samples N] [--repeats R] [--robot NAME] [--tool ...] [--json]
    pathopt demo
    pathopt reproduce [--out DIR]
    pathopt optimize TARGETS --out DIR [--time-budget movej|none|SECONDS|PCT%] [--vel-scale X] [--acc-scale Y] ...
    pathopt pareto TARGETS --out DIR [--points N] [--maxtime S | --maxeval N] ...
    pathopt run EXPERIMENT.yaml [--workers N] [--resume] [--out DIR] [--scheduler tcp://HOST:PORT]
    pathopt view RESULT_DIR [--out FILE.html]
    pathopt export RESULT_DIR [--format rapid|krl|fanuc|urscript|csv|json] [--out FILE] [--force] [--prefix P] ...

Files and options are in degrees and the tables in metres (lengths), seconds (cycle times) and degrees
(joints).
Bad input prints one line ``pathopt: error: FILE:LINE: field: message`` on stderr and exits 2;
Ctrl-C exits 130.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
from typing import Optional, Sequence

from pathopt._core import ASSUMED_ACCELERATION_PER_SPEED, Error, Robot, __version__, bench_fk, interpolation_names
from pathopt._data import paper_tables
from pathopt._io import InputError
from pathopt.robot_file import robot as load_robot_arg
from pathopt.program import read_program
from pathopt.targets import check_limits, default_targets, read_targets
from pathopt.tool_path import check_density, interpolation_name, tool_path_length

__all__ = ["main", "build_parser"]

PROG = "pathopt"


def _warn(message: str) -> None:
    print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)


def _one_line(message: str) -> str:
    return " ".join(str(message).split())


def _positive(value: int, option: str) -> int:
    if value < 1:
        raise InputError(f"must be at least 1, got {value}", field=option)
    return value


#: How the outputs say that the accelerations are pathopt's assumption, not the maker's.
_ASSUMED = f"assumed {ASSUMED_ACCELERATION_PER_SPEED:g} x speed/s"

#: --tool [m, rad], --base, --tip of the running command (set by main() before it dispatches), so
#: that every command reading a robot through _robot() honours them.
_robot_options: dict = {}


def _tool_option(text: Optional[str]):
    """--tool X,Y,Z[,RX,RY,RZ] (mm, deg, flange frame) as [m, m, m, rad, rad, rad], or None."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"expected X,Y,Z or X,Y,Z,RX,RY,RZ (mm, deg), got {text!r}", field="--tool") from None
    if len(values) not in (3, 6) or not all(math.isfinite(v) and abs(v) < 1e9 for v in values):
        raise InputError(f"expected 3 or 6 finite numbers X,Y,Z[,RX,RY,RZ] (mm, deg), got {text!r}",
                         field="--tool")
    return [v / 1000.0 for v in values[:3]] + [math.radians(v) for v in values[3:]]


def _add_robot_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--tool", default=None, metavar="X,Y,Z[,RX,RY,RZ]",
                   help="TCP in the flange frame, mm (and deg: fixed axes x, y, z); replaces the robot file's tool")
    p.add_argument("--base", default=None, help="URDF robots: the chain's base link (default base_link)")
    p.add_argument("--tip", default=None, help="URDF robots: the chain's tip link (default tool0)")


def _add_cell_options(p: argparse.ArgumentParser, search: bool = True) -> None:
    """--scene and the arm's body (pathopt.cell); with ``search`` also the corridor and the contact override."""
    p.add_argument("--scene", default=None, metavar="FILE",
                   help="cell file (YAML: obstacles in the robot's base frame, clearance): the path keeps clear of it")
    p.add_argument("--tool-shape", default=None, metavar="sphere:R|capsule:R|box:X,Y,Z",
                   help="the tool's collision shape, mm (default with a tool: a 20 mm capsule from the flange to the TCP)")
    p.add_argument("--package-path", action="append", default=[], metavar="DIR",
                   help="URDF robots: where package:// mesh files are found (repeatable)")
    if search:
        p.add_argument("--corridor", type=float, default=None, metavar="MM",
                       help="keep every TCP sample within MM of the program's own TCP path (without a cell model)")
        p.add_argument("--allow-program-contact", action="store_true",
                       help="go on when the program's own motion hits the cell (the result keeps the clearance check)")


def cell_from_args(args: argparse.Namespace, arm):
    """The pathopt.cell.Cell of --scene (None without --scene)."""
    if getattr(args, "scene", None) is None:
        return None
    from pathopt.cell import build_cell, parse_tool_shape
    from pathopt.robot_file import robot_collision
    if args.tool_shape is not None:
        parse_tool_shape(args.tool_shape)
    return build_cell(arm, args.scene, robot_spec=args.robot, base=_robot_options.get("base"),
                      package_paths=args.package_path, tool_shape=args.tool_shape or _robot_tool_shape(args.robot),
                      collision=robot_collision(args.robot, arm))


def _robot_tool_shape(spec: str):
    from pathopt.robot_file import robot_tool_shape
    return robot_tool_shape(spec)


def print_cell(cell, record: dict, what: str) -> None:
    """The clearance lines of a checked path."""
    for line in cell.fit_lines():
        print(f"  {line}")
    c = record.get("closest") or {}
    mn = record.get("min_clearance_mm")
    where = (f" at segment {c['segment']}" + (f", t = {c['t_s']:.3f} s" if c.get("t_s") is not None else "") +
             f", {c['link']} to {c['obstacle']}") if c else ""
    verdict = "clear" if record.get("clear") else "BELOW THE CLEARANCE"
    mn_text = "no obstacle" if mn is None else f"{mn:.1f} mm"
    print(f"  {what}: min clearance {mn_text} (required {record['clearance_mm']:g} mm){where}: {verdict} "
          f"(FCL, {record.get('checked_configurations', 0)} configurations)")


def _add_program_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--proc", dest="rapid_proc", default=None, metavar="NAME",
                   help="RAPID modules: the PROC read (default: the first with a motion instruction)")
    p.add_argument("--data-module", action="append", default=None, metavar="FILE",
                   help="RAPID modules: another module of the task whose data (tooldata, wobjdata, robtargets, "
                        "jointtargets, num) the program uses; repeatable")
    p.add_argument("--fanuc-j23", type=float, default=None, metavar="F",
                   help="FANUC .ls programs: the kinematic J3 is J3 + F x J2 (FANUC's J2/J3 interaction; "
                        "1 for models whose pendant measures J3 against the horizon; default 0)")
    p.add_argument("--config-dat", default=None, metavar="FILE",
                   help="KRL programs: the controller's $config.dat (XHOME, TOOL_DATA, BASE_DATA; default: found "
                        "beside the .src or in ../System)")
    p.add_argument("--kuka-base", default=None, metavar="X,Y,Z,A,B,C",
                   help="KRL programs: BASE_DATA of the program's base (mm, deg), replacing $config.dat's")
    p.add_argument("--uframe", default=None, metavar="X,Y,Z,W,P,R",
                   help="FANUC programs: UFRAME of the Cartesian points' user frame (mm, deg; it lives in the controller)")
    p.add_argument("--utool", default=None, metavar="X,Y,Z,W,P,R",
                   help="FANUC programs: UTOOL of the points' tool (mm, deg; it lives in the controller)")


def program_options(args: argparse.Namespace) -> dict:
    """The reader options of the command's targets file (``read_program``): ``j23`` for FANUC programs,
    ``proc`` and ``data_modules`` (absolute paths) for RAPID modules; refused on another kind of file."""
    out = {}
    rapid = str(args.targets).lower().endswith((".mod", ".modx", ".prg", ".sys"))
    for flag, key in (("rapid_proc", "proc"), ("data_module", "data_modules")):
        value = getattr(args, flag, None)
        if value is None or value == []:
            continue
        if not rapid:
            raise InputError("only for RAPID modules (.mod, .modx, .prg, .sys)", path=args.targets,
                             field="--proc" if key == "proc" else "--data-module")
        out[key] = [os.path.abspath(v) for v in value] if key == "data_modules" else value
    for flag, key, ending, names in (("config_dat", "config_dat", ".src", None), ("kuka_base", "base", ".src", "XYZABC"),
                                     ("uframe", "uframe", ".ls", "XYZWPR"), ("utool", "utool", ".ls", "XYZWPR")):
        value = getattr(args, flag, None)
        if value is None:
            continue
        option = "--" + flag.replace("_", "-")
        if not str(args.targets).lower().endswith(ending):
            raise InputError(f"only for {'KRL programs (.src)' if ending == '.src' else 'FANUC TP programs (.ls)'}",
                             path=args.targets, field=option)
        if names is None:
            out[key] = os.path.abspath(value)
            continue
        try:
            numbers = [float(v) for v in value.split(",")]
        except ValueError:
            numbers = []
        if len(numbers) != 6 or not all(math.isfinite(v) for v in numbers):
            raise InputError(f"expected 6 finite numbers {','.join(names)} (mm, deg), got {value!r}", field=option)
        out[key] = numbers
    j23 = getattr(args, "fanuc_j23", None)
    if j23 is None:
        return out
    if not str(args.targets).lower().endswith(".ls"):
        raise InputError("only for FANUC TP programs (.ls)", path=args.targets, field="--fanuc-j23")
    if not math.isfinite(j23):
        raise InputError(f"must be a finite number, got {j23!r}", field="--fanuc-j23")
    return {**out, "j23": j23}


def robot_record(spec: str) -> dict:
    """summary.json's record of how the robot was loaded, so that a result folder's readers (view,
    report) load the same robot: ``robot_spec`` (a preset name or a file's absolute path) and, for a
    URDF, ``robot_options`` (base and tip links). The tool is in the summary's ``tool``."""
    out = {"robot_spec": os.path.abspath(spec) if os.path.isfile(spec) else spec}
    links = {k: v for k, v in _robot_options.items() if k in ("base", "tip")}
    if links:
        out["robot_options"] = links
    return out


def _robot(spec: str) -> Robot:
    """--robot: a preset name, a YAML or a URDF file (file errors carry their own location), with
    --tool/--base/--tip of the running command."""
    try:
        arm = load_robot_arg(spec, **_robot_options)
        if _robot_options.get("tool") is not None:
            _check_tool_reach(load_robot_arg(spec, **{k: v for k, v in _robot_options.items() if k != "tool"}),
                              _robot_options["tool"])
        return arm
    except InputError:
        raise
    except Error as e:
        raise InputError(str(e), field="--robot") from None


def arm_reach(arm: Robot) -> float:
    """The arm's reach [m]: the farthest flange (tool-less TCP) position from the base over its joint
    ranges, estimated from the corners and a fixed set of configurations inside them."""
    import numpy as np
    lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
    rng = np.random.default_rng(0)
    q = np.vstack([np.zeros(arm.dof), lo + (hi - lo) * rng.random((256, arm.dof))])
    q = np.clip(q, lo, hi)
    p = np.asarray(arm.tcp_positions(np.ascontiguousarray(q)))
    return float(np.max(np.linalg.norm(p, axis=1)))


def _check_tool_reach(bare: Robot, tool) -> None:
    """--tool's offset within 10 x the arm's reach (a finite path length for a finite input)."""
    reach = max(arm_reach(bare), 0.1)
    d = math.sqrt(sum(v * v for v in tool[:3]))
    if not d <= 10.0 * reach:
        raise InputError(f"the TCP is {1000 * d:.6g} mm from the flange, more than 10 x the arm's reach "
                         f"({1000 * reach:.0f} mm)", field="--tool")


def _interp(name: str) -> str:
    try:
        return interpolation_name(name)
    except Error as e:
        raise InputError(str(e), field="--interp") from None


# --------------------------------------------------------------------------------------------
# pathopt length

def _tool_text(arm: Robot) -> str:
    return "x, y, z " + ", ".join(f"{1000 * v:g}" for v in arm.tool_offset) + " mm in the flange frame"


def read_command_targets(args: argparse.Namespace):
    """The robot and the targets of a command, with THE tool resolution (issue 19, item 6; the same
    as ``read_program`` then ``optimize_path`` in Python): ``--tool``, else the program's own tool
    (:func:`pathopt.programs.resolve_tool`), else the flange; for a CSV/JSON target file the robot's
    (file's) tool. Returns (robot with that TCP, targets, program or None); the tool also becomes
    the TCP of every robot the command loads next (``_robot_options``)."""
    from pathopt.programs import robot_with_tool, tool_option
    arm = _robot(args.robot)
    option = tool_option(_tool_option(args.tool)) if getattr(args, "tool", None) is not None else None
    options = program_options(args)
    targets = read_program(args.targets, robot=arm, **({"tool": option} if option is not None else {}), **options)
    program = getattr(targets, "program", None)
    if program is not None:
        arm = robot_with_tool(arm, program.tool)
        _robot_options["tool"] = list(program.tool.tool()) if program.tool is not None else [0.0] * 6
    return arm, targets, program


def tool_from_program(args: argparse.Namespace) -> Optional[str]:
    """The program's resolved tool (:func:`read_command_targets`) made the TCP of the robots the
    command loads next; returns its name (None for plain targets)."""
    if getattr(args, "targets", None) is None:
        return None
    from pathopt.programs import maker_of
    if maker_of(str(args.targets)) is None:
        return None
    _, _, program = read_command_targets(args)
    return program.tool.name if program is not None and program.tool is not None else "tool0"


def program_motion_of(program, arm):
    """The program's own motion (:func:`pathopt.motion.program_motion`) on ``arm``, or None for plain
    targets, a robot without axis speeds or fewer than two moves."""
    if program is None or not arm.max_velocity.size or len(program.moves) < 2:
        return None
    from pathopt.motion import program_motion
    return program_motion(program, arm)


def _print_program(program, out=None) -> None:
    """The tool line and the program's moves that keep their own motion (what the command prints)."""
    from pathopt.programs import tool_line
    out = out or sys.stdout
    print(tool_line(program.tool), file=out)
    kept = [m for m in program.moves[:-1] if not m.optimisable]
    cart = sum(1 for m in program.moves if m.kind != "joint")
    free = len(program.moves) - 1 - len(kept)
    print(f"{len(program.moves)} moves ({cart} Cartesian) in {program.routine or program.name or 'the program'}: "
          f"{free} of {len(program.moves) - 1} segments may be reshaped, {len(kept)} keep the program's own motion",
          file=out)


def _cmd_length(args: argparse.Namespace) -> int:
    density = _positive(args.density, "--density")
    interp = _interp(args.interp)
    arm, targets, program = read_command_targets(args)
    check_density(density, arm.dof, "--density")
    try:
        check_limits(arm, targets)
    except InputError as e:
        if not args.allow_out_of_limits:
            raise InputError(e.reason + " (use --allow-out-of-limits to proceed anyway)",
                             path=e.path, line=e.line, field=e.field) from None
        _warn(f"{e} (proceeding: --allow-out-of-limits)")
    # the program as its controller runs it (speeds, zones, time per move): a refused speed or zone fails
    # here, before anything is printed
    own = program_motion_of(program, arm)
    result = tool_path_length(arm, targets, interp, density)
    own = program_motion_of(program, arm)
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
                _warn(f"{targets.path}:{c.move_line}: {problem}")
    cell = cell_from_args(args, arm)
    cell_record = None
    if cell is not None:
        import numpy as np
        from pathopt.cell import check_path, clearance_record, linear_rows
        q = np.asarray(targets, dtype=float)
        if interp == "linear":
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
          f"{interp} interpolation, {density} samples per segment")
    if program is not None:
        _print_program(program)
    print(f"{'segment':>7}  {'targets':>8}  {'length [m]':>12}  {'straight [m]':>12}")
    for s, (length, straight) in enumerate(zip(segments, result.straight_segments)):
        how = f"  {cart[s].instruction or cart[s].kind} (TCP {cart[s].kind})" if s in cart else ""
        print(f"{s + 1:>7}  {f'{s + 1}->{s + 2}':>8}  {length:12.6f}  {straight:12.6f}{how}")
    print(f"{'total':>7}  {'':>8}  {total:12.6f}  {result.straight_line_bound:12.6f}")
    ratio_v = total / result.straight_line_bound if result.straight_line_bound > 0 else math.inf
    ratio = "inf" if not math.isfinite(ratio_v) else f"{ratio_v:.4f}"
    print(f"straight-line bound {result.straight_line_bound:.6f} m; length / bound = {ratio}")
    travel = ", ".join(f"{n} {t:.1f}" for n, t in zip(targets.names, result.joint_travel_deg))
    print(f"joint travel [deg]: {travel}")
    viol = result.max_limit_violation_deg
    note = ("the sampled path stays inside the joint limits" if viol == 0.0
            else "the sampled path leaves the joint limits between the targets")
    print(f"largest joint-limit violation of the sampled path: {viol:.2f} deg ({note})")
    if result.cycle_time_s is not None:
        how = "stopping at every target" if interp == "linear" else "flying through the targets"
        assumed = f", accelerations {_ASSUMED}" if result.acceleration_assumed else ""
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
        print_cell(cell, cell_record, f"{interp} path in {args.scene}")
    return 0


# --------------------------------------------------------------------------------------------
# pathopt bench fk

def _cmd_bench_collision(args: argparse.Namespace) -> int:
    from pathopt.cell import bench_collision
    r = bench_collision(_positive(args.repeats, "--repeats"))
    if args.json:
        print(json.dumps(r, indent=2))
        return 0
    print(f"one evaluation (J and dJ/dx) of set 1, irb140 with a 150 mm tool, {r['samples_length']} length samples; "
          f"{r['spheres']} spheres against {r['obstacles']} primitives at {r['clearance_density']} samples per "
          "station interval")
    print(f"  without the clearance term {1000 * r['without_s']:9.3f} ms")
    print(f"  with the clearance term    {1000 * r['with_s']:9.3f} ms")
    print(f"  ratio                      {r['ratio']:9.2f}  (aim <= 2)")
    return 0


def _cmd_bench_fk(args: argparse.Namespace) -> int:
    samples = _positive(args.samples, "--samples")
    repeats = _positive(args.repeats, "--repeats")
    arm = _robot(args.robot)
    from pathopt._core import fk_kernel_set, fk_kernel_sets, use_fk_kernels
    if args.kernels is not None:
        if args.kernels not in fk_kernel_sets():
            raise InputError(f"this CPU runs {', '.join(fk_kernel_sets())}, not {args.kernels!r}", field="--kernels")
        use_fk_kernels(args.kernels)
    r = bench_fk(arm, samples, repeats)
    kernels = fk_kernel_set()
    if args.json:
        print(json.dumps({"robot": arm.name, "samples": samples, "repeats": repeats, "fast_ns": r.fast_ns,
                          "kdl_ns": r.baseline_ns, "ratio": r.ratio, "max_abs_diff_m": r.max_abs_diff,
                          "kernels": kernels}, indent=2))
        return 0
    print(f"FK of {samples} random configurations inside the limits of {arm.name}, best of {repeats}, "
          f"{kernels} kernels")
    print(f"  fast path (pathopt)      {r.fast_ns:10.1f} ns per TCP position")
    print(f"  KDL ChainFkSolverPos     {r.baseline_ns:10.1f} ns per TCP position")
    print(f"  ratio KDL / fast         {r.ratio:10.2f}")
    print(f"  max |fast - KDL|         {r.max_abs_diff:10.2e} m")
    return 0


# --------------------------------------------------------------------------------------------
# pathopt demo

_DEMO_PATHS = ("linear", "cubic", "quintic")
_DEMO_DENSITIES = (320, 640)


def _cmd_demo(args: argparse.Namespace) -> int:
    paper = paper_tables()["table4_convergence"]
    # The paper's "optimized" trajectory is linear joint interpolation (CONVENTIONS.md), but its
    # density counts samples per station interval (21 per segment), not per segment.
    paper_row = {"linear": "optimized", "cubic": "cubic", "quintic": "quintic"}
    targets = default_targets()
    print(f"Set 1 of the paper (Table 3, {len(targets)} targets, {targets.path}); "
          f"lengths of the TCP path in metres, density = samples per segment.")
    for name in ("irb140", "irb140-paper"):  # the IRB140 presets: set 1 is an IRB140 program
        arm = Robot.preset(name)
        check_limits(arm, targets)
        with_paper = name == "irb140-paper"
        what = ("the paper's Table 2 read as standard DH: the kinematics of its figures" if with_paper
                else "the real ABB IRB140: Table 2 read as modified DH")
        print()
        print(f"robot {name} ({what})")
        head = f"  {'path':<20} {'density':>7}  {'length [m]':>12}"
        if with_paper:
            head += f"  {'paper [m]':>13}  {'diff [m]':>9}"
        print(head + f"  {'limit viol. [deg]':>17}")
        bound = None
        for interp in _DEMO_PATHS:
            for density in _DEMO_DENSITIES:
                r = tool_path_length(arm, targets, interp, density)
                bound = r.straight_line_bound
                line = f"  {interp:<20} {density:>7}  {r.total:12.8f}"
                if with_paper:
                    figure = paper[paper_row[interp]][str(density)]
                    mark = "*" if interp == "linear" else " "
                    line += f"  {figure:12.8f}{mark}  {r.total - figure:+9.1e}"
                print(line + f"  {r.max_limit_violation_deg:17.2f}")
        line = f"  {'straight-line bound':<20} {'':>7}  {bound:12.8f}"
        print(line)
    print()
    print("* the paper's \"optimized\" row of Table 4: its best path is linear joint interpolation,")
    print("  which the paper samples per station interval (20 nodes, 21 intervals per segment).")
    print("Limit violation: how far the sampled path leaves the IRB140's joint limits between the targets")
    print("(the targets themselves are inside).")
    return 0



# --------------------------------------------------------------------------------------------
# pathopt optimize

#: How ``pathopt optimize`` spells the options of :func:`pathopt.optimize.optimize_path`.
_OPTION_FLAGS = {"delta0_deg": "--delta0", "delta_min_deg": "--delta-min", "limit_margin_deg": "--limit-margin",
                 "restart_sigma_deg": "--restart-sigma"}


def _flag(name: str) -> str:
    return _OPTION_FLAGS.get(name, "--" + name.replace("_", "-"))


def _check_out_dir(out: str, inputs=(), kind: str = "result", locked: bool = False) -> None:
    """--out checked before any work (:func:`pathopt.result_folder.check_out_dir`): never a link, a file,
    the current directory, a folder holding an input, or a folder pathopt did not write."""
    from pathopt.result_folder import check_out_dir
    check_out_dir(out, kind=kind, inputs=inputs, locked=locked)


def command_inputs(args: argparse.Namespace) -> list:
    """The files a command reads (targets, robot file): an --out may not hold them."""
    out = []
    for key in ("targets", "robot", "experiment"):
        v = getattr(args, key, None)
        if isinstance(v, str) and os.path.exists(v):
            out.append(v)
            if key == "robot" and os.path.exists(v + ".yaml"):
                out.append(v + ".yaml")
    return out


def _cmd_optimize(args: argparse.Namespace) -> int:
    from pathopt.optimize import check_options

    arm, targets, program = read_command_targets(args)
    tool_name = (program.tool.name if program.tool is not None else "tool0") if program is not None else None
    if args.allow_out_of_limits:
        try:
            check_limits(arm, targets, path=args.targets)
        except (Error, ValueError) as e:
            _warn(f"{_one_line(str(e))} (proceeding: --allow-out-of-limits)")
    else:
        check_limits(arm, targets, path=args.targets)
    for option in ("nodes", "density", "iterations"):
        _positive(getattr(args, option), "--" + option)
    opts = dict(method=args.method, shape=args.shape, nodes=args.nodes, density=args.density, creg=args.creg,
                w_travel=args.w_travel, w_smooth=args.w_smooth, w_limits=args.w_limits,
                limit_margin_deg=args.limit_margin, iterations=args.iterations, delta0_deg=args.delta0,
                delta_min_deg=args.delta_min, temperature=args.temperature, seed=args.seed,
                maxeval=args.maxeval, maxtime=args.maxtime, ftol_rel=args.ftol_rel, xtol_rel=args.xtol_rel,
                restarts=args.restarts, restart_sigma_deg=args.restart_sigma, decompose=not args.no_decompose,
                coarse_density=args.coarse_density, global_starts=args.global_starts, bend_modes=args.bend_modes,
                screen_evals=args.screen_evals, vel_scale=args.vel_scale, acc_scale=args.acc_scale,
                w_time=args.w_time, samples=args.samples)
    if args.threads is not None:
        opts["threads"] = args.threads
    if args.time_budget is not None:
        opts["time_budget"] = args.time_budget
    check_options(opts, {k: _flag(k) for k in opts})
    if args.corridor is not None and not (math.isfinite(args.corridor) and args.corridor > 0):
        raise InputError(f"must be a positive number of mm, got {args.corridor!r}", field="--corridor")
    args._cell = cell_from_args(args, arm)
    _check_out_dir(args.out, command_inputs(args))
    from pathopt.result_folder import folder_lock
    with folder_lock(args.out):  # one process per output folder, from the search to the swap
        _check_out_dir(args.out, command_inputs(args), locked=True)  # again under the lock: nobody changed it
        return _optimize_locked(args, arm, targets, opts, tool_name)


def _optimize_locked(args: argparse.Namespace, arm, targets, opts: dict, tool_name) -> int:
    from pathopt.optimize import BASELINES, optimize_path, sample_count, write_results
    from pathopt.result_folder import AUTO_SAMPLES_LIMIT
    import numpy as np
    if args.method.startswith("nlopt:") and not (args.maxeval or args.maxtime or args.ftol_rel or args.xtol_rel):
        opts["maxtime"] = 5.0  # a budget when none is given
    show = sys.stderr.isatty() and not args.quiet
    from pathopt._io import signals_deferred, signals_received
    before = len(signals_received())

    def progress(iteration, J, L):
        if len(signals_received()) > before:
            return False  # Ctrl-C/SIGTERM: the search stops and keeps its best path
        if show:
            print(f"\r  {args.method}: evaluation {iteration}, best J {J:.6f}, L {L:.6f} m", end="",
                  file=sys.stderr, flush=True)
        return True

    # A quintic spline needs three targets: through two, the baselines are linear and cubic.
    baselines = BASELINES if len(targets) >= 3 else tuple(b for b in BASELINES if b != "quintic")
    own = program_motion_of(getattr(targets, "program", None), arm)
    # From here on Ctrl-C and SIGTERM (any number of them) stop the search, which keeps its best path;
    # that path is timed and written whole, then the command exits 130 saying so.
    with signals_deferred(raise_at_end=False):
        try:
            run = optimize_path(arm, targets, progress=progress, baselines=baselines, motion=own,
                               cell=args._cell, corridor_mm=args.corridor,
                               allow_program_contact=args.allow_program_contact, **opts)
        except InputError as e:  # an option refused by its Python name (e.g. time_budget): name the flag
            if e.path is None and e.field in opts:
                raise InputError(e.reason, field=_flag(e.field)) from None
            raise
        except Error as e:  # the core's refusals of an option (a method, a shape, a size) name it: so does the CLI
            if not getattr(e, "option", None):
                raise
            raise InputError(str(e), field=", ".join(_flag(name) for name in e.option.split(","))) from None
        if show:
            print(file=sys.stderr)
        from pathopt.programs import gain_line, provenance
        write_results(run, args.out, extra={**provenance(args.targets, **program_options(args)),
                                            **robot_record(args.robot),
                                            **({"tool_name": tool_name} if tool_name else {})})
    signalled = len(signals_received()) > before
    s = run.summary()
    hold = s.get("budget_hold") or {}
    if hold and not hold.get("held", True):
        _warn(f"the optimised path is {100 * (s['cycle_time_vs_program'] - 1):.2f} % slower than the program's own "
              "motion: no path of this shape kept its time (the program's own motion is the faster one)")
    if run.result.status.name == "Interrupted" or signalled:
        _warn(f"interrupted: the best path so far was written to {args.out}" if run.result.status.name == "Interrupted"
              else f"interrupted after the search: the complete result was written to {args.out}")
    if run.program is not None:
        _print_program(run.program)
        for problem in s.get("cartesian_problems", []):
            _warn(problem)
    print(f"{s['method']} on {arm.name}, {s['shape']}, z = {s['nodes']}, density {s['density']} per station "
          f"interval: {s['status']} ({s['message']}), {s['evaluations']} evaluations, {s['seconds']:.2f} s")
    print(f"  length {s['length_m']:.6f} m   J {s['J']:.8f}   Creg*R {s['creg_R']:.3e}")
    quintic = f"{s['quintic']:.6f}" if "quintic" in s else "n/a (two targets)"
    print(f"  baselines (density {s['density']} per segment): linear {s['linear']:.6f}  cubic {s['cubic']:.6f}  "
          f"quintic {quintic}  straight-line bound {s['straight_line_bound_m']:.6f} m")
    print(f"  {gain_line(s, args.targets)}")
    if s["cycle_time_s"] is not None:
        budget = "" if s["time_budget"] == "none" else f", budget {s['time_budget_s']:.4f} s ({s['time_budget']})"
        assumed = f" (accelerations {_ASSUMED})" if s["acceleration_assumed"] else ""
        cubic = s["baselines"]["cubic"].get("cycle_time_s")
        print(f"  cycle time {s['cycle_time_s']:.4f} s{budget}; MoveJ {s['movej_time_s']:.4f} s, "
              f"cubic {'not timed' if cubic is None else f'{cubic:.4f} s'}{assumed}")
        if s["length_vs_movej"] is not None and s["cycle_time_vs_movej"] is not None:
            print(f"  against MoveJ: length {100 * s['length_vs_movej']:.2f} %, cycle time "
                  f"{100 * s['cycle_time_vs_movej']:.2f} %")
        if s.get("cycle_time_vs_program") is not None and s.get("length_vs_program") is not None:
            print(f"  against the program's own motion ({s['program_time_s']:.4f} s, {s['program_length_m']:.4f} m): "
                  f"length {100 * s['length_vs_program']:.2f} %, cycle time {100 * s['cycle_time_vs_program']:.3f} % "
                  f"(measured)")
    else:
        print(f"  cycle time: not timed ({s['timing']})")
    if args._cell is not None:
        print_cell(args._cell, s, "optimised path")
        print(f"  the program's own motion: min clearance {s['program_clearance']['min_clearance_mm']} mm")
        if s.get("kept_program_motion"):
            print(f"  segments {', '.join(map(str, s['kept_program_motion']))}: the search could not clear them; "
                  "they keep the program's own motion")
        if not s.get("clear"):
            _warn("the result is below the required clearance: `pathopt export` refuses it without --force")
    v = s["max_limit_violation_deg"]
    print(f"  largest sampled joint-limit violation: {v:.4f} deg"
          + ("" if s["within_limits"] else "  -- THIS PATH LEAVES THE JOINT LIMITS"))
    mode = s["samples"]
    written = "summary.json, stations.csv, " + {"full": "samples.csv", "stations": "samples.csv (at the stations)",
                                               "none": "no samples.csv"}[mode] + ", history.csv" + (
        ", trajectory.csv" if s["cycle_time_s"] is not None else "") + ", manifest.json"
    if mode != "full" and args.samples == "auto":
        _warn(f"{sample_count(run.problem):,} samples: samples.csv holds the stations only (--samples auto writes "
              f"every sample up to {AUTO_SAMPLES_LIMIT:,}; --samples full to write them all)")
    print(f"  results in {args.out}/ ({written})")
    return 130 if run.result.status.name == "Interrupted" or signalled else 0


def _cmd_bench_optimizers(args: argparse.Namespace) -> int:
    from pathopt.bench import compare_optimizers
    from pathopt.optimize import check_options
    import numpy as np

    arm = _robot(args.robot)
    targets = default_targets() if args.targets is None else read_targets(args.targets, robot=arm)
    methods = args.methods.split(",") if args.methods else ["anneal"] + [
        "nlopt:" + a for a in _core_nlopt_names()]
    show = sys.stderr.isatty()
    options = {}
    if args.global_starts is not None:
        options["global_starts"] = args.global_starts
    if args.time_budget is not None:
        options["time_budget"] = args.time_budget
    check_options(options, {k: _flag(k) for k in options})
    rows = compare_optimizers(arm, np.asarray(targets), methods, args.budget,
                              progress=(lambda m: print(f"  running {m} ...", file=sys.stderr)) if show else None,
                              **options)
    if args.json:
        print(json.dumps({"robot": arm.name, "budget_s": args.budget, "rows": rows}, indent=2))
        return 0
    r0 = rows[0]
    print(f"Set of {len(targets)} targets on {arm.name}: z = 20, density 320 per station interval, budget "
          f"{args.budget:g} s per NLopt method (anneal: the paper's 100 iterations); cubic {r0['cubic']:.4f} m, "
          f"linear {r0['linear']:.4f} m, straight-line bound {r0['bound']:.4f} m"
          + (f"; --global-starts {args.global_starts}" if args.global_starts is not None else "")
          + f"; time budget {r0['time_budget']}"
          + ("" if r0["movej_time_s"] is None else f"; MoveJ {r0['movej_time_s']:.4f} s"))
    print(f"| method | length [m] | cycle time [s] | limit violation [deg] | evaluations | seconds |")
    print(f"|---|---|---|---|---|---|")
    for r in rows:
        cycle = "n/a" if r["cycle_time_s"] is None else f"{r['cycle_time_s']:.3f}"
        print(f"| `{r['method']}` | {r['length_m']:.4f} | {cycle} | {r['max_limit_violation_deg']:.3f} | "
              f"{r['evaluations']} | {r['seconds']:.2f} |")
    return 0


def _core_nlopt_names():
    from pathopt import _core
    return _core.nlopt_algorithm_names()


def _cmd_bench_objective(args: argparse.Namespace) -> int:
    from pathopt.bench import bench_optimize
    import numpy as np

    arm = _robot(args.robot)
    targets = default_targets() if args.targets is None else read_targets(args.targets, robot=arm)
    r = bench_optimize(arm, np.asarray(targets), _positive(args.repeats, "--repeats"))
    if args.json:
        print(json.dumps({"robot": arm.name, **r}, indent=2))
        return 0
    print(f"Objective of the paper's Table 5 settings (z = 20, density 320 per station interval, "
          f"{r['samples']} TCP positions) on {arm.name}, best of {args.repeats}, one thread")
    print(f"  J                  pathopt {r['eval_ms']:9.2f} ms   KDL FK + chords     {r['kdl_eval_ms']:9.2f} ms"
          f"   ratio {r['kdl_eval_ms'] / r['eval_ms']:6.1f}")
    print(f"  J and dJ/dx        pathopt {r['grad_ms']:9.2f} ms   KDL FK + Jacobians  {r['kdl_grad_ms']:9.2f} ms"
          f"   ratio {r['kdl_grad_ms'] / r['grad_ms']:6.1f}")
    if "time_eval_ms" in r:
        print(f"  J with time term   pathopt {r['time_eval_ms']:9.2f} ms   without it          {r['eval_ms']:9.2f} ms"
              f"   ratio {r['time_eval_ratio']:6.2f}  (every sample over the limits)")
        print(f"  and dJ/dx          pathopt {r['time_grad_ms']:9.2f} ms   without it          {r['grad_ms']:9.2f} ms"
              f"   ratio {r['time_grad_ratio']:6.2f}")
    print(f"  annealing, {r['anneal_evaluations'] - 1} iterations: pathopt {r['anneal_s']:.3f} s on "
          f"{r['anneal_threads']} threads ({r['anneal_one_thread_s']:.3f} s on one)   "
          f"through KDL about {r['kdl_anneal_s_estimate']:.2f} s   (the paper: 36.7 min)")
    return 0


def _cmd_bench_search(args: argparse.Namespace) -> int:
    from pathopt.bench import bench_search
    import numpy as np

    arm = _robot(args.robot)
    targets = default_targets() if args.targets is None else read_targets(args.targets, robot=arm)
    if not args.budget > 0 or not args.long > 0:
        raise InputError("must be > 0", field="--budget" if not args.budget > 0 else "--long")
    r = bench_search(arm, np.asarray(targets), args.budget, args.long)
    if args.json:
        print(json.dumps(r, indent=2))
        return 0
    e, o, g = r["every_core"], r["one_thread"], r["one_thread_long"]
    print(f"Pure length (--time-budget none) of {r['targets']} targets on {arm.name}, pathopt optimize's search")
    print(f"  {r['budget_s']:g} s on {e['threads'] or r['cores']} threads  {e['length_m']:.5f} m   "
          f"{e['evaluations']:>8} evaluations   limit violation {e['max_violation_deg']:.3g} deg")
    print(f"  {r['budget_s']:g} s on one thread  {o['length_m']:.5f} m   {o['evaluations']:>8} evaluations")
    print(f"  {r['long_s']:g} s on one thread  {g['length_m']:.5f} m   {g['evaluations']:>8} evaluations")
    print(f"  ratio evaluations every core / one thread  {e['evaluations'] / max(1, o['evaluations']):.2f}")
    return 0


def _cmd_bench_scaling(args: argparse.Namespace) -> int:
    from pathopt.bench import bench_scaling

    if args.evaluations < 100:
        raise InputError(f"must be at least 100, got {args.evaluations}", field="--evaluations")
    if args.big_targets < 10:
        raise InputError(f"must be at least 10, got {args.big_targets}", field="--big-targets")
    r = bench_scaling(args.robot, args.evaluations, big_passes=-(-(args.big_targets - 1) // 9))
    if args.json:
        print(json.dumps(r, indent=2))
        return 0
    s, l, b = r["small"], r["long"], r["big"]
    print(f"Cost against program size on {r['robot']}, pure length, one thread, same evaluations per segment")
    print(f"  set 1, 10 targets, {s['evaluations']} evaluations        {s['seconds']:8.2f} s")
    print(f"  set 1 there and back, 91 targets, {l['evaluations']} evaluations   {l['seconds']:8.2f} s")
    print(f"  ratio 91 / 10 targets at 10 x the evaluations  {r['time_ratio']:.2f}")
    print(f"  {b['targets']} targets, {b['evaluations']} evaluations: {b['seconds']:.2f} s, peak memory "
          f"{b['peak_rss_mb']:.0f} MB ({b['rss_before_mb']:.0f} MB before the search)")
    return 0


def _cmd_bench_program_motion(args: argparse.Namespace) -> int:
    from pathopt.bench import bench_program_motion
    if args.maxeval < 0:
        raise InputError(f"must be >= 0, got {args.maxeval}", field="--maxeval")
    if not (args.maxtime >= 0 and math.isfinite(args.maxtime)):
        raise InputError(f"must be >= 0, got {args.maxtime}", field="--maxtime")
    if args.write is not None and not os.path.isdir(args.write):
        raise InputError("is not a folder", path=args.write, field="--write")
    if args.random < 0:
        raise InputError(f"must be >= 0, got {args.random}", field="--random")
    r = bench_program_motion(args.robot, speed=args.speed, zone=args.zone, maxeval=args.maxeval,
                             maxtime=args.maxtime, folder=args.write)
    if args.random:
        from pathopt.bench import bench_random_programs
        r["random"] = bench_random_programs(seed=args.seed, per_maker=args.random, maxeval=args.maxeval or 3000,
                                            folder=args.write)
    if args.json:
        print(json.dumps(r, indent=2))
        return 0
    print(f"Set 1 as a RAPID module on {r['robot']}, MoveAbsJ at {r['speed']}: optimised against the program's own "
          "motion (its speeds, its blends)")
    print(f"  {'zones':<18} {'program [s]':>11} {'program [m]':>11} {'optimised [s]':>13} {'[m]':>8} "
          f"{'length':>8} {'time':>8}  shape")
    for row in r["sets"]:
        what = f"{row['zone']} at the vias" if row["zone"] != "fine" else "fine everywhere"
        print(f"  {what:<18} {row['program_time_s']:11.4f} {row['program_length_m']:11.4f} {row['cycle_time_s']:13.4f} "
              f"{row['length_m']:8.4f} {100 * row['length_vs_program']:7.2f}% {100 * row['cycle_time_vs_program']:7.3f}%"
              f"  {row['shape']}{'' if row['held'] else '  (NOT held)'}")
    if r.get("random"):
        print(f"Random programs (seed {args.seed}, {args.maxeval or 3000} evaluations each): against each program's "
              "own motion")
        print(f"  {'program':<26} {'robot':<9} {'zoned':>5} {'program [s]':>11} {'length':>8} {'time':>8}  given back")
        for row in r["random"]:
            print(f"  {row['file']:<26} {row['robot']:<9} {row['zoned_targets']:>5} {row['program_time_s']:11.4f} "
                  f"{100 * row['length_vs_program']:7.2f}% {100 * row['cycle_time_vs_program']:7.3f}%  "
                  f"{row['given_back'] or '-'}{'' if row['held'] else '  (NOT held)'}")
    return 0

# --------------------------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors as one line ``pathopt: error: ...`` and exit code 2."""

    def error(self, message: str):  # noqa: D401 (argparse's hook)
        self.exit(2, f"{PROG}: error: {_one_line(self.prog)}: {_one_line(message)} (see {self.prog} --help)\n")


def _add_bench_inputs(p: argparse.ArgumentParser, robots: str) -> None:
    """--robot, --targets and --json of the benchmarks that run a target set."""
    p.add_argument("--robot", default="irb140-paper", help=f"preset ({robots}), YAML or URDF robot file")
    p.add_argument("--targets", default=None, help="CSV of targets (default: the paper's set 1)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``pathopt`` command."""
    parser = _Parser(
        prog=PROG, description="Shorter Cartesian tool paths for industrial arms.",
        epilog="Files are degrees (targets) and mm or m / deg or rad (robot YAML, as declared); "
               "lengths print in metres.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    robots = ", ".join(Robot.preset_names())

    p = sub.add_parser("length", help="TCP path length of an interpolated path through targets",
                       description="Interpolate the targets in joint space and print the length of the "
                                   "TCP path per segment, the total, the straight-line bound and their "
                                   "ratio (metres), and the largest joint-limit violation (degrees).")
    p.add_argument("targets", metavar="TARGETS", help="targets: CSV (header q1..qn, degrees), JSON or RAPID module (.mod/.modx/.prg)")
    p.add_argument("--robot", default="irb140", help=f"preset ({robots}), YAML or URDF robot file (default irb140)")
    _add_robot_options(p)
    _add_program_options(p)
    p.add_argument("--interp", default="cubic",
                   help=f"joint interpolation: {', '.join(interpolation_names())} (default cubic)")
    p.add_argument("--density", type=int, default=320, help="samples per segment, >= 1 (default 320)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    _add_cell_options(p, search=False)
    p.add_argument("--allow-out-of-limits", action="store_true",
                   help="warn instead of failing when a target is outside the joint limits")
    p.set_defaults(func=_cmd_length)

    b = sub.add_parser("bench", help="benchmarks")
    bsub = b.add_subparsers(dest="bench", metavar="BENCH")
    fk = bsub.add_parser("fk", help="batch TCP positions: fast path against KDL",
                         description="Time batch forward kinematics (TCP positions) of random "
                                     "configurations: pathopt's fast path against KDL, same inputs.")
    fk.add_argument("--samples", type=int, default=100000, help="configurations per repeat (default 100000)")
    fk.add_argument("--repeats", type=int, default=5, help="repeats, the best is reported (default 5)")
    fk.add_argument("--robot", default="irb140", help=f"preset ({robots}), YAML or URDF robot file")
    _add_robot_options(fk)
    fk.add_argument("--kernels", default=None, metavar="SET",
                    help="the instruction set of the fast path: baseline, avx2 or avx512, as this CPU runs "
                         "them (default: the widest; all give the same bits)")
    fk.add_argument("--json", action="store_true", help="print one JSON object")
    fk.set_defaults(func=_cmd_bench_fk)
    bc = bsub.add_parser("collision", help="one evaluation of set 1 with 10 primitives and the arm's spheres, "
                         "against one without", description="The clearance term's cost: J and dJ/dx of set 1 with and "
                         "without it.")
    bc.add_argument("--repeats", type=int, default=5, help="repeats, the best is reported (default 5)")
    bc.add_argument("--json", action="store_true", help="print one JSON object")
    bc.set_defaults(func=_cmd_bench_collision)
    ob = bsub.add_parser("objective", help="J, dJ/dx and the paper's annealing run against KDL",
                         description="Time one evaluation of J and of J with its gradient at the paper's "
                                     "Table 5 settings, and the paper's 100-iteration annealing run, against "
                                     "the same work through KDL's solvers in the same process.")
    _add_bench_inputs(ob, robots)
    ob.add_argument("--repeats", type=int, default=5, help="repeats, the best is reported (default 5)")
    ob.set_defaults(func=_cmd_bench_objective)
    oz = bsub.add_parser("optimizers", help="every optimiser on one target set, same time budget",
                         description="Run anneal and every listed NLopt algorithm on the same targets with "
                                     "the same time budget and print a Markdown table: length, largest "
                                     "sampled joint-limit violation, evaluations, seconds.")
    _add_bench_inputs(oz, robots)
    oz.add_argument("--budget", type=float, default=5.0, help="seconds per NLopt method (default 5)")
    oz.add_argument("--methods", default=None, help="comma-separated method names (default: all)")
    oz.add_argument("--global-starts", type=int, default=None,
                    help="bend-search starts per segment for the NLopt methods (default: pathopt optimize's)")
    oz.add_argument("--time-budget", default=None, metavar="movej|none|SECONDS|PCT%",
                    help="time budget of every method (default: pathopt optimize's, movej)")
    oz.set_defaults(func=_cmd_bench_optimizers)
    se = bsub.add_parser("search", help="the search on every core against one thread and a longer budget",
                         description="Pure length (--time-budget none) with pathopt optimize's search under "
                                     "--budget seconds on every core and on one thread, and on one thread "
                                     "under --long seconds, in the same process.")
    _add_bench_inputs(se, robots)
    se.add_argument("--budget", type=float, default=1.0, help="seconds (default 1)")
    se.add_argument("--long", type=float, default=5.0, help="seconds of the one-thread reference (default 5)")
    se.set_defaults(func=_cmd_bench_search)
    pm = bsub.add_parser("program-motion", help="set 1 as a RAPID module with speeds and zones, against its own motion",
                         description="Set 1 as a RAPID module (MoveAbsJ at --speed, --zone at every via target, fine "
                                     "at both ends) and the same with fine everywhere, each optimised under its own "
                                     "motion: length and time against the program's own (its speeds and blends).")
    pm.add_argument("--robot", default="irb140", help=f"preset ({robots}) (default irb140)")
    pm.add_argument("--speed", default="v1000", help="speeddata of every move (default v1000)")
    pm.add_argument("--zone", default="z50", help="zonedata of the via targets (default z50)")
    pm.add_argument("--maxeval", type=int, default=0, help="evaluation budget of each run (default: optimize's)")
    pm.add_argument("--maxtime", type=float, default=0.0, help="seconds of each run's search (default: optimize's)")
    pm.add_argument("--write", default=None, metavar="DIR", help="write the two modules into DIR")
    pm.add_argument("--random", type=int, default=2, metavar="N",
                    help="also N random programs of each maker (RAPID, KRL, FANUC, UR) with mixed speeds and zones "
                         "(default 2; 0: none)")
    pm.add_argument("--seed", type=int, default=1, help="seed of the random programs (default 1)")
    pm.add_argument("--json", action="store_true", help="print one JSON object")
    pm.set_defaults(func=_cmd_bench_program_motion)
    sc = bsub.add_parser("scaling", help="cost against program size: 10, 91 and 1000 targets",
                         description="Set 1 (10 targets) against set 1 there and back (91 targets) at 10 x "
                                     "the evaluations, one thread, in the same process; and 1000 targets at "
                                     "200 evaluations per segment in a fresh interpreter, for its peak memory.")
    sc.add_argument("--robot", default="irb140-paper", help=f"preset ({robots})")
    sc.add_argument("--evaluations", type=int, default=20000, help="evaluations of the 10-target run (default 20000)")
    sc.add_argument("--big-targets", type=int, default=1000,
                    help="targets of the memory run, rounded up to whole passes of set 1 (default 1000)")
    sc.add_argument("--json", action="store_true", help="print one JSON object")
    sc.set_defaults(func=_cmd_bench_scaling)
    b.set_defaults(func=None, subparser=b)

    o = sub.add_parser("optimize", help="move the internal nodes to shorten the TCP path",
                       description="Insert NODES internal nodes per segment and move them to minimise "
                                   "J = L + creg R (+ optional joint-travel, smoothness and sampled-limit "
                                   "terms). L is measured with DENSITY samples per station interval (the "
                                   "paper's convention for its optimised path); the baselines with DENSITY "
                                   "samples per segment (its convention for the baselines). Angles in "
                                   "degrees.")
    o.add_argument("targets", metavar="TARGETS", help="targets: CSV (header q1..qn, degrees), JSON or RAPID module (.mod/.modx/.prg)")
    o.add_argument("--robot", default="irb140", help=f"preset ({robots}), YAML or URDF robot file (default irb140)")
    _add_robot_options(o)
    _add_program_options(o)
    o.add_argument("--method", default="nlopt:LD_LBFGS",
                   help="anneal or nlopt:ALGORITHM, e.g. nlopt:LD_LBFGS, nlopt:LN_BOBYQA, nlopt:GN_CRS2_LM")
    o.add_argument("--shape", default="per_segment", help="per_segment (the paper's) or global")
    o.add_argument("--nodes", type=int, default=20, help="internal nodes per segment (default 20)")
    o.add_argument("--density", type=int, default=320, help="samples per station interval (default 320)")
    o.add_argument("--creg", type=float, default=1e-6, help="weight of R [m/rad^2] (default 1e-6)")
    o.add_argument("--w-travel", type=float, default=0.0, help="weight of joint-space length [m/rad]")
    o.add_argument("--w-smooth", type=float, default=0.0, help="weight of mean ||q''||^2 [m/rad^2]")
    o.add_argument("--w-limits", type=float, default=1e4,
                   help="weight of the squared sampled joint-limit excess [m/rad^2] (default 1e4)")
    o.add_argument("--limit-margin", type=float, default=0.02,
                   help="the limit penalty acts this far inside the limits [deg] (default 0.02)")
    o.add_argument("--time-budget", default=None, metavar="movej|none|SECONDS|PCT%",
                   help="minimise TCP length subject to the cycle time: movej (default for a robot with axis "
                        "speeds): every segment within its own MoveJ time, held on the measured time (at most +0.01 %%); PCT%%: within PCT %% of it; "
                        "SECONDS: the whole cycle, shared in proportion to MoveJ's segment times; none: pure "
                        "length (the paper's objective)")
    o.add_argument("--vel-scale", type=float, default=1.0, help="scale of the axis speeds, in (0, 1] (default 1)")
    o.add_argument("--acc-scale", type=float, default=1.0,
                   help="scale of the axis accelerations, in (0, 1] (default 1)")
    o.add_argument("--w-time", type=float, default=1e3,
                   help="weight of the sampled speed/acceleration excess of the time budget [m] (default 1e3)")
    o.add_argument("--iterations", type=int, default=100, help="annealing iterations (default 100)")
    o.add_argument("--delta0", type=float, default=5.0, help="annealing initial sigma [deg] (default 5)")
    o.add_argument("--delta-min", type=float, default=0.1, help="annealing final sigma [deg] (default 0.1)")
    o.add_argument("--temperature", type=float, default=1e-3, help="annealing initial temperature [m]")
    o.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    o.add_argument("--threads", type=int, default=None,
                   help="threads optimising the segments side by side, 0 = one per core (default: "
                        "$PATHOPT_THREADS, else 0); under --maxeval the result does not depend on it")
    o.add_argument("--maxeval", type=int, default=0, help="NLopt evaluation budget")
    o.add_argument("--maxtime", type=float, default=0.0, help="NLopt time budget [s] (5 s if no rule is given)")
    o.add_argument("--ftol-rel", type=float, default=0.0, help="NLopt relative tolerance on J")
    o.add_argument("--xtol-rel", type=float, default=0.0, help="NLopt relative tolerance on x")
    o.add_argument("--global-starts", type=int, default=16,
                   help="NLopt: seeded starts per segment of the bend search, a search over smooth bends of "
                        "the straight start (zero at the targets) that finds the basin to polish; GN_* "
                        "methods search that space once instead; with --shape global it runs on the per-segment problem, whose result starts the global one; 0 = off (default 16)")
    o.add_argument("--bend-modes", type=int, default=1,
                   help="sine modes of the bend search: MODES x joints variables per segment (default 1)")
    o.add_argument("--restarts", type=int, default=0,
                   help="extra seeded random starts per segment, smooth bends in mirrored pairs (default 0)")
    o.add_argument("--restart-sigma", type=float, default=30.0,
                   help="sigma of the bend amplitudes of --global-starts and --restarts [deg] (default 30)")
    o.add_argument("--screen-evals", type=int, default=300,
                   help="evaluations each candidate start gets before the best is polished (default 300)")
    o.add_argument("--coarse-density", type=int, default=24,
                   help="NLopt: search at this density first, then polish at --density; 0 = off (default 24)")
    o.add_argument("--no-decompose", action="store_true",
                   help="per_segment: optimise all segments as one problem instead of one by one")
    _add_cell_options(o)
    o.add_argument("--out", required=True,
                   help="result folder: new, empty, or a previous result (replaced whole when the new one is complete)")
    o.add_argument("--samples", default="auto", choices=("auto", "full", "stations", "none"),
                   help="samples.csv: full (every sample of the optimised path), stations (one row per station), "
                        "none; auto (default): full up to 1,000,000 samples, else stations")
    o.add_argument("--quiet", action="store_true", help="no progress line")
    o.add_argument("--allow-out-of-limits", action="store_true",
                   help="warn instead of failing when a target is outside the joint limits")
    o.set_defaults(func=_cmd_optimize)

    from pathopt import export as _export
    _export.add_command(sub)

    d = sub.add_parser("demo", help="the paper's set-1 baselines on both presets, beside its Table 4",
                       description="Linear, cubic and quintic joint interpolation of the paper's set-1 "
                                   "targets at densities 320 and 640 and the straight-line bound, on "
                                   "irb140 and irb140-paper, with the paper's Table 4 figures.")
    d.set_defaults(func=_cmd_demo)
    rp = sub.add_parser("reproduce", help="the paper's case study on set 1: tables, figures, report.md",
                        description="Tables 4 and 6-12 and the figures of the paper's set-1 study on irb140-paper "
                                    "and irb140 (the paper's annealing and L-BFGS, 5 s), beside the paper's "
                                    "printed figures, into OUT/results, OUT/tables, OUT/figures and OUT/report.md.")
    rp.add_argument("--out", default="reproduction", help="output folder (default ./reproduction)")
    rp.set_defaults(func=lambda a: __import__("pathopt.reproduce", fromlist=["run_cli"]).run_cli(a))

    from pathopt.runner import add_parser as add_run_parser  # pathopt run EXPERIMENT.yaml
    add_run_parser(sub)
    from pathopt.pareto import add_parser as add_pareto_parser
    add_pareto_parser(sub)
    _add_robot_options(sub.choices["pareto"])
    _add_program_options(sub.choices["pareto"])
    from pathopt.view import add_command as add_view_command  # pathopt view RESULT_DIR
    add_view_command(sub)
    parser.set_defaults(func=None, subparser=parser)
    return parser


#: The range of an integer option: it reaches C++ as a 32-bit int.
_INT_RANGE = (-(2 ** 31), 2 ** 31 - 1)


def _check_integers(args: argparse.Namespace) -> None:
    """Every integer option within a C++ int before any work (a pybind11 TypeError otherwise), and within
    pathopt optimize's own bounds where it has them (:data:`pathopt.optimize.MAXIMUM`: --bend-modes, the
    seed)."""
    from pathopt.optimize import MAXIMUM
    for key, value in sorted(vars(args).items()):
        if isinstance(value, bool) or not isinstance(value, int):
            continue
        high = int(MAXIMUM[key]) if key in MAXIMUM else _INT_RANGE[1]  # the seed: unsigned 64-bit
        if not _INT_RANGE[0] <= value <= high:
            raise InputError(f"{value} is out of range (at most {high:,})", field="--" + key.replace("_", "-"))


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, OSError) and not isinstance(exc, InputError) and exc.strerror:
        where = exc.filename if exc.filename is not None else None
        return f"{where}: {exc.strerror}" if where else exc.strerror
    return str(exc) or type(exc).__name__


def _terminate_like_ctrl_c() -> None:
    """SIGTERM (a scheduler or `kill`) stops like Ctrl-C: the search keeps its best, finished files
    stay, nothing is left half-written. Only in the main thread of the main process."""
    from pathopt._io import record_signal

    def handler(signum, frame):
        record_signal(signum)  # so that a phase that turns the interrupt into another error still knows
        raise KeyboardInterrupt
    try:
        signal.signal(signal.SIGTERM, handler)
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:  # an ignored Ctrl-C (nohup, cmd &) stays so
            signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread
        pass


def _warnings_as_lines() -> None:
    """pathopt's own warnings (e.g. a degrees file that looks like radians) as ``pathopt: warning: ...``."""
    import warnings
    from pathopt.targets import RadiansWarning
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RadiansWarning):
            _warn(str(message))
        else:
            shown(message, category, filename, lineno, file, line)
    warnings.showwarning = show


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code:
    0 success, 2 bad input (one line on stderr), 130 interrupted (Ctrl-C or SIGTERM)."""
    _terminate_like_ctrl_c()
    _warnings_as_lines()
    try:
        parser = build_parser()
        args = parser.parse_args(None if argv is None else list(argv))
        if args.func is None:
            args.subparser.print_help(sys.stderr)
            return 2
        _robot_options.clear()
        if getattr(args, "tool", None) is not None:
            _robot_options["tool"] = _tool_option(args.tool)
        for link in ("base", "tip"):
            if getattr(args, link, None) is not None:
                _robot_options[link] = getattr(args, link)
        _check_integers(args)
        from pathopt.result_folder import manifest_optional
        try:
            with manifest_optional(bool(getattr(args, "no_manifest", False))):
                return args.func(args)
        finally:
            _robot_options.clear()
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted: nothing was written (a result folder is replaced only whole)", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # stdout closed early (e.g. piped into head): quiet, and no second error at exit.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return 1
    except (Error, ValueError, OSError) as e:
        print(f"{PROG}: error: {_one_line(_error_text(e))}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
