"""``pathopt view``: one self-contained, offline HTML page of a result folder (or of a study).

The page (plotly; its JavaScript bundle is embedded, nothing is fetched) shows

- a header table: length and cycle time of MoveJ (the straight joint line, stopping at every
  target), the cubic and quintic spline and every optimised path, each against MoveJ's;
- the TCP paths in 3D (MoveJ, cubic, quintic hidden at first, optimised; the targets numbered),
  rotatable, with the arm drawn at the instant a slider picks, or played as an animation, along
  the timed path (trajectory.csv; without it, along the path parameter of samples.csv);
- joint angles, speeds and accelerations against time with their limits (red) and MoveJ's time;
- per-segment TCP lengths and cycle times against MoveJ's;
- with a cell (``--scene``, or the run's own scene): the obstacles, the arm's collision geometry at the
  closest approach and that approach (a red line, its distance, link and obstacle).

Degrees and metres as in the files. :func:`view` reads one result folder (checked as
:func:`pathopt.export.read_result` checks it); :func:`study_html` is the page of
:func:`pathopt.report.write_report` (``report.html``): the same views per set and the tables.
"""
from __future__ import annotations

import html
import math
import os
import re
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pathopt import _core
from pathopt._io import InputError, atomic_write

__all__ = ["view", "view_html", "study_html"]

#: Frames of the arm animation (instants evenly spaced along the timed path).
FRAMES = 120
#: Points per drawn TCP path and per joint curve (the files can hold 60,000 samples).
MAX_POINTS = 2000


# --------------------------------------------------------------------------------------------
# Reading one result folder

def _load_set(result_dir: Union[str, os.PathLike]):
    """The folder as a one-task :class:`pathopt.results.SetResult` with its robot; InputError for a
    missing or incomplete folder, a malformed trajectory.csv or a robot that cannot be loaded."""
    from pathopt.results import SetResult, TaskResult
    from pathopt.result_folder import read_result
    res = read_result(result_dir)  # checked whole: manifest, counts, segments, length, limits
    folder = Path(res.path)
    summary = res.summary
    label = str(summary.get("label") or "optimised")
    task = TaskResult(str(summary.get("set") or folder.resolve().name), label, folder, summary, result=res)
    robot = res.robot
    return SetResult(task.set_name, [task], robot)


# --------------------------------------------------------------------------------------------
# Figures

def _color(name: str, i: int) -> str:
    from pathopt.results import COLORS as _COLORS, method_color as _method_color
    return _COLORS.get(name, _method_color(i))


_LEGEND_TOP = dict(orientation="h", yanchor="bottom", y=1.02, xanchor="left", x=0.0)  # clear of the data


def _tcp(robot: _core.Robot, Q_rad: np.ndarray) -> np.ndarray:
    return np.asarray(robot.tcp_positions(np.ascontiguousarray(Q_rad, dtype=float)))


def joint_origins(robot: _core.Robot, Q_rad: np.ndarray) -> np.ndarray:
    """F x (n + 1) x 3: the base, the frame after each joint but the last, and the TCP at each of the F
    configurations ``Q_rad`` (F x n) [m] (:meth:`pathopt.Robot.joint_origins`: DH and URDF robots)."""
    Q = np.ascontiguousarray(np.atleast_2d(np.asarray(Q_rad, dtype=float)))
    return np.asarray(robot.joint_origins(Q))


def _baseline_paths(s) -> List[Tuple[str, np.ndarray, float, bool]]:
    """(label, TCP points, length [m], shown at first) of MoveJ, cubic and quintic."""
    q = s.targets_rad
    out = []
    for kind, label, shown in (("linear", "MoveJ (linear)", True), ("cubic", "cubic", True),
                               ("quintic", "quintic", False)):
        if kind == "quintic" and len(q) < 3:
            continue
        u = np.linspace(0.0, len(q) - 1.0, 120 * (len(q) - 1) + 1)
        Q = np.asarray(_core.JointSpline(_core.parse_interpolation(kind), q).evaluate(u))
        length = float(s.baselines.get(kind, {}).get("total_m", float("nan")))
        out.append((label, _tcp(s.robot, Q), length, shown))
    return out


