"""``pathopt pareto``: the front of TCP length against cycle time, from MoveJ's time to the
pure-length optimum.

The pure-length optimum (time budget ``none``) runs first and gives its cycle time T_free. The N
points of the front then aim at times evenly spaced from MoveJ's time T_movej (point 0, budget
``movej``: every segment within its own MoveJ time, held on the measured time) to T_free (point N-1:
the pure-length run itself); the points between get ``PCT%`` budgets (every segment within PCT % of
its MoveJ time), each asking for its aim's excess over MoveJ divided by what the point before measured
of its own (the time term is conservative: a path measures less than its budget), so that the
MEASURED times spread evenly. Points are labelled and tabled by their measured time.

The output folder::

    DIR/pareto.csv                   one row per point (columns :data:`PARETO_COLUMNS`)
    DIR/pareto.png, DIR/pareto.svg   length [m] against cycle time [s]
    DIR/points/<k>-<budget>/         each point's result folder (pathopt.optimize.write_results),
                                     summary.json with "pareto_point": k and "budget"

The references (MoveJ: the linear joint path stopping at every target; the cubic spline flying
through the targets) are columns of every row of pareto.csv (``movej_*``, ``cubic_*``), so the file
holds exactly one row per point. DIR is written as one unit (:mod:`pathopt.result_folder`: built
beside it, swapped in when complete): it is complete or absent (Ctrl-C leaves none). Metres and seconds throughout.
"""
from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from pathopt import _core
from pathopt._io import InputError
from pathopt.optimize import MOVEJ_TOLERANCE

__all__ = ["PARETO_COLUMNS", "DOMINANCE_TOLERANCE", "ParetoPoint", "front_budgets", "pareto_front",
           "dominated_by", "front_rows", "write_front"]

#: Columns of pareto.csv. ``point``: k = 0 (budget movej) .. N-1 (the pure-length run);
#: ``time_budget``: as passed to :func:`pathopt.optimize.optimize_path` (movej, PCT%, none);
#: ``time_budget_s`` / ``budget_vs_movej``: the cycle the budget allows [s] and its ratio to MoveJ's
#: (empty for none); ``cycle_time_s``: the time-optimal cycle of the point's path (toppra) [s];
#: ``length_m``: its TCP length [m]; the ratios are to MoveJ (linear joint path, stopping at every
#: target); ``dominated``: 1 when another point of the front is better (see :func:`dominated_by`),
#: ``dominated_by``: those points, space-separated; ``folder``: the point's result folder, relative
#: to DIR; ``movej_*`` / ``cubic_*``: the references, the same in every row.
PARETO_COLUMNS = ("point", "time_budget", "time_budget_s", "budget_vs_movej", "cycle_time_s", "length_m",
                  "length_vs_movej", "cycle_time_vs_movej", "dominated", "dominated_by", "within_limits",
                  "status", "evaluations", "seconds", "folder", "movej_time_s", "movej_length_m",
                  "cubic_time_s", "cubic_length_m")

#: A point is dominated when another is shorter by more than this fraction of its length [-].
DOMINANCE_TOLERANCE = 1e-4


@dataclass
class ParetoPoint:
    """One point of the front: its index, its time budget, its result folder name and its run
    (:class:`pathopt.optimize.OptimizationRun`)."""
    point: int
    budget: str
    folder: str
    run: Any

    def summary(self) -> Dict[str, Any]:
        return self.run.summary({"pareto_point": self.point, "budget": self.budget})


def front_budgets(free_time_s: float, movej_time_s: float, points: int) -> List[str]:
    """The aimed times of the ``points`` points (>= 2): ``movej``, then ``PCT%`` evenly spaced in time
    up to the pure-length run's cycle ``free_time_s`` [s], and ``none`` (that run itself). When the
    pure-length path is no slower than a movej budget, every point but the last is ``movej``.
    :func:`pareto_front` asks each point for more than its aim where the points before measured less
    than their budgets, so that the MEASURED times spread evenly."""
    if points < 2:
        raise InputError(f"must be at least 2 (MoveJ's time and the pure-length optimum), got {points}",
                         field="points")
    free_pct = 100.0 * free_time_s / movej_time_s if movej_time_s > 0 else 100.0
    budgets = ["movej"]
    for k in range(1, points - 1):
        pct = 100.0 + (free_pct - 100.0) * k / (points - 1)
        budgets.append(f"{pct:.2f}%" if pct > 100.0 * (1.0 + MOVEJ_TOLERANCE) else "movej")
    return budgets + ["none"]


