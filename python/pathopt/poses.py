"""Poses and configuration data as the robot makers write them.

Inside pathopt a pose is a 4 x 4 homogeneous matrix (translation in metres) of the TCP in the robot's
base frame, and joint positions are radians. This module converts the makers' written forms at the
file boundary (millimetres and degrees where the maker writes them) and selects, among the inverse
kinematics solutions of a pose (``pathopt.ik_all``), the one a program's configuration data names.

Orientation conventions (each function says its units):

- ABB RAPID: quaternion ``[q1, q2, q3, q4]`` with q1 = w (scalar first); pose ``[[x, y, z], [q1..q4]]`` mm.
- KUKA KRL: ``A, B, C`` degrees, rotations about Z, then the new Y, then the new X (R = Rz(A) Ry(B) Rx(C)).
- FANUC: ``W, P, R`` degrees, rotations about the fixed X, Y, Z (R = Rz(R) Ry(P) Rx(W)).
- Universal Robots: ``p[x, y, z, rx, ry, rz]``, metres and a rotation vector (axis times angle, rad).

Configuration data (``rapid_confdata``, ``kuka_status_turn``, ``fanuc_config``) needs the arm's
geometry (front/back of axis 1, elbow up/down), so these take the ``pathopt.Robot`` (``robot=``, or the
one a solution of ``pathopt.ik_all`` remembers); they apply to
ortho-parallel arms with a spherical wrist (``pathopt.ik_solver(robot) == "opw"``). A ``select_*``
that finds no solution with the requested configuration raises ``ValueError`` naming the
configurations the pose does have (the program readers turn it into ``FILE:LINE: ...``). The selectors
take the robot as ``robot=``, or read it from the solutions of ``pathopt.ik_all`` (each remembers it).
"""
from __future__ import annotations

import math
import re
from typing import List, Optional, Sequence, Tuple

import numpy as np

from pathopt._core import IkSolver, Robot

__all__ = [
    "quat_to_matrix", "matrix_to_quat", "pose_matrix", "rotvec_to_matrix", "matrix_to_rotvec",
    "rapid_pose_to_matrix", "matrix_to_rapid_pose", "kuka_abc_to_matrix", "matrix_to_kuka_abc",
    "fanuc_wpr_to_matrix", "matrix_to_fanuc_wpr", "ur_pose_to_matrix", "matrix_to_ur_pose",
    "rapid_confdata", "select_rapid", "kuka_status_turn", "select_kuka", "fanuc_config", "parse_fanuc_config",
    "select_fanuc", "select_nearest",
]


# --- rotations -----------------------------------------------------------------------------------

