"""The cell: obstacles placed on the pure-length path are cleared (by the exact check and by an independent
closed-form check of the TCP), the program's own motion hitting the cell stops the run, a mesh box and a
primitive box give the same clearances, bad cell input is one located line."""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

import pathopt
from pathopt import _core
from pathopt.cell import build_cell, check_path, linear_rows, program_tcp_paths
from pathopt.optimize import optimize_path

from cli_checks import assert_one_line_error

ROOT = Path(__file__).resolve().parents[2]
SET1 = ROOT / "examples" / "irb140_set1_targets.csv"
FAST = dict(time_budget="none", maxeval=200, threads=1, nodes=10, density=64)


def _box_stl(path: Path, size, centre) -> None:
    """An ASCII STL of a box (12 triangles, outward normals)."""
    h = np.asarray(size, dtype=float) / 2
    c = np.asarray(centre, dtype=float)
    V = np.array([[(-1) ** (1 - (i & 1)), (-1) ** (1 - ((i >> 1) & 1)), (-1) ** (1 - ((i >> 2) & 1))]
                  for i in range(8)]) * h + c
    F = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4), (2, 6, 3), (3, 6, 7), (0, 4, 2),
         (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    lines = ["solid box"]
    for a, b, d in F:
        n = np.cross(V[b] - V[a], V[d] - V[a])
        n = n / np.linalg.norm(n)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop",
                  *[f"vertex {V[k][0]} {V[k][1]} {V[k][2]}" for k in (a, b, d)], "endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid box"]) + "\n")


@pytest.fixture(scope="module")
def set1():
    robot = _core.Robot.preset("irb140")
    q = np.asarray(pathopt.read_program(str(SET1), robot=robot), dtype=float)
    free = optimize_path(robot, q, **FAST)
    return robot, q, free


def _far_points(robot, q, run, count):
    """Points of the pure-length TCP path farthest from the program's own TCP path, in different segments."""
    Q, seg, _ = run.problem.samples(run.result.x)
    P, seg = robot.tcp_positions(Q), np.asarray(seg)
    own = program_tcp_paths(robot, q, 200)
    best = []
    for s in range(len(q) - 1):
        for i in np.flatnonzero(seg == s)[::25]:
            best.append((float(np.min(np.linalg.norm(own[s] - P[i], axis=1))), s, P[i]))
    best.sort(key=lambda t: -t[0])
    return best


def test_a_sphere_and_a_box_on_the_shortest_path_are_cleared(set1, tmp_path):
    robot, q, free = set1
    mm = lambda p: [round(1000 * float(v), 1) for v in p]  # noqa: E731
    lines = {"ball": "{name: ball, sphere: {radius: 60}, pose: %s}",
             "crate": "{name: crate, box: {size: [100, 100, 100]}, pose: %s}"}
    head = "units: {length: mm, angle: deg}\nclearance: 10\nobstacles:\n"
    # each obstacle where the pure-length TCP path leaves the program's corridor most, the program's own
    # motion (arm, tool) staying clear of it
    placed = {}
    for d, s, p in _far_points(robot, q, free, 0):
        name = next((n for n in lines if n not in placed), None)
        if name is None or d < 0.08:
            break
        if any(np.linalg.norm(pp - p) < 0.25 for _, pp in placed.values()):
            continue
        probe = tmp_path / "probe.yaml"
        probe.write_text(head + "  - " + lines[name] % mm(p) + "\n")
        if check_path(build_cell(robot, str(probe), robot_spec="irb140"), *linear_rows(q)).closest.distance > 0.03:
            placed[name] = (s, p)
    assert len(placed) == 2, "two places on the pure-length path away from the program's motion"
    p1, p2 = placed["ball"][1], placed["crate"][1]
    scene = tmp_path / "cell.yaml"
    scene.write_text(head + "".join("  - " + lines[n] % mm(placed[n][1]) + "\n" for n in lines))
    cell = build_cell(robot, str(scene), robot_spec="irb140")
    prog = check_path(cell, *linear_rows(q))
    assert prog.closest.distance >= 0.010, "the program's own motion must be clear for this test"
    free_check = check_path(cell, *(np.asarray(a) for a in free.problem.samples(free.result.x)))
    assert free_check.closest.distance < 0.0, "the obstacles must sit on the pure-length path"

    run = optimize_path(robot, q, cell=cell, **FAST)
    s = run.summary()
    assert s["clear"] and s["min_clearance_mm"] >= 10.0 - 1e-6, s["closest"]
    assert s["clearance_mm"] == 10.0 and len(s["segment_clearance_mm"]) == len(q) - 1
    assert s["length_m"] < s["linear"]  # still shorter than the program's own motion
    # independent of FCL: the TCP samples against the closed-form sphere and box
    Q, _, _ = run.problem.samples(run.result.x)
    P = robot.tcp_positions(np.asarray(Q))
    assert np.min(np.linalg.norm(P - np.round(p1, 4), axis=1)) - 0.060 >= 0.010 - 1e-6
    c2 = np.round(p2, 4)
    outside = np.maximum(np.abs(P - c2) - 0.050, 0.0)
    assert np.min(np.linalg.norm(outside, axis=1)) >= 0.010 - 1e-6