def _folder(k: int, budget: str) -> str:
    return f"{k}-{budget[:-1]}pct" if budget.endswith("%") else f"{k}-{budget}"


def _check_interrupted(run) -> None:
    if run.result.status == _core.Status.Interrupted:
        raise KeyboardInterrupt


def pareto_front(robot: _core.Robot, targets_rad, points: int, *,
                 on_point: Optional[Callable[[ParetoPoint], Any]] = None,
                 progress: Optional[Callable[[int, float, float], Any]] = None, **options: Any) -> List[ParetoPoint]:
    """The front of ``points`` (>= 2) points on ``robot`` through ``targets_rad`` (N x dof, radians):
    the pure-length run first, then budgets from :func:`front_budgets`. ``options`` go to every
    :func:`pathopt.optimize.optimize_path` (not ``time_budget``). ``on_point(point)`` is called as
    each point is done (the pure-length point first); ``progress`` is the optimisers' callback.
    Ctrl-C (a run that comes back interrupted) raises KeyboardInterrupt. The robot needs axis speeds
    (max_velocity)."""
    from pathopt.optimize import optimize_path

    if "time_budget" in options:
        raise InputError("is set per point by the front", field="time_budget")
    if not robot.max_velocity.size:
        raise InputError(f"robot '{robot.name}' has no max_velocity (axis speeds): a front of length against "
                         "cycle time needs them", field="robot")
    front_budgets(1.0, 1.0, points)  # refuses points < 2 before any work
    free = optimize_path(robot, targets_rad, progress=progress, time_budget="none", **options)
    _check_interrupted(free)
    s = free.summary()
    aims = front_budgets(s["cycle_time_s"], s["movej_time_s"], points)
    free_pct = 100.0 * s["cycle_time_s"] / s["movej_time_s"] if s["movej_time_s"] > 0 else 100.0
    last = ParetoPoint(points - 1, "none", _folder(points - 1, "none"), free)
    if on_point is not None:
        on_point(last)
    out = []
    rho = 1.0  # measured excess over MoveJ's time per budgeted excess, from the points so far
    for k, aim in enumerate(aims[:-1]):
        budget = aim
        if aim.endswith("%"):
            # the measured times, not the budgets, are to spread evenly: the term's law is conservative
            # (a path under a PCT% budget measures less), so ask for the aim's excess over rho
            want = float(aim[:-1])
            pct = min(free_pct, 100.0 + (want - 100.0) / rho)
            budget = f"{pct:.2f}%" if pct > 100.0 * (1.0 + MOVEJ_TOLERANCE) else "movej"
        run = optimize_path(robot, targets_rad, progress=progress, time_budget=budget, **options)
        _check_interrupted(run)
        out.append(ParetoPoint(k, budget, _folder(k, budget), run))
        if budget.endswith("%"):
            measured = 100.0 * run.summary()["cycle_time_vs_movej"] - 100.0
            asked = float(budget[:-1]) - 100.0
            if asked > 0 and measured > 0:
                rho = min(1.0, max(0.05, measured / asked))
        if on_point is not None:
            on_point(out[-1])
    return out + [last]


def dominated_by(cycle_time_s: Sequence[float], length_m: Sequence[float],
                 tolerance: float = DOMINANCE_TOLERANCE) -> List[List[int]]:
    """For each point k of a front in budget order (tightest first), the points j that beat it: shorter
    by more than ``tolerance`` x its length, and either a tighter budget (j < k: j's path also meets
    k's budget, so k's search stopped in a local minimum) or no slower (cycle time j <= k)."""
    n = len(length_m)
    out = []
    for k in range(n):
        out.append([j for j in range(n) if j != k and length_m[j] < length_m[k] * (1.0 - tolerance)
                    and (j < k or cycle_time_s[j] <= cycle_time_s[k])])
    return out


