"""The cell and the corridor after the search: a segment the search leaves outside (simulated by a search that is
given no clearance or corridor term) keeps the program's own motion and the summary says so; every path reported
is checked at a step of at most 1 mm; seeded obstacles on other target sets' pure-length paths are cleared."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pathopt
import pathopt.cell as pcell
from pathopt import _core
from pathopt.cell import build_cell, check_path, linear_rows, program_tcp_paths
from pathopt.optimize import optimize_path

ROOT = Path(__file__).resolve().parents[2]
SET1 = ROOT / "examples" / "irb140_set1_targets.csv"
FAST = dict(time_budget="none", maxeval=120, threads=1, nodes=6, density=32, global_starts=0)


@pytest.fixture(scope="module")
def set1():
    robot = _core.Robot.preset("irb140")
    return robot, np.asarray(pathopt.read_program(str(SET1), robot=robot), dtype=float)


def _no_terms(monkeypatch):
    """The search without the clearance term and the corridor (as if it had ignored them)."""
    monkeypatch.setattr(pcell, "wire_problem", lambda po, robot, q, cell, corridor_mm: None)


def _tcp_deviation(robot, q, run):
    """Independent of pathopt.cell: per segment the largest distance of a TCP sample of the result from dense
    points of the program's own TCP path (joint-linear, 4000 points per segment) [m]."""
    Q, seg, _ = run.problem.samples(run.result.x)
    P, seg = robot.tcp_positions(np.asarray(Q)), np.asarray(seg)
    own = program_tcp_paths(robot, q, 4000)
    return np.array([max(np.min(np.linalg.norm(own[s] - p, axis=1)) for p in P[seg == s]) for s in range(len(q) - 1)])


def test_corridor_is_checked_after_the_search(set1, monkeypatch):
    robot, q = set1
    run = optimize_path(robot, q, corridor_mm=20, **FAST)
    s = run.summary()
    dev = _tcp_deviation(robot, q, run)
    assert s["corridor_clear"] and s["corridor_mm"] == 20 and not s["kept_program_motion"]
    assert dev.max() <= 0.020 + 5e-5 and dev.max() > 0.010  # it uses the corridor, and keeps inside it
    assert s["corridor_segment_deviation_mm"] == pytest.approx(1000 * dev, abs=0.05)
    assert s["length_m"] < s["linear"]
    # a search that leaves the corridor: the check after it puts those segments back on the program's motion
    _no_terms(monkeypatch)
    run = optimize_path(robot, q, corridor_mm=20, **FAST)
    s = run.summary()
    outside = s["corridor_outside_after_search"]
    assert outside and s["kept_program_motion"] == outside and s["corridor_clear"]
    dev = _tcp_deviation(robot, q, run)
    assert dev.max() <= 0.020 + 5e-5, dev
    assert all(dev[k - 1] < 1e-3 for k in outside), (dev, outside)  # the program's own motion there


def _ball_clear(robot, run):
    """Independent of FCL: the TCP samples against the ball of examples/cell.yaml (closed form) [m]."""
    Q, _, _ = run.problem.samples(run.result.x)
    P = robot.tcp_positions(np.asarray(Q))
    return float(np.min(np.linalg.norm(P - np.array([0.3906, 0.3389, 0.9926]), axis=1)) - 0.060)


def test_a_segment_the_search_leaves_in_the_cell_is_searched_again_then_keeps_the_programs_motion(set1, monkeypatch):
    robot, q = set1
    cell = build_cell(robot, str(ROOT / "examples" / "cell.yaml"), robot_spec="irb140")
    _no_terms(monkeypatch)  # the ball is on the pure-length path: a search blind to it hits it
    # the continuation: that segment searched again on its own with the clearance term's weight raised
    run = optimize_path(robot, q, cell=cell, **FAST)
    s = run.summary()
    assert s["cleared_by_continuation"] and not s["kept_program_motion"]
    assert s["clear"] and s["min_clearance_mm"] >= 10.0 and _ball_clear(robot, run) >= 0.010
    assert s["length_m"] < s["linear"]
    continued = s["length_m"]
    # without the continuation: the segment keeps the program's own motion, and the summary says which
    import pathopt.optimize as popt
    monkeypatch.setattr(popt, "CONTINUATION_FACTORS", ())
    run = optimize_path(robot, q, cell=cell, **FAST)
    s = run.summary()
    assert s["kept_program_motion"] and "cleared_by_continuation" not in s
    assert s["clear"] and s["min_clearance_mm"] >= 10.0 and _ball_clear(robot, run) >= 0.010
    assert continued < s["length_m"] < s["linear"]
    # every path reported is checked at a step of at most 1 mm of any arm point's motion
    assert 0 < s["max_step_mm"] <= 1.0 and 0 < s["program_clearance"]["max_step_mm"] <= 1.0
    assert all(0 < s["baselines"][k]["max_step_mm"] <= 1.0 for k in ("linear", "cubic"))


