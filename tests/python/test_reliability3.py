"""Issue 23, "Reliability III": one test (or more) per probe of the adversarial review.

1. pathopt never deletes or overwrites what it did not write (a user's folder, the input's folder,
   the current directory, a user's report.md);
2. one lock for every writer (optimize, pareto, run, export, view), beside the folder;
3. a URDF with a loop or a link with two parents is one line, before KDL sees it;
4. no traceback: nested JSON/YAML, huge CSV cells, out-of-range integers, devices, bad summaries;
5. no hang: YAML alias bombs, FIFOs as inputs or inside a result folder;
6. readers stay inside the result folder (manifest keys, symlinks);
7. content checked with or without a manifest (refused by default, --no-manifest);
8. signals: Ctrl-C keeps the best path, a second one still writes it; a report is whole or untouched;
9. options before any work (--tool, a symlink --out), stale temporary files, --resume verifies.

Most probes run the command line in this process (``main``), the few that need a process of their own
(signals, a would-be segfault, a FIFO) in a subprocess with a generous timeout.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import pathopt
from cli_checks import assert_one_line_error as one_line
from pathopt._io import InputError
from pathopt.cli import main
from pathopt.optimize import optimize_path, write_results
from pathopt.result_folder import (MANIFEST, STUDY_MARKER, folder_lock, lock_path, publish_report, read_result,
                                   remove_stale_temps)

HERE = Path(__file__).resolve().parent
TARGETS = HERE.parents[1] / "examples" / "irb140_set1_targets.csv"
URDF = Path(str(pathopt.__file__)).parent / "data" / "irb140.urdf"
FAST = ("--method", "anneal", "--nodes", "2", "--density", "8", "--iterations", "3", "--quiet")


class Proc:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def cli(*args, cwd=None) -> Proc:
    """``pathopt ARGS`` in this process (stdout and stderr captured)."""
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in args])
    finally:
        os.chdir(old)
    return Proc(code, out.getvalue(), err.getvalue())


def sub(*args, timeout=120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pathopt", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, **kw)


def snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    """A small complete result folder (full samples, z = 2, density 8)."""
    base = tmp_path_factory.mktemp("good")
    arm = pathopt.robot("irb140")
    q = np.radians(np.loadtxt(TARGETS, delimiter=",", comments="#", skiprows=3))
    run = optimize_path(arm, q, method="anneal", iterations=3, nodes=2, density=8, samples="full")
    write_results(run, base / "res")
    return base / "res"


@pytest.fixture
def copy(good, tmp_path):
    def make(name="res") -> Path:
        shutil.copytree(good, tmp_path / name)
        return tmp_path / name
    return make


def _remanifest(folder: Path) -> None:
    """Rebuild the manifest after an edit (a tamperer who knows the format)."""
    doc = json.loads((folder / MANIFEST).read_text())
    for name in doc["files"]:
        data = (folder / name).read_bytes()
        doc["files"][name] = {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    (folder / MANIFEST).write_text(json.dumps(doc))


def _experiment(tmp_path: Path, seeds="[1]") -> Path:
    shutil.copy(TARGETS, tmp_path / "set1.csv")
    exp = tmp_path / "e.yaml"
    exp.write_text("robot: irb140\ntargets: set1.csv\nbaselines: [linear, cubic]\nmethods:\n"
                   "  - {name: an, method: anneal, nodes: 2, density: 4, iterations: 2}\n"
                   f"seeds: {seeds}\n")
    return exp


# --------------------------------------------------------------------------------------------
# 1. pathopt only replaces what it wrote

def test_a_users_folder_with_a_manifest_survives_optimize(tmp_path):
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "manifest.json").write_text('{"name":"app"}')
    (proj / "main.c").write_text("x")
    before = snapshot(proj)
    one_line(cli("optimize", TARGETS, "--out", proj, *FAST),
             "proj: --out: not a pathopt result folder (2 files); choose an empty or new folder")
    assert snapshot(proj) == before


@pytest.mark.parametrize("marker", ["summary.json", "pareto.csv"])
def test_a_folder_with_only_a_marker_name_is_not_replaced(tmp_path, marker):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / marker).write_text("{}")
    (mine / "notes.txt").write_text("keep")
    command = "pareto" if marker == "pareto.csv" else "optimize"
    one_line(cli(command, TARGETS, "--out", mine, "--nodes", "2", "--density", "4", "--maxeval", "5"),
             "not a pathopt result folder (2 files)")
    assert (mine / "notes.txt").read_text() == "keep"


def test_a_file_added_to_a_result_folder_is_not_deleted(copy):
    res = copy()
    (res / "notes.txt").write_text("mine")
    one_line(cli("optimize", TARGETS, "--out", res, *FAST), "holds notes.txt, which pathopt did not write")
    assert (res / "notes.txt").read_text() == "mine"


def test_never_the_inputs_folder_nor_the_current_directory(tmp_path):
    own = tmp_path / "own"
    own.mkdir()
    shutil.copy(TARGETS, own / "t.csv")
    before = snapshot(own)
    one_line(cli("optimize", own / "t.csv", "--out", own, *FAST), "holds the input")
    empty = tmp_path / "empty"
    empty.mkdir()  # even an empty current directory: the swap would leave the shell in a deleted one
    one_line(cli("optimize", TARGETS, "--out", ".", *FAST, cwd=empty), "is the current directory")
    one_line(cli("optimize", TARGETS, "--out", "..", *FAST, cwd=empty), "is the current directory (or holds it)")
    assert snapshot(own) == before and os.listdir(empty) == []


def test_run_never_overwrites_a_report_the_user_wrote(tmp_path):
    exp = _experiment(tmp_path)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "report.md").write_text("my notes")
    one_line(cli("run", exp, "--out", mine, "--workers", "1"), "not a pathopt result folder (1 file)")
    assert (mine / "report.md").read_text() == "my notes" and os.listdir(mine) == ["report.md"]


def test_a_file_pathopt_wrote_and_someone_changed_is_not_overwritten(tmp_path):
    exp = _experiment(tmp_path)
    out = tmp_path / "out"
    first = cli("run", exp, "--out", out, "--workers", "1", "--no-report")
    assert first.returncode == 0, first.stderr
    marker = json.loads((out / STUDY_MARKER).read_text())
    assert set(marker["files"]) == {"summary.csv"}  # what pathopt wrote there, with its SHA-256
    (out / "summary.csv").write_text("edited by hand")
    one_line(cli("run", exp, "--out", out, "--workers", "1", "--resume", "--no-report"),
             "holds summary.csv, which pathopt did not write (or which changed since)")
    assert (out / "summary.csv").read_text() == "edited by hand"
    (out / "summary.csv").unlink()
    (out / "report.md").write_text("mine")  # a name the run writes, not written by pathopt
    one_line(cli("run", exp, "--out", out, "--workers", "1", "--resume", "--no-report"), "holds report.md")
    assert (out / "report.md").read_text() == "mine"
    # a file pathopt never writes there is left alone and does not stop a run; stale temporaries go
    (out / "report.md").unlink()
    (out / "notes.txt").write_text("mine")
    (out / ".summary.csv.abcd1234.tmp").write_text("half")  # a killed write's leftover
    again = cli("run", exp, "--out", out, "--workers", "1", "--resume", "--no-report")
    assert again.returncode == 0, again.stderr
    assert (out / "notes.txt").read_text() == "mine" and (out / "summary.csv").is_file()
    assert not (out / ".summary.csv.abcd1234.tmp").exists()


# --------------------------------------------------------------------------------------------
# 2. One lock for every writer

@pytest.mark.parametrize("holder, command", [("pathopt run", "optimize"), ("pathopt optimize", "run"),
                                             ("pathopt run", "export"), ("pathopt export", "pareto")])
def test_every_writer_is_refused_by_every_other(tmp_path, copy, holder, command):
    res = copy()
    exp = _experiment(tmp_path)
    args = {"optimize": ("optimize", TARGETS, "--out", res, *FAST),
            "run": ("run", exp, "--out", res, "--workers", "1"),
            "export": ("export", res, "--force"),
            "pareto": ("pareto", TARGETS, "--out", res, "--nodes", "2", "--maxeval", "5")}[command]
    before = snapshot(res)
    with folder_lock(res, holder):
        assert lock_path(res).parent == res.parent  # beside the folder: no swap moves it
        one_line(cli(*args), f"another {holder} (pid {os.getpid()}) is writing into this folder")
    assert snapshot(res) == before
    assert not lock_path(res).exists()


def test_a_writer_into_a_folder_inside_a_locked_one_is_refused(tmp_path):
    study = tmp_path / "study"
    task = study / "results" / "set1" / "an"
    with folder_lock(study, "pathopt run"):
        one_line(cli("optimize", TARGETS, "--out", task, *FAST),
                 f"another pathopt run (pid {os.getpid()}) is writing into {study}")
    assert not task.exists()


# --------------------------------------------------------------------------------------------
# 3. URDF graphs

def _urdf(tmp_path: Path, extra: str) -> Path:
    f = tmp_path / "arm.urdf"
    f.write_text(URDF.read_text().replace("</robot>", extra + "</robot>"))
    return f


@pytest.mark.parametrize("extra, needle", [
    ('<joint name="back" type="fixed"><parent link="link_3"/><child link="link_1"/></joint>\n',
     "link 'link_1' has two parent joints, 'joint_1' and 'back'"),
    ('<joint name="back" type="fixed"><parent link="tool0"/><child link="base_link"/></joint>\n',
     "closes a loop through the link"),
    ('<joint name="self" type="fixed"><parent link="link_2"/><child link="link_2"/></joint>\n',
     "joins the link 'link_2' to itself"),
])
def test_a_urdf_that_is_not_a_tree_is_one_line(tmp_path, extra, needle):
    f = _urdf(tmp_path, extra)
    proc = sub("length", TARGETS, "--robot", f)  # a process of its own: the old code crashed (exit 139)
    line = one_line(proc, needle)
    assert f"{f}:" in line
    with pytest.raises(InputError, match="a URDF is a tree|to itself"):
        pathopt.robot(str(f))


# --------------------------------------------------------------------------------------------
# 4. No traceback on hostile input

def test_nested_json_targets_manifest_and_summary_are_one_line(tmp_path, copy):
    deep = "[" * 50000 + "]" * 50000
    t = tmp_path / "t.json"
    t.write_text('{"unit": "deg", "targets": ' + deep + "}")
    one_line(cli("length", t), "t.json:1: arrays or objects nested more than 64 deep")
    for name in (MANIFEST, "summary.json"):
        res = copy(name)
        (res / name).write_text('{"files": ' + deep + "}")
        if name == "summary.json":
            (res / MANIFEST).unlink()
        one_line(cli("export", res, "--force", "--no-manifest"), f"{name}:1: arrays or objects nested more than")


def test_nested_yaml_and_a_huge_csv_cell_are_one_line(tmp_path):
    exp = _experiment(tmp_path)
    nested = tmp_path / "nested.yaml"
    nested.write_text(exp.read_text() + "extra:\n" + "".join("  " * (i + 1) + f"k{i}:\n" for i in range(3000)))
    one_line(cli("run", nested, "--out", tmp_path / "o"), "nested.yaml:", "collections nested more than 64 deep")
    flow = tmp_path / "flow.yaml"
    flow.write_text(exp.read_text() + "extra: " + "[" * 20000 + "]" * 20000 + "\n")
    one_line(cli("run", flow, "--out", tmp_path / "o"), "flow.yaml:7: collections nested more than 64 deep")
    big = tmp_path / "big.csv"
    big.write_text("q1,q2,q3,q4,q5,q6\n" + "1" * 200_000 + ",0,0,0,0,0\n")
    one_line(cli("length", big), "big.csv:2: row: malformed CSV: field larger than field limit")
    (tmp_path / "set1.csv").write_text("set,q1,q2,q3,q4,q5,q6\n" + "s" * 200_000 + ",1,0,0,0,0,0\n")
    one_line(cli("run", exp, "--out", tmp_path / "o"), "set1.csv:2: row: malformed CSV")
    assert not (tmp_path / "o").exists()


def test_integers_are_range_checked_before_cpp(tmp_path):
    one_line(cli("optimize", TARGETS, "--out", tmp_path / "o", "--nodes", "1000000000000"),
             "--nodes: 1000000000000 is out of range")
    one_line(cli("length", TARGETS, "--density", str(2 ** 40)), "--density: 1099511627776 is out of range")
    assert not (tmp_path / "o").exists()


def test_devices_as_inputs_are_refused_by_type():
    one_line(cli("length", "/dev/zero"), "/dev/zero: cannot read targets: is a character device, not a regular file")
    one_line(cli("length", TARGETS, "--robot", "/dev/zero"), "/dev/zero: cannot read robot file: is a character device")


@pytest.mark.parametrize("edit, needle", [
    (lambda s: s.update(robot_options={"bogus": 1}), "summary.json: robot_options: expected {base: LINK, tip: LINK}"),
    (lambda s: s.update(tool={"xyz_mm": ["a", 0, 0], "rpy_deg": [0, 0, 0]}), "summary.json: tool.xyz_mm: expected three"),
    (lambda s: s.update(nodes=10 ** 400), "summary.json: nodes: expected a whole number >= 1, got 1000000000"),
    (lambda s: s.update(max_limit_violation_deg=1e6), "max_limit_violation_deg: expected a number in [0, 1e6)"),
])
def test_a_bad_summary_is_one_line(copy, edit, needle):
    res = copy()
    s = json.loads((res / "summary.json").read_text())
    edit(s)
    (res / "summary.json").write_text(json.dumps(s))
    _remanifest(res)
    line = one_line(cli("export", res, "--force"), needle)
    assert len(line) < 400


# --------------------------------------------------------------------------------------------
# 5. No hang

def test_a_yaml_alias_bomb_under_an_unknown_key_is_refused(tmp_path):
    exp = _experiment(tmp_path)
    lines = ['b0: &b0 ["x","x","x","x","x","x","x","x","x"]']
    lines += [f"b{i}: &b{i} [" + ",".join([f"*b{i - 1}"] * 9) + "]" for i in range(1, 10)]
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(exp.read_text() + "\n".join(lines) + "\n")
    one_line(cli("run", bomb, "--out", tmp_path / "o"), "bomb.yaml:", "aliases expand to more than 200,000 nodes")
    robot = tmp_path / "r.yaml"
    robot.write_text("name: r\n" + "\n".join(lines) + "\n")
    one_line(cli("length", TARGETS, "--robot", robot), "r.yaml:", "aliases expand to more than")


def test_a_fifo_is_refused_by_type_without_hanging(tmp_path, copy):
    fifo = tmp_path / "targets.csv"
    os.mkfifo(fifo)
    one_line(sub("length", fifo, timeout=60), "targets.csv: cannot read targets: is a FIFO (named pipe)")
    res = copy()
    (res / "history.csv").unlink()
    os.mkfifo(res / "history.csv")  # listed in the manifest, now a FIFO
    one_line(sub("export", res, "--force", timeout=60), "history.csv: a FIFO (named pipe), not a regular file")
    one_line(sub("view", res, "--out", tmp_path / "v.html", timeout=60), "history.csv: a FIFO")


# --------------------------------------------------------------------------------------------
# 6. Readers stay inside the folder

@pytest.mark.parametrize("key", ["../../outside.txt", "/etc/shadow", "sub/x.csv", ".."])
def test_manifest_keys_are_plain_names_of_the_folder(copy, tmp_path, key):
    res = copy()
    outside = tmp_path / "outside.txt"
    outside.write_text("secret")
    doc = json.loads((res / MANIFEST).read_text())
    doc["files"][key] = {"bytes": 6, "sha256": hashlib.sha256(b"secret").hexdigest()}
    (res / MANIFEST).write_text(json.dumps(doc))
    line = one_line(cli("export", res, "--force"), "is not a file name of the folder")
    assert "bytes" not in line.split("manifest.json")[1]  # nothing about the outside file


def test_a_symlinked_file_is_not_followed(copy, tmp_path):
    res = copy()
    other = tmp_path / "elsewhere.csv"
    shutil.copy(res / "stations.csv", other)
    (res / "stations.csv").unlink()
    (res / "stations.csv").symlink_to(other)  # the same bytes: the hash would pass
    one_line(cli("export", res, "--force"), "stations.csv: a symbolic link")
    one_line(cli("export", res, "--force", "--no-manifest"), "stations.csv: a symbolic link")


# --------------------------------------------------------------------------------------------
# 7. Content checked with or without a manifest

def test_a_folder_without_a_manifest_is_refused_by_default(copy, tmp_path):
    res = copy()
    (res / MANIFEST).unlink()
    one_line(cli("export", res, "--force", "--out", tmp_path / "x.mod"), "no manifest.json", "--no-manifest")
    ok = cli("export", res, "--force", "--out", tmp_path / "x.mod", "--no-manifest")
    assert ok.returncode == 0, ok.stderr
    with pytest.raises(InputError, match="no manifest.json"):
        read_result(res)
    assert not read_result(res, manifest=False).manifest


def _record_violation(res, manifest: bool) -> tuple:
    """summary.json of ``res`` recording a limit violation of 999,000 deg, then its manifest rebuilt
    (``manifest``) or removed; the export's manifest option that goes with it."""
    s = json.loads((res / "summary.json").read_text())
    s["max_limit_violation_deg"] = 999_000.0
    (res / "summary.json").write_text(json.dumps(s))
    if manifest:
        _remanifest(res)
        return ()
    (res / MANIFEST).unlink()
    return ("--no-manifest",)


