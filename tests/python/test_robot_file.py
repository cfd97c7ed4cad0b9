"""Robot YAML files: the shipped example, unit conversion, validation errors located by line."""
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import pathopt

EXAMPLE = Path(str(resources.files("pathopt").joinpath("data", "irb140.yaml")))


def example_text():
    return EXAMPLE.read_text()


def line_of(text, marker):
    """1-based line of the only line of `text` containing `marker`."""
    hits = [i for i, line in enumerate(text.splitlines(), start=1) if marker in line]
    assert len(hits) == 1, (marker, hits)
    return hits[0]


def assert_same_robot(a, b, fk_tol=1e-12):
    assert a.dof == b.dof
    assert a.convention == b.convention
    np.testing.assert_allclose(a.lower, b.lower, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.upper, b.upper, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.max_velocity, b.max_velocity, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.max_acceleration, b.max_acceleration, rtol=0, atol=1e-13)
    assert a.acceleration_assumed == b.acceleration_assumed
    rng = np.random.default_rng(11)
    Q = rng.uniform(-np.pi, np.pi, size=(500, a.dof))
    np.testing.assert_allclose(a.tcp_positions(Q), b.tcp_positions(Q), rtol=0, atol=fk_tol)


def test_example_yaml_equals_the_preset():
    loaded = pathopt.robot(str(EXAMPLE))
    assert loaded.name == "irb140"
    assert_same_robot(loaded, pathopt.Robot.irb140())
    # and it is not the paper's (standard-DH) reading
    Q = np.full((1, 6), 0.3)
    assert np.abs(loaded.tcp_positions(Q) - pathopt.Robot.irb140_paper().tcp_positions(Q)).max() > 0.01


def test_robot_accepts_path_objects_presets_and_robots():
    assert_same_robot(pathopt.robot(EXAMPLE), pathopt.robot("irb140"))
    assert pathopt.robot().name == "irb140"
    assert pathopt.robot("irb140-paper").convention == pathopt.DhConvention.Standard
    r = pathopt.Robot.irb140()
    assert pathopt.robot(r) is r


def test_unknown_preset_names_the_presets():
    with pytest.raises(pathopt.Error, match=r"unknown robot 'irb4600'.*irb140, irb140-paper"):
        pathopt.robot("irb4600")


def to_m_rad(text):
    """The example rewritten in metres and radians (every number converted here, independently)."""
    import yaml
    data = yaml.safe_load(text)
    data["units"] = {"length": "m", "angle": "rad"}
    for j in data["joints"]:
        for k in ("a", "d"):
            j[k] = j[k] / 1000.0
        for k in ("alpha", "theta", "lower", "upper", "max_velocity", "max_acceleration"):
            if k in j:
                j[k] = j[k] * math.pi / 180.0
    return yaml.safe_dump(data)


def test_mm_deg_file_equals_m_rad_file(tmp_path):
    m_rad = tmp_path / "irb140_si.yaml"
    m_rad.write_text(to_m_rad(example_text()))
    assert "units:\n  angle: rad\n  length: m" in m_rad.read_text()
    assert_same_robot(pathopt.robot(str(EXAMPLE)), pathopt.robot(str(m_rad)), fk_tol=1e-15)


def test_declared_units_are_applied(tmp_path):
    """Declaring the wrong unit changes the robot: the declaration is really used."""
    b = pathopt.robot("irb140")
    as_m = tmp_path / "as_m.yaml"  # the mm figures declared as metres: 1000 times the arm
    as_m.write_text(example_text().replace("{length: mm, angle: deg}", "{length: m, angle: deg}"))
    home = np.zeros((1, 6))
    np.testing.assert_allclose(pathopt.robot(str(as_m)).tcp_positions(home) / 1000, b.tcp_positions(home),
                               rtol=0, atol=1e-15)
    as_rad = tmp_path / "as_rad.yaml"  # the degree figures declared as radians
    as_rad.write_text(example_text().replace("{length: mm, angle: deg}", "{length: mm, angle: rad}"))
    np.testing.assert_allclose(np.asarray(pathopt.robot(str(as_rad)).lower) * math.pi / 180, b.lower,
                               rtol=0, atol=1e-15)


