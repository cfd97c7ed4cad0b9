"""Results tables, figures and ``report.md`` from a folder of optimisation results.

Layout read by :func:`write_report`::

    OUT/results/<set>/<task>/summary.json   (+ history.csv, stations.csv, samples.csv)

as written by :func:`pathopt.optimize.write_results` (``pathopt run``, ``pathopt reproduce``).
``summary.json`` may carry ``set``, ``label`` (else the folder names are used), ``robot`` (a
preset name) and ``robot_spec`` (a robot file, preferred when present).

Written (each file to a temporary name, renamed when complete)::

    OUT/tables/*.csv     metres, degrees, seconds; one table per file
    OUT/figures/*.png, *.svg
    OUT/report.md        the tables as Markdown, the figures linked

Table numbers refer to the paper (Cristoiu et al., Technologies 2025, 13(11), 490): per-segment
lengths (Tables 6, 7, 10), per set (Table 11), over all sets (Table 12), the iteration history
(Table 8) and the iterations shorter than the cubic spline (Table 9); :func:`convergence_table`
is Table 4. Differences are ``path - baseline`` (negative: shorter), per cent of the baseline.

Every path carries its cycle time beside its length: ``cycle_time_s`` of summary.json (the
time-optimal timing under the axis limits stated in the table notes) and its ratio to MoveJ's
``movej_time_s``; per segment from ``segment_cycle_times_s``; joint speed and acceleration over
time from trajectory.csv. A summary without these keys (a robot without axis speeds, a result
written before pathopt timed paths) shows empty cells.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pathopt import _core
from pathopt._io import atomic_write
from pathopt.result_folder import _load_robot  # the robot a result folder records

__all__ = ["Table", "TaskResult", "SetResult", "load_results", "convergence_table", "write_report",
           "markdown_table", "BASELINES"]

#: The joint-space baselines every summary.json carries, in the order the tables show them.
BASELINES = ("linear", "cubic", "quintic")
BOUND = "straight-line bound"


# --------------------------------------------------------------------------------------------
# Tables

@dataclass
class Table:
    """A table: ``name`` (CSV file stem), ``title``, ``header`` and ``rows`` (numbers or text)."""
    name: str
    title: str
    header: List[str]
    rows: List[List[Any]]
    note: str = ""

    def csv_text(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.header)
        for row in self.rows:
            w.writerow([_csv_cell(v) for v in row])
        return buf.getvalue()

    def column(self, name: str) -> List[Any]:
        i = self.header.index(name)
        return [r[i] for r in self.rows]


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(float(v)) else repr(float(v))
    if isinstance(v, np.integer):
        return str(int(v))
    return str(v)


def _md_cell(v: Any, digits: int) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            return ""
        if v != 0.0 and (abs(v) < 1e-3 or abs(v) >= 1e7):
            return f"{v:.3e}"
        return f"{v:.{digits}f}"
    return str(v).replace("|", "\\|")


def markdown_table(table: Table, digits: int = 6, max_rows: Optional[int] = None) -> str:
    """``table`` as a Markdown table (floats with ``digits`` decimals); with ``max_rows``, the
    first ``max_rows - 1`` rows and the last one, and a line saying how many were left out."""
    rows = table.rows
    skipped = 0
    if max_rows is not None and len(rows) > max_rows:
        skipped = len(rows) - max_rows
        rows = rows[:max_rows - 1] + [["…"] * len(table.header)] + rows[-1:]
    lines = ["| " + " | ".join(table.header) + " |", "|" + "---|" * len(table.header)]
    for r in rows:
        lines.append("| " + " | ".join(_md_cell(v, digits) for v in r) + " |")
    text = "\n".join(lines) + "\n"
    if skipped:
        text += f"\n({skipped} rows left out here; all {len(table.rows)} in `tables/{table.name}.csv`.)\n"
    return text


# --------------------------------------------------------------------------------------------
# Reading a results folder

def _read_csv(path: Path) -> Tuple[List[str], np.ndarray, List[List[str]]]:
    """Header, numeric array of the numeric columns (NaN elsewhere) and the raw rows."""
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        raw = [row for row in reader if row]
    arr = np.full((len(raw), len(header)), np.nan)
    for i, row in enumerate(raw):
        for j, cell in enumerate(row):
            try:
                arr[i, j] = float(cell)
            except ValueError:
                pass
    return header, arr, raw


def _num(v: Any) -> Optional[float]:
    """``v`` as a finite float, else None (a key missing from an old summary, a robot without speeds)."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _ratio(a: Optional[float], b: Optional[float]) -> Optional[float]:
    return a / b if a is not None and b else None


def _read_numeric(path: Path) -> Tuple[List[str], np.ndarray]:
    """Fast path for the all-numeric CSVs (samples.csv can have 60,000 rows)."""
    import warnings
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty table is not an error
            arr = np.loadtxt(f, delimiter=",", ndmin=2)
    if arr.size == 0:
        arr = np.zeros((0, len(header)))
    return header, arr


@dataclass
class TaskResult:
    """One optimisation run of a set: its folder, summary.json and (lazily) its CSVs."""
    set_name: str
    label: str
    folder: Path
    summary: Dict[str, Any]
    _samples: Optional[np.ndarray] = field(default=None, repr=False)
    _history: Optional[Tuple[List[str], np.ndarray]] = field(default=None, repr=False)
    _stations: Optional[Tuple[List[str], np.ndarray, List[List[str]]]] = field(default=None, repr=False)
    _trajectory: Optional[Tuple[List[str], np.ndarray]] = field(default=None, repr=False)
    #: the folder read back and checked (:func:`pathopt.result_folder.read_result`); its arrays are used
    result: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        r = self.result
        if r is not None:
            self._samples = np.column_stack([np.asarray(r.sample_segments, dtype=float), r.u, r.samples])
            self._trajectory = r.trajectory

    @property
    def history(self) -> Tuple[List[str], np.ndarray]:
        """history.csv: header and array (iteration, delta_deg, J, length_m, R, accepted, shorter)."""
        if self._history is None:
            p = self.folder / "history.csv"
            self._history = _read_numeric(p) if p.exists() else (
                ["iteration", "delta_deg", "J", "length_m", "R", "accepted", "shorter_than_cubic"], np.zeros((0, 7)))
        return self._history

    @property
    def samples(self) -> Optional[np.ndarray]:
        """samples.csv as an array: segment, u, q1..qn [deg]; None if absent."""
        if self._samples is None:
            p = self.folder / "samples.csv"
            if not p.exists():
                return None
            self._samples = _read_numeric(p)[1]
        return self._samples

    @property
    def targets_deg(self) -> Optional[np.ndarray]:
        """The targets (rows of stations.csv of kind "target"), degrees; None if absent."""
        if self.result is not None:
            return self.result.targets
        p = self.folder / "stations.csv"
        if not p.exists():
            return None
        if self._stations is None:
            self._stations = _read_csv(p)
        header, arr, raw = self._stations
        k = header.index("kind")
        rows = [i for i, r in enumerate(raw) if r[k] == "target"]
        return arr[rows, 3:]

    @property
    def trajectory(self) -> Optional[Tuple[List[str], np.ndarray]]:
        """trajectory.csv: header (t, q1..qn, qd1..qdn, qdd1..qddn) and array [s, deg, deg/s,
        deg/s^2]; None if absent (an untimed run)."""
        if self._trajectory is None:
            p = self.folder / "trajectory.csv"
            if not p.exists():
                return None
            self._trajectory = _read_numeric(p)
        return self._trajectory

    @property
    def length(self) -> float:
        return float(self.summary["length_m"])

    @property
    def cycle_time(self) -> Optional[float]:
        """The optimised path's time-optimal cycle time [s]; None when not timed."""
        return _num(self.summary.get("cycle_time_s"))

    @property
    def seconds(self) -> float:
        return float(self.summary.get("seconds", float("nan")))


