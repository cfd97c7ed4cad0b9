"""Node optimisation from Python: run a method on a target set and write its result folder.

Degrees at this boundary (``delta0_deg``, ``delta_min_deg``, ``limit_margin_deg``, every CSV),
radians inside (``targets_rad``, the C++ problem). Lengths in metres, times in seconds.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pathopt import _core
from pathopt._io import InputError, atomic_write

def _deg(rad: float) -> float:
    return round(math.degrees(rad), 12)  # 0.02 deg stays 0.02 through radians and back


#: The options of ``pathopt optimize`` that are fields of the C++ ProblemOptions / OptimizerOptions,
#: by their Python name: the field is the name without ``_deg``, which marks an angle in degrees.
_PROBLEM_KEYS = ("nodes", "density", "creg", "w_travel", "w_smooth", "w_limits", "limit_margin_deg", "w_time",
                 "time_margin", "time_density", "vel_scale", "acc_scale")
_OPTIMIZER_KEYS = ("iterations", "delta0_deg", "delta_min_deg", "temperature", "seed", "maxeval", "maxtime",
                   "ftol_rel", "xtol_rel", "restarts", "restart_sigma_deg", "decompose", "coarse_density",
                   "coarse_share", "global_starts", "bend_modes", "bend_evals", "screen_evals", "vector_storage",
                   "threads")


def _field(key: str) -> str:
    return key[:-4] if key.endswith("_deg") else key


def python_key(field: str) -> str:
    """The option of :data:`DEFAULTS` whose C++ field is ``field`` (``limit_margin`` ->
    ``limit_margin_deg``); ``field`` itself when no option has it."""
    return next((k for k in (*_PROBLEM_KEYS, *_OPTIMIZER_KEYS) if _field(k) == field), field)


def _from_core(options: Any, keys: Sequence[str]) -> Dict[str, Any]:
    return {k: _deg(getattr(options, _field(k))) if k.endswith("_deg") else getattr(options, _field(k))
            for k in keys}


def _to_core(options: Any, keys: Sequence[str], values: Dict[str, Any]) -> Any:
    for k in keys:
        v = values[k]
        setattr(options, _field(k), float(np.radians(v)) if k.endswith("_deg") else type(DEFAULTS[k])(v))
    return options


_P, _O = _core.recommended_problem_options(), _core.recommended_optimizer_options()

#: Defaults of ``pathopt optimize``: the C++ core's recommended options (the paper's Table 5, the
#: sampled-limit penalty, L-BFGS with the bend search and coarse-to-fine), in degrees where named so.
DEFAULTS: Dict[str, Any] = dict(
    method=_O.method, shape="per_segment" if _P.shape == _core.PathShape.PerSegment else "global",
    time_budget="movej", **_from_core(_P, _PROBLEM_KEYS), **_from_core(_O, _OPTIMIZER_KEYS))
del _P, _O


#: Smallest allowed value of each numeric option (floats must also be finite).
MINIMUM: Dict[str, float] = dict(
    nodes=1, density=1, seed=0, creg=0, w_travel=0, w_smooth=0, w_limits=0, limit_margin_deg=0, w_time=0,
    time_margin=0, time_density=1,
    iterations=0, delta0_deg=0, delta_min_deg=0, temperature=0, maxeval=0, maxtime=0,
    ftol_rel=0, xtol_rel=0, restarts=0, restart_sigma_deg=0, coarse_density=0, coarse_share=0,
    global_starts=0, bend_modes=1, bend_evals=1, screen_evals=1, vector_storage=0, threads=0,
)

#: Largest allowed value of the options that have one.
MAXIMUM: Dict[str, float] = dict(bend_modes=64, seed=2**64 - 1)


def check_options(options: Dict[str, Any], names: Optional[Dict[str, str]] = None) -> None:
    """Raise :class:`pathopt.InputError` naming the option for a value out of range: a count
    below :data:`MINIMUM` or above :data:`MAXIMUM`, a float that is NaN, infinite or below its minimum, a ``coarse_share``
    outside (0, 1). ``names`` maps option names to how the caller spells them (e.g.
    ``{"maxtime": "--maxtime"}``); the Python name by default."""
    names = names or {}
    for key, low in MINIMUM.items():
        if key not in options:
            continue
        value, field = options[key], names.get(key, key)
        if isinstance(DEFAULTS[key], int) and not isinstance(DEFAULTS[key], bool):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise InputError(f"expected a whole number, got {value!r}", field=field)
            if value < low:
                raise InputError(f"must be at least {low:g}, got {value}", field=field)
            if key in MAXIMUM and value > MAXIMUM[key]:
                raise InputError(f"must be at most {MAXIMUM[key]:g}, got {value}", field=field)
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise InputError(f"expected a number, got {value!r}", field=field) from None
        if not math.isfinite(number):
            raise InputError(f"must be a finite number, got {value!r}", field=field)
        if number < low:
            raise InputError(f"must be >= {low:g}, got {number:g}", field=field)
    share = options.get("coarse_share")
    if share is not None and not 0.0 < float(share) < 1.0:
        raise InputError(f"must be in (0, 1), got {float(share):g}", field=names.get("coarse_share", "coarse_share"))
    for key in ("vel_scale", "acc_scale"):
        if key not in options:
            continue
        try:
            scale = float(options[key])
        except (TypeError, ValueError):
            raise InputError(f"expected a number, got {options[key]!r}", field=names.get(key, key)) from None
        if not 0.0 < scale <= 1.0:  # NaN fails too
            raise InputError(f"must be in (0, 1], got {options[key]!r}", field=names.get(key, key))
    margin = options.get("time_margin")
    if margin is not None and isinstance(margin, (int, float)) and not float(margin) < 1.0:
        raise InputError(f"must be < 1, got {margin!r}", field=names.get("time_margin", "time_margin"))
    if "time_budget" in options:
        parse_time_budget(options["time_budget"], field=names.get("time_budget", "time_budget"))


#: A ``movej`` budget is MoveJ's time plus this stated tolerance (MoveJ is the lower bound of a path that
#: stops at every target: paths reach it, none beats it) [-].
MOVEJ_TOLERANCE = _core.MOVEJ_TIME_TOLERANCE


def parse_time_budget(value: Any, field: str = "time_budget") -> Tuple[str, Optional[float]]:
    """``"none"`` (pure length, the paper's objective), ``"movej"`` (every segment within its own
    MoveJ time, + :data:`MOVEJ_TOLERANCE`), ``SECONDS`` (the cycle, shared by the segments in
    proportion to their MoveJ times) or ``"PCT%"`` (every segment within PCT % of its MoveJ time):
    returns (``"none" | "movej" | "seconds" | "percent"``, the number or None). Raises
    :class:`pathopt.InputError` naming ``field``."""
    text = str(value).strip()
    if text in ("none", "movej"):
        return text, None
    unit = "percent" if text.endswith("%") else "seconds"
    number = text[:-1].strip() if unit == "percent" else text
    try:
        x = float(number)
    except ValueError:
        raise InputError(f"expected movej, none, a number of seconds or a percentage like 110%, got {value!r}",
                         field=field) from None
    if isinstance(value, bool) or not math.isfinite(x) or x <= 0:
        raise InputError(f"must be movej, none, or a positive finite time or percentage, got {value!r}", field=field)
    return unit, x


def segment_time_budget(budget: Any, movej_s: np.ndarray, field: str = "time_budget") -> Optional[np.ndarray]:
    """Each segment's time [s] under ``budget`` (see :func:`parse_time_budget`), from MoveJ's time per
    segment ``movej_s`` [s]; None for ``none``. A budget below MoveJ's time is refused: no path that
    stops at every target is faster. A segment that does not move gets 1 ms."""
    kind, x = parse_time_budget(budget, field)
    movej_s = np.asarray(movej_s, dtype=float)
    total = float(movej_s.sum())
    if kind == "none":
        return None
    if kind == "movej":
        t = movej_s * (1.0 + MOVEJ_TOLERANCE)
    elif kind == "percent":
        if x < 100.0:
            raise InputError(f"{x:g}% is below MoveJ's time (100%): no path that stops at every target is "
                             "faster than MoveJ", field=field)
        t = movej_s * (x / 100.0)
    else:
        if x < total:
            raise InputError(f"{x:g} s is below MoveJ's {total:.4f} s, the shortest cycle of a path that stops at "
                             f"every target ({100 * (total - x) / total:.1f} % short)", field=field)
        t = movej_s * (x / total) if total > 0 else np.full_like(movej_s, x / max(len(movej_s), 1))
    return np.maximum(t, 1e-3)


@dataclass
class OptimizationRun:
    """A finished optimisation: the C++ problem and result, the baselines and the settings, and (for a
    robot with axis speeds) the timing of the optimised path under ``limits``."""
    robot: _core.Robot
    problem: _core.Problem
    result: _core.OptimizerResult
    settings: Dict[str, Any]
    baselines: Dict[str, Dict[str, Any]] = field(default_factory=dict)
    straight_line_bound: float = 0.0
    limits: Optional[_core.AxisLimits] = None
    movej_s: Optional[np.ndarray] = None          #: MoveJ's time per segment [s]
    segment_budget_s: Optional[np.ndarray] = None  #: the time term's duration per segment [s]; None: no term
    timing: Any = None                             #: :class:`pathopt.timing.PathTiming` of the best path

    def summary(self, extra: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
        """Everything ``summary.json`` holds (metres, degrees, seconds); ``extra`` (e.g. the
        experiment's set id, method label, seed, robot spec) is merged in last. The totals of the
        baselines linear, cubic and quintic are top-level keys when they were measured (see
        :func:`optimize_path`); ``cycle_time_s`` is the time-optimal cycle of the optimised path
        under the limits stated beside it (None for a robot without axis speeds)."""
        r = self.result
        b = r.best
        out = {
            "robot": self.robot.name,
            # the TCP every length and time is of: offset in the flange frame, rotation about fixed x, y, z
            "tool": {"xyz_mm": [float(v) * 1000.0 for v in self.robot.tool_offset],
                     "rpy_deg": [float(v) for v in np.degrees(self.robot.tool_rpy)]},
            **{k: v for k, v in self.settings.items()},
            "status": r.status.name.lower(),
            "message": r.message,
            "length_m": b.length,
            "cycle_time_s": None,
            "J": b.J,
            "R": b.regularization,
            "creg_R": self.settings["creg"] * b.regularization,
            "joint_travel_rad": b.travel,
            "smoothness": b.smoothness,
            "limit_penalty": b.limit_penalty,
            "segments": [float(v) for v in b.segments],
            "initial": {"length_m": r.initial.length, "J": r.initial.J, "R": r.initial.regularization},
            "baselines": self.baselines,
            **{k: self.baselines[k]["total_m"] for k in BASELINES if k in self.baselines},
            "straight_line_bound_m": self.straight_line_bound,
            "evaluations": r.evaluations,
            "seconds": r.seconds,
            "max_limit_violation_deg": float(np.degrees(b.max_violation)),
            "within_limits": bool(b.max_violation <= 1e-9),
        }
        out.update(self._time_summary())
        out.update(extra or {})
        return out

    def _time_summary(self) -> Dict[str, Any]:
        if self.limits is None:
            return {"time_budget": "none", "timing": "the robot has no axis speeds (max_velocity): not timed"}
        t = self.timing
        if t is None:
            return {"timing": "the path could not be timed (toppra and the reference pass both failed)"}
        movej = float(np.sum(self.movej_s))
        linear = self.baselines.get("linear", {}).get("total_m")
        out = {
            "cycle_time_s": t.cycle_time_s,
            "segment_cycle_times_s": t.segment_times_s,
            "movej_time_s": movej,
            "cycle_time_vs_movej": t.cycle_time_s / movej if movej > 0 else None,
            "length_vs_movej": self.result.best.length / linear if linear else None,
            "max_velocity_deg_s": [float(v) for v in np.degrees(self.limits.velocity)],
            "max_acceleration_deg_s2": [float(v) for v in np.degrees(self.limits.acceleration)],
            "acceleration_assumed": bool(self.robot.acceleration_assumed),
            "timing": _timing_note(self.robot, self.settings["shape"]),
            "timing_methods": [p.method for p in t.pieces],
        }
        if self.segment_budget_s is not None:
            b = self.result.best
            out["segment_time_budget_s"] = [float(v) for v in self.segment_budget_s]
            out["time_budget_s"] = float(np.sum(self.segment_budget_s))
            out["time_term_bound_s"] = b.duration
            out["time_penalty"] = b.time_penalty
        return out


def _timing_note(robot: _core.Robot, shape: str) -> str:
    stops = ("stopping at every target" if shape == "per_segment" else
             "flying through the targets, at rest at the first and the last")
    acc = (f"accelerations assumed {_core.ASSUMED_ACCELERATION_PER_SPEED:g} x speed per second"
           if robot.acceleration_assumed else "accelerations from the robot file")
    return f"time-optimal under the axis speeds and accelerations ({acc}), {stops} (toppra)"


def path_pieces(problem: _core.Problem, x: np.ndarray):
    """The optimised path through the nodes ``x`` as timing pieces ``(spline, u0, u1)``: per segment its
    natural cubic through its stations (stopping at every target), or the global natural cubic through
    every station (flying through the targets)."""
    st = problem.stations(x)
    z = problem.options.nodes
    if problem.options.shape == _core.PathShape.PerSegment:
        return [(_core.JointSpline(_core.Interpolation.Cubic, st[s * (z + 1):(s + 1) * (z + 1) + 1]), 0.0, z + 1.0)
                for s in range(problem.num_segments)]
    return [(_core.JointSpline(_core.Interpolation.Cubic, st), 0.0, float(len(st) - 1))]


#: Baselines measured by default (cubic is always measured: the optimisers compare against it).
BASELINES = ("linear", "cubic", "quintic")


def _baselines(robot: _core.Robot, q: np.ndarray, density: int, kinds: Sequence[str] = BASELINES,
               limits: Optional[_core.AxisLimits] = None) -> Dict[str, Dict[str, Any]]:
    out = {}
    for kind in dict.fromkeys([*kinds, "cubic"]):
        spline = _core.JointSpline(_core.parse_interpolation(kind), q)
        pl = _core.path_length(robot, spline, density)
        out[kind] = {
            "total_m": pl.total,
            "segments_m": [float(v) for v in pl.segments],
            "max_limit_violation_deg": float(np.degrees(_core.max_limit_violation(robot, spline, density))),
        }
        if limits is not None:
            # MoveJ stops at every target (fine points); a spline through the targets flies through them.
            from pathopt.timing import interpolation_pieces, time_path
            timing = time_path(interpolation_pieces(spline), limits)
            out[kind]["cycle_time_s"] = None if timing is None else timing.cycle_time_s
            out[kind]["timing"] = "stopping at every target" if kind == "linear" else "flying through the targets"
    return out


def optimize_path(robot: _core.Robot, targets_rad, *, progress: Optional[Callable[[int, float, float], Any]] = None,
                  baselines: Sequence[str] = BASELINES, **options: Any) -> OptimizationRun:
    """Optimise the nodes of a path through ``targets_rad`` (N x dof, radians) on ``robot``.

    ``options`` are the keys of :data:`DEFAULTS` (angles in degrees where the name says ``_deg``).
    Baselines are measured at ``density`` samples per target segment (the paper's convention for
    its baselines); the optimised path at ``density`` samples per station interval (the paper's
    convention for its optimised path). ``baselines``: the interpolations measured for comparison
    (``pathopt.interpolation_names()``; cubic is always measured)."""
    s, problem, oo, limits, movej, budget = _problem(robot, targets_rad, options)
    q = problem.targets
    measured = _baselines(robot, q, problem.options.density, baselines, limits)
    result = _core.optimize(problem, oo, cubic_length=measured["cubic"]["total_m"], progress=progress)
    bound = _core.straight_line_bound(robot, q).total
    timing = None
    if limits is not None:
        from pathopt.timing import time_path  # toppra: imported only for a robot that is timed
        timing = time_path(path_pieces(problem, result.x), limits)
    return OptimizationRun(robot, problem, result, s, measured, bound, limits, movej, budget, timing)


def _problem(robot: _core.Robot, targets_rad, options: Dict[str, Any]):
    """The settings (DEFAULTS with ``options``), the C++ problem and optimiser options, the limits,
    MoveJ's time per segment and the time term's budget per segment (None without): every option
    checked, nothing run."""
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise _core.Error(f"unknown option(s): {', '.join(sorted(unknown))}")
    check_options(options)
    s = {**DEFAULTS, **options}
    q = np.ascontiguousarray(np.asarray(targets_rad, dtype=float))
    po = _to_core(_core.ProblemOptions(), _PROBLEM_KEYS, s)
    po.shape = _core.parse_path_shape(s["shape"])
    limits = movej = budget = None
    if robot.max_velocity.size:
        limits = _core.axis_limits(robot, s["vel_scale"], s["acc_scale"])
        movej = _core.movej_times(q, limits)
        budget = segment_time_budget(s["time_budget"], movej)
    elif "time_budget" in options and parse_time_budget(options["time_budget"])[0] != "none":
        raise InputError(f"robot '{robot.name}' has no max_velocity (axis speeds): a time budget needs them "
                         "(give max_velocity in the robot file, or time_budget none)", field="time_budget")
    else:
        s["time_budget"] = "none"  # the default budget needs axis speeds: this robot has none
    if budget is not None:
        po.segment_times = budget
    problem = _core.Problem(robot, q, po)
    oo = _to_core(_core.OptimizerOptions(), _OPTIMIZER_KEYS, s)
    oo.method = str(s["method"])
    return s, problem, oo, limits, movej, budget


def check_problem(robot: _core.Robot, targets_rad, **options: Any) -> None:
    """Every check :func:`optimize_path` makes before it runs — option ranges, the time budget against
    MoveJ's time, the problem's size — without running anything: raises :class:`pathopt.Error` (an
    :class:`pathopt.InputError`, or a core error whose ``option`` names the option)."""
    _problem(robot, targets_rad, options)


def _csv(header, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def result_files(run: OptimizationRun, extra: Optional[Dict[str, Any]] = None) -> Dict[str, str]:
    """The text of every file of a result folder, by name: stations.csv, samples.csv, history.csv,
    (for a timed run) trajectory.csv — degrees in the CSVs — and summary.json, last (see
    :meth:`OptimizationRun.summary`; ``extra`` is merged into it). Formatted in memory, written by
    the caller: :func:`write_results`, or a client that received them from a remote worker."""
    p = run.problem
    x = run.result.x
    n = p.robot.dof
    names = [f"q{j + 1}" for j in range(n)]
    z = p.options.nodes
    st = np.degrees(p.stations(x))
    st_rows = []
    for i, row in enumerate(st):
        seg = min(i // (z + 1), p.num_segments - 1)
        kind = "target" if i % (z + 1) == 0 else "node"
        st_rows.append([seg, i, kind, *[repr(float(v)) for v in row]])
    Q, seg, u = p.samples(x)
    Qd = np.degrees(Q)
    sm_rows = [[s, repr(float(uu)), *[repr(float(v)) for v in row]] for s, uu, row in zip(seg, u, Qd)]
    hist = [[h.iteration, repr(float(np.degrees(h.delta))), repr(h.J), repr(h.length), repr(h.regularization),
             int(h.accepted), int(h.shorter)] for h in run.result.history]
    files = {}
    if run.timing is not None:
        from pathopt.timing import write_trajectory_csv
        files["trajectory.csv"] = write_trajectory_csv(run.timing, "trajectory.csv", names)
    files.update({
        "stations.csv": _csv(["segment", "station", "kind", *names], st_rows),
        "samples.csv": _csv(["segment", "u", *names], sm_rows),
        "history.csv": _csv(["iteration", "delta_deg", "J", "length_m", "R", "accepted", "shorter_than_cubic"], hist),
        "summary.json": json.dumps(run.summary(extra), indent=2) + "\n",
    })
    return files


def write_files(files: Dict[str, str], out_dir: Union[str, os.PathLike]) -> Path:
    """Write ``files`` (name -> text, as :func:`result_files` gives them) into ``out_dir``, each to a
    temporary name renamed when complete, in their order (summary.json last)."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _core.Error(f"{out}: cannot create the output folder: {e.strerror or e}") from None
    if not os.access(out, os.W_OK):
        raise _core.Error(f"{out}: the output folder is not writable")
    for name, text in files.items():
        atomic_write(out / name, text)
    return out


def write_results(run: OptimizationRun, out_dir: Union[str, os.PathLike],
                  extra: Optional[Dict[str, Any]] = None) -> Path:
    """Write summary.json, stations.csv, samples.csv, history.csv and (for a timed run) trajectory.csv
    (t, q, qd, qdd of the time-optimal timing) into ``out_dir`` (degrees in the CSVs). Everything is
    formatted before anything is written (an error leaves no file behind); each file is written to a
    temporary name and renamed when complete. ``extra`` is merged into summary.json (see
    :meth:`OptimizationRun.summary`)."""
    return write_files(result_files(run, extra), out_dir)


def bench_optimize(robot: _core.Robot, targets_rad, repeats: int = 3) -> Dict[str, Any]:
    """The issue's speed figures on one target set: J and dJ/dx with the paper's Table 5 settings
    against the same work through KDL, the same with the time term (every sample over the limits, its
    worst case) against without, and the paper's whole annealing run (100 iterations) against
    100 evaluations done through KDL (FK of the same samples, in the same process)."""
    q = np.ascontiguousarray(np.asarray(targets_rad, dtype=float))
    po = _core.ProblemOptions()
    problem = _core.Problem(robot, q, po)
    ob = _core.bench_objective(problem, repeats)
    def anneal(threads: int):
        oo = _core.OptimizerOptions()
        oo.method = "anneal"
        oo.threads = threads
        runs = [_core.optimize(problem, oo) for _ in range(repeats)]
        return min(r.seconds for r in runs), runs[-1]

    best, r = anneal(0)  # every core: the segments are evaluated side by side
    one, _ = anneal(1)
    timed = {}
    if robot.max_velocity.size:
        # The same problem with the time term, every sample over the limits (segments in half MoveJ's time):
        # the term's most expensive case, every sample's gradient accumulated.
        pt = _core.ProblemOptions()
        pt.segment_times = 0.5 * _core.movej_times(q, _core.axis_limits(robot))
        pt.w_time = _core.recommended_problem_options().w_time
        tb = _core.bench_objective(_core.Problem(robot, q, pt), repeats)
        timed = {"time_eval_ms": tb.eval_ms, "time_grad_ms": tb.grad_ms,
                 "time_eval_ratio": tb.eval_ms / ob.eval_ms, "time_grad_ratio": tb.grad_ms / ob.grad_ms}
    return {
        "samples": ob.samples, "J": ob.J,
        "eval_ms": ob.eval_ms, "kdl_eval_ms": ob.kdl_eval_ms,
        "grad_ms": ob.grad_ms, "kdl_grad_ms": ob.kdl_grad_ms, **timed,
        "anneal_s": best, "anneal_one_thread_s": one, "anneal_threads": min(_core.thread_count(), problem.num_segments),
        "anneal_evaluations": r.evaluations,
        "kdl_anneal_s_estimate": ob.kdl_eval_ms * r.evaluations / 1e3,
    }


def compare_optimizers(robot: _core.Robot, targets_rad, methods, budget_s: float = 5.0,
                       progress: Optional[Callable[[str], Any]] = None, **options: Any):
    """Every method in ``methods`` on the same target set with the same time budget [s]
    (annealing: its own iteration count, ``iterations``). Returns one dict per method with
    length [m], largest sampled limit violation [deg], evaluations and seconds."""
    rows = []
    for method in methods:
        if progress:
            progress(method)
        extra = {} if method == "anneal" else {"maxtime": budget_s}
        run = optimize_path(robot, targets_rad, method=method, **{**options, **extra})
        s = run.summary()
        rows.append({"method": method, "length_m": s["length_m"], "J": s["J"],
                     "max_limit_violation_deg": s["max_limit_violation_deg"],
                     "evaluations": s["evaluations"], "seconds": s["seconds"], "status": s["status"],
                     "cubic": s["cubic"], "linear": s["linear"], "bound": s["straight_line_bound_m"],
                     "cycle_time_s": s["cycle_time_s"], "movej_time_s": s.get("movej_time_s"),
                     "time_budget": s["time_budget"]})
    return rows
