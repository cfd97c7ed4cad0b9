"""Robot programs out: `pathopt export` of a result folder as RAPID, CSV and JSON, and round trips."""
import csv
import json
import re

import numpy as np
import pytest

import pathopt
from cli_checks import assert_one_line_error
from pathopt.export import export, read_result
from pathopt.optimize import optimize_path, write_results
from pathopt.rapid import parse_rapid

EXT = "[9E9,9E9,9E9,9E9,9E9,9E9]"

# A hand-written program with more decimals than a teach pendant shows.
PROGRAM = f"""MODULE Weld
  ! three taught positions and one inline
  CONST jointtarget start := [[90.405123,-12.224,44.548,63.158,-97.397,332.936],{EXT}];
  PERS jointtarget mid := [[86.176,57.213987,-86.94,-15.876,-31.008,298.735],
                           [9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  CONST jointtarget stop := [[47.475,64.552,-30.185,-87.284,13.100001,-305.328],{EXT}];
  PROC main()
    MoveAbsJ start\\NoEOffs, v1000, fine, tool0;
    MoveAbsJ mid\\NoEOffs, v1000, z10, tool0;
    MoveAbsJ stop\\NoEOffs, v1000, fine, tool0;
    MoveAbsJ [[10.5,20.25,-30.125,40,-50,60.000001],{EXT}], v100, fine, tool0;
  ENDPROC
ENDMODULE
"""
EXPECTED_DEG = np.array([[90.405123, -12.224, 44.548, 63.158, -97.397, 332.936],
                         [86.176, 57.213987, -86.94, -15.876, -31.008, 298.735],
                         [47.475, 64.552, -30.185, -87.284, 13.100001, -305.328],
                         [10.5, 20.25, -30.125, 40, -50, 60.000001]])


@pytest.fixture
def result_dir(tmp_path):
    """The hand-written program read, 'optimised' (iteration 0: nodes on the joint-space line)
    with 2 nodes per segment, and written as a result folder."""
    f = tmp_path / "weld.mod"
    f.write_text(PROGRAM)
    arm = pathopt.robot("irb140")
    targets = pathopt.read_program(f, arm)
    np.testing.assert_allclose(targets.degrees, EXPECTED_DEG, rtol=0, atol=1e-9)
    run = optimize_path(arm, targets.q, method="anneal", iterations=0, nodes=2, density=4)
    return write_results(run, tmp_path / "result")


def kinds(folder):
    with open(folder / "stations.csv") as f:
        return [row["kind"] for row in csv.DictReader(f)]


def test_rapid_round_trip_keeps_the_targets(result_dir, tmp_path):
    out = export(result_dir, "rapid", tmp_path / "out.mod")
    back = pathopt.read_program(out, pathopt.robot("irb140"))
    k = kinds(result_dir)
    assert len(back) == len(k) == 3 * 3 + 1
    np.testing.assert_allclose(back.degrees[[x == "target" for x in k]], EXPECTED_DEG, rtol=0, atol=1e-6)
    # the nodes too, to the 6 decimals written
    st = read_result(result_dir).stations
    np.testing.assert_allclose(back.degrees, st, rtol=0, atol=5.1e-7)


def test_rapid_module_is_loadable_shape(result_dir, tmp_path):
    out = export(result_dir, "rapid", tmp_path / "out.mod", speed="v500", zone="z50", tool="gripper",
                 module="WeldShort", proc="path1")
    text = out.read_text()
    lines = text.splitlines()
    assert lines[0] == "MODULE WeldShort" and lines[-1] == "ENDMODULE"
    assert "  PROC path1()" in lines and "  ENDPROC" in lines
    assert max(len(line) for line in lines) < 80
    assert not any("\t" in line for line in lines)
    decls = re.findall(r"^  CONST jointtarget (p\d+) := \[", text, flags=re.M)
    moves = re.findall(r"^    MoveAbsJ (p\d+)\\NoEOffs, v500, (fine|z50), gripper;$", text, flags=re.M)
    k = kinds(result_dir)
    assert decls == [f"p{i + 1}" for i in range(len(k))]
    assert [m[0] for m in moves] == decls
    assert [m[1] for m in moves] == ["fine" if x == "target" else "z50" for x in k]
    assert text.count("[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]") == len(k)
    p = parse_rapid(text, "out.mod")
    assert p.module == "WeldShort" and p.proc == "path1" and p.target_names == tuple(decls)
    # the header states the path's cycle time beside its length, and the assumed accelerations
    summary = json.loads((result_dir / "summary.json").read_text())
    assert f"  ! cycle time {summary['cycle_time_s']:.3f} s (MoveJ {summary['movej_time_s']:.3f} s)" in text
    assert "accelerations assumed 5 x speed/s" in text


def test_json_export_carries_the_cycle_time(result_dir, tmp_path):
    out = export(result_dir, "json", tmp_path / "out.json")
    metrics = json.loads(out.read_text())["metrics"]
    summary = json.loads((result_dir / "summary.json").read_text())
    assert metrics["cycle_time_s"] == summary["cycle_time_s"] > 0
    assert metrics["max_acceleration_deg_s2"] == summary["max_acceleration_deg_s2"]
    assert metrics["acceleration_assumed"] is True