def test_standard_convention_from_yaml_equals_paper_preset(tmp_path):
    f = tmp_path / "paper.yaml"
    f.write_text(example_text().replace("convention: modified", "convention: standard")
                 .replace("name: irb140", "name: irb140-paper"))
    assert_same_robot(pathopt.robot(str(f)), pathopt.robot("irb140-paper"))


JOINT3 = "{a: 360, alpha: 0,"  # the start of joints[2] in the example


@pytest.mark.parametrize("edit, field, message", [
    ((JOINT3, "{a: 360, alpha: .nan,"), "joints[2].alpha", "finite"),
    ((JOINT3, "{a: 360, alpha: .inf,"), "joints[2].alpha", "finite"),
    ((JOINT3, "{a: 360, alpha: abc,"), "joints[2].alpha", "valid number"),
    ((JOINT3, "{a: 360, alpha: 1e3,"), "joints[2].alpha", "1.0e3"),
    ((JOINT3, "{a: 360, alpha: true,"), "joints[2].alpha", "valid number"),
    ((JOINT3, "{a: 360, alpha: 0, beta: 1,"), "joints[2].beta", "unknown key"),
    ((JOINT3, "{a: 360,"), "joints[2].alpha", "required"),
    ((JOINT3, "{a: 360, a: 1, alpha: 0,"), "joints[2].a", "duplicate key"),
    (("lower: -230, upper: 50", "lower: 50, upper: 50"), "joints[2].upper", "greater than lower"),
    (("lower: -230, upper: 50", "lower: 60, upper: 50"), "joints[2].upper", "greater than lower"),
    (("max_velocity: 260}", "max_velocity: -1}"), "joints[2].max_velocity", "greater than 0"),
    (("max_velocity: 260}", "max_velocity: 260, max_acceleration: -1}"), "joints[2].max_acceleration",
     "greater than 0"),
    (("max_velocity: 260}", "max_velocity: 260, max_acceleration: 0}"), "joints[2].max_acceleration",
     "greater than 0"),
    (("max_velocity: 260}", "max_velocity: 260, max_acceleration: .nan}"), "joints[2].max_acceleration",
     "finite"),
    (("max_velocity: 260}", "max_velocity: 260, max_acceleration: .inf}"), "joints[2].max_acceleration",
     "finite"),
    (("max_velocity: 260}", "max_acceleration: 1300}"), "joints[2].max_acceleration",
     "given without max_velocity"),
    (("convention: modified", "convention: craig"), "convention", "'standard' or 'modified'"),
    (("{length: mm, angle: deg}", "{length: inch, angle: deg}"), "units.length", "'mm' or 'm'"),
    (("name: irb140", "name: irb140\ncolour: orange"), "colour", "unknown key"),
])
def test_validation_errors_name_file_line_and_key(tmp_path, edit, field, message):
    old, new = edit
    text = example_text()
    assert old in text
    text = text.replace(old, new, 1)
    marker = new.split("\n")[-1]
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.robot(str(f))
    e = info.value
    assert isinstance(e, pathopt.Error) and isinstance(e, ValueError)
    assert (e.path, e.line, e.field) == (str(f), line_of(text, marker), field)
    assert str(e).startswith(f"{f}:{e.line}: {field}: ")
    assert message in str(e)


def test_missing_top_level_key_is_reported(tmp_path):
    f = tmp_path / "nounits.yaml"
    f.write_text(example_text().replace("units: {length: mm, angle: deg}\n", ""))
    with pytest.raises(pathopt.InputError, match=r"nounits\.yaml:\d+: units: required key is missing"):
        pathopt.robot(str(f))


HEAD = "name: r\nconvention: standard\nunits: {length: m, angle: rad}\n"


