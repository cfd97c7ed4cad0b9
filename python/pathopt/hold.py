"""Holding a whole program to its own time, stretch by stretch (issue 20).

A program's own motion (:func:`pathopt.motion.program_motion`) stops only at its fine targets; between
two stops (a *stretch*) it flies by every zoned target on its blends, and its kept segments (a Cartesian
move, control flow between two moves: ``ProblemOptions.fixed_segments``) run as the program runs them.
The per-segment search reshapes each free segment on its own, at rest at both of its targets. Where such
a segment meets a zoned target, stopping there costs time the program does not spend; a run timed that
way is slower than the program although every reshaped segment holds its own budget.

:func:`hold_stretches` decides, for every stretch, which free segments keep their reshaped path and which
keep the program's own motion, so that the stretch, timed as it then runs, takes at most the program's
time for it:

- a reshaped segment runs rest to rest (its own timing: each move's axis limits, TCP and reorientation
  caps);
- every maximal run of consecutive segments that keep the program's motion (kept ones and free ones
  given back) runs as the program runs it, its zoned targets flown by on the program's blends, at rest
  only at the run's two ends (where it meets a reshaped segment or a stop of the program);
- among the subsets of reshaped segments whose stretch time holds, the one that saves the most TCP length
  (the straight joint line's length minus the reshaped one's) is kept; keeping none is the program's own
  motion and always holds, so every stretch, and the whole run, ends at most at the program's time.

The record says which free segments were given back to the program's motion, per stretch its time and
the program's. Deterministic: the same inputs give the same choice.
"""
from __future__ import annotations

import itertools
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

__all__ = ["hold_stretches", "kept_run_motion", "MAX_EXHAUSTIVE"]

#: Up to this many free segments in a stretch every subset is tried; above, a greedy descent from all
#: reshaped (dropping, one at a time, the segment whose loss costs the least length per second gained) [-].
MAX_EXHAUSTIVE = 10
#: Grid intervals per piece of a kept run's timing: the program's own motion is timed on the same grid
#: (:func:`pathopt.motion.program_motion`), so a run that keeps a whole stretch takes exactly its time [-].
KEPT_GRID = 200


def kept_run_motion(robot, motion, q: np.ndarray, a: int, b: int):
    """(path, timing) of targets a..b run as the program runs them (its speeds, its zones at the targets
    inside), at rest at a and at b: a :class:`pathopt.motion.BlendedPath` and its
    :class:`pathopt.timing.BlendedTiming`."""
    from pathopt.motion import BlendedPath, Zone, chords, zone_radii
    from pathopt.timing import time_blended
    sub = np.asarray(q[a:b + 1], dtype=float)
    zones = [m.zone for m in motion.moves[a:b + 1]]
    zones[0], zones[-1] = Zone(zones[0].text, True), Zone(zones[-1].text, True)
    speeds = [m.speed for m in motion.moves[a:b + 1]]
    path = BlendedPath(robot, sub, zone_radii(zones, chords(robot, sub)))
    return path, time_blended(path, speeds, robot, grid_per_piece=KEPT_GRID)


def _length_between(robot, path, u0: float, u1: float, per_piece: int = 320) -> float:
    """TCP length of ``path`` (a BlendedPath) between u0 and u1 [m]: ``per_piece`` chords per piece."""
    k = path.knots
    first, last = int(path.piece_of(u0 + 1e-12)[0]), int(path.piece_of(u1 - 1e-12)[0])
    u = np.concatenate([np.linspace(max(k[i], u0), min(k[i + 1], u1), per_piece + 1)[:-1]
                        for i in range(first, last + 1)] + [np.array([u1])])
    pieces = np.minimum(path.piece_of(u), last)
    p = np.asarray(robot.tcp_positions(np.ascontiguousarray(path(u, 0, pieces))))
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _runs(keep: Sequence[bool], a: int, b: int) -> List[Tuple[int, int]]:
    """Maximal runs [i, j) of segments in [a, b) with keep[k] true, as (first target, last target)."""
    out, k = [], a
    while k < b:
        if keep[k]:
            j = k
            while j < b and keep[j]:
                j += 1
            out.append((k, j))
            k = j
        else:
            k += 1
    return out


