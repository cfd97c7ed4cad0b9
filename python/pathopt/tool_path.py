"""Documented helpers for joint-space paths through targets and their TCP length.

Inputs are radians (targets) as everywhere inside pathopt; results are metres for lengths and
DEGREES for the joint-space figures meant for people (joint travel, limit violation), as each
field's name says. All computation is the C++ core's.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Union

import numpy as np

from pathopt._core import (Interpolation, JointSpline, Robot, axis_limits, joint_travel, max_limit_violation,
                           parse_interpolation, path_length, straight_line_bound)
from pathopt._io import InputError
from pathopt.robot_file import robot as _robot
from pathopt.targets import as_joint_array

__all__ = ["MAX_SEGMENT_SCRATCH_BYTES", "ToolPathLength", "check_density", "interpolate",
           "interpolation_name", "tool_path_length"]

#: Largest scratch of one segment's samples [bytes]: the core samples density + 1 rows of
#: dof + 3 doubles (joints and TCP position) per segment.
MAX_SEGMENT_SCRATCH_BYTES = 2 * 1024 ** 3


def check_density(density: int, dof: int, field: str = "density") -> int:
    """``density`` (samples per segment) as an int, or :class:`pathopt.InputError` naming
    ``field`` when it is below 1 or its samples would need more than
    :data:`MAX_SEGMENT_SCRATCH_BYTES` of memory (refused before anything is allocated)."""
    density = int(density)
    if density < 1:
        raise InputError(f"must be at least 1, got {density}", field=field)
    need = (density + 1) * (dof + 3) * 8
    if need > MAX_SEGMENT_SCRATCH_BYTES:
        most = MAX_SEGMENT_SCRATCH_BYTES // ((dof + 3) * 8) - 1
        raise InputError(f"{density} samples per segment would need {need / 1024 ** 3:.0f} GB of scratch "
                         f"(at most {most} for a {dof}-joint robot)", field=field)
    return density


def _kind(kind: Union[str, Interpolation]) -> Interpolation:
    return kind if isinstance(kind, Interpolation) else parse_interpolation(str(kind))


def interpolation_name(kind: Union[str, Interpolation]) -> str:
    """The lower-case name ("linear", "cubic", ...) of an interpolation; Error if unknown."""
    return _kind(kind).name.lower()


def interpolate(targets_rad, kind: Union[str, Interpolation] = "cubic") -> JointSpline:
    """A :class:`pathopt.JointSpline` through the targets, target k at parameter u = k.

    ``targets_rad``: N x n joint angles IN RADIANS (an array or :class:`pathopt.Targets`), N >= 2.
    ``kind``: ``pathopt.interpolation_names()`` ("linear", "cubic" = natural cubic, "quintic" =
    the paper's natural quintic, "clamped") or an :class:`pathopt.Interpolation`.
    The spline evaluates to radians.
    """
    return JointSpline(_kind(kind), as_joint_array(targets_rad))


@dataclass(frozen=True)
class ToolPathLength:
    """TCP path length of a joint-space path through targets, and its limit check.

    Lengths in METRES, joint figures in DEGREES. ``segments[s]`` is target s -> s+1, sampled at
    ``density`` equal steps; ``straight_segments`` the straight-line distances between the
    target TCP positions, whose sum ``straight_line_bound`` is a lower bound on any path;
    ``ratio = total / straight_line_bound`` (inf when the bound is 0).
    """

    robot: str                              #: robot name
    interp: str                             #: interpolation name
    density: int                            #: samples per segment [-]
    segments: np.ndarray                    #: per segment [m]
    total: float                            #: sum of the segments [m]
    straight_segments: np.ndarray           #: per segment, straight line [m]
    straight_line_bound: float              #: sum of straight_segments [m]
    ratio: float                            #: total / straight_line_bound [-]
    joint_travel_deg: np.ndarray            #: per joint, sum of |dq| over the samples [deg]
    max_limit_violation_deg: float          #: largest joint-limit excess of the samples [deg]; 0 inside
    num_targets: int = field(default=0)     #: N
    #: Time-optimal cycle under the robot's axis limits [s] (MoveJ/linear stops at every target, a spline
    #: flies through them); None for a robot without axis speeds
    cycle_time_s: Any = None
    segment_times_s: Any = None             #: linear: per segment [s]; a spline: one piece, the whole path
    acceleration_assumed: bool = False      #: the accelerations are the assumed 5 x speed per second

    def to_dict(self) -> Dict[str, Any]:
        """JSON-ready dict (plain floats and lists; a ratio of inf becomes None)."""
        return {
            "robot": self.robot,
            "interp": self.interp,
            "density": self.density,
            "num_targets": self.num_targets,
            "segments": [float(x) for x in self.segments],
            "total": float(self.total),
            "straight_line_segments": [float(x) for x in self.straight_segments],
            "straight_line_bound": float(self.straight_line_bound),
            "ratio": float(self.ratio) if math.isfinite(self.ratio) else None,
            "joint_travel_deg": [float(x) for x in self.joint_travel_deg],
            "max_limit_violation_deg": float(self.max_limit_violation_deg),
            "cycle_time_s": self.cycle_time_s,
            "segment_cycle_times_s": self.segment_times_s,
            "acceleration_assumed": self.acceleration_assumed,
            "units": {"length": "m", "angle": "deg", "time": "s"},
        }


def tool_path_length(robot: Union[Robot, str, os.PathLike], targets_rad,
                     interp: Union[str, Interpolation] = "cubic", density: int = 320) -> ToolPathLength:
    """Interpolate the targets and measure the TCP path: :class:`ToolPathLength`.

    ``robot``: a :class:`pathopt.Robot`, a preset name or a YAML robot file (see
    :func:`pathopt.robot`). ``targets_rad``: N x n joint angles IN RADIANS. ``interp``: see
    :func:`interpolate`. ``density``: samples per segment (>= 1). Lengths come back in metres,
    joint travel and the largest joint-limit violation of the sampled path in degrees. The limit
    violation is reported, not raised (the paper's baselines leave the limits between targets);
    use :func:`pathopt.check_limits` for the targets themselves.
    """
    arm = _robot(robot)
    density = check_density(density, arm.dof)
    spline = interpolate(targets_rad, interp)
    length = path_length(arm, spline, density)
    bound = straight_line_bound(arm, spline.targets)
    total = float(length.total)
    ratio = total / bound.total if bound.total > 0 else math.inf
    cycle = segment_times = None
    if arm.max_velocity.size:
        from pathopt.timing import interpolation_pieces, time_path
        timing = time_path(interpolation_pieces(spline), axis_limits(arm))
        if timing is not None:  # None: e.g. targets far outside the limits (--allow-out-of-limits)
            cycle, segment_times = timing.cycle_time_s, [float(t) for t in timing.segment_times_s]
    return ToolPathLength(
        robot=arm.name,
        interp=interpolation_name(spline.kind),
        density=int(density),
        segments=np.asarray(length.segments),
        total=total,
        straight_segments=np.asarray(bound.segments),
        straight_line_bound=float(bound.total),
        ratio=ratio,
        joint_travel_deg=np.degrees(joint_travel(spline, int(density))),
        max_limit_violation_deg=math.degrees(max_limit_violation(arm, spline, int(density))),
        num_targets=spline.num_targets,
        cycle_time_s=cycle,
        segment_times_s=segment_times,
        acceleration_assumed=bool(arm.acceleration_assumed),
    )