@dataclass
class SetResult:
    """All runs of one target set (same targets, same robot), and what they share."""
    name: str
    tasks: List[TaskResult]
    robot: Optional[_core.Robot] = None
    robot_error: str = ""

    @property
    def first(self) -> Dict[str, Any]:
        return self.tasks[0].summary

    @property
    def baselines(self) -> Dict[str, Dict[str, Any]]:
        return self.first.get("baselines", {})

    @property
    def targets_rad(self) -> Optional[np.ndarray]:
        for t in self.tasks:
            q = t.targets_deg
            if q is not None and len(q) >= 2:
                return np.ascontiguousarray(np.radians(q))
        return None

    @property
    def num_segments(self) -> int:
        return len(self.first.get("segments", []))

    @property
    def dof(self) -> int:
        q = self.targets_rad
        return 0 if q is None else q.shape[1]

    def cubic(self) -> float:
        return float(self.first.get("cubic", self.baselines.get("cubic", {}).get("total_m", float("nan"))))

    def quintic(self) -> float:
        return float(self.first.get("quintic", self.baselines.get("quintic", {}).get("total_m", float("nan"))))

    @property
    def timed(self) -> Optional[Dict[str, Any]]:
        """The first summary that carries MoveJ's time (the set's timing reference), else None."""
        for t in self.tasks:
            if _num(t.summary.get("movej_time_s")) is not None:
                return t.summary
        return None

    def movej_time(self) -> Optional[float]:
        """MoveJ's cycle time [s] (closed form, stopping at every target); None when not timed."""
        return None if self.timed is None else _num(self.timed["movej_time_s"])

    def baseline_cycle_time(self, kind: str) -> Optional[float]:
        """A baseline's cycle time [s] (linear = MoveJ stopping at every target; cubic, quintic fly
        through them); None when not timed."""
        src = self.timed or self.first
        return _num(src.get("baselines", {}).get(kind, {}).get("cycle_time_s"))


def load_results(out_dir: Union[str, os.PathLike]) -> List[SetResult]:
    """Every ``out_dir/results/<set>/<task>/``, each read back and checked
    (:func:`pathopt.result_folder.read_result`: a damaged folder is refused, naming its file), grouped
    by set (``summary["set"]`` or the folder name) and sorted by name; tasks labelled
    ``summary["label"]`` or the folder."""
    out = Path(out_dir)
    root = out / "results"
    groups: Dict[str, List[TaskResult]] = {}
    from pathopt.result_folder import read_result
    for path in sorted(root.glob("*/*/summary.json")):
        res = read_result(path.parent)  # every task folder checked whole: a damaged one is refused by name
        summary = res.summary
        set_name = str(summary.get("set") or path.parent.parent.name)
        label = str(summary.get("label") or path.parent.name)
        groups.setdefault(set_name, []).append(TaskResult(set_name, label, path.parent, summary, result=res))
    sets = []
    for name in sorted(groups, key=_natural_key):
        tasks = sorted(groups[name], key=lambda t: _natural_key(t.label))
        labels = [t.label for t in tasks]
        for t in tasks:  # the same label twice in a set (seeds): tell them apart
            if labels.count(t.label) > 1:
                t.label = f"{t.label} ({t.folder.name})"
        s = SetResult(name, tasks)
        try:
            s.robot = _load_robot(tasks[0].summary, out)
        except (ValueError, OSError, KeyError) as e:
            s.robot_error = str(e)
        sets.append(s)
    return sets


def _natural_key(s: str):
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", s)]


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s).strip("_") or "set"


# --------------------------------------------------------------------------------------------
# The tables of one set

def _bound_segments(s: SetResult) -> Optional[np.ndarray]:
    q = s.targets_rad
    if s.robot is None or q is None:
        return None
    return np.asarray(_core.straight_line_bound(s.robot, q).segments)


def segment_table(s: SetResult) -> Table:
    """Tables 6, 7, 10: per-segment length [m] of the straight-line bound, every baseline and
    every method (rows), segments as columns, and the total."""
    n = s.num_segments
    header = ["path"] + [f"{k + 1}->{k + 2}" for k in range(n)] + ["total"]
    rows = []
    bound = _bound_segments(s)
    if bound is not None and len(bound) == n:
        rows.append([BOUND, *bound.tolist(), float(bound.sum())])
    else:
        rows.append([BOUND, *([None] * n), float(s.first.get("straight_line_bound_m", float("nan")))])
    for kind in BASELINES:
        b = s.baselines.get(kind)
        if b:
            rows.append([kind, *b["segments_m"], float(b["total_m"])])
    for t in s.tasks:
        seg = [float(v) for v in t.summary.get("segments", [])]
        rows.append([t.label, *seg, t.length])
    per_method = "; ".join(f"`{m}` at {_setting(ts, 'density')} samples per station interval, "
                           f"{_setting(ts, 'nodes')} nodes per segment" for m, ts in method_groups(s))
    return Table(f"segments_{_slug(s.name)}", f"Per-segment TCP path length [m], {s.name}", header, rows,
                 note=f"Baselines at {s.first.get('density')} samples per segment; {per_method}.")


def segment_times_table(s: SetResult) -> Table:
    """Per-segment cycle time [s]: MoveJ's (closed form, stopping at every target), and every timed
    method's (``segment_cycle_times_s``, stopping at every target) with its budget per segment
    (``segment_time_budget_s``) when it ran under one; segments as columns, and the total."""
    n = s.num_segments
    header = ["path"] + [f"{k + 1}->{k + 2}" for k in range(n)] + ["total"]
    rows: List[List[Any]] = []
    movej = s.movej_time()
    if movej is not None:
        seg = _movej_segments(s)
        rows.append(["MoveJ", *(seg.tolist() if seg is not None else [None] * n), movej])
    for t in s.tasks:
        for key, label in (("segment_cycle_times_s", t.label), ("segment_time_budget_s", f"{t.label} budget")):
            v = t.summary.get(key)
            if isinstance(v, list) and len(v) == n:
                rows.append([label, *[float(x) for x in v], float(sum(v))])
    return Table(f"segment_times_{_slug(s.name)}", f"Per-segment cycle time [s], {s.name}", header, rows,
                 note="Time-optimal under the axis limits (see the table of the set), at rest at every target. "
                      "MoveJ: the straight joint line, the slowest joint's trapezoid; budget: the longest time the "
                      "optimiser allowed the segment.")