def test_default_names_and_file(result_dir, run_cli):
    proc = run_cli("export", result_dir)
    assert proc.returncode == 0, proc.stderr
    out = result_dir / "PathoptPath.mod"
    assert out.is_file() and str(out) in proc.stdout
    text = out.read_text()
    assert text.startswith("MODULE PathoptPath\n") and "  PROC main()\n" in text
    assert "MoveAbsJ p2\\NoEOffs, v1000, z10, tool0;" in text
    assert "MoveAbsJ p1\\NoEOffs, v1000, fine, tool0;" in text


def test_cli_export_each_format(result_dir, run_cli, tmp_path):
    mod, js, cs = tmp_path / "a.mod", tmp_path / "a.json", tmp_path / "a.csv"
    for fmt, out in (("rapid", mod), ("json", js), ("csv", cs)):
        proc = run_cli("export", result_dir, "--format", fmt, "--out", out)
        assert proc.returncode == 0, proc.stderr
        assert proc.stderr == "" and out.is_file()
    # RAPID and JSON read back as programs
    k = kinds(result_dir)
    back = pathopt.read_program(mod)
    np.testing.assert_allclose(back.degrees[[x == "target" for x in k]], EXPECTED_DEG, atol=1e-6)
    jt = pathopt.read_program(js, pathopt.robot("irb140"))
    np.testing.assert_allclose(jt.degrees, EXPECTED_DEG, atol=1e-9)
    doc = json.loads(js.read_text())
    summary = json.loads((result_dir / "summary.json").read_text())
    assert doc["unit"] == "deg" and doc["shape"] == "per_segment"
    assert [s["kind"] for s in doc["stations"]] == k
    assert doc["metrics"]["length_m"] == summary["length_m"]
    assert doc["metrics"]["cubic"] == summary["cubic"]
    spline = doc["spline"]
    assert spline["type"] == "natural_cubic" and len(spline["pieces"]) == 3
    assert spline["pieces"][1]["stations"] == [3, 4, 5, 6]
    np.testing.assert_allclose(spline["pieces"][1]["knots"], [1, 4 / 3, 5 / 3, 2])
    # CSV: the samples of the result folder, same numbers
    with open(cs) as f:
        rows = list(csv.reader(f))
    with open(result_dir / "samples.csv") as f:
        ref = list(csv.reader(f))
    assert rows[0] == ["segment", "u", "q1", "q2", "q3", "q4", "q5", "q6"]
    np.testing.assert_array_equal(np.array(rows[1:], dtype=float), np.array(ref[1:], dtype=float))


def test_json_export_of_a_global_path(tmp_path):
    arm = pathopt.robot("irb140")
    run = optimize_path(arm, np.radians(EXPECTED_DEG), method="anneal", iterations=0, nodes=1, density=4,
                        shape="global")
    folder = write_results(run, tmp_path / "g")
    doc = json.loads(export(folder, "json").read_text())
    assert doc["shape"] == "global" and len(doc["spline"]["pieces"]) == 1
    np.testing.assert_allclose(doc["spline"]["pieces"][0]["knots"], np.arange(7) / 2)


@pytest.mark.parametrize("damage, needle", [
    ("no_folder", "not a result folder (no such directory)"),
    ("no_samples", "samples.csv: missing:"),
    ("no_summary", "summary.json: missing:"),
    ("empty_stations", "stations.csv: empty file"),
    ("bad_summary", "summary.json:1: invalid JSON"),
    ("short_row", "stations.csv:3: row: 8 fields"),
    ("bad_number", "stations.csv:2: q1: not a number"),
])
def test_bad_result_folder_is_one_line_exit_2(result_dir, run_cli, tmp_path, damage, needle):
    folder = result_dir
    if damage == "no_folder":
        folder = tmp_path / "absent"
    elif damage == "no_samples":
        (folder / "samples.csv").unlink()
    elif damage == "no_summary":
        (folder / "summary.json").unlink()
    elif damage == "empty_stations":
        (folder / "stations.csv").write_text("")
    elif damage == "bad_summary":
        (folder / "summary.json").write_text("{not json")
    else:
        lines = (folder / "stations.csv").read_text().splitlines()
        if damage == "short_row":
            lines[2] = lines[2].rsplit(",", 1)[0]
        else:
            cells = lines[1].split(",")
            cells[3] = "ninety"
            lines[1] = ",".join(cells)
        (folder / "stations.csv").write_text("\n".join(lines) + "\n")
    for fmt in ("rapid", "csv", "json"):
        proc = run_cli("export", folder, "--format", fmt, "--out", tmp_path / f"x.{fmt}")
        assert_one_line_error(proc, needle)
        assert not (tmp_path / f"x.{fmt}").exists()


@pytest.mark.parametrize("args, needle", [
    (("--module", "1st"), "--module: '1st' is not a RAPID identifier"),
    (("--proc", "ENDPROC"), "--proc: 'ENDPROC' is a RAPID reserved word"),
    (("--zone", "z 10"), "--zone: 'z 10' is not a RAPID identifier"),
    (("--module", "p3"), "--module: 'p3' clashes with the station names"),
    (("--format", "csv", "--speed", "v100"), "speed: RAPID options, not for --format csv"),
])
def test_bad_export_options(result_dir, run_cli, args, needle):
    assert_one_line_error(run_cli("export", result_dir, *args), needle)
