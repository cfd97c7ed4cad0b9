"""The Cartesian moves of a program as part of its path: their TCP length, joint path and time.

A segment k (``moves[k]`` -> ``moves[k+1]``) whose end move is ``linear`` (MoveL, LIN, L, movel)
or ``circular`` (MoveC, CIRC, C, movec) is not reshaped: the controller moves the TCP on a straight
line or a circle arc. Its length is that line's or arc's; its joint path is the inverse kinematics
along it at a fine step (:data:`STEP_M`, :data:`STEP_DEG`), each step seeded from the one before
(the controller keeps the configuration); a step that leaves the joint range, passes a wrist
singularity (|q5| below :data:`WRIST_SINGULAR_DEG`) or needs a joint to jump is reported with the
move's line. Everything in metres and radians, the robot's TCP the program's resolved tool.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from pathopt.programs.model import matrix_quat, quat_matrix

__all__ = ["SegmentMotion", "program_motion", "cartesian_time", "tcp_speed_mps", "STEP_M", "STEP_DEG",
           "WRIST_SINGULAR_DEG"]

#: Largest TCP step of the sampled line [m].
STEP_M = 0.002
#: Largest orientation step of the sampled line [deg].
STEP_DEG = 1.0
#: |q5| below this is a wrist singularity on a spherical-wrist arm [deg].
WRIST_SINGULAR_DEG = 1.0
#: A joint moving more than this in one step is a configuration jump (the line is not followed) [deg].
JUMP_DEG = 15.0


@dataclass(frozen=True)
class SegmentMotion:
    """The program's own motion of one segment: ``kind`` (the end move's), ``length_m`` (the TCP
    line's or arc's), ``q`` the sampled joint path (rad, first and last row the targets), ``problems``
    (one phrase each, with the line), ``move_line`` of the end move, ``instruction``."""
    segment: int
    kind: str
    length_m: float
    q: np.ndarray = field(repr=False)
    problems: Tuple[str, ...] = ()
    move_line: int = 0
    instruction: str = ""
    f: Optional[np.ndarray] = field(default=None, repr=False)  #: the fraction of the line at each row of q [-]

    def at(self, fractions) -> np.ndarray:
        """The joint path at ``fractions`` of the line (0: the start target, 1: the end target) [rad]:
        the sampled IK path interpolated (steps of at most :data:`STEP_M` / :data:`STEP_DEG`)."""
        fr = np.clip(np.asarray(fractions, dtype=float), 0.0, 1.0)
        f = self.f if self.f is not None else np.linspace(0.0, 1.0, len(self.q))
        return np.column_stack([np.interp(fr, f, self.q[:, j]) for j in range(self.q.shape[1])])


def _slerp_rot(r0: np.ndarray, r1: np.ndarray, f: float) -> np.ndarray:
    q0, q1 = np.array(matrix_quat(r0)), np.array(matrix_quat(r1))
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9999995:
        q = q0 + f * (q1 - q0)
    else:
        th = math.acos(min(1.0, d))
        q = (math.sin((1 - f) * th) * q0 + math.sin(f * th) * q1) / math.sin(th)
    return quat_matrix(q)


def _angle(r0: np.ndarray, r1: np.ndarray) -> float:
    c = (np.trace(r0.T @ r1) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def _circle(p0, pv, p1):
    """Centre, radius, normal and the arc angle from p0 through pv to p1 (None when collinear)."""
    a, b = pv - p0, p1 - p0
    n = np.cross(a, b)
    nn = float(np.dot(n, n))
    if nn < 1e-18:
        return None
    c = p0 + (np.dot(a, a) * np.cross(b, n) + np.dot(b, b) * np.cross(n, a)) / (2.0 * nn)
    r = float(np.linalg.norm(p0 - c))
    n = n / math.sqrt(nn)
    u = (p0 - c) / r
    w = np.cross(n, u)

    def ang(p):
        v = p - c
        return math.atan2(float(np.dot(v, w)), float(np.dot(v, u))) % (2 * math.pi)
    return c, r, u, w, ang(p1), ang(pv)


def program_motion(program, robot) -> Dict[int, SegmentMotion]:
    """Per Cartesian segment k of ``program`` (end move linear or circular): its
    :class:`SegmentMotion` on ``robot`` (the program's TCP already applied:
    :func:`pathopt.programs.robot_with_tool`)."""
    import pathopt
    out: Dict[int, SegmentMotion] = {}
    q_all = np.asarray(program.targets.q, dtype=float)
    lo, hi = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
    for k in range(len(program.moves) - 1):
        m = program.moves[k + 1]
        if m.kind not in ("linear", "circular"):
            continue
        qa, qb = q_all[k], q_all[k + 1]
        Ta, Tb = np.asarray(robot.tcp_frame(qa)), np.asarray(robot.tcp_frame(qb))
        pa, pb = Ta[:3, 3], Tb[:3, 3]
        arc = None
        if m.kind == "circular" and m.via_q_deg is not None:
            Tv = np.asarray(robot.tcp_frame(np.radians(m.via_q_deg)))
            arc = _circle(pa, Tv[:3, 3], pb)
        if arc is not None:
            c, r, u, w, end, _ = arc
            length = r * end
        else:
            length = float(np.linalg.norm(pb - pa))
        turn = _angle(Ta[:3, :3], Tb[:3, :3])
        steps = max(2, int(math.ceil(length / STEP_M)), int(math.ceil(math.degrees(turn) / STEP_DEG)))
        qs = [qa]
        fs = [0.0]
        problems: List[str] = []
        where = f"{m.instruction or m.kind} at line {m.move_line}"
        seed = qa
        for i in range(1, steps):
            f = i / steps
            T = np.eye(4)
            T[:3, :3] = _slerp_rot(Ta[:3, :3], Tb[:3, :3], f)
            if arc is not None:
                c, r, u, w, end, _ = arc
                a = f * end
                T[:3, 3] = c + r * (math.cos(a) * u + math.sin(a) * w)
            else:
                T[:3, 3] = pa + f * (pb - pa)
            try:
                q = np.asarray(pathopt.ik_near(robot, T, seed), dtype=float)
            except Exception as e:  # pathopt.Error: out of reach or out of the joint range
                problems.append(f"{where} leaves the reachable joint range {100 * f:.0f} % along its line ({e})")
                break
            if np.any(q < lo - 1e-9) or np.any(q > hi + 1e-9):
                j = int(np.argmax(np.maximum(lo - q, q - hi)))
                problems.append(f"{where} leaves the joint range of axis {j + 1} ({math.degrees(q[j]):.1f} deg) "
                                f"{100 * f:.0f} % along its line")
                break
            jump = np.degrees(np.abs(q - seed))
            if float(jump.max()) > JUMP_DEG:
                problems.append(f"{where}: axis {int(np.argmax(jump)) + 1} jumps {float(jump.max()):.1f} deg "
                                f"{100 * f:.0f} % along its line (a configuration change the linear move cannot make)")
                break
            qs.append(q)
            fs.append(f)
            seed = q
        qs.append(qb)
        fs.append(1.0)
        q5 = np.degrees(np.abs(np.array(qs)[:, 4])) if robot.dof >= 6 else np.array([])
        if q5.size and float(q5.min()) < WRIST_SINGULAR_DEG and not any("wrist" in p for p in problems):
            problems.append(f"{where} passes a wrist singularity (|q5| {float(q5.min()):.2f} deg, below "
                            f"{WRIST_SINGULAR_DEG:g} deg)")
        out[k] = SegmentMotion(k, m.kind, float(length), np.array(qs), tuple(problems), m.move_line, m.instruction,
                               np.array(fs))
    return out


def tcp_speed_mps(speed: Optional[str]) -> Optional[float]:
    """The programmed TCP speed of a Cartesian move [m/s] from its speed as written, when it says
    one: RAPID ``v500`` / ``\\V:=`` (mm/s), FANUC ``500mm/sec`` / ``30cm/min``, URScript ``v=0.25`` (m/s),
    KRL ``VEL 0.5`` of an LDAT (m/s). None otherwise."""
    if not speed:
        return None
    s = speed.strip()
    for form, per_mps in _TCP_SPEED_FORMS:
        m = form.search(s)
        if m:
            return float(m.group(1)) / per_mps
    return None


#: The speeds as written that name a TCP speed, first match first: (pattern, units per m/s).
_TCP_SPEED_FORMS = tuple((re.compile(p, re.IGNORECASE), per_mps) for p, per_mps in (
    (r"\\V:=\s*([0-9.]+)", 1000.0),                 # RAPID \V:= anywhere in the speed [mm/s]
    (r"\Av(\d+(?:\.\d+)?)(\\.*)?\Z", 1000.0),         # RAPID speeddata v500 [mm/s]
    (r"\A(\d+(?:\.\d+)?)\s*mm/sec\Z", 1000.0),        # FANUC
    (r"\A(\d+(?:\.\d+)?)\s*cm/min\Z", 6000.0),        # FANUC
    (r"\Av\s*=\s*(\d+(?:\.\d+)?)\Z", 1.0),            # URScript v= [m/s]
    (r"\A(\d+(?:\.\d+)?)\s*m/s\Z", 1.0),              # KRL: the reader writes a CP speed as "0.5 m/s"
))


def cartesian_time(motion: SegmentMotion, speed: Optional[str], max_velocity: np.ndarray) -> Optional[float]:
    """Without the program's own motion (:mod:`pathopt.motion`, which needs the program's speeds and the
    axes' accelerations): the time of a Cartesian segment [s] as the TCP distance at the programmed speed, no faster than
    the axis speeds allow along the sampled joint path (no accelerations). None without axis speeds."""
    v = np.asarray(max_velocity, dtype=float)
    if v.size == 0:
        return None
    dq = np.abs(np.diff(motion.q, axis=0))
    axis_time = float(np.sum(np.max(dq / v, axis=1))) if len(dq) else 0.0
    tcp = tcp_speed_mps(speed)
    tcp_time = motion.length_m / tcp if tcp else 0.0
    return max(axis_time, tcp_time)