def _thin(n: int, m: int = MAX_POINTS) -> np.ndarray:
    from pathopt.results import thin
    return thin(n, m)


def _anim_task(s):
    """The task whose arm is animated: the shortest one with a trajectory, else the shortest."""
    timed = [t for t in s.tasks if t.trajectory is not None and len(t.trajectory[1]) > 1]
    pool = timed or [t for t in s.tasks if t.samples is not None]
    return min(pool, key=lambda t: t.length) if pool else None


def figure_3d(s, cell: Any = None):
    """The TCP paths in 3D, the targets numbered, the arm at the instant of a slider (and a play
    button) along the animated task's timed path; with ``cell`` (:class:`pathopt.cell.Cell`) the
    obstacles, the arm's collision geometry at the closest approach and that approach (a line)."""
    import plotly.graph_objects as go
    robot = s.robot
    fig = go.Figure()
    pts = []
    _add_cell(fig, s, cell, pts)
    for i, (label, P, length, shown) in enumerate(_baseline_paths(s)):
        kind = {"MoveJ (linear)": "linear"}.get(label, label)
        pts.append(P)
        fig.add_trace(go.Scatter3d(x=P[:, 0], y=P[:, 1], z=P[:, 2], mode="lines", name=f"{label}: {length:.3f} m",
                                   line=dict(color=_color(kind, i), width=3, dash="dash"),
                                   visible=True if shown else "legendonly"))
    for i, t in enumerate(s.tasks):
        smp = t.samples
        if smp is None:
            continue
        idx = _thin(len(smp))
        P = _tcp(robot, np.radians(smp[idx, 2:]))
        pts.append(P)
        ct = f", {t.cycle_time:.2f} s" if t.cycle_time is not None else ""
        fig.add_trace(go.Scatter3d(x=P[:, 0], y=P[:, 1], z=P[:, 2], mode="lines", name=f"{t.label}: {t.length:.3f} m{ct}",
                                   line=dict(color=_color(t.label, i), width=6)))
    T = _tcp(robot, s.targets_rad)
    fig.add_trace(go.Scatter3d(x=T[:, 0], y=T[:, 1], z=T[:, 2], mode="markers+text", name="targets",
                               text=[str(k + 1) for k in range(len(T))], textposition="top center",
                               marker=dict(color="black", size=4)))
    task = _anim_task(s)
    frames, labels, what = [], [], ""
    if task is not None:
        tr = task.trajectory
        if tr is not None and len(tr[1]) > 1:
            header, arr = tr
            col = {h: k for k, h in enumerate(header)}
            times = np.linspace(arr[0, col["t"]], arr[-1, col["t"]], FRAMES)
            Qdeg = np.column_stack([np.interp(times, arr[:, col["t"]], arr[:, col[f"q{j + 1}"]])
                                    for j in range(robot.dof)])
            labels = [f"{x:.2f} s" for x in times]
            what = f"the arm along {task.label}'s timed path (t from trajectory.csv)"
        else:
            smp = task.samples
            idx = np.unique(np.linspace(0, len(smp) - 1, FRAMES).round().astype(int))
            Qdeg = smp[idx, 2:]
            from pathopt.results import path_parameter as _path_parameter
            labels = [f"u {x:.2f}" for x in _path_parameter(smp)[idx]]
            what = f"the arm along {task.label}'s path (untimed: the path parameter)"
        O = joint_origins(robot, np.radians(Qdeg))
        pts.append(O.reshape(-1, 3))
        arm_i = len(fig.data)
        fig.add_trace(go.Scatter3d(x=O[0, :, 0], y=O[0, :, 1], z=O[0, :, 2], mode="lines+markers", name="arm",
                                   line=dict(color="#555555", width=9), marker=dict(size=4, color="#333333")))
        fig.add_trace(go.Scatter3d(x=O[0, -1:, 0], y=O[0, -1:, 1], z=O[0, -1:, 2], mode="markers", name="TCP now",
                                   marker=dict(size=7, color="#d62728", symbol="diamond")))
        for k in range(len(O)):
            frames.append(go.Frame(name=str(k), traces=[arm_i, arm_i + 1], data=[
                go.Scatter3d(x=O[k, :, 0], y=O[k, :, 1], z=O[k, :, 2]),
                go.Scatter3d(x=O[k, -1:, 0], y=O[k, -1:, 1], z=O[k, -1:, 2])]))
        fig.frames = frames
        step_ms = 50
        fig.update_layout(
            updatemenus=[dict(type="buttons", showactive=False, x=0.0, y=0.0, xanchor="left", yanchor="top",
                              pad=dict(t=40, r=10), buttons=[
                                  dict(label="play", method="animate",
                                       args=[None, dict(frame=dict(duration=step_ms, redraw=True), fromcurrent=True,
                                                        transition=dict(duration=0), mode="immediate")]),
                                  dict(label="pause", method="animate",
                                       args=[[None], dict(frame=dict(duration=0, redraw=False), mode="immediate")])])],
            sliders=[dict(active=0, x=0.12, len=0.88, y=0.0, yanchor="top", pad=dict(t=30),
                          currentvalue=dict(prefix="arm at "),
                          steps=[dict(label=lab, method="animate",
                                      args=[[str(k)], dict(frame=dict(duration=0, redraw=True), mode="immediate",
                                                           transition=dict(duration=0))])
                                 for k, lab in enumerate(labels)])])
    allp = np.vstack([p for p in pts if len(p)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    _add_planes(fig, cell, lo, hi)
    c, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-3) * 1.05
    axis = {a: dict(title=f"{a} [m]", range=[c[i] - r, c[i] + r]) for i, a in enumerate("xyz")}
    fig.update_layout(title=f"TCP paths, {s.name} ({robot.name})" + (f"; grey: {what}" if what else ""),
                      scene=dict(xaxis=axis["x"], yaxis=axis["y"], zaxis=axis["z"], aspectmode="cube"),
                      legend=dict(x=0.0, y=1.0, xanchor="left", yanchor="top", bgcolor="rgba(255,255,255,0.7)"),
                      height=720, margin=dict(l=0, r=0, t=60, b=90))
    return fig


# --------------------------------------------------------------------------------------------
# The cell: obstacles, the arm's collision geometry, the closest approach

def _sphere_grid(n_lat: int = 9, n_lon: int = 16) -> Tuple[np.ndarray, np.ndarray]:
    """A unit sphere as a latitude-longitude mesh: vertices, triangles (poles included)."""
    th = np.linspace(0.0, np.pi, n_lat)
    ph = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
    V = np.array([[np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)] for t in th for p in ph])
    F = []
    for i in range(n_lat - 1):
        for j in range(n_lon):
            a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
            F += [(a, b, a + n_lon), (b, b + n_lon, a + n_lon)]
    return V, np.array(F)


