"""URDF robots, tools and the new presets through the Python API and the command line: the IRB140
URDF gives the preset's lengths, the tool's TCP against an independent computation, every refusal
one located line."""
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import pathopt

URDF = Path(str(resources.files("pathopt").joinpath("data", "irb140.urdf")))
SET1 = "irb140_set1_targets.csv"


def _mdh(alpha, a, theta, d):
    """Craig's modified DH transform Rx(alpha) Tx(a) Rz(theta) Tz(d), written out by hand."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0, 0, 0, 1]])


def irb140_flange(q):
    """The IRB140's flange frame (4 x 4) from the paper's Table 2 as modified DH, in numpy only."""
    alpha = np.radians([0, -90, 0, -90, 90, -90])
    a = [0, 0.070, 0.360, 0, 0, 0]
    d = [0.352, 0, 0, 0.380, 0, 0.065]
    theta = np.radians([0, -90, 0, 0, 0, 180])
    T = np.eye(4)
    for i in range(6):
        T = T @ _mdh(alpha[i], a[i], q[i] + theta[i], d[i])
    return T


def random_q(robot, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(np.asarray(robot.lower), np.asarray(robot.upper), size=(n, robot.dof))


# ---- the IRB140 URDF ------------------------------------------------------------------------

def test_irb140_urdf_is_the_preset():
    u, p = pathopt.robot(str(URDF)), pathopt.robot("irb140")
    assert u.dof == 6 and not u.is_dh and u.convention is None
    assert list(u.joint_names) == [f"joint_{i}" for i in range(1, 7)]
    Q = random_q(p, 1000, 1)
    np.testing.assert_allclose(u.tcp_positions(Q), p.tcp_positions(Q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(u.tcp_positions(Q), u.tcp_positions_kdl(Q), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(u.lower, p.lower)
    np.testing.assert_array_equal(u.upper, p.upper)
    np.testing.assert_array_equal(u.max_velocity, p.max_velocity)
    assert u.acceleration_assumed


def test_length_of_set1_on_the_urdf_equals_the_preset(run_cli, reference):
    targets = str(reference(SET1))
    out = {}
    for robot in ("irb140", str(URDF)):
        proc = run_cli("length", targets, "--robot", robot, "--interp", "cubic", "--json")
        assert proc.returncode == 0, proc.stderr
        out[robot] = json.loads(proc.stdout)
    u, p = out[str(URDF)], out["irb140"]
    assert round(u["total"], 4) == 12.6964
    assert abs(u["total"] - p["total"]) < 1e-9
    np.testing.assert_allclose(u["segments"], p["segments"], rtol=0, atol=1e-9)
    assert u["convention"] == "urdf" and p["convention"] == "modified"


def test_base_and_tip_choose_the_chain(run_cli, reference):
    wrist = pathopt.robot(str(URDF), tip="link_5")
    assert wrist.dof == 5
    np.testing.assert_allclose(wrist.tcp_position(np.zeros(5)), [0.450, 0, 0.712], atol=1e-12)
    proc = run_cli("length", str(reference(SET1)), "--robot", str(URDF), "--tip", "link_5")
    assert proc.returncode == 2
    assert "6 joint columns, robot 'abb_irb140' has 5 joints" in proc.stderr


def test_base_and_tip_are_for_urdf_robots_only(run_cli, reference):
    with pytest.raises(pathopt.Error, match="base and tip name links of a URDF file"):
        pathopt.robot("irb140", tip="tool0")
    proc = run_cli("length", str(reference(SET1)), "--base", "base_link")
    assert proc.returncode == 2 and "--robot: base and tip name links of a URDF file" in proc.stderr


def test_bench_fk_runs_on_a_urdf(run_cli):
    proc = run_cli("bench", "fk", "--robot", str(URDF), "--samples", "500", "--repeats", "1", "--json")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    assert r["robot"] == "abb_irb140" and r["max_abs_diff_m"] < 1e-12


# ---- the YAML beside a URDF -----------------------------------------------------------------

def test_yaml_beside_the_urdf_gives_accelerations_and_a_tool(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(URDF.read_text())
    (tmp_path / "arm.urdf.yaml").write_text(
        "units: {length: mm, angle: deg}\n"
        "max_acceleration: {joint_1: 500, joint_2: 600, joint_3: 700, joint_4: 800, joint_5: 900, joint_6: 1000}\n"
        "tool: [0, 0, 150]\n")
    r = pathopt.robot(str(urdf))
    assert not r.acceleration_assumed
    np.testing.assert_allclose(r.max_acceleration, np.radians([500, 600, 700, 800, 900, 1000]), rtol=1e-15)
    np.testing.assert_allclose(r.tool_offset, [0, 0, 0.150], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.tcp_position(np.zeros(6)), [0.665, 0, 0.712], atol=1e-12)


def test_yaml_beside_the_urdf_needs_every_chain_joint(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(URDF.read_text())
    side = tmp_path / "arm.urdf.yaml"
    side.write_text("units: {length: mm, angle: deg}\nmax_acceleration: {joint_1: 500, joint_7: 1}\n")
    with pytest.raises(pathopt.InputError) as e:
        pathopt.robot(str(urdf))
    assert e.value.path == str(side) and e.value.line == 2 and e.value.field == "max_acceleration"
    assert "no joint 'joint_7' on the chain" in e.value.reason
    side.write_text("units: {length: mm, angle: deg}\ntool: [1, 2]\n")
    with pytest.raises(pathopt.InputError) as e:
        pathopt.robot(str(urdf))
    assert e.value.line == 2 and e.value.field == "tool"


# ---- the tool -------------------------------------------------------------------------------

def test_tool_tcp_against_an_independent_computation():
    t = np.array([0.012, -0.034, 0.2105])
    r = pathopt.robot("irb140", tool=[*t, 0.3, -0.2, 1.1])
    Q = random_q(r, 200, 4)
    expected = []
    for q in Q:
        T = irb140_flange(q)
        expected.append(T[:3, 3] + T[:3, :3] @ t)
    np.testing.assert_allclose(r.tcp_positions(Q), np.array(expected), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.tool_rpy, [0.3, -0.2, 1.1], atol=1e-12)
    # without the tool the same hand computation gives the flange
    flange = np.array([irb140_flange(q)[:3, 3] for q in Q])
    np.testing.assert_allclose(pathopt.robot("irb140").tcp_positions(Q), flange, rtol=0, atol=1e-12)


def test_cli_tool_is_mm_and_deg_and_lengthens_the_path(run_cli, reference):
    targets = str(reference(SET1))
    lengths = {}
    for tool in (None, "0,0,150", "0,0,150,10,20,30"):
        args = ["length", targets, "--json", "--interp", "cubic"] + ([] if tool is None else ["--tool", tool])
        proc = run_cli(*args)
        assert proc.returncode == 0, proc.stderr
        lengths[tool] = json.loads(proc.stdout)["total"]
    arm = pathopt.robot("irb140", tool=[0, 0, 0.150])
    from pathopt.targets import read_targets
    q = np.asarray(read_targets(targets))  # radians
    spline = pathopt.JointSpline(pathopt.Interpolation.Cubic, q)
    assert abs(lengths["0,0,150"] - pathopt.path_length(arm, spline, 320).total) < 1e-9
    assert lengths["0,0,150"] > lengths[None] + 0.5  # the wrist turns: the TCP 150 mm out travels further
    assert lengths["0,0,150,10,20,30"] == lengths["0,0,150"]  # the tool's rotation does not move its TCP


@pytest.mark.parametrize("tool, what", [("1,2", "3 or 6 finite numbers"), ("1,2,3,4", "3 or 6 finite numbers"),
                                         ("a,b,c", "expected X,Y,Z"), ("1,2,nan", "3 or 6 finite numbers")])
def test_cli_bad_tool_is_one_line(run_cli, reference, tool, what):
    proc = run_cli("length", str(reference(SET1)), "--tool", tool)
    assert proc.returncode == 2
    assert proc.stderr.startswith("pathopt: error: --tool: ") and what in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_robot_yaml_tool_in_file_units(tmp_path):
    from test_robot_file import example_text
    f = tmp_path / "arm.yaml"
    f.write_text(example_text() + "tool: [10, 20, 150, 0, 90, 0]\n")
    r = pathopt.robot(str(f))
    np.testing.assert_allclose(r.tool_offset, [0.010, 0.020, 0.150], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.tool_rpy, [0, math.pi / 2, 0], atol=1e-12)
    ref = pathopt.robot("irb140", tool=[0.010, 0.020, 0.150, 0, math.pi / 2, 0])
    Q = random_q(r, 100, 8)
    np.testing.assert_allclose(r.tcp_positions(Q), ref.tcp_positions(Q), rtol=0, atol=1e-15)
    f.write_text(example_text() + "tool: [10, 20]\n")
    with pytest.raises(pathopt.InputError) as e:
        pathopt.robot(str(f))
    assert e.value.field == "tool" and "3 numbers (x, y, z) or 6" in e.value.reason


# ---- refusals through the command line ------------------------------------------------------

ARM = """<robot name="arm">
  <link name="base_link"/>
  <link name="l1"/>
  <link name="tool0"/>
  <joint name="j1" type="{type}">
    <parent link="base_link"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    {limit}
  </joint>
  <joint name="j2" type="fixed">
    <parent link="l1"/>
    <child link="tool0"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>