def _movej_segments(s: SetResult) -> Optional[np.ndarray]:
    """MoveJ's time per segment [s] under the limits of the timed summary (the robot's, scaled by
    its vel_scale and acc_scale); None when the robot or targets are missing or the sum disagrees
    with the summary's ``movej_time_s`` (a robot file changed since)."""
    q, ts = s.targets_rad, s.timed
    if s.robot is None or q is None or ts is None or not s.robot.max_velocity.size:
        return None
    try:
        limits = _core.axis_limits(s.robot, float(ts.get("vel_scale", 1.0)), float(ts.get("acc_scale", 1.0)))
        seg = np.asarray(_core.movej_times(q, limits)).ravel()
    except (_core.Error, ValueError, TypeError):
        return None
    total = _num(ts.get("movej_time_s"))
    if total is None or len(seg) != s.num_segments or abs(seg.sum() - total) > 1e-9 * max(1.0, total):
        return None
    return seg


def _diff(length: float, ref: float) -> Tuple[float, float]:
    d = length - ref
    return d, (100.0 * d / ref if ref else float("nan"))


def _set_rows(s: SetResult) -> List[List[Any]]:
    cubic, quintic = s.cubic(), s.quintic()
    movej_len = _num(s.baselines.get("linear", {}).get("total_m"))
    movej_t = s.movej_time()
    rows = []
    entries: List[Tuple[str, float, Optional[float], Optional[float], Optional[float], Optional[int]]] = []
    for kind in BASELINES:
        b = s.baselines.get(kind)
        if b:
            entries.append((kind, float(b["total_m"]), s.baseline_cycle_time(kind), None,
                            float(b.get("max_limit_violation_deg", float("nan"))), None))
    refs = [(cubic, quintic, movej_len, movej_t)] * len(entries)
    for t in s.tasks:  # each task against the baselines of its own summary (methods may differ in density)
        own = t.summary.get("baselines", {})
        refs.append((_num(own.get("cubic", {}).get("total_m")) or cubic,
                     _num(own.get("quintic", {}).get("total_m")) or quintic,
                     _num(own.get("linear", {}).get("total_m")) or movej_len,
                     _num(t.summary.get("movej_time_s")) or movej_t))
        entries.append((t.label, t.length, t.cycle_time, t.seconds,
                        float(t.summary.get("max_limit_violation_deg", float("nan"))), t.summary.get("evaluations")))
    for (path, length, cycle, seconds, viol, evals), (c, q5, mlen, mt) in zip(entries, refs):
        dc, pc = _diff(length, c)
        dq, pq = _diff(length, q5)
        rows.append([s.name, path, length, cycle, _ratio(cycle, mt), _ratio(length, mlen), seconds, evals,
                     dc, pc, dq, pq, viol])
    return rows


SET_HEADER = ["set", "path", "length_m", "cycle_time_s", "cycle_time_vs_movej", "length_vs_movej", "seconds",
              "evaluations", "vs_cubic_m", "vs_cubic_pct", "vs_quintic_m", "vs_quintic_pct",
              "max_limit_violation_deg"]


def _fmt_list(v: Any) -> str:
    return "[" + ", ".join(f"{float(x):g}" for x in v) + "]" if isinstance(v, list) else "?"


def timing_note(sets: Sequence[SetResult]) -> str:
    """How the cycle times of ``sets`` were timed: the methods' and the baselines' timing, and the
    axis limits of each set (speeds, accelerations, and whether those are assumed)."""
    how: List[str] = []
    limits: Dict[str, List[str]] = {}
    untimed: List[str] = []
    for s in sets:
        ts = s.timed
        if ts is None:
            untimed.append(s.name)
            continue
        for t in s.tasks:
            sentence = t.summary.get("timing")
            if t.cycle_time is not None and sentence and f"methods: {sentence}" not in how:
                how.append(f"methods: {sentence}")
        for kind in BASELINES:
            b = s.baselines.get(kind, {})
            if "timing" in b and f"{kind}: {b['timing']}" not in how:
                how.append(f"{kind}: {b['timing']}")
        text = (f"max speed {_fmt_list(ts.get('max_velocity_deg_s'))} deg/s, max acceleration "
                f"{_fmt_list(ts.get('max_acceleration_deg_s2'))} deg/s^2")
        if ts.get("acceleration_assumed"):
            text += (f" (accelerations ASSUMED: {_core.ASSUMED_ACCELERATION_PER_SPEED:g} x speed per second, the "
                     "robot gives none)")
        limits.setdefault(text, []).append(s.name)
    if not limits:
        return ("No cycle times: these results carry no timing (a robot without axis speeds, or written before "
                "pathopt timed paths).")
    note = ("cycle_time_s: " + "; ".join(how) + ". cycle_time_vs_movej: cycle time / MoveJ's time (the straight "
            "joint line, stopping at every target, closed form); length_vs_movej: length / MoveJ's (linear) length. "
            "Limits: " + "; ".join(f"{', '.join(names)}: {text}" for text, names in limits.items()) + ".")
    if untimed:
        note += f" Not timed (empty cells): {', '.join(untimed)}."
    return note


def set_table(sets: Sequence[SetResult]) -> Table:
    """Table 11: per set, every baseline and method: length [m], cycle time [s] and its ratio to
    MoveJ's, length / MoveJ's length, computation time [s], evaluations, difference to the cubic
    and the quintic spline [m, %], largest limit violation. Cycle times of untimed results are
    empty cells."""
    rows = [r for s in sets for r in _set_rows(s)]
    return Table("sets", "Length, cycle time and difference to the baselines per set (Table 11)", SET_HEADER, rows,
                 note="vs_*: path minus baseline; negative = shorter. seconds: the optimiser's wall-clock time. "
                      + timing_note(sets))


def _geomean(values: Sequence[float]) -> float:
    v = np.asarray(values, dtype=float)
    if len(v) == 0 or np.any(v <= 0):
        return float("nan")
    return float(np.exp(np.mean(np.log(v))))


TOTALS_HEADER = ["path", "sets", "total_m", "total_cycle_time_s", "total_cycle_time_vs_movej", "mean_m",
                 "geomean_m", "total_seconds", "total_vs_cubic_pct", "mean_vs_cubic_pct", "geomean_ratio_to_cubic"]