def _prism(n: int = 24) -> Tuple[np.ndarray, np.ndarray]:
    """A unit cylinder (radius 1, z from -1/2 to 1/2) with its caps: vertices, triangles."""
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.column_stack([np.cos(a), np.sin(a)])
    V = np.vstack([np.column_stack([ring, np.full(n, -0.5)]), np.column_stack([ring, np.full(n, 0.5)]),
                   [[0, 0, -0.5], [0, 0, 0.5]]])
    F = []
    for j in range(n):
        k = (j + 1) % n
        F += [(j, k, n + j), (k, n + k, n + j), (2 * n, k, j), (2 * n + 1, n + j, n + k)]
    return V, np.array(F)


_BOX_F = np.array([(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4), (2, 6, 3), (3, 6, 7),
                   (0, 4, 2), (2, 4, 6), (1, 3, 5), (3, 7, 5)])


def shape_mesh(shape: Any, T: np.ndarray) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """A :class:`pathopt.Shape` placed by the 4 x 4 ``T`` (its parent frame in the base frame) as a triangle
    mesh for drawing: vertices [m] in the base frame, triangles; None for a plane (drawn over the plot)."""
    kind = shape.kind.name
    if kind == "Plane":
        return None
    W = T @ np.asarray(shape.pose)
    if kind == "Sphere":
        V, F = _sphere_grid()
        V = V * shape.radius
    elif kind == "Capsule":
        V, F = _sphere_grid()
        V = V * shape.radius + np.where(V[:, 2:3] >= 0, 0.5, -0.5) * np.array([0.0, 0.0, shape.length])
    elif kind == "Cylinder":
        V, F = _prism()
        V = V * np.array([shape.radius, shape.radius, shape.length])
    elif kind == "Box":
        V = np.array([[(i & 1) - 0.5, ((i >> 1) & 1) - 0.5, ((i >> 2) & 1) - 0.5] for i in range(8)])
        V, F = V * np.asarray(shape.size), _BOX_F
    else:  # a mesh
        V, F = np.asarray(shape.mesh.vertices), np.asarray(shape.mesh.triangles)
    return (W[:3, :3] @ V.T).T + W[:3, 3], F