"""
LIMIT = '<limit lower="-1" upper="1" velocity="1" effort="0"/>'


@pytest.mark.parametrize("text, line, what", [
    (ARM.format(type="revolute", limit=LIMIT).replace("<link name=\"l1\"/>", "<link name=\"l1\">"), 3,
     "malformed XML: XML_ERROR_MISMATCHED_ELEMENT"),
    (ARM.format(type="revolute", limit=LIMIT).replace('<robot name="arm">',
                                                      '<robot name="arm" xmlns:xacro="http://ros.org/wiki/xacro">'),
     1, "xacro is not read: expand it first"),
    (ARM.format(type="continuous", limit=""), 5, "joint 'j1' is continuous"),
    (ARM.format(type="prismatic", limit=LIMIT), 5, "joint 'j1' is prismatic: pathopt supports revolute joints only"),
    (ARM.format(type="revolute", limit=""), 5, "joint 'j1' (revolute) has no <limit"),
])
def test_bad_urdf_is_one_located_line(run_cli, reference, tmp_path, text, line, what):
    f = tmp_path / "arm.urdf"
    f.write_text(text)
    proc = run_cli("length", str(reference(SET1)), "--robot", str(f))
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"pathopt: error: {f}:{line}: "), proc.stderr
    assert what in proc.stderr and proc.stderr.count("\n") == 1


def test_unknown_tip_names_the_links(run_cli, reference, tmp_path):
    f = tmp_path / "arm.urdf"
    f.write_text(ARM.format(type="revolute", limit=LIMIT))
    proc = run_cli("length", str(reference(SET1)), "--robot", str(f), "--tip", "flange")
    assert proc.returncode == 2
    assert proc.stderr == f"pathopt: error: {f}: no link 'flange' (the tip); the links are: base_link, l1, tool0\n"


def test_joint_count_differing_from_the_targets(run_cli, reference, tmp_path):
    f = tmp_path / "arm.urdf"
    f.write_text(ARM.format(type="revolute", limit=LIMIT))
    proc = run_cli("length", str(reference(SET1)), "--robot", str(f))
    assert proc.returncode == 2
    assert "6 joint columns, robot 'arm' has 1 joints" in proc.stderr


def test_xacro_file_is_refused_by_its_ending(run_cli, reference, tmp_path):
    f = tmp_path / "arm.urdf.xacro"
    f.write_text(ARM.format(type="revolute", limit=LIMIT))
    proc = run_cli("length", str(reference(SET1)), "--robot", str(f))
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"pathopt: error: {f}:1: xacro is not read: expand it first")


# ---- the new presets ------------------------------------------------------------------------

@pytest.mark.parametrize("name, home", [("irb120", [0.374, 0, 0.630]), ("ur5e", [-0.8172, -0.2329, 0.0628]),
                                        ("kr6-r900", [0.980, 0, 0.435])])
def test_new_presets_home_and_kdl(name, home):
    r = pathopt.robot(name)
    assert r.dof == 6 and r.max_velocity.size == 6 and r.acceleration_assumed
    np.testing.assert_allclose(r.tcp_position(np.zeros(6)), home, atol=1e-12)
    Q = random_q(r, 300, 2)
    np.testing.assert_allclose(r.tcp_positions(Q), r.tcp_positions_kdl(Q), rtol=0, atol=1e-12)


def test_summary_json_records_the_tool(run_cli, reference, tmp_path):
    out = {}
    for tool in (None, "0,0,150,0,90,0"):
        d = tmp_path / ("flange" if tool is None else "tool")
        args = ["optimize", str(reference(SET1)), "--robot", str(URDF), "--time-budget", "none", "--nodes", "2",
                "--density", "8", "--maxeval", "30", "--global-starts", "0", "--out", str(d)]
        proc = run_cli(*(args + ([] if tool is None else ["--tool", tool])))
        assert proc.returncode == 0, proc.stderr
        out[tool] = json.loads((d / "summary.json").read_text())
    assert out[None]["tool"] == {"xyz_mm": [0.0, 0.0, 0.0], "rpy_deg": [0.0, 0.0, 0.0]}
    t = out["0,0,150,0,90,0"]["tool"]
    np.testing.assert_allclose(t["xyz_mm"], [0, 0, 150], atol=1e-9)
    np.testing.assert_allclose(t["rpy_deg"], [0, 90, 0], atol=1e-9)
    # the baselines are the tool's: its cubic spline (8 samples per segment, as --density) is what length measures
    proc = run_cli("length", str(reference(SET1)), "--robot", str(URDF), "--tool", "0,0,150", "--density", "8",
                   "--json", "--interp", "cubic")
    assert abs(out["0,0,150,0,90,0"]["cubic"] - json.loads(proc.stdout)["total"]) < 1e-9
    assert out["0,0,150,0,90,0"]["cubic"] > out[None]["cubic"] + 0.5


def test_experiment_file_reads_a_urdf_robot(tmp_path):
    from pathopt.experiment import load_experiment
    sets = tmp_path / "sets.csv"
    q = pathopt.default_targets().degrees
    sets.write_text("q1,q2,q3,q4,q5,q6\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in q[:4]) + "\n")
    (tmp_path / "arms").mkdir()
    (tmp_path / "arms" / "irb140.urdf").write_text(URDF.read_text())
    exp = tmp_path / "exp.yaml"
    exp.write_text("robot: arms/irb140.urdf\ntargets: sets.csv\nmethods:\n  - {name: sa, method: anneal, nodes: 2, "
                   "density: 8, iterations: 3}\nseeds: [1]\noutput: out\n")
    e = load_experiment(exp)
    assert e.robot.name == "abb_irb140" and not e.robot.is_dh
    assert e.robot_spec == str(tmp_path / "arms" / "irb140.urdf")
    # a broken URDF is located in the URDF, not in the experiment file
    (tmp_path / "arms" / "irb140.urdf").write_text("<robot name='a'>\n<link name='x'>\n</robot>\n")
    with pytest.raises(pathopt.InputError) as err:
        load_experiment(exp)
    assert err.value.path == str(tmp_path / "arms" / "irb140.urdf") and err.value.line == 2
