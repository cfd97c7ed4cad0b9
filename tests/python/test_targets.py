"""Targets CSV files: degrees in, radians out, every error located by file, line and field."""
import math

import numpy as np
import pytest

import pathopt

GOOD = """\
# two comment lines
#   and a header below
q1,q2,q3

10, -20.5, 30
# a comment between targets
-1e1,0,359.5
5,5,5
"""


def write(tmp_path, text, name="t.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_read_targets_converts_degrees_to_radians_and_keeps_lines(tmp_path):
    f = write(tmp_path, GOOD)
    t = pathopt.read_targets(f)
    assert isinstance(t, pathopt.Targets)
    assert t.joints == ("q1", "q2", "q3") and t.names == tuple(f"t{k}" for k in range(1, len(t) + 1))
    assert t.lines == (5, 7, 8)
    assert t.path == str(f)
    expected_deg = np.array([[10, -20.5, 30], [-10, 0, 359.5], [5, 5, 5]])
    np.testing.assert_allclose(t.q, expected_deg * math.pi / 180, rtol=0, atol=1e-15)
    np.testing.assert_allclose(t.degrees, expected_deg, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.asarray(t), t.q)
    assert len(t) == 3
    assert not t.q.flags.writeable


def test_crlf_and_bom_are_accepted(tmp_path):
    f = tmp_path / "win.csv"
    f.write_bytes(b"\xef\xbb\xbfq1,q2\r\n1,2\r\n3,4\r\n")
    t = pathopt.read_targets(f)
    assert t.joints == ("q1", "q2") and t.lines == (2, 3)
    np.testing.assert_allclose(t.degrees, [[1, 2], [3, 4]])


def test_default_targets_are_the_papers_set_1(reference):
    t = pathopt.default_targets()
    shared = pathopt.read_targets(reference("irb140_set1_targets.csv"))
    np.testing.assert_array_equal(t.q, shared.q)
    assert t.q.shape == (10, 6)
    assert t.joints == tuple(f"q{i}" for i in range(1, 7))
    # Table 3, first and last target, degrees
    np.testing.assert_allclose(t.degrees[0], [90.405, -12.224, 44.548, 63.158, -97.397, 332.936], atol=1e-12)
    np.testing.assert_allclose(t.degrees[-1], [67.705, 56.146, -27.395, 21.997, -86.449, -269.829], atol=1e-12)


HEADER = "# targets\nq1,q2,q3\n"   # header on line 2


@pytest.mark.parametrize("body, line, field, message", [
    ("1,2,3\n1,2\n", 4, "row", "2 fields, the header (line 2) has 3"),
    ("1,2,3\n1,2,3,4\n", 4, "row", "4 fields"),
    ("1,2,3\n1,abc,3\n", 4, "q2", "not a number: 'abc'"),
    ("1,2,3\n1,,3\n", 4, "q2", "empty cell"),
    ("1,2,3\n1,2,nan\n", 4, "q3", "not a finite number"),
    ("1,2,3\n\n1,2,3\ninf,2,3\n", 6, "q1", "not a finite number: 'inf'"),
    ("1,2,3\n-Infinity,2,3\n", 4, "q1", "not a finite number"),
    ("1,2,3\n", 3, "targets", "1 target, a path needs at least two"),
    ("", 2, "targets", "0 targets"),
])
def test_bad_rows(tmp_path, body, line, field, message):
    f = write(tmp_path, HEADER + body)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.read_targets(f)
    e = info.value
    assert (e.path, e.line, e.field) == (str(f), line, field)
    assert str(e).startswith(f"{f}:{line}: {field}: ")
    assert message in str(e)


@pytest.mark.parametrize("text, line, message", [
    ("# comment\n1,2,3\n4,5,6\n", 2, "header line is missing"),
    ("q1,q2,q1\n1,2,3\n4,5,6\n", 1, "duplicate joint name 'q1' (columns 1 and 3)"),
    ("q1,,q3\n1,2,3\n4,5,6\n", 1, "column 2 has no name"),
    ("q1,q3,q2\n1,2,3\n4,5,6\n", 1, "column 2 is 'q3', expected 'q2'"),
])
def test_bad_headers(tmp_path, text, line, message):
    f = write(tmp_path, text)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.read_targets(f)
    assert (info.value.line, info.value.field) == (line, "header")
    assert message in str(info.value)


@pytest.mark.parametrize("text", ["", "\n\n", "# only\n# comments\n"])
def test_empty_file(tmp_path, text):
    f = write(tmp_path, text)
    with pytest.raises(pathopt.InputError, match="empty"):
        pathopt.read_targets(f)


def test_joint_count_must_match_the_robot(tmp_path):
    f = write(tmp_path, HEADER + "1,2,3\n4,5,6\n")
    with pytest.raises(pathopt.InputError) as info:
        pathopt.read_targets(f, robot=pathopt.robot("irb140"))
    assert (info.value.line, info.value.field) == (2, "header")
    assert "3 joint columns, robot 'irb140' has 6 joints" in str(info.value)


def test_missing_and_unreadable_files(tmp_path):
    for path, message in [(tmp_path / "nope.csv", "No such file"), (tmp_path, "is a folder, not a file")]:
        with pytest.raises(pathopt.InputError) as info:
            pathopt.read_targets(path)
        assert str(info.value).startswith(f"{path}: cannot read targets")
        assert message in str(info.value)
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"q1,q2\n\xff\xfe,1\n")
    with pytest.raises(pathopt.InputError, match="not UTF-8"):
        pathopt.read_targets(binary)


SIX = "q1,q2,q3,q4,q5,q6\n"


def test_check_limits_names_line_joint_value_and_range(tmp_path):
    robot = pathopt.robot("irb140")
    f = write(tmp_path, "# limits\n" + SIX + "0,0,0,0,0,0\n\n0,0,0,0,120,0\n0,-95,0,0,0,0\n")
    t = pathopt.read_targets(f, robot)
    with pytest.raises(pathopt.InputError) as info:
        pathopt.check_limits(robot, t)
    e = info.value
    assert (e.path, e.line, e.field) == (str(f), 5, "q5")
    assert "120 deg is outside the joint limits [-115, 115] deg of robot 'irb140'" in str(e)
    assert "1 more target" in str(e)
    # a plain array: the target is numbered, the path taken from the argument
    with pytest.raises(pathopt.InputError, match=r"^x\.csv: target 3, q2: -95 deg .* \[-90, 110\]"):
        pathopt.check_limits(robot, t.q[[0, 0, 2]], path="x.csv")


def test_check_limits_accepts_targets_on_the_limits(tmp_path):
    robot = pathopt.robot("irb140")
    f = write(tmp_path, SIX + "-180,-90,-230,-200,-115,-400\n180,110,50,200,115,400\n")
    assert pathopt.check_limits(robot, pathopt.read_targets(f, robot)) is None
    assert pathopt.check_limits(robot, pathopt.default_targets()) is None
    nudged = np.array(pathopt.read_targets(f).q)
    nudged[1, 3] += 1e-9
    with pytest.raises(pathopt.InputError, match="q4"):
        pathopt.check_limits(robot, nudged)