@pytest.mark.parametrize("joints, field, message", [
    ("joints: []\n", "joints", "no joints"),
    ("joints:\n  - {a: 0, alpha: 1, d: 0, theta: 0.5, lower: -1, upper: 1}\n"
     "  - {a: 0, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1}\n", "joints", "singular"),
    ("joints:\n  - {a: 1, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1, max_velocity: 2}\n"
     "  - {a: 1, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1}\n", "joints", "missing in joints[1]"),
    ("joints:\n  - {a: 1, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1, max_velocity: 2, max_acceleration: 9}\n"
     "  - {a: 1, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1, max_velocity: 2}\n", "joints",
     "max_acceleration must be given for every joint or for none; missing in joints[1]"),
])
def test_physically_impossible_tables_are_rejected(tmp_path, joints, field, message):
    f = tmp_path / "r.yaml"
    f.write_text(HEAD + joints)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.robot(str(f))
    assert (info.value.line, info.value.field) == (4 if joints.startswith("joints: []") else 5, field)
    assert message in str(info.value)


def with_accelerations(text, deg_per_s2):
    """The example with max_acceleration [deg/s^2] appended to every joint, in joint order."""
    lines = text.splitlines(True)
    joints = [i for i, line in enumerate(lines) if "max_velocity:" in line and line.lstrip().startswith("- {")]
    assert len(joints) == len(deg_per_s2)
    for i, acc in zip(joints, deg_per_s2):
        assert lines[i].rstrip().endswith("}")
        lines[i] = lines[i].rstrip()[:-1] + f", max_acceleration: {acc}}}\n"
    return "".join(lines)


ACCEL_DEG = [1000, 1500, 1300, 1800, 2000, 2250]  # deg/s^2, not all 5 x speed


def test_max_acceleration_in_deg_per_s2_loads_to_rad_per_s2(tmp_path):
    f = tmp_path / "acc.yaml"
    f.write_text(with_accelerations(example_text(), ACCEL_DEG))
    r = pathopt.robot(str(f))
    np.testing.assert_allclose(r.max_acceleration, [a * math.pi / 180.0 for a in ACCEL_DEG], rtol=0, atol=1e-13)
    assert not r.acceleration_assumed
    np.testing.assert_allclose(r.max_velocity, pathopt.Robot.irb140().max_velocity, rtol=0, atol=1e-15)


def test_max_acceleration_in_rad_file_equals_deg_file(tmp_path):
    deg = tmp_path / "acc_deg.yaml"
    deg.write_text(with_accelerations(example_text(), ACCEL_DEG))
    rad = tmp_path / "acc_rad.yaml"
    rad.write_text(to_m_rad(deg.read_text()))
    assert "max_acceleration" in rad.read_text()
    assert_same_robot(pathopt.robot(str(deg)), pathopt.robot(str(rad)), fk_tol=1e-15)


def test_without_max_acceleration_the_robot_reports_assumed_five_times_speed():
    assert "max_acceleration:" not in "".join(l for l in example_text().splitlines(True) if not l.startswith("#"))
    r = pathopt.robot(str(EXAMPLE))
    assert r.acceleration_assumed
    assert pathopt._core.ASSUMED_ACCELERATION_PER_SPEED == 5.0
    np.testing.assert_allclose(r.max_acceleration, 5.0 * np.asarray(r.max_velocity), rtol=1e-15, atol=0)
    np.testing.assert_allclose(r.max_acceleration, np.radians([1000, 1000, 1300, 1800, 1800, 2250]),
                               rtol=0, atol=1e-13)


def test_max_acceleration_without_max_velocity_is_located_on_its_own_line(tmp_path):
    text = (HEAD + "joints:\n"
            "  - {a: 1, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1}\n"
            "  - a: 1\n    alpha: 0\n    d: 0\n    theta: 0\n    lower: -1\n    upper: 1\n"
            "    max_acceleration: 3\n")
    f = tmp_path / "r.yaml"
    f.write_text(text)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.robot(str(f))
    assert (info.value.line, info.value.field) == (line_of(text, "max_acceleration"), "joints[1].max_acceleration")
    assert str(info.value) == (f"{f}:{info.value.line}: joints[1].max_acceleration: given without max_velocity "
                               "(an axis acceleration needs the axis speed too)")