def _mesh_trace(V: np.ndarray, F: np.ndarray, name: str, color: str, opacity: float, group: str, first: bool):
    import plotly.graph_objects as go
    return go.Mesh3d(x=V[:, 0], y=V[:, 1], z=V[:, 2], i=F[:, 0], j=F[:, 1], k=F[:, 2], name=name, color=color,
                     opacity=opacity, flatshading=True, legendgroup=group, showlegend=first, hoverinfo="name")


def _closest_q(task, rec: Dict[str, Any]) -> Optional[np.ndarray]:
    """The configuration [rad] of the task's samples nearest the closest approach (segment, u), or None."""
    smp = task.samples
    if smp is None or not rec or rec.get("segment") is None:
        return None
    rows = smp[smp[:, 0] == rec["segment"] - 1]
    if not len(rows):
        return None
    u = float(rec.get("u") or 0.0)
    return np.radians(rows[int(np.argmin(np.abs(rows[:, 1] - u)))][2:])


def _add_cell(fig, s, cell: Any, pts: List[np.ndarray]) -> None:
    """The obstacles, the arm's collision geometry at the closest approach of the shortest task, and that
    approach as a line with its distance (from summary.json)."""
    import plotly.graph_objects as go
    if cell is not None:
        for k, ob in enumerate(cell.model.scene.obstacles):
            m = shape_mesh(ob.shape, np.eye(4))
            if m is not None:
                fig.add_trace(_mesh_trace(*m, name="cell: obstacles", color="#8c6d31", opacity=0.35, group="cell",
                                          first=k == 0))
                fig.data[-1].hovertext = ob.name
                pts.append(m[0])
    task = min((t for t in s.tasks if t.samples is not None), key=lambda t: t.length, default=None)
    rec = (task.summary.get("closest") if task is not None else None) or {}
    q = _closest_q(task, rec) if task is not None else None
    if cell is not None and q is not None:
        T = [np.asarray(t) for t in cell.model.frame_poses(q)]
        for k, part in enumerate(cell.model.body.parts):
            m = shape_mesh(part.shape, T[part.frame])
            if m is not None:
                fig.add_trace(_mesh_trace(*m, name=f"arm's collision geometry at the closest approach ({task.label})",
                                          color="#1f77b4", opacity=0.25, group="body", first=k == 0))
    if rec.get("point_arm_mm") and rec.get("point_obstacle_mm"):
        L = np.array([rec["point_arm_mm"], rec["point_obstacle_mm"]]) / 1000.0
        d = rec.get("distance_mm")
        fig.add_trace(go.Scatter3d(x=L[:, 0], y=L[:, 1], z=L[:, 2], mode="lines+markers",
                                   name=f"closest approach: {d} mm, {rec.get('link')} to {rec.get('obstacle')}"
                                        f" (segment {rec.get('segment')})",
                                   line=dict(color="#e41a1c", width=8), marker=dict(size=5, color="#e41a1c")))


