"""pathopt: shorter Cartesian tool paths for industrial arms.

Inside, everything is radians and metres (the C++ core, ``pathopt._core``). The documented
helpers of this package that read files or take user figures say when they take degrees.
"""
from pathopt._core import (
    BenchResult,
    DhConvention,
    DhJoint,
    Error,
    Interpolation,
    JointSpline,
    PathLength,
    Robot,
    bench_fk,
    interpolation_names,
    joint_travel,
    max_limit_violation,
    parse_dh_convention,
    parse_interpolation,
    path_length,
    polyline_length,
    straight_line_bound,
)

__all__ = [
    "BenchResult", "DhConvention", "DhJoint", "Error", "Interpolation", "JointSpline", "PathLength",
    "Robot", "bench_fk", "interpolation_names", "joint_travel", "max_limit_violation",
    "parse_dh_convention", "parse_interpolation", "path_length", "polyline_length",
    "straight_line_bound",
]