def totals_table(sets: Sequence[SetResult]) -> Table:
    """Table 12: per path over all sets that have it: total, mean and geometric mean of the
    lengths [m], total cycle time [s] and its ratio to MoveJ's total (empty unless every one of
    those sets is timed), total computation time [s], the total's difference to the cubic total
    [%], the mean of the per-set differences [%] and the geometric mean of length / cubic."""
    col = {h: i for i, h in enumerate(SET_HEADER)}
    per: Dict[str, List[Tuple[float, float, float, float, float]]] = {}
    order: List[str] = []
    for s in sets:
        movej = s.movej_time()
        for r in _set_rows(s):
            path = r[col["path"]]
            if path not in per:
                per[path] = []
                order.append(path)
            per[path].append((r[col["length_m"]], math.nan if r[col["seconds"]] is None else r[col["seconds"]],
                              s.cubic(), math.nan if r[col["cycle_time_s"]] is None else r[col["cycle_time_s"]],
                              math.nan if movej is None else movej))
    rows = []
    for path in order:
        L, T, C, CT, M = (np.array([v[k] for v in per[path]], dtype=float) for k in range(5))
        total_t = None if np.all(np.isnan(T)) else float(np.nansum(T))
        timed = bool(np.all(np.isfinite(CT)) and np.all(np.isfinite(M)))
        total_ct = float(CT.sum()) if timed else None
        with np.errstate(invalid="ignore", divide="ignore"):  # a set of identical targets: cubic 0, NaN
            rows.append([path, len(L), float(L.sum()), total_ct, _ratio(total_ct, float(M.sum()) if timed else None),
                         float(L.mean()), _geomean(L), total_t,
                         100.0 * (L.sum() - C.sum()) / C.sum(), float(np.mean(100.0 * (L - C) / C)),
                         _geomean(L / C)])
    return Table("totals", "Over all sets (Table 12)", TOTALS_HEADER, rows,
                 note="A path's figures are over the sets that have it; its cycle time only when every one of them "
                      "is timed. total_cycle_time_vs_movej: total cycle time / the total of MoveJ's times. "
                      + timing_note(sets))


def _method_of(t: TaskResult) -> str:
    """The method a task ran: ``method_label`` of its summary (``pathopt run`` writes it; the
    folder label adds ``-seed<k>``), else its label."""
    return str(t.summary.get("method_label") or t.label)


def method_groups(s: SetResult) -> List[Tuple[str, List[TaskResult]]]:
    """The tasks of ``s`` per method (its seeds), methods in the order they first appear."""
    groups: Dict[str, List[TaskResult]] = {}
    for t in s.tasks:
        groups.setdefault(_method_of(t), []).append(t)
    return list(groups.items())


def _setting(tasks: Sequence[TaskResult], key: str) -> str:
    """A setting of a method's tasks: the one value, or every value when the seeds differ."""
    vals: List[str] = []
    for t in tasks:
        v = t.summary.get(key)
        text = "" if v is None else (f"{v:g}" if isinstance(v, float) else str(v))
        if text not in vals:
            vals.append(text)
    return " / ".join(vals) if vals != [""] else ""


#: Settings shown per method in report.md: those of every method, then per optimiser family.
COMMON_SETTINGS = ("method", "shape", "nodes", "density", "time_budget", "creg")
ANNEAL_SETTINGS = ("iterations", "delta0_deg", "delta_min_deg", "temperature")
NLOPT_SETTINGS = ("maxtime", "maxeval", "global_starts", "restarts", "coarse_density")


def settings_table(sets: Sequence[SetResult]) -> Table:
    """Per set and method, the settings its tasks ran with (from their summaries, so a method run
    with 10 nodes says 10), the seeds, and the optimiser's own settings."""
    rows = []
    for s in sets:
        for m, ts in method_groups(s):
            family = ANNEAL_SETTINGS if _setting(ts, "method") == "anneal" else NLOPT_SETTINGS
            own = ", ".join(f"{k} {_setting(ts, k)}" for k in family if _setting(ts, k) != "")
            seeds = ", ".join(str(t.summary.get("seed", "?")) for t in ts)
            rows.append([s.name, m, *(_setting(ts, k) for k in COMMON_SETTINGS), seeds, own])
    return Table("settings", "Settings per method", ["set", "method label", "optimiser", "shape", "nodes per segment",
                                                     "density per station interval", "time budget", "creg",
                                                     "seeds", "optimiser settings"], rows,
                 note="From each task's summary.json; a value differing between the seeds of one method is shown "
                      "as a / b.")


SUMMARY_STATS = (("length_m", "length [m]"), ("length_vs_movej", "length / MoveJ's"),
                 ("vs_cubic_pct", "vs cubic [%]"), ("cycle_time_s", "cycle time [s]"),
                 ("cycle_time_vs_movej", "cycle time / MoveJ's"), ("evaluations", "evaluations"),
                 ("seconds", "seconds"))


def _stats(values: Sequence[Optional[float]]) -> Tuple[Optional[float], Optional[float], Optional[float]]:
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not v:
        return None, None, None
    return float(np.mean(v)), min(v), max(v)


def summary_table(sets: Sequence[SetResult]) -> Table:
    """The summary a study opens with: per set, MoveJ and the cubic spline, then per method the
    mean, min and max over its seeds of length [m], length / MoveJ's, difference to the cubic
    spline [%], cycle time [s] and its ratio to MoveJ's, evaluations and seconds."""
    header = ["set", "path", "seeds"] + [f"{k}_{st}" for k, _ in SUMMARY_STATS for st in ("mean", "min", "max")]
    rows = []
    for s in sets:
        movej_len = _num(s.baselines.get("linear", {}).get("total_m"))
        movej_t, cubic = s.movej_time(), s.cubic()
        for kind, label in (("linear", "MoveJ (linear)"), ("cubic", "cubic")):
            b = s.baselines.get(kind)
            if not b:
                continue
            L, ct = float(b["total_m"]), s.baseline_cycle_time(kind)
            vals = [L, _ratio(L, movej_len), _diff(L, cubic)[1], ct, _ratio(ct, movej_t), None, None]
            rows.append([s.name, label, None] + [x for v in vals for x in (v, v, v)])
        for m, ts in method_groups(s):
            per = []
            for t in ts:  # each task against the baselines of its own summary (its own density)
                own = t.summary.get("baselines", {})
                t_movej = _num(own.get("linear", {}).get("total_m")) or movej_len
                t_cubic = _num(own.get("cubic", {}).get("total_m")) or cubic
                t_time = _num(t.summary.get("movej_time_s")) or movej_t
                per.append([t.length, _ratio(t.length, t_movej), _diff(t.length, t_cubic)[1], t.cycle_time,
                            _ratio(t.cycle_time, t_time), _num(t.summary.get("evaluations")),
                            _num(t.summary.get("seconds"))])
            rows.append([s.name, m, len(ts)] + [x for k in range(len(SUMMARY_STATS)) for x in _stats([p[k] for p in per])])
    return Table("summary", "Summary: per set and method, mean (min to max) over the seeds", header, rows,
                 note="length / MoveJ's and cycle time / MoveJ's: below 1 is shorter / faster than MoveJ (the straight "
                      "joint line, stopping at every target). vs cubic: length minus the cubic spline's, per cent of it "
                      "(negative: shorter); each task against the baselines of its own summary.json. seconds: the "
                      "optimiser's wall-clock time. Every task in `tables/sets.csv` and the tasks table of its set.")


