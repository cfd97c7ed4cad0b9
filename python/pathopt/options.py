"""The options the ``pathopt`` commands share, below the commands (:mod:`pathopt.commands`): the robot,
its tool, the program reader's options, the cell, the output folder, the one-line warnings; each a
public function that any command (or another entry point) calls.

Files and options are in degrees and millimetres; what these functions return is in radians and metres.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Optional

from pathopt._core import ASSUMED_ACCELERATION_PER_SPEED, Error, Robot
from pathopt._io import InputError
from pathopt.tool_path import interpolation_name
from pathopt.usecases import Job, RobotChoice, job_for, load_robot

PROG = "pathopt"


def robot_names() -> str:
    """The robot presets, as the --robot help lists them."""
    return ", ".join(Robot.preset_names())


def warn(message: str) -> None:
    print(f"{PROG}: warning: {one_line(message)}", file=sys.stderr)


def one_line(message: str) -> str:
    return " ".join(str(message).split())


def positive(value: int, option: str) -> int:
    if value < 1:
        raise InputError(f"must be at least 1, got {value}", field=option)
    return value


#: How the outputs say that the accelerations are pathopt's assumption, not the maker's.
ASSUMED = f"assumed {ASSUMED_ACCELERATION_PER_SPEED:g} x speed/s"

def tool_from_text(text: Optional[str]):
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


def add_robot_options(p: argparse.ArgumentParser) -> None:
    """--tool (the TCP, into ``args.robot_tool``), --base and --tip: the robot's options (:func:`robot_choice`)."""
    p.add_argument("--tool", dest="robot_tool", default=None, metavar="X,Y,Z[,RX,RY,RZ]",
                   help="TCP in the flange frame, mm (and deg: fixed axes x, y, z); replaces the robot file's tool")
    p.add_argument("--base", default=None, help="URDF robots: the chain's base link (default base_link)")
    p.add_argument("--tip", default=None, help="URDF robots: the chain's tip link (default tool0)")


def add_cell_options(p: argparse.ArgumentParser, search: bool = True) -> None:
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
    from pathopt.usecases import cell_for
    return cell_for(arm, args.scene, args.robot, base=getattr(args, "base", None), package_paths=args.package_path,
                    tool_shape=args.tool_shape)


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


#: The help text of a command's TARGETS argument.
TARGETS_HELP = "targets: CSV (header q1..qn, degrees), JSON or RAPID module (.mod/.modx/.prg)"


def add_command(sub, name: str, help: str, description: str) -> argparse.ArgumentParser:
    """The parser of the subcommand ``name`` on the subparsers ``sub``, with its one-line ``help`` and
    its ``description`` (the text of ``pathopt NAME --help``)."""
    return sub.add_parser(name, help=help, description=description)


def add_program_inputs(p: argparse.ArgumentParser, robots: str) -> None:
    """TARGETS, --robot (default irb140; ``robots``: the preset names), the robot's options
    (:func:`add_robot_options`) and the program's (:func:`add_program_options`) of a command that reads
    a robot program or a target file."""
    p.add_argument("targets", metavar="TARGETS", help=TARGETS_HELP)
    p.add_argument("--robot", default="irb140", help=f"preset ({robots}), YAML or URDF robot file (default irb140)")
    add_robot_options(p)
    add_program_options(p)


def add_program_options(p: argparse.ArgumentParser) -> None:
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


def robot_choice(args: argparse.Namespace) -> RobotChoice:
    """The robot a command asks for: --robot with --tool (mm, deg: :func:`tool_from_text`), --base, --tip."""
    tool = tool_from_text(getattr(args, "robot_tool", None))
    return RobotChoice(args.robot, tool=None if tool is None else tuple(tool), base=getattr(args, "base", None),
                       tip=getattr(args, "tip", None))


def command_robot(args: argparse.Namespace) -> Robot:
    """--robot: a preset name, a YAML or a URDF file (file errors carry their own location), with
    --tool/--base/--tip (:func:`pathopt.usecases.load_robot`); other errors name --robot."""
    try:
        return load_robot(robot_choice(args))
    except InputError:
        raise
    except Error as e:
        raise InputError(str(e), field="--robot") from None


def check_interpolation(name: str) -> str:
    try:
        return interpolation_name(name.strip().lower())
    except Error as e:
        raise InputError(str(e), field="--interp") from None




def read_command_targets(args: argparse.Namespace) -> Job:
    """The robot and the targets of a command (:func:`pathopt.usecases.read_targets_for`, THE tool
    resolution: ``--tool``, else the program's own tool, else the flange; for a CSV/JSON target file the
    robot's, or --tool), with the program reader's options (:func:`program_options`)."""
    return job_for(robot_choice(args), command_robot(args), args.targets, program_options(args))


def print_program(program, out=None) -> None:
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



#: How ``pathopt optimize`` spells the options of :func:`pathopt.optimize.optimize_path`.
OPTION_FLAGS = {"delta0_deg": "--delta0", "delta_min_deg": "--delta-min", "limit_margin_deg": "--limit-margin",
                 "restart_sigma_deg": "--restart-sigma"}


def flag(name: str) -> str:
    return OPTION_FLAGS.get(name, "--" + name.replace("_", "-"))


def check_out_dir(out: str, inputs=(), kind: str = "result", locked: bool = False) -> None:
    """--out checked before any work (:func:`pathopt.result_folder.check_out_dir`): never a link, a file,
    the current directory, a folder holding an input, or a folder pathopt did not write."""
    from pathopt.result_folder import check_out_dir as check_folder
    check_folder(out, kind=kind, inputs=inputs, locked=locked)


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



#: The range of an integer option: it reaches C++ as a 32-bit int.
INT_RANGE = (-(2 ** 31), 2 ** 31 - 1)


def check_integers(args: argparse.Namespace) -> None:
    """Every integer option within a C++ int before any work (a pybind11 TypeError otherwise), and within
    pathopt optimize's own bounds where it has them (:data:`pathopt.optimize.MAXIMUM`: --bend-modes, the
    seed)."""
    from pathopt.optimize import MAXIMUM
    for key, value in sorted(vars(args).items()):
        if isinstance(value, bool) or not isinstance(value, int):
            continue
        high = int(MAXIMUM[key]) if key in MAXIMUM else INT_RANGE[1]  # the seed: unsigned 64-bit
        if not INT_RANGE[0] <= value <= high:
            raise InputError(f"{value} is out of range (at most {high:,})", field="--" + key.replace("_", "-"))

