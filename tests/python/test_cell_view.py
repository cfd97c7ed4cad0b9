"""--scene on pareto and view: every point of a front is checked against the cell; the view draws the obstacles,
the arm's collision geometry at the closest approach and that approach."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from pathopt import _core
from pathopt.view import shape_mesh

ROOT = Path(__file__).resolve().parents[2]
SET1 = ROOT / "examples" / "irb140_set1_targets.csv"
CELL = ROOT / "examples" / "cell.yaml"
QUICK = ["--maxeval", "60", "--nodes", "4", "--density", "24"]


def test_shape_meshes_have_the_shapes_extent():
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    V, F = shape_mesh(_core.Shape.box(np.array([0.2, 0.4, 0.6]), np.eye(4)), T)
    assert np.allclose(V.min(axis=0), [0.9, 1.8, 2.7]) and np.allclose(V.max(axis=0), [1.1, 2.2, 3.3])
    assert F.shape == (12, 3)
    V, _ = shape_mesh(_core.Shape.capsule(np.zeros(3), np.array([0.0, 0.0, 0.5]), 0.1), np.eye(4))
    assert V[:, 2].min() == pytest.approx(-0.1) and V[:, 2].max() == pytest.approx(0.6)
    V, _ = shape_mesh(_core.Shape.cylinder(0.1, 0.4, np.asarray(_core.pose_xyz_rpy(np.zeros(3), np.array([np.pi / 2, 0, 0])))),
                      np.eye(4))
    assert np.ptp(V[:, 1]) == pytest.approx(0.4) and np.ptp(V[:, 2]) == pytest.approx(0.2, abs=1e-3)
    assert shape_mesh(_core.Shape.plane(np.array([0.0, 0.0, 1.0]), 0.0), np.eye(4)) is None


def test_view_draws_the_cell_the_arm_body_and_the_closest_approach(run_cli, tmp_path):
    out = tmp_path / "r"
    proc = run_cli("optimize", SET1, "--out", out, "--time-budget", "none", "--scene", CELL, *QUICK)
    assert proc.returncode == 0, proc.stderr
    closest = json.loads((out / "summary.json").read_text())["closest"]
    proc = run_cli("view", out)  # the run's own scene, from summary.json
    assert proc.returncode == 0, proc.stderr
    html = (out / "view.html").read_text()
    assert "cell: obstacles" in html and "collision geometry at the closest approach" in html
    assert f"closest approach: {closest['distance_mm']} mm, {closest['link']} to {closest['obstacle']}" in html
    assert html.count('"type":"mesh3d"') >= 1 + 6  # the ball and the arm's links
    # another cell given on the command line: its obstacles drawn (a box named crate)
    other = tmp_path / "other.yaml"
    other.write_text("units: {length: mm, angle: deg}\nobstacles:\n"
                     "  - {name: crate, box: {size: [100, 100, 100]}, pose: [500, 0, 300, 0, 0, 20]}\n"
                     "  - {name: floor, plane: {normal: [0, 0, 1], offset: -5}}\n")
    proc = run_cli("view", out, "--scene", other, "--out", tmp_path / "v.html")
    assert proc.returncode == 0, proc.stderr
    html = (tmp_path / "v.html").read_text()
    assert '"hovertext":"crate"' in html and "cell: plane floor" in html
    # a bad cell file for the view: one located line, nothing written
    bad = tmp_path / "bad.yaml"
    bad.write_text("units: {length: mm, angle: deg}\nobstacles:\n  - {name: a, cone: {r: 1}, pose: [0, 0, 0]}\n")
    proc = run_cli("view", out, "--scene", bad, "--out", tmp_path / "w.html")
    assert proc.returncode == 2 and re.search(r"bad\.yaml:3: .*cone", proc.stderr), proc.stderr
    assert not (tmp_path / "w.html").exists()


def test_pareto_checks_every_point_against_the_cell(run_cli, tmp_path):
    proc = run_cli("pareto", SET1, "--out", tmp_path / "p", "--points", "2", "--scene", CELL, *QUICK)
    assert proc.returncode == 0, proc.stderr
    assert "every point checked" in proc.stdout
    for folder in sorted((tmp_path / "p" / "points").iterdir()):
        s = json.loads((folder / "summary.json").read_text())
        assert s["clearance_mm"] == 10.0 and s["clear"] and s["min_clearance_mm"] >= 10.0, folder
        assert s["scene"] == str(CELL.resolve())