def summary_markdown(table: Table) -> str:
    """The summary table in Markdown: one column per quantity, ``mean (min to max)`` when the
    seeds differ."""
    head = ["set", "path", "seeds"] + [name for _, name in SUMMARY_STATS]
    digits = {"length_m": 4, "length_vs_movej": 4, "vs_cubic_pct": 2, "cycle_time_s": 3, "cycle_time_vs_movej": 4,
              "evaluations": 0, "seconds": 2}
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table.rows:
        cells = [str(r[0]), str(r[1]), "" if r[2] is None else str(r[2])]
        for k, (key, _) in enumerate(SUMMARY_STATS):
            mean, lo, hi = r[3 + 3 * k: 6 + 3 * k]
            d = digits[key]
            if mean is None:
                cells.append("")
            elif lo == hi:
                cells.append(f"{mean:.{d}f}")
            else:
                cells.append(f"{mean:.{d}f} ({lo:.{d}f} to {hi:.{d}f})")
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def tasks_table(s: SetResult) -> Table:
    """Per task of ``s``: method, seed, length [m], cycle time [s], evaluations, seconds, status and
    where its history is (the history itself is in the CSVs, not in report.md)."""
    rows = [[t.label, _method_of(t), t.summary.get("seed"), t.length, t.cycle_time, t.summary.get("evaluations"),
             t.seconds, t.summary.get("status", ""), f"tables/history_{_slug(t.set_name)}_{_slug(t.label)}.csv"]
            for t in s.tasks]
    return Table(f"tasks_{_slug(s.name)}", f"Tasks, {s.name}", ["task", "method", "seed", "length_m", "cycle_time_s",
                                                                "evaluations", "seconds", "status", "history"], rows)


def history_table(t: TaskResult) -> Table:
    """Table 8: the optimiser's history, one row per recorded evaluation (annealing: per
    iteration): delta [deg], J, L [m], Creg·R, accepted, shorter than the cubic spline."""
    header, h = t.history
    creg = float(t.summary.get("creg", 0.0))
    col = {n: i for i, n in enumerate(header)}
    rows = []
    for k, r in enumerate(h):
        rows.append([k, int(r[col["iteration"]]), float(r[col["delta_deg"]]), float(r[col["J"]]),
                     float(r[col["length_m"]]), creg * float(r[col["R"]]), bool(r[col["accepted"]]),
                     bool(r[col["shorter_than_cubic"]])])
    return Table(f"history_{_slug(t.set_name)}_{_slug(t.label)}", f"History of {t.label}, {t.set_name} (Table 8)",
                 ["evaluation", "iteration", "delta_deg", "J", "length_m", "creg_R", "accepted", "shorter_than_cubic"],
                 rows)


def beats_cubic_table(t: TaskResult, cubic: float) -> Table:
    """Table 9: the recorded evaluations whose path is shorter than the cubic spline, with the
    gain [m, %] and whether the evaluation improved on the best J so far."""
    header, h = t.history
    col = {n: i for i, n in enumerate(header)}
    rows = []
    best = math.inf
    for k, r in enumerate(h):
        J, L = float(r[col["J"]]), float(r[col["length_m"]])
        improved = J < best
        best = min(best, J)
        if bool(r[col["shorter_than_cubic"]]):
            d, p = _diff(L, cubic)
            rows.append([k, int(r[col["iteration"]]), L, J, d, p, improved])
    return Table(f"beats_cubic_{_slug(t.set_name)}_{_slug(t.label)}",
                 f"Evaluations of {t.label} shorter than the cubic spline, {t.set_name} (Table 9)",
                 ["evaluation", "iteration", "length_m", "J", "vs_cubic_m", "vs_cubic_pct", "new_best"], rows)


def _travel_deg(samples: np.ndarray) -> np.ndarray:
    """Per joint, sum of |dq| over consecutive samples within each segment [deg]."""
    seg = samples[:, 0]
    q = samples[:, 2:]
    d = np.abs(np.diff(q, axis=0))
    same = seg[1:] == seg[:-1]
    return d[same].sum(axis=0)


def joints_table(s: SetResult) -> Table:
    """Joint travel per joint [deg] (baselines: sampled at the set's density per segment;
    methods: from samples.csv) and the largest sampled joint-limit violation [deg]."""
    n = s.dof
    header = ["path"] + [f"travel_q{j + 1}_deg" for j in range(n)] + ["travel_total_deg", "max_limit_violation_deg"]
    rows = []
    q = s.targets_rad
    density = int(s.first.get("density", 320))
    for kind in BASELINES:
        b = s.baselines.get(kind)
        if not b:
            continue
        if q is not None and not (kind == "quintic" and len(q) < 3):
            tr = np.degrees(_core.joint_travel(_core.JointSpline(_core.parse_interpolation(kind), q), density))
            rows.append([kind, *tr.tolist(), float(tr.sum()), float(b.get("max_limit_violation_deg", float("nan")))])
    for t in s.tasks:
        smp = t.samples
        if smp is None:
            continue
        tr = _travel_deg(smp)
        rows.append([t.label, *tr.tolist(), float(tr.sum()), float(t.summary.get("max_limit_violation_deg", float("nan")))])
    return Table(f"joints_{_slug(s.name)}", f"Joint travel and joint limits, {s.name}", header, rows,
                 note="Travel: sum of |dq| over the sampled path, per joint. Violation: how far the sampled path "
                      "leaves the joint limits (0 = inside).")


def convergence_table(robot: _core.Robot, targets, densities: Sequence[int] = (80, 160, 320, 640),
                      nodes: int = 20) -> Table:
    """Table 4: total length [m] against the evaluation density of the cubic, quintic and
    linear spline through ``targets`` (N x n, RADIANS; density = samples per segment) and of the
    paper's "optimised" path with ``nodes`` collinear internal nodes per segment (= linear joint
    interpolation, density = samples per station interval, i.e. ``density * (nodes + 1)`` per
    segment)."""
    q = np.ascontiguousarray(np.asarray(targets, dtype=float))
    splines = {k: _core.JointSpline(_core.parse_interpolation(k), q) for k in BASELINES
               if not (k == "quintic" and len(q) < 3)}
    rows = []
    for d in densities:
        row = [int(d)]
        for k in ("cubic", "quintic", "linear"):
            row.append(_core.path_length(robot, splines[k], int(d)).total if k in splines else None)
        row.append(_core.path_length(robot, splines["linear"], int(d) * (nodes + 1)).total)
        rows.append(row)
    return Table(f"convergence_{_slug(robot.name)}", f"Length against density, {robot.name} (Table 4)",
                 ["density", "cubic_m", "quintic_m", "linear_m", "optimized_paper_m"], rows,
                 note=f"density: samples per segment (cubic, quintic, linear); per station interval for the paper's "
                      f"\"optimized\" path ({nodes} collinear nodes per segment = linear joint interpolation).")


# --------------------------------------------------------------------------------------------
# Figures

_COLORS = {"cubic": "#1f77b4", "quintic": "#ff7f0e", "linear": "#7f7f7f", BOUND: "#000000"}
_METHOD_COLORS = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#d62728"]  # red: limits


def _method_color(i: int) -> str:
    return _METHOD_COLORS[i % len(_METHOD_COLORS)]


def _new_figure(w: float, h: float):
    from matplotlib.figure import Figure
    return Figure(figsize=(w, h), dpi=110, layout="constrained")


def _legend_outside(fig, fontsize: int = 8):
    """The legend of a one-axes figure to the right of the axes, clear of the data (constrained
    layout makes room for it)."""
    return fig.legend(loc="outside right upper", fontsize=fontsize)


def _best_per_method(s: SetResult) -> List[Tuple[int, TaskResult, int]]:
    """Per method, (colour index, its shortest task with samples, number of seeds): what a figure
    draws where the seeds of one method would overlap."""
    out = []
    for i, (m, ts) in enumerate(method_groups(s)):
        with_samples = [t for t in ts if t.samples is not None]
        if with_samples:
            out.append((i, min(with_samples, key=lambda t: t.length), len(ts)))
    return out