@pytest.mark.parametrize("manifest", [True, False])
def test_a_large_recorded_violation_does_not_widen_the_limit_check(copy, tmp_path, manifest):
    res = copy()
    manifest_option = _record_violation(res, manifest)
    one_line(cli("export", res, "--force", "--out", tmp_path / "x.mod", *manifest_option),
             "max_limit_violation_deg: 999000.0 deg, its samples leave the joint limits by 0 deg at most")
    assert not (tmp_path / "x.mod").exists()


@pytest.mark.parametrize("manifest", [True, False])
def test_out_of_limits_with_a_large_recorded_violation_is_refused(copy, tmp_path, manifest):
    res = copy()
    lines = (res / "stations.csv").read_text().split("\n")
    cells = lines[2].split(",")
    cells[7] = "900.0"  # q5 of station 1 (limits +-115 deg)
    lines[2] = ",".join(cells)
    (res / "stations.csv").write_text("\n".join(lines))
    manifest_option = _record_violation(res, manifest)
    # q5 moves the flange: the stations no longer make the recorded lengths (checked before the samples)
    one_line(cli("export", res, "--force", "--out", tmp_path / "x.mod", *manifest_option),
             "stations.csv:2: segment: segment 0's stations alone make a TCP path of")
    assert not (tmp_path / "x.mod").exists()