def test_program_motion_through_a_wall_stops_with_where(run_cli, tmp_path):
    targets = tmp_path / "two.csv"
    targets.write_text("q1,q2,q3,q4,q5,q6\n-30,0,0,0,30,0\n30,0,0,0,30,0\n")
    scene = tmp_path / "wall.yaml"
    # a 2 mm wall the arm sweeps through between the two targets (each target clear of it)
    scene.write_text("units: {length: mm, angle: deg}\nobstacles:\n"
                     "  - {name: wall, box: {size: [300, 2, 300]}, pose: [450, 0, 712]}\n")
    robot = _core.Robot.preset("irb140")
    cell = build_cell(robot, str(scene), robot_spec="irb140")
    q = np.radians([[-30, 0, 0, 0, 30, 0], [30, 0, 0, 0, 30, 0]])
    assert cell.model.distance(q[0]).distance > 0.02 and cell.model.distance(q[1]).distance > 0.02
    proc = run_cli("optimize", targets, "--scene", scene, "--out", tmp_path / "out", "--maxeval", "20",
                   "--nodes", "3", "--density", "16", "--time-budget", "none")
    line = assert_one_line_error(proc, "hits the cell", "segment 1", "wall", "mm deep", "--allow-program-contact")
    assert "wall.yaml" in line
    assert not (tmp_path / "out").exists()


def test_mesh_box_and_primitive_box_give_the_same_clearance(run_cli, tmp_path):
    _box_stl(tmp_path / "crate.stl", [200, 300, 100], [0, 0, 0])
    common = "units: {length: mm, angle: deg}\nclearance: 5\nobstacles:\n"
    (tmp_path / "prim.yaml").write_text(common + "  - {name: crate, box: {size: [200, 300, 100]}, "
                                                 "pose: [600, 0, 100, 0, 0, 30]}\n")
    (tmp_path / "mesh.yaml").write_text(common + "  - {name: crate, mesh: {file: crate.stl}, "
                                                 "pose: [600, 0, 100, 0, 0, 30]}\n")
    out = {}
    for name in ("prim", "mesh"):
        proc = run_cli("length", SET1, "--interp", "cubic", "--density", "40", "--scene", tmp_path / f"{name}.yaml",
                       "--json")
        assert proc.returncode == 0, proc.stderr
        out[name] = json.loads(proc.stdout)
    a, b = out["prim"], out["mesh"]
    assert a["min_clearance_mm"] == pytest.approx(b["min_clearance_mm"], abs=1e-3)
    assert a["segment_clearance_mm"] == pytest.approx(b["segment_clearance_mm"], abs=1e-3)
    assert a["closest"]["segment"] == b["closest"]["segment"] and a["closest"]["obstacle"] == "crate"


def _scene(tmp_path, body: str) -> Path:
    p = tmp_path / "bad.yaml"
    p.write_text("units: {length: mm, angle: deg}\nobstacles:\n" + body)
    return p


