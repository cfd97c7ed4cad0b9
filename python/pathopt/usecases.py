"""The use cases every entry point shares: load a robot, resolve its tool, read a program with its
reader options, optimise it and write its result folder.

Each command of the command line (:mod:`pathopt.commands`), ``pathopt pareto``, ``pathopt run``
and its workers (local processes and Dask tasks: :func:`pathopt.tasks.compute_task`), and the Python
API (:func:`optimize_program`) call these functions, so the robot, the TCP and the numbers of one
program with one tool cannot differ between them. The commands only parse and print.

THE tool resolution (issue 19, item 6): a tool given by the caller (``--tool``, ``tool=``) first,
else the program's own tool (RAPID ``tooldata``, KRL ``TOOL_DATA[n]``, UR ``set_tcp``, FANUC
``UTOOL``: :func:`pathopt.programs.resolve_tool`), else the flange; for CSV/JSON targets the robot
file's tool (or the caller's). Radians and metres throughout (a tool is X, Y, Z [m], RX, RY, RZ [rad]).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union

from pathopt._core import Robot
from pathopt._io import InputError
from pathopt.program import read_program
from pathopt.robot_file import robot as load_robot_spec

__all__ = ["PROGRAM_MOTION", "Job", "RobotChoice", "arm_reach", "check_tool_reach", "job_for", "load_robot", "optimize_job", "optimize_program",
           "program_motion_length", "program_motion_of", "program_motion_samples", "program_robot", "read_job", "read_targets_for", "write_job_result"]


@dataclass(frozen=True)
class RobotChoice:
    """How a robot is asked for: ``spec`` a preset name (any case), a YAML or a URDF file; ``tool``
    X, Y, Z [m] (and RX, RY, RZ [rad], fixed axes x, y, z) in the flange frame, replacing the file's
    and a program's own; ``base``/``tip``: a URDF's chain links."""

    spec: str = "irb140"
    tool: Optional[Tuple[float, ...]] = None
    base: Optional[str] = None
    tip: Optional[str] = None

    def record(self) -> Dict[str, Any]:
        """summary.json's record of how the robot was loaded, so that a result folder's readers (view,
        report) load the same robot: ``robot_spec`` (a preset name or a file's absolute path) and, for a
        URDF, ``robot_options`` (base and tip links). The tool is in the summary's ``tool``."""
        spec = os.fspath(self.spec)
        out: Dict[str, Any] = {"robot_spec": os.path.abspath(spec) if os.path.isfile(spec) else spec}
        links = {k: v for k, v in (("base", self.base), ("tip", self.tip)) if v is not None}
        if links:
            out["robot_options"] = links
        return out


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


def check_tool_reach(bare: Robot, tool: Sequence[float], field: str = "--tool") -> None:
    """A tool's offset within 10 x the arm's reach (a finite path length for a finite input)."""
    reach = max(arm_reach(bare), 0.1)
    d = math.sqrt(sum(v * v for v in tool[:3]))
    if not d <= 10.0 * reach:
        raise InputError(f"the TCP is {1000 * d:.6g} mm from the flange, more than 10 x the arm's reach "
                         f"({1000 * reach:.0f} mm)", field=field)


def load_robot(choice: RobotChoice) -> Robot:
    """The robot of ``choice`` (:func:`pathopt.robot`) with its tool; a tool farther than 10 x the
    arm's reach is refused (:func:`check_tool_reach`). Raises :class:`pathopt.InputError` for a file's
    problem (located) and :class:`pathopt.Error` for the rest (an unknown preset, a bad tool)."""
    links = {k: v for k, v in (("base", choice.base), ("tip", choice.tip)) if v is not None}
    arm = load_robot_spec(choice.spec, tool=choice.tool, **links)
    if choice.tool is not None:
        check_tool_reach(load_robot_spec(choice.spec, **links), choice.tool)
    return arm


def program_robot(robot: Robot, program) -> Robot:
    """THE robot of a program: ``robot`` moving the program's resolved tool (None: the flange); for
    plain targets (``program`` None) or without a robot, ``robot`` itself."""
    if program is None or robot is None:
        return robot
    from pathopt.programs import robot_with_tool
    return robot_with_tool(robot, program.tool)


def program_motion_of(program, arm: Robot):
    """The program's own motion (:func:`pathopt.motion.program_motion`) on ``arm``, or None for plain
    targets, a robot without axis speeds or fewer than two moves."""
    if program is None or not arm.max_velocity.size or len(program.moves) < 2:
        return None
    from pathopt.motion import program_motion
    return program_motion(program, arm)


#: ``pathopt length --interp program``: the program's own motion (:func:`pathopt.motion.program_motion`).
PROGRAM_MOTION = "program"


def program_motion_samples(motion, density: int):
    """The joint path of a program's own motion (``motion.path``, its joint moves blended at the zones)
    sampled at ``density`` equal steps of its parameter per segment: (rows N x dof [rad], the segment of
    each row, its path parameter); each segment's samples end where the next one's start."""
    import numpy as np
    path, tu = motion.path, motion.path.target_u
    parts, segs, us = [], [], []
    for k in range(len(tu) - 1):
        u = np.linspace(tu[k], tu[k + 1], density + 1)
        parts.append(np.asarray(path(u)))
        segs.extend([k] * len(u))
        us.append(u)
    return np.vstack(parts), segs, np.concatenate(us)


def program_motion_length(robot: Robot, targets_rad, motion, density: int = 320):
    """The TCP path of a program's own motion (``motion``: :func:`program_motion_of` on ``robot``) as a
    :class:`pathopt.ToolPathLength` (``interp`` ``"program"``): per segment the TCP length of the
    blended joint path between the targets' path parameters at ``density`` samples, the joint travel and
    the largest limit excess of the samples, and the program's own cycle time and segment times."""
    import numpy as np
    from dataclasses import replace
    from pathopt.tool_path import tool_path_length
    base = tool_path_length(robot, targets_rad, "linear", density)  # the straight-line bound, the target count
    rows, segs, _ = program_motion_samples(motion, density)
    p = np.asarray(robot.tcp_positions(np.ascontiguousarray(rows)))
    segs = np.asarray(segs)
    same = segs[1:] == segs[:-1]
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    segments = np.bincount(segs[:-1][same], weights=steps[same], minlength=len(motion.path.target_u) - 1)
    dq = np.abs(np.diff(rows, axis=0))[same]
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    excess = float(np.max(np.maximum(0.0, np.maximum(lo - rows, rows - hi)))) if rows.size else 0.0
    total = float(np.sum(segments))
    bound = base.straight_line_bound
    return replace(base, interp=PROGRAM_MOTION, segments=segments, total=total,
                   ratio=total / bound if bound > 0 else math.inf, joint_travel_deg=np.degrees(dq.sum(axis=0)),
                   max_limit_violation_deg=math.degrees(excess), cycle_time_s=float(motion.time_s),
                   segment_times_s=[float(t) for t in motion.segment_times_s])


def cell_for(robot: Robot, scene: Optional[str], robot_spec: str, *, base: Optional[str] = None,
             package_paths: Sequence[str] = (), tool_shape: Optional[str] = None):
    """The cell (:class:`pathopt.cell.Cell`) of ``robot`` (with its tool) in the cell file ``scene``:
    the robot file's collision body and tool shape unless ``tool_shape`` is given. One use case for
    ``--scene`` on the command line and ``scene:`` in an experiment's tasks."""
    from pathopt.cell import build_cell, parse_tool_shape
    from pathopt.robot_file import robot_collision, robot_tool_shape
    if tool_shape is not None:
        parse_tool_shape(tool_shape)
    return build_cell(robot, scene, robot_spec=robot_spec, base=base, package_paths=package_paths,
                      tool_shape=tool_shape or robot_tool_shape(robot_spec), collision=robot_collision(robot_spec, robot))


def read_targets_for(robot: Robot, path: Union[str, os.PathLike], tool: Optional[Sequence[float]] = None,
                     **reader_options: Any):
    """Read the targets file or robot program ``path`` for ``robot`` (:func:`pathopt.read_program` with
    the reader's options), ``tool`` replacing the program's own. Returns (the robot with the resolved
    TCP: :func:`program_robot`, the targets, the program or None)."""
    from pathopt.programs import tool_option
    frame = tool_option(tool) if tool is not None else None
    targets = read_program(path, robot=robot, **({"tool": frame} if frame is not None else {}), **reader_options)
    program = getattr(targets, "program", None)
    return program_robot(robot, program), targets, program


@dataclass(frozen=True)
class Job:
    """A program (or targets file) read for a robot: ``robot`` moves the resolved TCP, ``targets`` are
    radians (:class:`pathopt.Targets`; a program's :class:`pathopt.program.ProgramTargets`),
    ``program`` is the :class:`pathopt.programs.Program` or None, ``reader_options`` the options its
    reader got (``proc``, ``data_modules``, ``j23``, ...)."""

    robot: Robot
    targets: Any
    program: Any
    choice: RobotChoice
    path: str
    reader_options: Dict[str, Any] = field(default_factory=dict)

    @property
    def tool_name(self) -> Optional[str]:
        """The resolved tool's name (``tool0``: the flange), None for plain targets."""
        if self.program is None:
            return None
        return self.program.tool.name if self.program.tool is not None else "tool0"

    def motion(self):
        """The program's own motion on the job's robot (:func:`program_motion_of`), or None."""
        return program_motion_of(self.program, self.robot)

    def extra(self) -> Dict[str, Any]:
        """What the job's summary.json records besides the run's own figures: the source's provenance
        (path, SHA-256, format, reader options), how the robot was loaded and the tool's name."""
        from pathopt.programs import provenance
        return {**provenance(self.path, **self.reader_options), **self.choice.record(),
                **({"tool_name": self.tool_name} if self.tool_name else {})}


def job_for(choice: RobotChoice, robot: Robot, path: Union[str, os.PathLike],
            reader_options: Optional[Dict[str, Any]] = None) -> Job:
    """Read ``path`` for ``robot`` (loaded from ``choice``: :func:`load_robot`) with THE tool resolution
    (:func:`read_targets_for`): ``choice.tool``, else the program's own tool, else the flange (plain
    targets: the robot file's tool)."""
    options = dict(reader_options or {})
    arm, targets, program = read_targets_for(robot, path, choice.tool, **options)
    return Job(robot=arm, targets=targets, program=program, choice=choice, path=os.fspath(path),
               reader_options=options)


def read_job(choice: RobotChoice, path: Union[str, os.PathLike], reader_options: Optional[Dict[str, Any]] = None) -> Job:
    """Load the robot of ``choice`` and read ``path`` for it (:func:`job_for`)."""
    return job_for(choice, load_robot(choice), path, reader_options)


def optimize_job(job: Job, *, progress: Optional[Callable[[int, float, float], Any]] = None, **options: Any):
    """Optimise the job's path (:func:`pathopt.optimize.optimize_path` on the job's robot, under the
    program's own motion); ``options`` as optimize_path's (``baselines``, ``cell``, ``corridor_mm``,
    the keys of :data:`pathopt.optimize.DEFAULTS`). Returns the :class:`pathopt.optimize.OptimizationRun`."""
    from pathopt.optimize import optimize_path
    return optimize_path(job.robot, job.targets, progress=progress, motion=job.motion(), **options)


def write_job_result(run, job: Job, out: Union[str, os.PathLike]):
    """Write ``run`` of ``job`` as the result folder ``out`` (one unit: :func:`pathopt.optimize.write_results`),
    its summary.json recording :meth:`Job.extra`. Returns the folder's path."""
    from pathopt.optimize import write_results
    return write_results(run, out, extra=job.extra())


def optimize_program(path: Union[str, os.PathLike], robot: str = "irb140", *, tool: Optional[Sequence[float]] = None,
                     base: Optional[str] = None, tip: Optional[str] = None, out: Union[str, os.PathLike, None] = None,
                     reader_options: Optional[Dict[str, Any]] = None, **options: Any):
    """``pathopt optimize`` in Python: read the targets file or robot program ``path`` for ``robot`` (a
    preset name, a YAML or URDF file) with ``tool`` (X, Y, Z [m][, RX, RY, RZ [rad]]) replacing the
    program's own, optimise it under the program's own motion (``options``: the keys of
    :data:`pathopt.optimize.DEFAULTS`, e.g. ``maxeval=2000``) and, with ``out``, write the result folder
    as ``pathopt optimize --out`` does. Returns the :class:`pathopt.optimize.OptimizationRun`."""
    job = read_job(RobotChoice(os.fspath(robot), None if tool is None else tuple(float(v) for v in tool), base, tip),
                   path, reader_options)
    run = optimize_job(job, **options)
    if out is not None:
        write_job_result(run, job, out)
    return run