def _save(fig, stem: Path) -> List[Path]:
    out = []
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        meta = {"Software": "pathopt"} if fmt == "png" else {"Date": None}
        fig.savefig(buf, format=fmt, metadata=meta)
        out.append(atomic_write(stem.with_suffix("." + fmt), buf.getvalue()))
    return out


def _thin(n: int, max_points: int) -> np.ndarray:
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_points).round().astype(int))


def _path_parameter(samples: np.ndarray) -> np.ndarray:
    """The global path parameter of samples.csv rows (target k at u = k): its ``u`` column when
    that is already global (segment s spans u = s..s+1), else segment + u."""
    seg, u = samples[:, 0], samples[:, 1]
    if np.all(u >= seg - 1e-9) and np.all(u <= seg + 1 + 1e-9):
        return u
    return seg + u


def _joint_origins(robot: _core.Robot, q: np.ndarray) -> np.ndarray:
    """(n + 1) x 3: the base, the frame after each joint but the last, and the TCP at configuration q
    [rad] (:meth:`pathopt.Robot.joint_origins`, along the KDL chain: DH and URDF robots alike)."""
    return np.asarray(robot.joint_origins(np.ascontiguousarray(np.asarray(q, dtype=float)[None, :])))[0]


def _set_axes_equal(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c = (lo + hi) / 2
    r = max(float((hi - lo).max()) / 2, 1e-3) * 1.05
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))


def figure_paths_3d(s: SetResult, stem: Path, max_points: int = 1500) -> List[Path]:
    """3D TCP paths of MoveJ (the straight joint line), the cubic and quintic spline and every
    method (of several seeds the shortest), the targets numbered and the robot as a stick figure at
    each target; equal axis scales, the legend beside the axes."""
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3d projection)
    q = s.targets_rad
    if s.robot is None or q is None:
        return []
    robot = s.robot
    fig = _new_figure(8.0, 7.0)
    ax = fig.add_subplot(projection="3d")
    allpts = []
    per_seg = max(8, min(200, int(s.first.get("density", 320)) * (int(s.first.get("nodes", 20)) + 1)))
    for kind in ("linear", "cubic", "quintic"):
        if kind == "quintic" and len(q) < 3:
            continue
        spline = _core.JointSpline(_core.parse_interpolation(kind), q)
        u = np.linspace(0.0, len(q) - 1.0, per_seg * (len(q) - 1) + 1)
        P = np.asarray(robot.tcp_positions(np.ascontiguousarray(spline.evaluate(u))))
        allpts.append(P)
        name = "MoveJ (linear)" if kind == "linear" else kind
        ax.plot(P[:, 0], P[:, 1], P[:, 2], color=_COLORS[kind], lw=1.2, ls=":" if kind == "linear" else "--",
                label=f"{name} ({s.baselines.get(kind, {}).get('total_m', float('nan')):.3f} m)")
    for i, t, seeds in _best_per_method(s):
        smp = t.samples
        idx = _thin(len(smp), max_points)
        P = np.asarray(robot.tcp_positions(np.ascontiguousarray(np.radians(smp[idx, 2:]))))
        allpts.append(P)
        best = f", shortest of {seeds} seeds" if seeds > 1 else ""
        ax.plot(P[:, 0], P[:, 1], P[:, 2], color=_method_color(i), lw=1.8,
                label=f"{_method_of(t)} ({t.length:.3f} m{best})")
    T = np.asarray(robot.tcp_positions(q))
    for k, qk in enumerate(q):
        O = _joint_origins(robot, qk)
        allpts.append(O)
        ax.plot(O[:, 0], O[:, 1], O[:, 2], color="0.55", lw=1.0, alpha=0.45, marker="o", ms=2)
    ax.scatter(T[:, 0], T[:, 1], T[:, 2], color="k", s=18, depthshade=False, label="targets")
    for k, p in enumerate(T):
        ax.text(p[0], p[1], p[2], f" {k + 1}", fontsize=9, fontweight="bold")
    _set_axes_equal(ax, np.vstack(allpts))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"TCP paths, {s.name} ({robot.name}); grey: the arm at each target")
    _legend_outside(fig, fontsize=8)
    return _save(fig, stem)


def convergence_ylim(histories: Sequence[np.ndarray], references: Sequence[float],
                     bound: Optional[float]) -> Tuple[float, float, int]:
    """Y range of a convergence chart [m] and how many evaluations lie above it. The top is the
    worst reference (the baselines, each history's start), not the worst evaluation: line searches
    probe far outside the joint limits, where the penalty makes J a million metres."""
    allJ = np.concatenate([np.asarray(h, dtype=float) for h in histories])
    lo = min(float(np.min(allJ)), bound if bound else np.inf)
    hi = max([float(h[0]) for h in histories if len(h)] + list(references))
    pad = 0.05 * (hi - lo if hi > lo else 1.0)
    return lo - pad, hi + pad, int(np.count_nonzero(allJ > hi + pad))


def figure_convergence(s: SetResult, stem: Path, max_points: int = 2500) -> List[Path]:
    """J against the recorded evaluation for every method (best so far as a line, every
    evaluation as dots), cubic and linear lengths for reference; log x axis."""
    fig = _new_figure(8.0, 4.8)
    ax = fig.add_subplot()
    ys = []
    for i, t in enumerate(s.tasks):
        header, h = t.history
        if len(h) == 0:
            continue
        J = h[:, header.index("J")]
        x = np.arange(1, len(J) + 1)
        idx = _thin(len(J), max_points)  # SVG size: thousands of NLopt evaluations
        ax.plot(x[idx], J[idx], ".", color=_method_color(i), ms=2, alpha=0.35)
        ax.plot(x[idx], np.minimum.accumulate(J)[idx], color=_method_color(i), lw=1.8,
                label=f"{t.label}: best J so far ({len(J)} evaluations)")
        ys.append(J)
    for kind in ("cubic", "linear"):
        b = s.baselines.get(kind)
        if b:
            ax.axhline(b["total_m"], color=_COLORS[kind], ls="--", lw=1, label=f"{kind} length")
    bound = s.first.get("straight_line_bound_m")
    if bound:
        ax.axhline(bound, color="k", ls=":", lw=1, label=BOUND)
    ax.set_xscale("log")
    off_chart = 0
    if ys:
        refs = [b["total_m"] for b in (s.baselines.get(k) for k in ("cubic", "linear")) if b]
        low, high, off_chart = convergence_ylim(ys, refs, bound)
        ax.set_ylim(low, high)
    ax.set_xlabel("evaluation (1-based; annealing: iteration + 1)"
                  + (f"\n{off_chart} evaluations above the chart: line-search probes beyond the joint limits, penalised"
                     if off_chart else ""))
    ax.set_ylabel("J = L + Creg R + penalties [m]")
    ax.set_title(f"Convergence, {s.name}")
    ax.grid(True, which="both", alpha=0.3)
    _legend_outside(fig, fontsize=8)
    return _save(fig, stem)