def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def quat_to_matrix(q: Sequence[float]) -> np.ndarray:
    """3 x 3 rotation of the quaternion (w, x, y, z) (normalised first; ValueError for a zero or
    non-finite quaternion)."""
    w, x, y, z = (float(v) for v in q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not math.isfinite(n) or n < 1e-12:
        raise ValueError(f"quaternion {list(q)} has no direction (norm {n:g})")
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(R: np.ndarray) -> Tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of a rotation (3 x 3, or the rotation of a 4 x 4), w >= 0."""
    R = np.asarray(R, dtype=float)[:3, :3]
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def pose_matrix(xyz_m: Sequence[float], R: np.ndarray) -> np.ndarray:
    """4 x 4 pose from a translation [m] and a 3 x 3 rotation."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(xyz_m, dtype=float)
    return T


def rotvec_to_matrix(v: Sequence[float]) -> np.ndarray:
    """3 x 3 rotation of a rotation vector (axis times angle [rad])."""
    v = np.asarray(v, dtype=float)
    angle = float(np.linalg.norm(v))
    if angle < 1e-300:
        return np.eye(3)
    k = v / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


def matrix_to_rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle [rad], angle in [0, pi]) of a rotation."""
    w, x, y, z = matrix_to_quat(R)
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-300:
        return np.zeros(3)
    angle = 2.0 * math.atan2(s, w)
    return np.array([x, y, z]) * (angle / s)


def _euler_zyx(R: np.ndarray) -> Tuple[float, float, float]:
    """(a, b, c) [rad] with R = Rz(a) Ry(b) Rx(c); b in [-pi/2, pi/2]; at b = +-pi/2, c = 0."""
    R = np.asarray(R, dtype=float)
    b = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:  # gimbal lock: a and c turn about the same axis
        return math.atan2(-R[0, 1], R[1, 1]), b, 0.0
    return math.atan2(R[1, 0], R[0, 0]), b, math.atan2(R[2, 1], R[2, 2])


# --- the makers' written poses -------------------------------------------------------------------

def rapid_pose_to_matrix(trans_mm: Sequence[float], rot: Sequence[float]) -> np.ndarray:
    """RAPID ``[[x, y, z], [q1, q2, q3, q4]]`` (mm, quaternion with q1 = w) -> 4 x 4 [m]."""
    return pose_matrix(np.asarray(trans_mm, dtype=float) / 1000.0, quat_to_matrix(rot))


def matrix_to_rapid_pose(T: np.ndarray) -> Tuple[List[float], List[float]]:
    """4 x 4 [m] -> ([x, y, z] mm, [q1, q2, q3, q4]) with q1 = w >= 0."""
    T = np.asarray(T, dtype=float)
    return [float(v) * 1000.0 for v in T[:3, 3]], list(matrix_to_quat(T))


def _zyx_to_matrix(x: float, y: float, z: float, rz: float, ry: float, rx: float) -> np.ndarray:
    # (mm, degrees) rotated about Z, then the new Y, then the new X (= about the fixed X, Y, Z) -> 4 x 4 [m]
    R = _rz(math.radians(rz)) @ _ry(math.radians(ry)) @ _rx(math.radians(rx))
    return pose_matrix(np.array([x, y, z], dtype=float) / 1000.0, R)


def _matrix_to_zyx(T: np.ndarray) -> Tuple[float, float, float, float, float, float]:
    # 4 x 4 [m] -> (x, y, z mm, rz, ry, rx degrees) of _zyx_to_matrix, ry in [-90, 90]
    T = np.asarray(T, dtype=float)
    rz, ry, rx = _euler_zyx(T[:3, :3])
    x, y, z = (float(v) * 1000.0 for v in T[:3, 3])
    return x, y, z, math.degrees(rz), math.degrees(ry), math.degrees(rx)


def kuka_abc_to_matrix(x: float, y: float, z: float, a: float, b: float, c: float) -> np.ndarray:
    """KUKA ``{X, Y, Z, A, B, C}`` (mm, degrees: about Z, then the new Y, then the new X) -> 4 x 4 [m]."""
    return _zyx_to_matrix(x, y, z, a, b, c)


def matrix_to_kuka_abc(T: np.ndarray) -> Tuple[float, float, float, float, float, float]:
    """4 x 4 [m] -> (X, Y, Z mm, A, B, C degrees), B in [-90, 90]."""
    return _matrix_to_zyx(T)


def fanuc_wpr_to_matrix(x: float, y: float, z: float, w: float, p: float, r: float) -> np.ndarray:
    """FANUC ``X, Y, Z, W, P, R`` (mm, degrees about the fixed X, then Y, then Z) -> 4 x 4 [m]."""
    return _zyx_to_matrix(x, y, z, r, p, w)


def matrix_to_fanuc_wpr(T: np.ndarray) -> Tuple[float, float, float, float, float, float]:
    """4 x 4 [m] -> (X, Y, Z mm, W, P, R degrees), P in [-90, 90]."""
    x, y, z, r, p, w = _matrix_to_zyx(T)
    return x, y, z, w, p, r


def ur_pose_to_matrix(pose: Sequence[float]) -> np.ndarray:
    """URScript ``p[x, y, z, rx, ry, rz]`` (m, rotation vector [rad]) -> 4 x 4 [m]."""
    pose = [float(v) for v in pose]
    if len(pose) != 6:
        raise ValueError(f"a UR pose has 6 numbers, {len(pose)} given")
    return pose_matrix(pose[:3], rotvec_to_matrix(pose[3:]))


def matrix_to_ur_pose(T: np.ndarray) -> List[float]:
    """4 x 4 [m] -> [x, y, z, rx, ry, rz] (m, rotation vector with angle in [0, pi] [rad])."""
    T = np.asarray(T, dtype=float)
    return [float(v) for v in T[:3, 3]] + [float(v) for v in matrix_to_rotvec(T[:3, :3])]


# --- configuration data --------------------------------------------------------------------------

def _solver(robot) -> IkSolver:
    if isinstance(robot, IkSolver):
        return robot
    if not isinstance(robot, Robot):
        raise TypeError(f"configuration data needs the pathopt.Robot (got {type(robot).__name__})")
    from pathopt.ik import solver_for
    return solver_for(robot)


def _robot_of(solutions, robot):
    """The robot given, else the one the solutions of pathopt.ik_all remember."""
    if robot is not None:
        return robot
    for s in solutions:
        r = getattr(s, "robot", None)
        if r is not None:
            return r
    if len(solutions) == 0:
        return None
    raise TypeError("selecting by configuration data needs the robot: pass robot=, or solutions from pathopt.ik_all")


def _solutions_solver(solutions, robot):
    """(the solutions as a list, the IK solver of ``robot`` or of the robot they remember; None without)."""
    solutions = list(solutions)
    robot = _robot_of(solutions, robot)
    return solutions, (_solver(robot) if robot is not None else None)


def _quadrant(angle_rad: float) -> int:
    # floor(angle / 90 deg), with angles within 1e-9 deg of a quadrant boundary put on the boundary
    x = math.degrees(angle_rad) / 90.0
    r = round(x)
    return int(r) if abs(x - r) < 1e-11 else int(math.floor(x))


def rapid_confdata(q: Sequence[float], robot: Optional[Robot] = None) -> Tuple[int, int, int, int]:
    """ABB ``confdata`` ``(cf1, cf4, cf6, cfx)`` of a joint position q [rad].

    cf1, cf4, cf6: the quadrants of axes 1, 4, 6, ``floor(angle / 90 deg)`` (-1 for -90..0 deg).
    cfx (0..7), as in the RAPID reference's confdata table for the serial six-axis arms:
    bit 2 (4) the wrist centre is behind axis 1, bit 1 (2) the wrist centre is behind the lower arm,
    bit 0 (1) axis 5 is negative — cfx 0 = in front of axis 1, in front of the lower arm, axis 5
    positive; 1 = the same with axis 5 negative; 2, 3 = behind the lower arm; 4..7 = behind axis 1.
    Sources: cf1/cf4/cf6 as quadrants: ABB RAPID Reference Manual, data type confdata (yumpu.com,
    "Basic Characteristics RAPID", p. 165); ABB.Robotics.RobotStudio.Stations.ConfigurationData
    (developercenter.robotstudio.com) defers cfx to the RAPID reference. The cfx bit order above is the
    confdata table of ABB's "Technical reference manual - RAPID Instructions, Functions and Data
    types" (cfx 0..7: wrist centre relative to axis 1, wrist centre relative to the lower arm, axis 5
    angle); that table itself was not in the searchable corpus: confirm against the manual.
    """
    front, elbow_up = _solver(_robot_of([q], robot)).arm_configuration(np.asarray(q, dtype=float))
    q = np.asarray(q, dtype=float)
    cfx = (0 if front else 4) + (0 if elbow_up else 2) + (1 if q[4] < 0 else 0)
    return _quadrant(q[0]), _quadrant(q[3]), _quadrant(q[5]), cfx


def kuka_status_turn(q: Sequence[float], robot: Optional[Robot] = None) -> Tuple[int, int]:
    """KUKA ``(S, T)`` of a joint position q [rad] (the robot with KUKA's joint signs).

    T: bit i set when axis A(i+1) < 0 deg (i = 0..5).
    S (KSS "Status"): bit 0 set in the overhead area (the wrist root point, where A4, A5, A6 meet, has a
    negative x in the A1 coordinate system, which turns with A1: behind axis 1 -- KSS expert
    programming manual as quoted in robot-forum.com thread 7173 "x-value of wrist root point"); bit 1 set when A3 >= phi (the arm's
    elbow-up side; phi is the A3 angle at which the wrist point crosses the line through A2 and A3,
    which depends on the A3-A4 offset); bit 2 set when A5 <= 0 deg.
    """
    front, elbow_up = _solver(_robot_of([q], robot)).arm_configuration(np.asarray(q, dtype=float))
    q = np.asarray(q, dtype=float)
    s = (0 if front else 1) + (2 if elbow_up else 0) + (4 if q[4] <= 0 else 0)
    t = sum(1 << i for i in range(min(6, len(q))) if q[i] < 0)
    return s, t


def _turn(angle_rad: float) -> int:
    # FANUC turn number: 0 for (-180, 180] deg, 1 for (180, 540], -1 for (-540, -180], ...
    return int(math.ceil((math.degrees(angle_rad) - 180.0) / 360.0 - 1e-12))


def fanuc_config(q: Sequence[float], robot: Optional[Robot] = None) -> str:
    """FANUC ``CONFIG`` string ``'N U T, t1, t4, t6'`` of a joint position q [rad] (FANUC's joint signs).

    N / F: no flip / flip of the wrist — F when J5 > 0 (with FANUC's sign of J5, positive J5 tilts the
    faceplate up from the forearm; the common tool-down pose has J5 = -90 and is N). No FANUC manual
    was at hand for this sign: confirm on the controller (a robot whose J5 counts the other way
    reads F for N);
    U / D: elbow up / down (the wrist centre's side of the lower arm, as for ABB and KUKA);
    T / B: the wrist centre in front of / behind axis 1. t1, t4, t6: turn numbers of J1, J4, J6
    (0 for -180..180 deg, 1 for 180..540, -1 for -540..-180).
    """
    front, elbow_up = _solver(_robot_of([q], robot)).arm_configuration(np.asarray(q, dtype=float))
    q = np.asarray(q, dtype=float)
    return "{} {} {}, {}, {}, {}".format("F" if q[4] > 0 else "N", "U" if elbow_up else "D",
                                         "T" if front else "B", _turn(q[0]), _turn(q[3]), _turn(q[5]))


_FANUC_CONFIG = re.compile(r"^\s*([NF])\s*([UD])\s*([TB])\s*(?:,\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*)?$", re.I)


def parse_fanuc_config(text: str) -> Tuple[str, int, int, int]:
    """``'N U T, 0, 0, 0'`` -> ("NUT", 0, 0, 0); turn numbers default to 0. ValueError otherwise."""
    m = _FANUC_CONFIG.match(text.strip().strip("'\""))
    if not m:
        raise ValueError(f"FANUC configuration {text!r} is not of the form 'N U T, 0, 0, 0' "
                         "(N/F, U/D, T/B, then the turn numbers of J1, J4, J6)")
    flags = (m.group(1) + m.group(2) + m.group(3)).upper()
    turns = tuple(int(g) if g is not None else 0 for g in m.group(4, 5, 6))
    return (flags,) + turns


def select_nearest(solutions: Sequence[np.ndarray], q_ref: Sequence[float]) -> np.ndarray:
    """The solution nearest q_ref [rad] (least sum of squared joint differences): UR's ``qnear``, or
    the previous joint position. ValueError when there is none."""
    sols = list(solutions)
    if not sols:
        raise ValueError("the pose has no inverse kinematics solution within the joint limits")
    ref = np.asarray(q_ref, dtype=float)
    return sols[int(np.argmin([float(np.sum((np.asarray(s, dtype=float) - ref) ** 2)) for s in sols]))]


def _select(solutions, key, wanted, describe, near) -> np.ndarray:
    sols = list(solutions)
    if not sols:
        raise ValueError("the pose has no inverse kinematics solution within the joint limits")
    keys = [key(np.asarray(s, dtype=float)) for s in sols]
    hits = [s for s, k in zip(sols, keys) if k == wanted]
    if not hits:
        have = []
        for k in keys:
            if k not in have:
                have.append(k)
        raise ValueError(f"the pose has no solution with configuration {describe(wanted)}; it has "
                         + ", ".join(describe(k) for k in have))
    return hits[0] if near is None else select_nearest(hits, near)


def select_rapid(solutions: Sequence[np.ndarray], conf: Sequence[int], robot: Optional[Robot] = None,
                 near: Optional[Sequence[float]] = None) -> np.ndarray:
    """The solution whose ``rapid_confdata`` is ``conf`` = (cf1, cf4, cf6, cfx); among several the
    first (or the one nearest ``near`` [rad]). ValueError naming the pose's configurations otherwise.
    ``robot``: the robot, by default the one ``pathopt.ik_all``'s solutions remember."""
    solutions, solver = _solutions_solver(solutions, robot)
    wanted = tuple(int(v) for v in conf)
    if len(wanted) != 4:
        raise ValueError(f"confdata has 4 numbers [cf1, cf4, cf6, cfx], {len(wanted)} given")
    return _select(solutions, lambda s: rapid_confdata(s, solver), wanted,
                   lambda k: "[{}, {}, {}, {}]".format(*k), near)


def select_kuka(solutions: Sequence[np.ndarray], s: int, t: int, robot: Optional[Robot] = None,
                near: Optional[Sequence[float]] = None) -> np.ndarray:
    """The solution whose ``kuka_status_turn`` is (S, T) (S bits 0-2 compared, T bits 0-5); among
    several the first (or the one nearest ``near`` [rad]). ValueError naming the pose's S and T otherwise."""
    solutions, solver = _solutions_solver(solutions, robot)
    wanted = (int(s) & 7, int(t) & 63)
    return _select(solutions, lambda q: kuka_status_turn(q, solver), wanted,
                   lambda k: "S {} T {}".format(*k), near)


def select_fanuc(solutions: Sequence[np.ndarray], config: str, robot: Optional[Robot] = None,
                 near: Optional[Sequence[float]] = None) -> np.ndarray:
    """The solution whose ``fanuc_config`` is ``config`` ('N U T, 0, 0, 0'); among several the first
    (or the one nearest ``near`` [rad]). ValueError naming the pose's configurations otherwise."""
    solutions, solver = _solutions_solver(solutions, robot)
    wanted = parse_fanuc_config(config)

    def describe(k):
        return "'{} {} {}, {}, {}, {}'".format(k[0][0], k[0][1], k[0][2], *k[1:])
    return _select(solutions, lambda q: parse_fanuc_config(fanuc_config(q, solver)), wanted, describe, near)