@pytest.mark.parametrize("body, needles", [
    ("  - {name: a, cube: {size: [1, 2, 3]}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "cube", "unknown key"]),
    ("  - {name: a, box: {size: [100, 0, 3]}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "size[1]", "> 0"]),
    ("  - {name: a, sphere: {radius: -5}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "radius", "> 0"]),
    ("  - {name: a, sphere: {radius: 5, colour: red}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "colour"]),
    ("  - {name: a, mesh: {file: empty.stl}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "mesh", "empty"]),
    ("  - {name: a, mesh: {file: open.stl}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "not closed"]),
    ("  - {name: a, mesh: {file: junk.stl}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "cannot read the mesh"]),
    ("  - {name: a, mesh: {file: missing.stl}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "missing.stl", "does not exist"]),
    ("  - {name: a, cylinder: {radius: 50, length: 0}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "length", "> 0"]),
    ("  - {name: a, mesh: {file: empty.stl, scale: -1}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "scale", "> 0"]),
    ("  - {name: a, box: {}, pose: [0, 0, 0]}\n", ["bad.yaml:3", "box.size", "missing"]),
    ("  - {name: a, plane: {normal: [0, 0, 0]}}\n", ["bad.yaml:3", "normal", "zero"]),
])
def test_bad_cell_input_is_one_located_line(run_cli, tmp_path, body, needles):
    (tmp_path / "empty.stl").write_text("solid e\nendsolid e\n")
    (tmp_path / "open.stl").write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                       "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n")
    (tmp_path / "junk.stl").write_bytes(b"\x01\x02 this is not a mesh \xff" * 3)
    proc = run_cli("length", SET1, "--scene", _scene(tmp_path, body))
    assert_one_line_error(proc, *needles)


def test_a_bad_cell_writes_nothing(run_cli, tmp_path):
    p = _scene(tmp_path, "  - {name: a, sphere: {radius: 0}, pose: [500, 0, 500]}\n")
    proc = run_cli("optimize", SET1, "--scene", p, "--out", tmp_path / "out", "--maxeval", "5")
    assert_one_line_error(proc, "bad.yaml:3", "radius")
    assert not (tmp_path / "out").exists()


def test_a_cell_in_millimetres_declared_as_metres_is_refused(run_cli, tmp_path):
    p = tmp_path / "units.yaml"
    p.write_text("units: {length: m, angle: deg}\nobstacles:\n  - {name: t, box: {size: [800, 600, 40]}, "
                 "pose: [600, 0, 300]}\n")
    assert_one_line_error(run_cli("length", SET1, "--scene", p), "units.yaml:3", "look like millimetres")


def test_a_cell_in_metres_declared_as_millimetres_is_refused(run_cli, tmp_path):
    p = tmp_path / "units.yaml"
    p.write_text("units: {length: mm, angle: deg}\nobstacles:\n  - {name: t, box: {size: [0.8, 0.6, 0.04]}, "
                 "pose: [0.6, 0, 0.3]}\n")
    assert_one_line_error(run_cli("length", SET1, "--scene", p), "units.yaml:3", "look like metres")


def test_urdf_package_mesh_not_found_is_located(run_cli, tmp_path):
    urdf = (ROOT / "python" / "pathopt" / "data" / "irb140.urdf").read_text()
    lines = urdf.splitlines()
    i = next(k for k, ln in enumerate(lines) if '<link name="link_2"/>' in ln)
    lines[i] = ('  <link name="link_2"><collision><geometry>\n'
                '    <mesh filename="package://abb_irb140/meshes/link_2.stl"/></geometry></collision></link>')
    path = tmp_path / "arm.urdf"
    path.write_text("\n".join(lines) + "\n")
    scene = _scene(tmp_path, "  - {name: floor, plane: {normal: [0, 0, 1], offset: -10}}\n")
    proc = run_cli("length", SET1, "--robot", path, "--scene", scene, "--package-path", tmp_path)
    assert_one_line_error(proc, f"arm.urdf:{i + 2}", "package://abb_irb140", "not found")
    # with the package there, the mesh is read and checked
    (tmp_path / "abb_irb140" / "meshes").mkdir(parents=True)
    _box_stl(tmp_path / "abb_irb140" / "meshes" / "link_2.stl", [0.1, 0.1, 0.3], [0, 0, 0.15])
    proc = run_cli("length", SET1, "--robot", path, "--scene", scene, "--package-path", tmp_path, "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["min_clearance_mm"] is not None


def test_tool_shape_is_checked(run_cli, tmp_path):
    scene = _scene(tmp_path, "  - {name: floor, plane: {normal: [0, 0, 1], offset: 0}}\n")
    assert_one_line_error(run_cli("length", SET1, "--scene", scene, "--tool-shape", "cone:5"), "--tool-shape")
    assert_one_line_error(run_cli("length", SET1, "--scene", scene, "--tool-shape", "box:1,-2,3"), "--tool-shape")
    proc = run_cli("length", SET1, "--scene", scene, "--tool", "0,0,150", "--tool-shape", "sphere:30", "--json")
    assert proc.returncode == 0, proc.stderr
