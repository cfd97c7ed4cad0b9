"""pathopt.timing: rest-to-rest time-optimal timing of joint splines (toppra + the reference pass).

Set 1 on the IRB140 (speeds 200/200/260/360/360/450 deg/s, accelerations 5 x speed per second):
the figures asserted here are those of ``docs/cycle-time-facts.md`` (MoveJ 9.776 s) and the
closed-form trapezoid; the others are properties (agreement, scaling, limits, rest).
"""
from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

import pathopt
from pathopt import timing
from pathopt.timing import time_piece, time_pieces, write_trajectory_csv

PRESETS = ["irb140", "irb140-paper"]


def limits(arm):
    """(vmax [rad/s], amax [rad/s^2]) of a preset."""
    return np.asarray(arm.max_velocity), np.asarray(arm.max_acceleration)


@pytest.fixture(params=PRESETS)
def set1(request, reference):
    """(arm, targets [rad] (10 x 6), vmax, amax) of set 1 on a preset."""
    arm = pathopt.robot(request.param)
    q = pathopt.read_targets(reference("irb140_set1_targets.csv"), arm).q
    return (arm, q) + limits(arm)


def spline(kind, q):
    return pathopt.JointSpline(pathopt.parse_interpolation(kind), q)


def per_segment(sp):
    return [(sp, k, k + 1) for k in range(sp.num_segments)]


def test_presets_assume_five_times_speed_per_second(set1):
    _, _, vmax, amax = set1
    np.testing.assert_allclose(amax, 5.0 * vmax, rtol=1e-12)


def test_linear_segments_take_the_closed_form_movej_time(set1):
    _, q, vmax, amax = set1
    pt = time_pieces(per_segment(spline("linear", q)), vmax, amax)
    movej = [timing.movej_time(q[k + 1] - q[k], vmax, amax) for k in range(len(q) - 1)]
    np.testing.assert_allclose(pt.segment_times_s, movej, rtol=5e-4)
    assert pt.cycle_time_s == pytest.approx(9.776, abs=5e-4)
    assert sum(movej) == pytest.approx(9.776, abs=5e-4)


def test_movej_closed_form_both_branches():
    # 1 rad at 1 rad/s, 1 rad/s^2: exactly v^2/a, trapezoid = triangle = 2 s
    assert timing.movej_time([1.0], [1.0], [1.0]) == pytest.approx(2.0)
    # 4 rad: cruise, 4/1 + 1/1 = 5 s; 0.25 rad: triangle, 2 sqrt(0.25) = 1 s; the slowest counts
    assert timing.movej_time([4.0, 0.25], [1.0, 1.0], [1.0, 1.0]) == pytest.approx(5.0)
    assert timing.movej_time([-0.25], [1.0], [1.0]) == pytest.approx(1.0)


@pytest.mark.parametrize("kind", ["linear", "cubic"])
def test_toppra_and_reference_agree_per_segment(set1, kind):
    _, q, vmax, amax = set1
    pt = time_pieces(per_segment(spline(kind, q)), vmax, amax)
    for p in pt.pieces:
        assert math.isfinite(p.toppra_duration) and math.isfinite(p.reference_duration)
        assert p.toppra_duration == pytest.approx(p.reference_duration, rel=5e-3)
        assert p.duration == min(p.toppra_duration, p.reference_duration)
        assert p.method in ("toppra", "reference")


def test_cubic_stopping_at_each_target(set1):
    _, q, vmax, amax = set1
    pt = time_pieces(per_segment(spline("cubic", q)), vmax, amax)
    assert pt.cycle_time_s == pytest.approx(10.91, rel=2e-3)
    # no path stopping at both ends beats the straight joint line (CYCLE_TIME.md)
    movej = [timing.movej_time(q[k + 1] - q[k], vmax, amax) for k in range(len(q) - 1)]
    assert all(t >= m * (1 - 5e-4) for t, m in zip(pt.segment_times_s, movej))