def _seeded_cell(robot, q, free, seed, tmp_path):
    """A sphere and a box, random but seeded, on the pure-length TCP path where the program's own motion is clear."""
    rng = np.random.default_rng(seed)
    Q, seg, _ = free.problem.samples(free.result.x)
    P, seg = robot.tcp_positions(np.asarray(Q)), np.asarray(seg)
    own = program_tcp_paths(robot, q, 200)
    far = [i for i in range(0, len(P), 3) if np.min(np.linalg.norm(own[seg[i]] - P[i], axis=1)) > 0.06]
    rng.shuffle(far)
    far = far[:30]  # a bounded number of tries
    head = "units: {length: mm, angle: deg}\nclearance: 10\nobstacles:\n"
    lines, placed = [], []
    for i in far:
        if len(lines) == 2:
            break
        if any(np.linalg.norm(P[i] - p) < 0.2 for p in placed):
            continue
        mm = [round(1000 * float(v), 1) for v in P[i]]
        line = ("{name: ball, sphere: {radius: %d}, pose: %s}" % (rng.integers(30, 70), mm) if not lines else
                "{name: crate, box: {size: %s}, pose: %s}" % ([int(v) for v in rng.integers(50, 140, 3)],
                                                              mm + [int(v) for v in rng.integers(0, 90, 3)]))
        path = tmp_path / f"cell{seed}.yaml"
        path.write_text(head + "".join("  - " + ln + "\n" for ln in lines + [line]))
        if check_path(build_cell(robot, str(path), robot_spec="irb140"), *linear_rows(q)).closest.distance > 0.012:
            lines.append(line)
            placed.append(P[i])
    path.write_text(head + "".join("  - " + ln + "\n" for ln in lines))
    return build_cell(robot, str(path), robot_spec="irb140"), len(lines)


@pytest.mark.parametrize("seed", [4, 8])
def test_seeded_obstacles_on_another_target_sets_path_are_cleared(set1, seed, tmp_path):
    robot, q1 = set1
    rng = np.random.default_rng(seed)  # a held-out target set: set 1 moved, inside the limits
    q = np.clip(q1 + rng.normal(0, 0.25, q1.shape), np.asarray(robot.lower) + 0.1, np.asarray(robot.upper) - 0.1)
    free = optimize_path(robot, q, **FAST)
    cell, placed = _seeded_cell(robot, q, free, seed, tmp_path)
    assert placed == 2
    assert check_path(cell, *(np.asarray(a) for a in free.problem.samples(free.result.x))).closest.distance < 0.010
    run = optimize_path(robot, q, cell=cell, **FAST)
    s = run.summary()
    assert s["clear"] and s["min_clearance_mm"] >= 10.0, s["closest"]
    assert s["length_m"] < s["linear"]


def test_scene_in_an_experiment_file_reaches_every_task(tmp_path):
    from pathopt.experiment import load_experiment
    from pathopt.runner import run_task
    (tmp_path / "cell.yaml").write_text((ROOT / "examples" / "cell.yaml").read_text())
    (tmp_path / "set1.csv").write_text(SET1.read_text())
    exp = tmp_path / "study.yaml"
    exp.write_text("robot: irb140\ntargets: set1.csv\nscene: cell.yaml\nbaselines: [linear, cubic]\nmethods:\n"
                   "  - {name: quick, method: 'nlopt:LD_LBFGS', maxeval: 60, nodes: 4, density: 24, "
                   "time_budget: none, global_starts: 0, threads: 1}\n")
    e = load_experiment(exp)
    assert e.tasks[0].scene == str((tmp_path / "cell.yaml").resolve())
    out = run_task(e.tasks[0], str(tmp_path / "results"))
    s = out["summary"]
    assert s["clearance_mm"] == 10.0 and s["clear"] and s["min_clearance_mm"] >= 10.0
    assert s["scene"] == str((tmp_path / "cell.yaml").resolve())
    # the report says the clearance and where the closest approach is
    from pathopt.report import write_report
    report = write_report(tmp_path, figures=False, html=False).read_text()
    section = report[report.index("### Clearance to the cell"):]
    row = next(line for line in section.splitlines() if line.startswith("| quick"))
    assert f"{s['min_clearance_mm']:.4g}"[:4] in row and s["closest"]["obstacle"] in row and s["closest"]["link"] in row
    # the scene's content is part of what a task's result depends on
    fp = e.tasks[0].fingerprint
    (tmp_path / "cell.yaml").write_text((ROOT / "examples" / "cell.yaml").read_text().replace("radius: 60", "radius: 61"))
    assert load_experiment(exp).tasks[0].fingerprint != fp