def test_another_runs_stations_are_refused_even_with_a_rebuilt_manifest(tmp_path, copy):
    res = copy()
    arm = pathopt.robot("irb140")
    q = np.radians(np.loadtxt(TARGETS, delimiter=",", comments="#", skiprows=3))
    other = optimize_path(arm, q, method="nlopt:LD_LBFGS", maxeval=40, global_starts=0, nodes=2, density=8,
                          samples="full")
    write_results(other, tmp_path / "other")
    assert (tmp_path / "other" / "stations.csv").read_bytes() != (res / "stations.csv").read_bytes()
    shutil.copy(tmp_path / "other" / "stations.csv", res / "stations.csv")
    _remanifest(res)
    one_line(cli("export", res, "--force"), "samples.csv:", "the stations are not this result's")
    for mode in ("stations", "none"):  # without the samples: the stations' own TCP polyline against the lengths
        write_results(other, tmp_path / mode, samples=mode)
        s = json.loads((tmp_path / mode / "summary.json").read_text())
        s["segments"] = [v * 0.9 for v in s["segments"]]
        s["length_m"] = sum(s["segments"])
        (tmp_path / mode / "summary.json").write_text(json.dumps(s))
        _remanifest(tmp_path / mode)
        with pytest.raises(InputError, match=r"stations\.csv:2: segment: segment 0's stations alone make a TCP path"):
            read_result(tmp_path / mode)