def _add_planes(fig, cell: Any, lo: np.ndarray, hi: np.ndarray) -> None:
    """Each plane obstacle as a square over the plot's extent, through the point of the plane nearest its middle."""
    if cell is None:
        return
    c, r = (lo + hi) / 2, float((hi - lo).max()) / 2 * 1.05
    for ob in cell.model.scene.obstacles:
        if ob.shape.kind.name != "Plane":
            continue
        n = np.asarray(ob.shape.normal, dtype=float)
        p0 = c - (n @ c - ob.shape.offset) * n
        u = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        V = np.array([p0 + r * (a * u + b * v) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        fig.add_trace(_mesh_trace(V, np.array([(0, 1, 2), (0, 2, 3)]), name=f"cell: plane {ob.name}",
                                  color="#999999", opacity=0.2, group="planes", first=True))


def figure_motion(s):
    """Joint angle, speed and acceleration against time (one row per joint) of every timed task,
    with the limits (red dotted) and MoveJ's cycle time (grey dashed); untimed tasks: the angles
    against the path parameter. None if no task has samples."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots
    from pathopt.results import path_parameter as _path_parameter
    n = s.robot.dof
    timed = [(i, t) for i, t in enumerate(s.tasks) if t.trajectory is not None and len(t.trajectory[1]) > 1]
    if timed:
        cols, titles = 3, ["angle [deg]", "speed [deg/s]", "acceleration [deg/s²]"]
        xlabel = "time [s] (time-optimal under the axis limits, at rest at every target)"
    else:
        cols, titles = 1, ["angle [deg]"]
        xlabel = "path parameter u (target k at u = k - 1)"
    fig = make_subplots(rows=n, cols=cols, shared_xaxes=True, column_titles=titles,
                        row_titles=[f"q{j + 1}" for j in range(n)], vertical_spacing=0.025, horizontal_spacing=0.06)
    lower, upper = np.degrees(np.asarray(s.robot.lower)), np.degrees(np.asarray(s.robot.upper))
    xmax = 0.0
    first_limit = True
    series = timed or [(i, t) for i, t in enumerate(s.tasks) if t.samples is not None]
    for i, t in series:
        color = _color(t.label, i)
        if timed:
            header, arr = t.trajectory
            colx = {h: k for k, h in enumerate(header)}
            idx = _thin(len(arr))
            x = arr[idx, colx["t"]]
            ys = [[arr[idx, colx[f"{p}{j + 1}"]] for j in range(n)] for p in ("q", "qd", "qdd")]
            name = f"{t.label} ({arr[-1, colx['t']]:.2f} s)"
        else:
            smp = t.samples
            idx = _thin(len(smp))
            x = _path_parameter(smp)[idx]
            ys = [[smp[idx, 2 + j] for j in range(n)]]
            name = t.label
        xmax = max(xmax, float(x[-1]))
        for c in range(cols):
            for j in range(n):
                fig.add_trace(go.Scatter(x=x, y=ys[c][j], mode="lines", name=name, legendgroup=t.label,
                                         showlegend=(c == 0 and j == 0), line=dict(color=color, width=1.4)),
                              row=j + 1, col=c + 1)
    limits = [(lower, upper)]
    if timed:
        v = s.tasks[timed[0][0]].summary
        for key in ("max_velocity_deg_s", "max_acceleration_deg_s2"):
            lim = v.get(key)
            limits.append((-np.asarray(lim, dtype=float), np.asarray(lim, dtype=float))
                          if isinstance(lim, list) and len(lim) == n else None)
    for c, lim in enumerate(limits):
        if lim is None:
            continue
        for j in range(n):
            for bound in (lim[0][j], lim[1][j]):
                fig.add_trace(go.Scatter(x=[0.0, xmax], y=[bound, bound], mode="lines", name="limits",
                                         legendgroup="limits", showlegend=first_limit, hoverinfo="name+y",
                                         line=dict(color="red", width=1, dash="dot")), row=j + 1, col=c + 1)
                first_limit = False
    movej = s.movej_time()
    if timed and movej is not None:
        for c in range(cols):
            for j in range(n):
                fig.add_trace(go.Scatter(x=[movej, movej], y=_yspan(fig, j, c, n, cols), mode="lines",
                                         name=f"MoveJ's time {movej:.2f} s", legendgroup="movej",
                                         showlegend=(c == 0 and j == 0), line=dict(color="grey", width=1, dash="dash")),
                              row=j + 1, col=c + 1)
    for c in range(cols):
        fig.update_xaxes(title_text=xlabel if c == 0 else "time [s]" if timed else None, row=n, col=c + 1)
    note = " (accelerations assumed)" if timed and any(t.summary.get("acceleration_assumed") for _, t in timed) else ""
    fig.update_layout(title=f"Joints against {'time' if timed else 'the path'}, {s.name}; red: the limits{note}",
                      height=170 * n + 160, legend=_LEGEND_TOP, margin=dict(t=110))
    return fig


def _yspan(fig, j: int, c: int, n: int, cols: int) -> List[float]:
    """The y extent of the data already in subplot (j, c), for a vertical marker line."""
    ax = "y" if j * cols + c == 0 else f"y{j * cols + c + 1}"
    lo, hi = math.inf, -math.inf
    for tr in fig.data:
        if getattr(tr, "yaxis", None) == ax and tr.y is not None and len(tr.y):
            y = np.asarray(tr.y, dtype=float)
            lo, hi = min(lo, float(np.nanmin(y))), max(hi, float(np.nanmax(y)))
    return [lo, hi] if math.isfinite(lo) else [0.0, 1.0]


def figure_segments(s):
    """Bars per segment: TCP length [m] of MoveJ, the splines and every task; cycle time [s] of
    MoveJ and every timed task."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots
    from pathopt.results import movej_segments as _movej_segments
    n = s.num_segments
    names = [f"{k + 1}→{k + 2}" for k in range(n)]
    fig = make_subplots(rows=1, cols=2, subplot_titles=["TCP length per segment [m]", "cycle time per segment [s]"],
                        horizontal_spacing=0.08)
    for i, (kind, label) in enumerate((("linear", "MoveJ (linear)"), ("cubic", "cubic"), ("quintic", "quintic"))):
        b = s.baselines.get(kind)
        if b and len(b.get("segments_m", [])) == n:
            fig.add_trace(go.Bar(x=names, y=b["segments_m"], name=f"{label}: {float(b['total_m']):.3f} m",
                                 marker_color=_color(kind, i), legendgroup=kind), row=1, col=1)
    mj = _movej_segments(s)
    if mj is not None:
        fig.add_trace(go.Bar(x=names, y=mj, name=f"MoveJ: {float(mj.sum()):.2f} s", legendgroup="linear",
                             marker_color=_color("linear", 0)), row=1, col=2)
    for i, t in enumerate(s.tasks):
        seg = t.summary.get("segments", [])
        if len(seg) == n:
            fig.add_trace(go.Bar(x=names, y=seg, name=f"{t.label}: {t.length:.3f} m", legendgroup=t.label,
                                 marker_color=_color(t.label, i)), row=1, col=1)
        ct = t.summary.get("segment_cycle_times_s")
        if isinstance(ct, list) and len(ct) == n:
            fig.add_trace(go.Bar(x=names, y=ct, name=f"{t.label}: {float(sum(ct)):.2f} s", legendgroup=t.label,
                                 marker_color=_color(t.label, i)), row=1, col=2)
    fig.update_xaxes(title_text="segment (target → target)")
    fig.update_layout(barmode="group", height=460, legend=_LEGEND_TOP, margin=dict(t=110),
                      title=f"Per segment, {s.name}")
    return fig


# --------------------------------------------------------------------------------------------
# HTML

def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.{digits}f}" if math.isfinite(float(v)) else ""
    return html.escape(str(v))


def html_table(header: Sequence[str], rows: Sequence[Sequence[Any]], digits: int = 4, cls: str = "") -> str:
    """An HTML table; numbers with ``digits`` decimals, None and NaN as empty cells."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(v, digits)}</td>" for v in r) + "</tr>\n" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>\n{body}</tbody></table>\n'


def header_rows(s) -> List[List[Any]]:
    """Rows of the header table: path, length [m], length / MoveJ's, cycle time [s], cycle time /
    MoveJ's, largest joint-limit violation [deg]."""
    from pathopt.results import num as _num, ratio as _ratio
    movej_len = _num(s.baselines.get("linear", {}).get("total_m"))
    movej_t = s.movej_time()
    rows = []
    for kind, label in (("linear", "MoveJ (linear)"), ("cubic", "cubic"), ("quintic", "quintic")):
        b = s.baselines.get(kind)
        if b:
            L, ct = _num(b.get("total_m")), s.baseline_cycle_time(kind)
            rows.append([label, L, _ratio(L, movej_len), ct, _ratio(ct, movej_t), _num(b.get("max_limit_violation_deg"))])
    for t in s.tasks:
        rows.append([t.label, t.length, _ratio(t.length, movej_len), t.cycle_time, _ratio(t.cycle_time, movej_t),
                     _num(t.summary.get("max_limit_violation_deg"))])
    return rows


HEADER = ["path", "length [m]", "length / MoveJ's", "cycle time [s]", "cycle time / MoveJ's",
          "largest limit violation [deg]"]


def _settings_line(t) -> str:
    sm = t.summary
    keys = [("method", "method"), ("time_budget", "time budget"), ("shape", "shape"), ("nodes", "nodes per segment"),
            ("density", "samples per station interval"), ("seed", "seed"), ("evaluations", "evaluations"),
            ("seconds", "seconds")]
    parts = [f"{label} {_fmt(sm[k], 2)}" for k, label in keys if k in sm]
    if sm.get("acceleration_assumed"):
        parts.append("accelerations assumed (the robot gives none)")
    return f"<b>{html.escape(t.label)}</b>: " + ", ".join(parts)


def shortest_per_method(s):
    """``s`` with, of each method run with several seeds, only its shortest task (labelled so):
    the figures of a study, where the seeds of one method would overlap."""
    import dataclasses
    from pathopt.results import method_groups
    groups = method_groups(s)
    if all(len(ts) == 1 for _, ts in groups):
        return s
    tasks = []
    for m, ts in groups:
        best = min(ts, key=lambda t: t.length)
        tasks.append(dataclasses.replace(best, label=f"{m} (shortest of {len(ts)} seeds)" if len(ts) > 1 else m))
    return dataclasses.replace(s, tasks=tasks)


def set_section(s, level: int = 2, cell: Any = None) -> str:
    """The views of one set: header table (every task), settings, then the figures (of several
    seeds of a method only the shortest): 3D paths, joints, segments (HTML divs)."""
    parts = [f"<h{level}>{html.escape(s.name)} — robot {html.escape(s.robot.name)}, "
             f"{len(s.targets_rad)} targets</h{level}>",
             html_table(HEADER, header_rows(s), cls="header"),
             "<p class=note>MoveJ: the straight joint line, stopping at every target. Cycle times: time-optimal "
             "under the axis speed and acceleration limits. Ratios below 1: shorter / faster than MoveJ.</p>",
             "<ul>" + "".join(f"<li>{_settings_line(t)}</li>" for t in s.tasks) + "</ul>"]
    shown = shortest_per_method(s)
    for fig in (figure_3d(shown, cell), figure_motion(shown), figure_segments(shown)):
        if fig is not None:
            parts.append(fig.to_html(full_html=False, include_plotlyjs=False,
                                     config={"displaylogo": False, "responsive": True}))
    return "\n".join(parts)


_CSS = """body{font-family:sans-serif;margin:1.2em 2em;color:#222}
table{border-collapse:collapse;margin:.6em 0;font-size:13px}th,td{border:1px solid #bbb;padding:2px 8px}
th{background:#eee}td{text-align:right}td:first-child{text-align:left}.note{color:#555;font-size:13px}
h1{font-size:22px}h2{font-size:18px;border-top:2px solid #888;padding-top:.5em}h3{font-size:15px}"""


def page(title: str, body: str) -> str:
    """A complete HTML page with plotly's JavaScript bundle embedded (works offline)."""
    from plotly.offline import get_plotlyjs
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n"
            f"<script type=\"text/javascript\">{get_plotlyjs()}</script>\n</head><body>\n"
            f"<h1>{html.escape(title)}</h1>\n{body}\n</body></html>\n")