def test_a_bad_scene_in_an_experiment_file_is_located(run_cli, tmp_path):
    from cli_checks import assert_one_line_error
    (tmp_path / "set1.csv").write_text(SET1.read_text())
    exp = tmp_path / "study.yaml"
    exp.write_text("robot: irb140\ntargets: set1.csv\nscene: nowhere.yaml\nmethods:\n  - {name: a, method: anneal}\n")
    assert_one_line_error(run_cli("run", exp, "--out", tmp_path / "o"), "study.yaml:3", "scene", "nowhere.yaml")
    (tmp_path / "bad.yaml").write_text("units: {length: mm, angle: deg}\nobstacles:\n"
                                       "  - {name: a, sphere: {radius: 0}, pose: [0, 0, 0]}\n")
    exp.write_text("robot: irb140\ntargets: set1.csv\nscene: bad.yaml\nmethods:\n  - {name: a, method: anneal}\n")
    assert_one_line_error(run_cli("run", exp, "--out", tmp_path / "o"), "bad.yaml:3", "radius", "> 0")
    assert not (tmp_path / "o").exists()


def _cylinder_distance(p, a, b, r):
    """Closed form: distance of points p (k x 3) to the solid cylinder of axis a -> b and radius r [m]."""
    ax = (b - a) / np.linalg.norm(b - a)
    h = 0.5 * np.linalg.norm(b - a)
    d = p - 0.5 * (a + b)
    z = d @ ax
    rho = np.linalg.norm(d - np.outer(z, ax), axis=1)
    qr, qz = rho - r, np.abs(z) - h
    outside = np.hypot(np.maximum(qr, 0), np.maximum(qz, 0))
    return np.where((qr > 0) | (qz > 0), outside, np.maximum(qr, qz))


def test_a_urdf_arms_collision_primitives_clear_the_cell(tmp_path):
    from pathopt.robot_file import robot as load_robot
    text = (ROOT / "python" / "pathopt" / "data" / "irb140.urdf").read_text()
    col = {"link_2": '<cylinder radius="0.06" length="0.36"/>', "link_3": '<cylinder radius="0.05" length="0.30"/>',
           "link_5": '<sphere radius="0.05"/>', "link_6": '<sphere radius="0.04"/>'}
    origin = {"link_2": '<origin xyz="0 0 0.18"/>', "link_3": '<origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>',
              "link_5": "", "link_6": ""}
    for name, geo in col.items():
        text = text.replace(f'<link name="{name}"/>', f'<link name="{name}"><collision>{origin[name]}<geometry>{geo}'
                                                      '</geometry></collision></link>')
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text)
    robot = load_robot(str(urdf))
    q = np.asarray(pathopt.read_program(str(SET1), robot=robot), dtype=float)
    cell = build_cell(robot, str(ROOT / "examples" / "cell.yaml"), robot_spec=str(urdf))
    assert cell.body_source.startswith("the URDF's <collision> elements (4)")
    assert check_path(cell, *linear_rows(q)).closest.distance >= 0.010
    free = optimize_path(robot, q, **FAST)
    assert check_path(cell, *(np.asarray(a) for a in free.problem.samples(free.result.x))).closest.distance < 0.010
    run = optimize_path(robot, q, cell=cell, **FAST)
    s = run.summary()
    assert s["clear"] and s["min_clearance_mm"] >= 10.0 and s["length_m"] < s["linear"]
    # independent of pathopt.cell: the primitives from the joint origins (FK kernel), closed form, against the ball
    Q, _, _ = run.problem.samples(run.result.x)
    O = np.asarray(robot.joint_origins(np.asarray(Q)))
    ball, r = np.array([0.3906, 0.3389, 0.9926]), 0.060
    d2 = np.array([_cylinder_distance(ball[None], o[2], o[3], 0.06)[0] for o in O])
    d3 = np.array([_cylinder_distance(ball[None], o[3], o[3] + 0.30 * (o[5] - o[3]) / np.linalg.norm(o[5] - o[3]),
                                      0.05)[0] for o in O])
    d5 = np.linalg.norm(O[:, 5] - ball, axis=1) - 0.05
    d6 = np.linalg.norm(O[:, 6] - ball, axis=1) - 0.04
    assert min(d2.min(), d3.min(), d5.min(), d6.min()) - r >= 0.010 - 2e-4  # samples 2e-4 apart at most