def figure_segments(s: SetResult, stem: Path) -> List[Path]:
    """Grouped bars: per-segment length of the bound, the baselines and every method."""
    tab = segment_table(s)
    n = s.num_segments
    fig = _new_figure(max(7.0, 0.9 * n + 2), 4.5)
    ax = fig.add_subplot()
    rows = [r for r in tab.rows if r[1] is not None]
    w = 0.8 / max(1, len(rows))
    x = np.arange(n)
    mi = 0
    for i, r in enumerate(rows):
        name = r[0]
        if name in _COLORS:
            c = _COLORS[name]
        else:
            c = _method_color(mi)
            mi += 1
        ax.bar(x + (i - (len(rows) - 1) / 2) * w, r[1:1 + n], w, color=c, label=f"{name} ({r[-1]:.3f} m)")
    ax.set_xticks(x, tab.header[1:1 + n])
    ax.set_xlabel("segment (target -> target)")
    ax.set_ylabel("TCP path length [m]")
    ax.set_title(f"Length per segment, {s.name}")
    ax.grid(True, axis="y", alpha=0.3)
    _legend_outside(fig, fontsize=8)
    return _save(fig, stem)


def figure_joints(s: SetResult, stem: Path, max_points: int = 2000) -> List[Path]:
    """Joint angles [deg] against the path parameter (target k at u = k) for every method, the
    cubic and quintic spline thin, the joint limits as red lines."""
    q = s.targets_rad
    n = s.dof
    if n == 0:
        return []
    cols = 3 if n > 4 else 2 if n > 1 else 1
    nrows = int(math.ceil(n / cols))
    fig = _new_figure(4.0 * cols, 2.8 * nrows)
    axes = fig.subplots(nrows, cols, squeeze=False)
    lower = upper = None
    if s.robot is not None:
        lower, upper = np.degrees(np.asarray(s.robot.lower)), np.degrees(np.asarray(s.robot.upper))
    U = np.linspace(0.0, len(q) - 1.0, 100 * (len(q) - 1) + 1)
    base = {}
    for kind in ("cubic", "quintic"):
        if not (kind == "quintic" and len(q) < 3):
            base[kind] = np.degrees(_core.JointSpline(_core.parse_interpolation(kind), q).evaluate(U))
    for j in range(nrows * cols):
        ax = axes[j // cols][j % cols]
        if j >= n:
            ax.set_visible(False)
            continue
        for kind, Q in base.items():
            ax.plot(U, Q[:, j], color=_COLORS[kind], lw=0.9, ls="--", label=kind)
        for i, t in enumerate(s.tasks):
            smp = t.samples
            if smp is None:
                continue
            idx = _thin(len(smp), max_points)
            ax.plot(_path_parameter(smp)[idx], smp[idx, 2 + j], color=_method_color(i), lw=1.4, label=t.label)
        ax.plot(np.arange(len(q)), np.degrees(q[:, j]), "k.", ms=5)
        if lower is not None:
            ax.axhline(lower[j], color="red", lw=1.2)
            ax.axhline(upper[j], color="red", lw=1.2, label="joint limits")
        ax.set_title(f"q{j + 1}", fontsize=10)
        ax.set_xlabel("path parameter u (target k at u = k - 1)", fontsize=8)
        ax.set_ylabel("deg", fontsize=8)
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(labels)), fontsize=7)
    fig.suptitle(f"Joint angles along the path, {s.name}")
    return _save(fig, stem)


def _limits_deg(summary: Dict[str, Any], key: str, n: int) -> Optional[np.ndarray]:
    v = summary.get(key)
    if not isinstance(v, list) or len(v) != n:
        return None
    return np.asarray(v, dtype=float)


def figure_motion(s: SetResult, stem: Path, max_points: int = 3000) -> List[Path]:
    """Joint speed [deg/s] (left column) and acceleration [deg/s^2] (right column) against time
    [s], one row per joint, every method with a trajectory.csv (its time-optimal timing); the
    limits of its summary (±max_velocity, ±max_acceleration) as red lines and MoveJ's cycle time
    as a grey line. None of the methods timed: no figure."""
    trajs = [(i, t, t.trajectory) for i, t in enumerate(s.tasks)]
    trajs = [(i, t, tr) for i, t, tr in trajs if tr is not None and len(tr[1]) > 1]
    if not trajs:
        return []
    n = max(sum(1 for h in tr[0] if re.fullmatch(r"qd\d+", h)) for _, _, tr in trajs)
    if n == 0:
        return []
    fig = _new_figure(11.0, 1.75 * n + 1.0)
    axes = fig.subplots(n, 2, squeeze=False, sharex=True)
    movej = s.movej_time()
    drawn: List[Tuple[str, Tuple[float, ...]]] = []
    for i, t, (header, arr) in trajs:
        col = {h: k for k, h in enumerate(header)}
        idx = _thin(len(arr), max_points)
        time = arr[idx, col["t"]]
        for c, (prefix, key, unit) in enumerate((("qd", "max_velocity_deg_s", "deg/s"),
                                                  ("qdd", "max_acceleration_deg_s2", "deg/s^2"))):
            lim = _limits_deg(t.summary, key, n)
            new = lim is not None and (key, tuple(lim)) not in drawn
            if new:
                drawn.append((key, tuple(lim)))
            for j in range(n):
                ax = axes[j][c]
                name = f"{prefix}{j + 1}"
                if name in col:
                    ax.plot(time, arr[idx, col[name]], color=_method_color(i), lw=1.1,
                            label=f"{t.label} ({arr[-1, col['t']]:.2f} s)")
                if new:
                    first = len(drawn) <= 2
                    for sign in (-1, 1):
                        ax.axhline(sign * lim[j], color="red" if first else _method_color(i),
                                   lw=1.0, ls="-" if first else ":",
                                   label=("limits" if first else f"limits of {t.label}") if sign > 0 else None)
                ax.set_ylabel(f"{name} [{unit}]", fontsize=8)
    for j in range(n):
        for c in range(2):
            ax = axes[j][c]
            if movej is not None:
                ax.axvline(movej, color="0.4", lw=0.9, ls="--", label=f"MoveJ's time ({movej:.2f} s)")
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
    for c, what in enumerate(("joint speed", "joint acceleration")):
        axes[0][c].set_title(what, fontsize=10)
        axes[-1][c].set_xlabel("time [s] (time-optimal under the limits, at rest at every target)", fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(labels)), fontsize=8)
    note = " (accelerations assumed)" if any(t.summary.get("acceleration_assumed") for _, t, _ in trajs) else ""
    fig.suptitle(f"Joint speed and acceleration over time, {s.name}; red: the axis limits{note}")
    return _save(fig, stem)