# --------------------------------------------------------------------------------------------
# 8. Signals

def test_two_ctrl_cs_still_write_the_interrupted_searchs_best(tmp_path):
    out = tmp_path / "res"
    proc = subprocess.Popen([sys.executable, "-m", "pathopt", "optimize", str(TARGETS), "--out", str(out),
                             "--method", "nlopt:LD_LBFGS", "--maxtime", "60", "--threads", "1", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list(tmp_path.glob(".res.lock")):
            time.sleep(0.05)  # the lock is taken once the inputs are read: the search is about to start
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert f"pathopt: warning: interrupted: the best path so far was written to {out}" in stderr
    r = read_result(out)
    assert r.summary["status"] == "interrupted" and r.manifest


def test_ctrl_c_while_reading_says_nothing_was_written(tmp_path, monkeypatch):
    import pathopt.usecases as cli_mod

    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli_mod, "read_program", interrupted)
    proc = cli("optimize", TARGETS, "--out", tmp_path / "o", *FAST)
    assert proc.returncode == 130
    assert proc.stderr.strip() == "pathopt: interrupted: nothing was written (a result folder is replaced only whole)"
    assert not (tmp_path / "o").exists()


def test_a_report_interrupted_while_written_leaves_the_old_one_whole(tmp_path):
    out = tmp_path / "study"
    (out / "results").mkdir(parents=True)

    def write(d: Path, text: str, stop: bool = False):
        (d / "tables").mkdir()
        (d / "tables" / "a.csv").write_text(text)
        if stop:
            raise KeyboardInterrupt
        (d / "report.md").write_text(text)
        return d / "report.md"

    assert publish_report(out, lambda d: write(d, "one")) == out / "report.md"
    with pytest.raises(KeyboardInterrupt):
        publish_report(out, lambda d: write(d, "two", stop=True))
    assert (out / "report.md").read_text() == "one" and (out / "tables" / "a.csv").read_text() == "one"
    assert sorted(p.name for p in out.iterdir()) == [STUDY_MARKER, "report.md", "results", "tables"]
    marker = json.loads((out / STUDY_MARKER).read_text())
    assert set(marker["files"]) == {"report.md", "tables/a.csv"} and "pending" not in marker


def test_sigterm_stops_a_run_and_keeps_the_finished_tasks(tmp_path):
    exp = _experiment(tmp_path, seeds="[1, 2, 3, 4, 5, 6]")
    (tmp_path / "e.yaml").write_text((tmp_path / "e.yaml").read_text().replace(
        "iterations: 2", "iterations: 100000000"))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "pathopt", "run", str(exp), "--out", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert "6 tasks" in proc.stdout.readline()  # printed once the experiment is read, before the workers start
        time.sleep(3.0)  # the workers start their (endless) searches
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=90)  # a hang fails here
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert not (out / "report.md").exists()


