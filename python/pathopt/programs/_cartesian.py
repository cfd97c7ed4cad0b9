"""What the KRL, FANUC and URScript readers share: the program text as lines with character offsets,
the makers' rotation conventions, and the joint values of a Cartesian target (inverse kinematics
in the program's own configuration, a located error otherwise).

Units: metres and radians inside; the readers convert the maker's mm/deg at the file boundary.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable, List, NamedTuple, Optional, Sequence

import numpy as np

from pathopt._io import InputError
from pathopt.programs.model import matrix_pose, robot_with_tool
from pathopt.programs.text import fmt


class Line(NamedTuple):
    """One line of a text: ``number`` (1-based), ``start``/``end`` character offsets (``end`` after
    the line's newline, if any) and ``content`` (without the line ending)."""
    number: int
    start: int
    end: int
    content: str


def lines_of(text: str) -> List[Line]:
    """Every line of ``text`` with its offsets (``\\n`` and ``\\r\\n`` endings; the text is not changed)."""
    out, pos, n = [], 0, 0
    size = len(text)
    while pos < size:
        n += 1
        nl = text.find("\n", pos)
        end = size if nl < 0 else nl + 1
        content = text[pos:end].rstrip("\n")
        if content.endswith("\r"):
            content = content[:-1]
        out.append(Line(n, pos, end, content))
        pos = end
    return out


# -- the makers' pose forms (pathopt.poses) ------------------------------------------------------

def kuka_matrix(x_mm: float, y_mm: float, z_mm: float, a_deg: float, b_deg: float, c_deg: float) -> np.ndarray:
    """The 4x4 transform [m] of a KUKA frame {X, Y, Z [mm], A, B, C [deg]} (about Z, the new Y, the new X)."""
    from pathopt.poses import kuka_abc_to_matrix
    return np.asarray(kuka_abc_to_matrix(x_mm, y_mm, z_mm, a_deg, b_deg, c_deg), dtype=float)


def fanuc_matrix(x_mm: float, y_mm: float, z_mm: float, w_deg: float, p_deg: float, r_deg: float) -> np.ndarray:
    """The 4x4 transform [m] of a FANUC position X, Y, Z [mm], W, P, R [deg] (about the fixed X, Y, Z)."""
    from pathopt.poses import fanuc_wpr_to_matrix
    return np.asarray(fanuc_wpr_to_matrix(x_mm, y_mm, z_mm, w_deg, p_deg, r_deg), dtype=float)


def ur_matrix(pose: Sequence[float]) -> np.ndarray:
    """The 4x4 transform of a URScript pose p[x, y, z (m), rx, ry, rz (rotation vector, rad)]."""
    from pathopt.poses import ur_pose_to_matrix
    return np.asarray(ur_pose_to_matrix(list(pose)), dtype=float)


def inverse(t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


# -- inverse kinematics of a program's Cartesian target ------------------------------------------

def ik_robot(robot, tool):
    """The robot whose TCP is the program's tool (:class:`pathopt.programs.ToolFrame`; None: the
    flange), the robot every length of the program is measured with."""
    return robot_with_tool(robot, tool)


def solve(robot, target: np.ndarray, select: Optional[Callable[[list], np.ndarray]], *, seed: Optional[np.ndarray],
          path: str, line: Optional[int], field: str, what: str) -> np.ndarray:
    """The joint values [rad] of the Cartesian ``target`` (4x4, TCP in the robot's base frame, metres)
    on ``robot`` (its tool the program's): every closed-form branch (``pathopt.ik_all``) filtered by
    ``select`` (the program's configuration data; a ValueError names what the pose has instead; None:
    the solution nearest ``seed``, the controller keeping the configuration), or
    KDL's numeric solver from ``seed`` for a chain without a closed form. Raises
    :class:`pathopt.InputError` ``FILE:LINE: field: message`` (``what`` names the target)."""
    import pathopt
    if robot is None:
        raise InputError(f"{what} is a Cartesian target: its joint values need the robot's inverse kinematics "
                         f"(give the robot: robot= in Python, --robot on the command line)",
                         path=path, line=line, field=field)
    try:
        solver = pathopt.ik_solver(robot)
    except AttributeError:  # pragma: no cover - the IK bindings are part of the package
        raise InputError("this pathopt has no inverse kinematics (pathopt.ik_all)", path=path, line=line,
                         field=field) from None
    if solver == "numeric":
        start = np.zeros(robot.dof) if seed is None else np.asarray(seed, dtype=float)
        try:
            return np.asarray(pathopt.ik_near(robot, target, start), dtype=float)
        except pathopt.Error as e:
            raise InputError(f"{what}: unreachable pose ({e})", path=path, line=line, field=field) from None
    solutions = list(pathopt.ik_all(robot, target))
    if not solutions:
        near = ""
        try:
            q = pathopt.ik_near(robot, target, np.zeros(robot.dof) if seed is None else np.asarray(seed, float))
            near = f"; KDL's numeric solver ends at {np.round(np.degrees(q), 3).tolist()} deg"
        except pathopt.Error as e:
            near = f" ({e})"
        xyz = ", ".join(f"{1000.0 * v:.3f}" for v in target[:3, 3])
        raise InputError(f"{what}: unreachable pose (TCP at [{xyz}] mm in the robot's base frame): no inverse "
                         f"kinematics solution within the joint limits{near}", path=path, line=line,
                         field=field) from None
    try:
        return np.asarray(select(solutions) if select is not None else nearest(solutions, seed), dtype=float)
    except ValueError as e:
        raise InputError(f"{what}: {e}", path=path, line=line, field=field) from None


def with_poses(moves: Sequence, robot, tool) -> list:
    """The moves (:class:`pathopt.programs.Move`) with ``pose`` set where the reader left it None: the
    TCP of their joint values on ``robot`` with the program's ``tool`` (forward kinematics). The moves
    as they are without a robot."""
    if robot is None or not hasattr(robot, "tcp_frame"):
        return list(moves)
    r = ik_robot(robot, tool)
    return [m if m.pose is not None else replace(m, pose=pose7(np.asarray(r.tcp_frame(np.radians(m.q_deg)))))
            for m in moves]


def nearest(solutions: Sequence[np.ndarray], q_ref: Sequence[float]) -> np.ndarray:
    """The solution nearest ``q_ref`` [rad] (the controller's choice for a move that keeps the
    configuration, and UR's ``qnear``)."""
    from pathopt.poses import select_nearest
    return np.asarray(select_nearest(solutions, np.asarray(q_ref, dtype=float)), dtype=float)


def pose7(t: np.ndarray) -> tuple:
    """(x, y, z [m], qw, qx, qy, qz) of a 4x4 transform (:attr:`pathopt.programs.Move.pose`)."""
    return matrix_pose(t)



def num(v: float, decimals: int = 6) -> str:
    """A number as a controller's editor writes it: at most ``decimals`` decimals, trailing zeros
    dropped but one (``12.5``, ``-90.0``, ``0.123457``), never ``-0``."""
    s = fmt(float(v), decimals)
    if "." in s:
        s = s.rstrip("0")
        if s.endswith("."):
            s += "0"
    return "0.0" if s in ("-0.0", "-0") else s


def frames_option(value, option: str, path: str, to_matrix, angles: str):
    """A frame option given in Python or on the command line: 6 numbers (every frame number the program
    uses) or {n: 6 numbers}, X, Y, Z [mm] and the maker's three ``angles`` [deg] -> callable n -> 4x4 (the
    maker's ``to_matrix``) or None. A malformed frame is an InputError naming ``option`` (``option[n]``)."""
    if value is None:
        return lambda n: None

    def frame(values, label):
        try:
            v = [float(x) for x in values]
        except (TypeError, ValueError):
            v = []
        if len(v) != 6 or not all(math.isfinite(x) for x in v):
            raise InputError(f"expected X, Y, Z [mm], {angles} [deg] (6 numbers), got {values!r}", path=path,
                             field=label)
        return to_matrix(*v)
    if isinstance(value, dict):
        table = {int(k): frame(v, f"{option}[{k}]") for k, v in value.items()}
        return lambda n: table.get(n)
    one = frame(value, option)
    return lambda n: one