def hold_stretches(robot, problem, x: np.ndarray, motion, piece_timing, tolerance: float, budget_factor: float = 1.0) -> Tuple[np.ndarray, Any, Dict[str, Any]]:
    """Choose, per stretch of the program's motion, the reshaped segments that keep its time (see the
    module's doc). ``x``: the held nodes of the per-segment search; ``piece_timing(x, s)``: a
    :class:`pathopt.timing.PieceTiming` of segment s reshaped (rest to rest); ``tolerance``: the relative
    slack of "at most" [-]; ``budget_factor``: each stretch's budget is the program's time for it times this
    (1: the default budget, the program's own time; 1.1 for 110 %) [-]. Returns (nodes: the given-back free segments on their straight joint lines,
    the :class:`pathopt.timing.PathTiming` of the path as it runs, a record)."""
    from pathopt.timing import PathTiming, PieceTiming, Trajectory, blended_trajectory
    S, z, n = problem.num_segments, problem.options.nodes, problem.robot.dof
    q = np.asarray(problem.targets, dtype=float)
    x = np.array(x, dtype=float)
    x_line = np.asarray(problem.initial_nodes(), dtype=float)
    own = np.asarray(problem.evaluate(x).segments, dtype=float)
    line = np.asarray(problem.evaluate(x_line).segments, dtype=float)
    prog_t = np.asarray(motion.segment_times_s, dtype=float)
    stops = [k for k, m in enumerate(motion.moves) if m.zone.fine]
    free = [not problem.is_fixed(k) for k in range(S)]
    reshaped_t: Dict[int, Any] = {}
    kept: Dict[Tuple[int, int], Tuple[Any, Any]] = {}

    def seg_time(k: int) -> float:
        if k not in reshaped_t:
            reshaped_t[k] = piece_timing(x, k)
        return reshaped_t[k].duration

    def run_time(i: int, j: int) -> float:
        if (i, j) not in kept:
            kept[(i, j)] = kept_run_motion(robot, motion, q, i, j)
        return float(kept[(i, j)][1].t[-1])

    keep_prog = [not f for f in free]  # True: the segment runs as the program runs it
    stretches = []
    for A, B in zip(stops[:-1], stops[1:]):
        T = float(prog_t[A:B].sum())
        cand = [k for k in range(A, B) if free[k] and own[k] < line[k]]  # reshaping gains length
        for k in range(A, B):
            if free[k] and k not in cand:
                keep_prog[k] = True

        def time_of(R) -> float:
            mask = list(keep_prog)
            for k in range(A, B):
                if free[k]:
                    mask[k] = k not in R
            total = sum(seg_time(k) for k in R)
            for i, j in _runs(mask, A, B):
                total += T if (i, j) == (A, B) else run_time(i, j)
            return total

        cap = T * budget_factor * (1.0 + tolerance)
        best: Tuple[float, Tuple[int, ...]] = (0.0, ())
        if len(cand) <= MAX_EXHAUSTIVE:
            for r in range(len(cand), 0, -1):
                for R in itertools.combinations(cand, r):
                    gain = float(sum(line[k] - own[k] for k in R))
                    if gain > best[0] + 1e-12 and time_of(R) <= cap:
                        best = (gain, R)
        else:
            R = list(cand)
            while R and time_of(R) > cap:
                now = time_of(R)
                scored = []
                for k in R:
                    rest = [m for m in R if m != k]
                    dt = now - time_of(rest)
                    scored.append(((line[k] - own[k]) / max(dt, 1e-9), k))
                R.remove(min(scored)[1])
            best = (float(sum(line[k] - own[k] for k in R)), tuple(R))
        R = set(best[1])
        for k in cand:
            keep_prog[k] = k not in R
        stretches.append({"targets": [A + 1, B + 1], "program_time_s": T, "budget_s": T * budget_factor, "time_s": time_of(tuple(sorted(R))),
                          "reshaped_segments": sorted(k + 1 for k in R)})
    given_back = [k for k in range(S) if free[k] and keep_prog[k]]
    for k in given_back:
        sl = slice(k * z * n, (k + 1) * z * n)
        x[sl] = x_line[sl]
    # the path as it runs: reshaped pieces rest to rest, kept runs as the program runs them
    pieces: List[Any] = []
    parts: List[Trajectory] = []
    lengths: Dict[int, float] = {}
    t0 = 0.0

    def add(tr: Trajectory, duration: float) -> None:
        nonlocal t0
        keep = slice(1, None) if parts else slice(None)
        parts.append(Trajectory(tr.t[keep] + t0, tr.q[keep], tr.qd[keep], tr.qdd[keep]))
        t0 += duration

    k = 0
    while k < S:
        if not keep_prog[k]:
            pt = reshaped_t.get(k) or piece_timing(x, k)
            pieces.append(pt)
            add(pt.trajectory, pt.duration)
            k += 1
            continue
        j = k
        while j < S and keep_prog[j] and (j == k or j not in stops):
            j += 1
        path, timing = kept[(k, j)] if (k, j) in kept else kept_run_motion(robot, motion, q, k, j)
        tr = blended_trajectory(path, timing)
        t_at = np.interp(path.target_u, timing.u, timing.t)
        for m in range(j - k):
            lengths[k + m] = _length_between(robot, path, path.target_u[m], path.target_u[m + 1])
            lo, hi = t_at[m], t_at[m + 1]
            sel = (tr.t >= lo - 1e-12) & (tr.t <= hi + 1e-12)
            piece_tr = Trajectory(tr.t[sel] - lo, tr.q[sel], tr.qd[sel], tr.qdd[sel])
            pieces.append(PieceTiming(float(hi - lo), float("nan"), float(hi - lo), "reference", KEPT_GRID, piece_tr))
        add(tr, float(timing.t[-1]))
        k = j
    whole = Trajectory(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("t", "q", "qd", "qdd")))
    timing = PathTiming(pieces, np.asarray(robot.max_velocity, dtype=float),
                        np.asarray(robot.max_acceleration, dtype=float), whole)
    record = {"stretches": stretches,
              "program_motion_segments": [k + 1 for k in given_back],
              # each segment run as the program runs it: its TCP length on the program's blended path [m]
              "program_segment_lengths_m": {str(k + 1): v for k, v in sorted(lengths.items())},
              "rule": ("per stretch between the program's stops: the reshaped segments run rest to rest, every "
                       "run of segments kept or given back runs as the program runs it (its blends), at rest "
                       "only at the run's ends; of the choices whose stretch time holds, the one that saves the "
                       "most TCP length")}
    return x, timing, record