def test_cubic_fly_through_agrees_and_beats_stopping(set1):
    _, q, vmax, amax = set1
    sp = spline("cubic", q)
    fly = time_piece(sp, 0, len(q) - 1, vmax, amax)
    assert fly.toppra_duration == pytest.approx(fly.reference_duration, rel=5e-3)
    stop = time_pieces(per_segment(sp), vmax, amax).cycle_time_s
    assert fly.duration < stop - 1.0  # 9.66 s against 10.91 s
    # at 800 grid points the 9-segment piece breaks the limits between grid points (0.6 %):
    # it is refined until its trajectory keeps them
    assert fly.grid > timing.DEFAULT_GRID
    rv, ra = timing._ratios(fly.trajectory, vmax, amax)
    assert max(rv.max(), ra.max()) <= 1 + 1e-3


@pytest.mark.parametrize("kind", ["linear", "cubic", "quintic"])
def test_trajectory_keeps_the_limits_and_rests_at_the_targets(set1, kind):
    _, q, vmax, amax = set1
    pt = time_pieces(per_segment(spline(kind, q)), vmax, amax)
    rv, ra = pt.max_ratios()
    assert rv.shape == ra.shape == (6,)
    assert rv.max() <= 1 + 1e-3 and ra.max() <= 1 + 1e-3
    assert rv.max() > 0.99  # time-optimal: some joint reaches its speed (the segments are long)
    tr = pt.trajectory
    assert np.all(np.diff(tr.t) > 0)
    assert tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(pt.cycle_time_s, rel=1e-12)
    # at rest at every target, at the time the pieces add up to
    stops = np.concatenate([[0.0], np.cumsum(pt.segment_times_s)])
    for k, t_k in enumerate(stops):
        i = int(np.argmin(np.abs(tr.t - t_k)))
        assert tr.t[i] == pytest.approx(t_k, abs=1e-9)
        np.testing.assert_allclose(tr.q[i], q[k], atol=1e-9)
        np.testing.assert_allclose(tr.qd[i], 0.0, atol=1e-9)


def test_scaling_speed_by_k_and_acceleration_by_k2_divides_the_time_by_k(set1):
    _, q, vmax, amax = set1
    sp = spline("cubic", q)
    base = time_piece(sp, 2, 3, vmax, amax)
    for k in (0.5, 2.0):
        scaled = time_piece(sp, 2, 3, k * vmax, k * k * amax)
        assert scaled.reference_duration == pytest.approx(base.reference_duration / k, rel=1e-9)
        assert scaled.toppra_duration == pytest.approx(base.toppra_duration / k, rel=1e-6)
        assert scaled.duration == pytest.approx(base.duration / k, rel=1e-6)
    # halving both: between the acceleration-bound (x sqrt 2) and speed-bound (x 2) extremes
    half = time_piece(sp, 2, 3, 0.5 * vmax, 0.5 * amax).duration
    assert math.sqrt(2) * base.duration < half < 2 * base.duration


def test_zero_motion_piece_takes_no_time(set1):
    _, q, vmax, amax = set1
    sp = spline("cubic", np.vstack([q[0], q[0], q[0]]))
    still = time_piece(sp, 0, 1, vmax, amax)
    assert still.duration == 0.0 and still.method == "none"
    assert still.toppra_duration == 0.0 and still.reference_duration == 0.0
    np.testing.assert_allclose(still.trajectory.q, q[:1], atol=1e-12)
    # a repeated target inside a program: the still piece adds nothing
    lin = spline("linear", np.vstack([q[0], q[0], q[1]]))
    pt = time_pieces(per_segment(lin), vmax, amax)
    assert pt.segment_times_s[0] == 0.0
    assert pt.cycle_time_s == pytest.approx(timing.movej_time(q[1] - q[0], vmax, amax), rel=5e-4)


def test_a_joint_that_does_not_move_is_no_obstacle(set1):
    _, q, vmax, amax = set1
    q2 = q[:2].copy()
    q2[1, [0, 2, 5]] = q2[0, [0, 2, 5]]  # joints 1, 3 and 6 stay where they are
    p = time_piece(spline("linear", q2), 0, 1, vmax, amax)
    assert p.duration == pytest.approx(timing.movej_time(q2[1] - q2[0], vmax, amax), rel=5e-4)