def view_cell(s, scene: Optional[str] = None, *, tool_shape: Optional[str] = None,
              package_paths: Sequence[str] = ()):
    """The :class:`pathopt.cell.Cell` to draw for the folder's set ``s``: of ``scene`` (a cell file), else of the
    summary's ``scene`` when that file is still there; None without one. The arm's body as the run had it (the
    robot file's collision geometry, its tool shape)."""
    summary = s.tasks[0].summary if s.tasks else {}
    if scene is None:
        scene = summary.get("scene")
        if not scene or not os.path.isfile(scene):
            return None
    from pathopt.cell import build_cell
    from pathopt.robot_file import robot_collision, robot_tool_shape
    spec = summary.get("robot_spec") or summary.get("robot") or s.robot.name
    if tool_shape is None:
        tool_shape = (summary.get("arm_model") or {}).get("tool_shape")
        tool_shape = None if not tool_shape or "(default" in tool_shape else tool_shape
        if tool_shape is None and os.path.isfile(str(spec)):
            tool_shape = robot_tool_shape(spec)
    collision = robot_collision(spec, s.robot) if os.path.isfile(str(spec)) else None
    return build_cell(s.robot, scene, robot_spec=spec, tool_shape=tool_shape, package_paths=package_paths,
                      collision=collision)