# --------------------------------------------------------------------------------------------
# 9. Options before any work, stale temporaries, --resume

def test_tool_and_a_symlink_out_are_refused_before_any_work(tmp_path, good):
    one_line(cli("length", TARGETS, "--tool", "1e308,0,0"), "--tool: expected 3 or 6 finite numbers")
    one_line(cli("length", TARGETS, "--tool", "1e8,0,0"), "--tool: the TCP is 1e+08 mm from the flange, more than 10 x")
    link = tmp_path / "link"
    link.symlink_to(good)
    proc = cli("optimize", TARGETS, "--out", link, "--method", "nlopt:LD_LBFGS", "--maxtime", "600")
    one_line(proc, "link: --out: is a symbolic link")  # at once: a 600 s search would not end in this test


def test_stale_temporaries_of_dead_writes_are_removed(tmp_path):
    out = tmp_path / "study"
    (out / "tables").mkdir(parents=True)
    stale = [out / "tables" / ".settings.csv.k3j4h5g6.tmp", out / ".report.md.a1b2c3d4.tmp"]
    for p in stale:
        p.write_text("half")
    (out / ".report.tmp-999999999").mkdir()
    keep = out / "tables" / "settings.csv"
    keep.write_text("whole")
    gone = remove_stale_temps(out)
    assert len(gone) == 3 and not any(p.exists() for p in stale) and keep.read_text() == "whole"


def test_resume_recomputes_a_damaged_task_folder(tmp_path):
    exp = _experiment(tmp_path, seeds="[1, 2]")
    out = tmp_path / "out"
    assert cli("run", exp, "--out", out, "--workers", "1", "--no-report").returncode == 0
    task = out / "results" / "set1" / "an-seed2"
    lines = (task / "samples.csv").read_text().split("\n")
    (task / "samples.csv").write_text("\n".join(lines[:-5]) + "\n")  # cut off: the manifest's size differs
    proc = cli("run", exp, "--out", out, "--workers", "1", "--no-report", "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "resume: set1/an-seed2 is damaged or stale" in proc.stdout
    assert "1 run, 1 skipped" in proc.stdout
    assert read_result(task).manifest