def test_failed_toppra_falls_back_to_the_reference(set1, monkeypatch):
    _, q, vmax, amax = set1
    sp = spline("cubic", q)
    good = time_piece(sp, 4, 5, vmax, amax)
    monkeypatch.setattr(timing, "_toppra", lambda *args: None)
    p = time_piece(sp, 4, 5, vmax, amax)
    assert math.isnan(p.toppra_duration)
    assert p.method == "reference" and p.duration == p.reference_duration
    assert p.duration == pytest.approx(good.reference_duration, rel=1e-12)


def test_csv_header_units_and_round_trip(set1):
    _, q, vmax, amax = set1
    pt = time_pieces(per_segment(spline("cubic", q[:3])), vmax, amax)
    text = write_trajectory_csv(pt, "traj.csv", [f"j{i}" for i in range(1, 7)])
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == (["t"] + [f"q{j}" for j in range(1, 7)] + [f"qd{j}" for j in range(1, 7)]
                       + [f"qdd{j}" for j in range(1, 7)])
    data = np.array(rows[1:], dtype=float)
    tr = pt.trajectory
    assert data.shape == (len(tr.t), 19)
    # degrees, deg/s, deg/s^2, written as repr floats (exact round trip)
    np.testing.assert_array_equal(data[:, 0], tr.t)
    np.testing.assert_array_equal(data[:, 1:7], np.degrees(tr.q))
    np.testing.assert_array_equal(data[:, 7:13], np.degrees(tr.qd))
    np.testing.assert_array_equal(data[:, 13:19], np.degrees(tr.qdd))
    np.testing.assert_allclose(data[0, 1:7], np.degrees(q[0]), atol=1e-9)
    assert np.abs(data[:, 7:13]).max() > 100.0  # deg/s, not rad/s
    with pytest.raises(pathopt.Error, match="traj.csv"):
        write_trajectory_csv(pt, "traj.csv", ["j1"])


def test_bad_arguments_are_errors(set1):
    _, q, vmax, amax = set1
    sp = spline("cubic", q)
    with pytest.raises(pathopt.Error, match="vmax"):
        time_piece(sp, 0, 1, vmax[:5], amax)
    with pytest.raises(pathopt.Error, match="amax"):
        time_piece(sp, 0, 1, vmax, -amax)
    with pytest.raises(pathopt.Error, match="u1 > u0"):
        time_piece(sp, 1, 1, vmax, amax)
    with pytest.raises(pathopt.Error, match="outside"):
        time_piece(sp, 0, 10, vmax, amax)
    with pytest.raises(pathopt.Error, match="piece 1 starts"):
        time_pieces([(sp, 0, 1), (sp, 2, 3)], vmax, amax)


def test_a_long_path_is_timed_by_the_reference_pass_alone(monkeypatch):
    # Above LONG_PATH_PIECES pieces: the reference pass on LONG_PATH_GRID intervals, toppra not asked
    # (a minute for 2,000 pieces); conservative and close to the full timing on set 1's optimised path.
    from pathopt.optimize import optimize_path, path_pieces

    arm = pathopt.robot("irb140")
    run = optimize_path(arm, np.asarray(pathopt.default_targets()), maxeval=3000, baselines=())
    pieces = path_pieces(run.problem, run.result.x)
    v, a = run.limits.velocity, run.limits.acceleration
    full = time_pieces(pieces, v, a)
    asked = []
    real = timing._toppra
    monkeypatch.setattr(timing, "_toppra", lambda *args: asked.append(1) or real(*args))
    monkeypatch.setattr(timing, "LONG_PATH_PIECES", len(pieces) - 1)
    long = time_pieces(pieces, v, a)
    assert not asked
    assert {p.method for p in long.pieces} == {"reference"}
    assert all(p.grid >= timing.LONG_PATH_GRID for p in long.pieces)
    assert all(math.isnan(p.toppra_duration) for p in long.pieces)
    for p, f in zip(long.pieces, full.pieces):
        assert f.duration <= p.duration * (1 + 1e-9) and p.duration <= 1.001 * f.duration
    rv, ra = long.max_ratios()
    assert max(rv.max(), ra.max()) <= 1 + timing.LIMIT_TOLERANCE
    monkeypatch.setattr(timing, "LONG_PATH_PIECES", len(pieces))
    time_pieces(pieces, v, a)
    assert asked  # at the threshold itself toppra still runs