def view_html(result_dir: Union[str, os.PathLike], scene: Optional[str] = None, *, tool_shape: Optional[str] = None,
              package_paths: Sequence[str] = ()) -> str:
    """The page of one result folder (see the module docstring) as text; the cell of ``scene`` (or of the run's
    own scene, see :func:`view_cell`) drawn in the 3D view."""
    s = _load_set(result_dir)
    cell = view_cell(s, scene, tool_shape=tool_shape, package_paths=package_paths)
    return page(f"pathopt: {Path(result_dir).resolve().name}", set_section(s, cell=cell))


def view(result_dir: Union[str, os.PathLike], out: Union[str, os.PathLike, None] = None,
         scene: Optional[str] = None, *, tool_shape: Optional[str] = None, package_paths: Sequence[str] = ()) -> Path:
    """Write the page of the result folder ``result_dir`` to ``out`` (default
    ``result_dir/view.html``), atomically; returns its path. Raises :class:`pathopt.InputError`
    for a missing or incomplete folder or a bad cell file."""
    text = view_html(result_dir, scene, tool_shape=tool_shape, package_paths=package_paths)
    target = Path(out) if out is not None else Path(result_dir) / "view.html"
    return atomic_write(target, text)


# --------------------------------------------------------------------------------------------
# A study (report.html)

