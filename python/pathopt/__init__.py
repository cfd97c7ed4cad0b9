"""pathopt: shorter Cartesian tool paths for industrial arms.

Inside, everything is radians and metres (the C++ core, ``pathopt._core``). The documented
helpers of this package that read files or take user figures say when they take degrees.
"""
from pathopt._core import (
    __version__,
    ASSUMED_ACCELERATION_PER_SPEED,
    MOVEJ_TIME_TOLERANCE,
    AxisLimits,
    BenchResult,
    DhConvention,
    DhJoint,
    Error,
    Interpolation,
    JointSpline,
    PathLength,
    Robot,
    axis_limits,
    bench_fk,
    interpolation_names,
    joint_travel,
    max_limit_violation,
    movej_times,
    parse_dh_convention,
    parse_interpolation,
    path_length,
    polyline_length,
    straight_line_bound,
)
from pathopt._data import paper_tables
from pathopt.ik import IkSolution, IkSolver, ik_all, ik_near, ik_solver
from pathopt._io import InputError, atomic_write
from pathopt.program import read_program
from pathopt.robot_file import JointSpec, RobotFile, Units, load_robot, parse_robot_yaml, robot
from pathopt.targets import Targets, check_limits, default_targets, parse_targets, read_targets
from pathopt.tool_path import ToolPathLength, interpolate, interpolation_name, tool_path_length
from pathopt.optimize import OptimizationRun, optimize_path
from pathopt.usecases import optimize_program
from pathopt.view import view  # the module stays importable as `from pathopt.view import ...`

__all__ = [
    "__version__",
    "ASSUMED_ACCELERATION_PER_SPEED", "MOVEJ_TIME_TOLERANCE", "AxisLimits", "axis_limits", "movej_times",
    "BenchResult", "DhConvention", "DhJoint", "Error", "Interpolation", "JointSpline", "PathLength",
    "Robot", "bench_fk", "interpolation_names", "joint_travel", "max_limit_violation",
    "parse_dh_convention", "parse_interpolation", "path_length", "polyline_length",
    "straight_line_bound", "IkSolution", "IkSolver", "ik_all", "ik_near", "ik_solver",
    # Python layer: files (degrees at the boundary), documented helpers
    "InputError", "JointSpec", "RobotFile", "Targets", "ToolPathLength", "Units", "atomic_write",
    "check_limits", "default_targets", "interpolate", "interpolation_name", "load_robot", "OptimizationRun",
    "optimize_path", "optimize_program",
    "paper_tables", "parse_robot_yaml", "parse_targets", "read_program", "read_targets", "robot", "tool_path_length", "view",
]