def front_rows(front: Sequence[ParetoPoint]) -> List[Dict[str, Any]]:
    """The rows of pareto.csv (a dict per point, keys :data:`PARETO_COLUMNS`)."""
    summaries = [p.summary() for p in front]
    beaten = dominated_by([s["cycle_time_s"] for s in summaries], [s["length_m"] for s in summaries])
    rows = []
    for p, s, by in zip(front, summaries, beaten):
        budget_s = s.get("time_budget_s")
        rows.append({
            "point": p.point, "time_budget": p.budget, "time_budget_s": budget_s,
            "budget_vs_movej": None if budget_s is None else budget_s / s["movej_time_s"],
            "cycle_time_s": s["cycle_time_s"], "length_m": s["length_m"],
            "length_vs_movej": s["length_vs_movej"], "cycle_time_vs_movej": s["cycle_time_vs_movej"],
            "dominated": int(bool(by)), "dominated_by": " ".join(str(j) for j in by),
            "within_limits": int(s["within_limits"]), "status": s["status"], "evaluations": s["evaluations"],
            "seconds": s["seconds"], "folder": f"points/{p.folder}",
            "movej_time_s": s["movej_time_s"], "movej_length_m": s["baselines"]["linear"]["total_m"],
            "cubic_time_s": s["baselines"]["cubic"]["cycle_time_s"],
            "cubic_length_m": s["baselines"]["cubic"]["total_m"],
        })
    return rows


def _cell(v: Any) -> str:
    if v is None:
        return ""
    return repr(float(v)) if isinstance(v, (float, np.floating)) else str(v)


def _csv_text(rows: Sequence[Dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(PARETO_COLUMNS)
    w.writerows([[_cell(r[c]) for c in PARETO_COLUMNS] for r in rows])
    return buf.getvalue()


def _figure(rows: Sequence[Dict[str, Any]], title: str):
    from matplotlib.figure import Figure  # the Agg canvas, no pyplot, no display

    fig = Figure(figsize=(7.5, 5.0), dpi=110, layout="constrained")
    ax = fig.add_subplot()
    t = [r["cycle_time_s"] for r in rows]
    L = [r["length_m"] for r in rows]
    ax.plot(t, L, "-o", color="#2ca02c", label="front (pathopt)", zorder=3)
    for r in rows:
        # each point labelled with its measured time (the reference timing), not its budget
        label = f"{100 * r['cycle_time_vs_movej']:.1f} %" + (" (pure length)" if r["time_budget"] == "none" else "")
        ax.annotate(label, (r["cycle_time_s"], r["length_m"]), textcoords="offset points", xytext=(5, 5),
                    fontsize=8)
    bad = [r for r in rows if r["dominated"]]
    if bad:
        ax.plot([r["cycle_time_s"] for r in bad], [r["length_m"] for r in bad], "x", color="#d62728",
                markersize=11, mew=2, label="dominated (a local minimum)", zorder=4)
    r0 = rows[0]
    ax.axvline(r0["movej_time_s"], color="#7f7f7f", linestyle="--", linewidth=1, label="MoveJ's time")
    ax.plot([r0["movej_time_s"]], [r0["movej_length_m"]], "s", color="#7f7f7f", markersize=8,
            label="MoveJ (linear joints, stop at each target)")
    if r0["cubic_time_s"] is not None:  # not timed for a long program (pathopt.optimize.TIMED_BASELINES_MAX_SEGMENTS)
        ax.plot([r0["cubic_time_s"]], [r0["cubic_length_m"]], "D", color="#1f77b4", markersize=7,
                label="cubic spline (flies through the targets)")
    ax.set_xlabel("cycle time [s] (time-optimal under the axis limits)")
    ax.set_ylabel("TCP path length [m]")
    ax.set_title(title)
    ax.margins(x=0.1, y=0.08)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def write_front(front: Sequence[ParetoPoint], out: Union[str, os.PathLike], title: str,
                extra: Optional[Dict[str, Any]] = None) -> Path:
    """Write the front into ``out`` (an existing pareto folder is replaced): the point folders (``extra``
    merged into each summary.json, each with its manifest), pareto.csv, pareto.png and pareto.svg: one unit
    (:func:`pathopt.result_folder.write_folder`, built beside it and swapped in whole)."""
    from pathopt.optimize import result_producer
    from pathopt.result_folder import write_folder

    def produce(w) -> None:
        for p in front:
            point = w.sub(f"points/{p.folder}")
            result_producer(p.run, {**(extra or {}), "pareto_point": p.point, "budget": p.budget}, None)(point)
            point.finish()
        rows = front_rows(front)
        w.text("pareto.csv", _csv_text(rows))
        fig = _figure(rows, title)
        fig.savefig(w.path / "pareto.png", metadata={"Software": "pathopt"})
        fig.savefig(w.path / "pareto.svg", metadata={"Date": None})
        w.adopt("pareto.png")
        w.adopt("pareto.svg")
    final = write_folder(out, produce, marker="pareto.csv")
    return final