def markdown_to_html(md: str) -> str:
    """The Markdown that pathopt writes (headings, paragraphs, bullet lists, pipe tables, inline
    code, images) as HTML; anything else as escaped text."""
    out: List[str] = []
    blocks = re.split(r"\n\s*\n", md.strip())
    for block in blocks:
        lines = block.splitlines()
        if not lines:
            continue
        if all(l.lstrip().startswith("|") for l in lines) and len(lines) >= 2:
            cells = [[c.strip() for c in l.strip().strip("|").split(" | ")] for l in lines]
            head = "".join(f"<th>{_inline(c)}</th>" for c in cells[0])
            body = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>\n" for r in cells[2:])
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>\n{body}</tbody></table>")
            continue
        m = re.match(r"(#{1,6}) (.*)", lines[0])
        if m and len(lines) == 1:
            k = min(6, len(m.group(1)) + 1)
            out.append(f"<h{k}>{_inline(m.group(2))}</h{k}>")
            continue
        if all(l.startswith(("- ", "* ", "  ")) for l in lines):
            items, cur = [], []
            for l in lines:
                if l.startswith(("- ", "* ")) and cur:
                    items.append(" ".join(cur))
                    cur = []
                cur.append(l[2:] if l.startswith(("- ", "* ")) else l.strip())
            items.append(" ".join(cur))
            out.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in items) + "</ul>")
            continue
        out.append(f"<p>{_inline(' '.join(lines))}</p>")
    return "\n".join(out)


def _inline(text: str) -> str:
    t = html.escape(text)
    t = re.sub(r"!\[([^\]]*)\]\(([^)]+)\)", lambda m: f'<img alt="{m.group(1)}" src="{m.group(2)}" width="600">', t)
    t = re.sub(r"(?<!!)\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', t)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    t = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", t)
    return t


def study_html(title: str, sets: Sequence[Any], tables_md: str) -> str:
    """``report.html``: the study's tables (``tables_md``, the Markdown that report.md opens
    with) and the views of every set whose robot and targets could be loaded."""
    body = [markdown_to_html(tables_md)]
    for s in sets:
        if s.robot is None or s.targets_rad is None:
            body.append(f"<h2>{html.escape(s.name)}</h2><p>No views: the robot or the targets could not be "
                        f"loaded ({html.escape(s.robot_error or 'no stations.csv')}).</p>")
            continue
        body.append(set_section(s))
    return page(title, "\n".join(body))