def test_a_bad_max_velocity_beside_an_acceleration_is_the_only_error(tmp_path):
    """A max_velocity that fails its own check is not also reported as missing for max_acceleration."""
    f = tmp_path / "r.yaml"
    f.write_text(HEAD + "joints:\n  - {a: 1, alpha: 0, d: 0, theta: 0, lower: -1, upper: 1, "
                 "max_velocity: -2, max_acceleration: 3}\n")
    with pytest.raises(pathopt.InputError) as info:
        pathopt.robot(str(f))
    assert info.value.field == "joints[0].max_velocity"
    assert "more error" not in str(info.value)


def test_a_planar_two_link_arm_from_yaml(tmp_path):
    """A 2R arm written by hand: TCP = (l1 cos q1 + l2 cos(q1+q2), l1 sin q1 + l2 sin(q1+q2), 0)."""
    f = tmp_path / "2r.yaml"
    f.write_text(HEAD.replace("{length: m, angle: rad}", "{length: mm, angle: deg}") +
                 "joints:\n  - {a: 300, alpha: 0, d: 0, theta: 0, lower: -170, upper: 170}\n"
                 "  - {a: 200, alpha: 0, d: 0, theta: 0, lower: -170, upper: 170}\n")
    r = pathopt.robot(str(f))
    q1, q2 = 0.4, -1.1
    np.testing.assert_allclose(r.tcp_position([q1, q2]),
                               [0.3 * math.cos(q1) + 0.2 * math.cos(q1 + q2),
                                0.3 * math.sin(q1) + 0.2 * math.sin(q1 + q2), 0.0], atol=1e-15)
    np.testing.assert_allclose(r.upper, np.radians([170, 170]), atol=1e-15)
    assert r.max_velocity.size == 0
    assert r.max_acceleration.size == 0 and not r.acceleration_assumed


@pytest.mark.parametrize("text, line", [
    ("name: r\nconvention: standard\njoints: [\n  {a: 1\n", 5),       # unclosed flow collection
    ("name: r\n  convention: standard\n", 2),                          # bad indentation
    ("name: r\n\tconvention: standard\n", 2),                          # tab
    ("name: r\nconvention: 'standard\n", 3),                           # unclosed quote
])
def test_malformed_yaml_gives_file_and_line(tmp_path, text, line):
    f = tmp_path / "broken.yaml"
    f.write_text(text)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.robot(str(f))
    assert info.value.line == line
    assert str(info.value).startswith(f"{f}:{line}: malformed YAML")


@pytest.mark.parametrize("text, message", [("", "empty"), ("- 1\n- 2\n", "expected a mapping"),
                                           ("# only a comment\n", "empty")])
def test_not_a_robot_mapping(tmp_path, text, message):
    f = tmp_path / "odd.yaml"
    f.write_text(text)
    with pytest.raises(pathopt.InputError, match=message):
        pathopt.robot(str(f))


def test_missing_robot_file(tmp_path):
    f = tmp_path / "nowhere.yaml"
    with pytest.raises(pathopt.InputError, match=r"nowhere\.yaml: cannot read robot file"):
        pathopt.robot(str(f))


def test_robot_file_model_is_usable_directly():
    spec = pathopt.parse_robot_yaml(example_text(), "x.yaml")
    assert isinstance(spec, pathopt.RobotFile)
    assert spec.units.length == "mm" and len(spec.joints) == 6
    assert_same_robot(spec.to_robot(), pathopt.Robot.irb140())
    with pytest.raises(Exception):
        pathopt.JointSpec(a=0, alpha=0, d=0, theta=0, lower=0, upper=1, extra=2)