def figure_lengthtime(s: SetResult, stem: Path) -> List[Path]:
    """TCP path length [m] against cycle time [s]: one labelled point per baseline (MoveJ =
    linear, cubic, quintic) and per method, MoveJ's time as a vertical line and the straight-line
    bound as a horizontal one. Nothing timed: no figure."""
    pts: List[Tuple[str, float, float, str, str]] = []
    for kind in BASELINES:
        b = s.baselines.get(kind)
        ct = s.baseline_cycle_time(kind)
        if b and ct is not None:
            pts.append(("MoveJ (linear)" if kind == "linear" else kind, ct, float(b["total_m"]), _COLORS[kind], "s"))
    for i, t in enumerate(s.tasks):
        if t.cycle_time is not None:
            pts.append((t.label, t.cycle_time, t.length, _method_color(i), "o"))
    if not pts:
        return []
    fig = _new_figure(7.5, 5.0)
    ax = fig.add_subplot()
    movej = s.movej_time()
    for label, x, y, color, marker in pts:
        ax.plot([x], [y], marker, color=color, ms=8, label=f"{label}: {y:.3f} m, {x:.2f} s")
        ax.annotate(label, (x, y), textcoords="offset points", xytext=(6, 4), fontsize=8)
    if movej is not None:
        ax.axvline(movej, color="0.3", ls="--", lw=1, label=f"MoveJ's time {movej:.2f} s")
    bound = _num(s.first.get("straight_line_bound_m"))
    if bound:
        ax.axhline(bound, color="k", ls=":", lw=1, label=f"{BOUND} {bound:.3f} m")
    ax.margins(x=0.1, y=0.08)  # room for the labels at the edges
    ax.set_xlabel("cycle time [s] (time-optimal under the axis limits)")
    ax.set_ylabel("TCP path length [m]")
    ax.set_title(f"Length against cycle time, {s.name}")
    ax.grid(True, alpha=0.3)
    _legend_outside(fig, fontsize=7)
    return _save(fig, stem)


# --------------------------------------------------------------------------------------------
# The report

def _methods_sentence(s: SetResult) -> str:
    groups = method_groups(s)
    def one(m: str, ts: List[TaskResult]) -> str:
        bits = [_setting(ts, "method") or "?", f"{_setting(ts, 'nodes')} nodes per segment",
                f"density {_setting(ts, 'density')}"]
        if _setting(ts, "time_budget"):
            bits.append(f"time budget {_setting(ts, 'time_budget')}")
        seeds = [str(t.summary.get("seed", "?")) for t in ts]
        bits.append(f"seed{'s' if len(seeds) > 1 else ''} {', '.join(seeds)}")
        return f"`{m}` ({', '.join(bits)})"
    return (f"{len(groups)} method(s), {len(s.tasks)} task(s): " + "; ".join(one(m, ts) for m, ts in groups) + ".")


def _section_for_set(s: SetResult, tables: List[Table], figs: Dict[str, List[Path]], out: Path) -> str:
    parts = [f"## {s.name}\n"]
    robot = s.first.get("robot", "?")
    nt = len(s.targets_rad) if s.targets_rad is not None else "?"
    parts.append(f"Robot `{robot}`, {nt} targets, {_methods_sentence(s)}")
    if s.robot_error:
        parts.append(f"\n(The robot could not be loaded, so no figures and no per-segment bound: {s.robot_error})")
    parts.append("")
    for tab in tables:
        parts.append(f"### {tab.title}\n")
        if tab.note:
            parts.append(tab.note + "\n")
        parts.append(markdown_table(tab))
    if figs:
        parts.append("### Figures\n")
        for kind, paths in figs.items():
            png = [p for p in paths if p.suffix == ".png"]
            if png:
                rel = png[0].relative_to(out).as_posix()
                svg = rel[:-4] + ".svg"
                parts.append(f"![{kind}, {s.name}]({rel}) ([SVG]({svg}))\n")
    return "\n".join(parts)


def write_report(out_dir: Union[str, os.PathLike], *, title: str = "pathopt results",
                 sections: Sequence[str] = (), extra_tables: Sequence[Table] = (),
                 figures: bool = True, html: bool = True) -> Path:
    """Read ``out_dir/results/<set>/<task>/``, write ``out_dir/tables/*.csv``,
    ``out_dir/figures/*.png|svg``, ``out_dir/report.md`` and (``html``) ``out_dir/report.html``;
    returns the path of report.md.

    report.md opens with the summary (per set and method, mean/min/max over the seeds) and the
    settings per method, then ``sections``, then per set the details: tables (the history of
    every task only in ``tables/history_*.csv``) and figures. report.html (:func:`pathopt.view.study_html`,
    self-contained, offline) has the same opening and per set the interactive views.

    ``sections``: Markdown put after the summary (e.g. what a study found); ``extra_tables`` are
    written to ``tables/`` too (the caller embeds them in ``sections`` if it wants them shown).
    """
    out = Path(out_dir)
    sets = load_results(out)
    tdir, fdir = out / "tables", out / "figures"
    tdir.mkdir(parents=True, exist_ok=True)
    if figures:
        fdir.mkdir(parents=True, exist_ok=True)
    for tab in extra_tables:
        atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
    md = [f"# {title}\n"]
    if sets:
        summ, sett = summary_table(sets), settings_table(sets)
        for tab in (summ, sett):
            atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        md.append(f"## {summ.title}\n\n{summ.note}\n\n{summary_markdown(summ)}")
        md.append(f"## {sett.title}\n\n{sett.note}\n\n{markdown_table(sett)}")
    md.extend(sec.rstrip() + "\n" for sec in sections)
    opening = "\n".join(md[1:])
    if not sets:
        md.append(f"No results found under `{out / 'results'}` (expected `<set>/<task>/summary.json`).\n")
        opening += "\n" + md[-1]
    for s in sets:
        tables = [segment_table(s), set_table([s]), joints_table(s), tasks_table(s)]
        tables[1].name = f"set_{_slug(s.name)}"
        tables[1].title = f"Length, cycle time and difference to the baselines, {s.name} (Table 11)"
        seg_times = segment_times_table(s)
        if seg_times.rows:
            tables.insert(1, seg_times)
        for tab in tables:
            atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        for t in s.tasks:  # CSV only: report.md is not the place for thousands of evaluations
            for tab in (history_table(t), beats_cubic_table(t, s.cubic())):
                atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        figs: Dict[str, List[Path]] = {}
        if figures:
            slug = _slug(s.name)
            for kind, prefix, fn in (("TCP paths", "paths3d", figure_paths_3d),
                                     ("convergence", "convergence", figure_convergence),
                                     ("length per segment", "segments", figure_segments),
                                     ("joint angles", "joints", figure_joints),
                                     ("joint speed and acceleration over time", "motion", figure_motion),
                                     ("length against cycle time", "lengthtime", figure_lengthtime)):
                figs[kind] = fn(s, fdir / f"{prefix}_{slug}")
        md.append(_section_for_set(s, tables, figs, out))
    if sets:
        st, tt = set_table(sets), totals_table(sets)
        for tab in (st, tt):
            atomic_write(tdir / f"{tab.name}.csv", tab.csv_text())
        md.append("## All sets\n")
        for tab in (st, tt):
            md.append(f"### {tab.title}\n")
            if tab.note:
                md.append(tab.note + "\n")
            md.append(markdown_table(tab))
    if sets:
        opening += "\n## All sets\n\n" + "\n".join(f"### {tab.title}\n\n{tab.note}\n\n{markdown_table(tab)}"
                                                for tab in (st, tt))
    report = atomic_write(out / "report.md", "\n".join(md))
    if html:
        from pathopt.view import study_html
        atomic_write(out / "report.html", study_html(title, sets, opening))
    return report
