"""Experiment files and `pathopt run`: schema errors with file:line:key, multi-set CSVs, tasks in
worker processes (same numbers whatever the worker count), --resume, Ctrl-C, a dying worker."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import pathopt
from pathopt.experiment import load_experiment, parse_experiment_yaml, read_target_sets
from pathopt.runner import SUMMARY_COLUMNS, run_experiment, run_task, write_summary_csv

SET1 = pathopt.default_targets().degrees


def _rows(q, start=0):
    return "\n".join(",".join(repr(float(v)) for v in row) for row in q[start:])


def _multi_set_csv(path: Path) -> Path:
    """Two sets: 'a' is set 1's first four targets, 'b' its last four (degrees)."""
    lines = ["# two sets", "set,q1,q2,q3,q4,q5,q6"]
    lines += ["a," + ",".join(repr(float(v)) for v in row) for row in SET1[:4]]
    lines += ["", "# the second set"]
    lines += ["b," + ",".join(repr(float(v)) for v in row) for row in SET1[6:]]
    path.write_text("\n".join(lines) + "\n")
    return path


TINY = """\
robot: irb140
targets: sets.csv
methods:
  - {name: sa, method: anneal, nodes: 3, density: 8, iterations: 15, temperature: 0.05}
  - {name: lbfgs, method: "nlopt:LD_LBFGS", nodes: 3, density: 8, maxeval: 40, coarse_density: 4}
seeds: [1]
output: out
"""


@pytest.fixture
def tiny(tmp_path):
    _multi_set_csv(tmp_path / "sets.csv")
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    return exp


def _error(tmp_path, text, name="exp.yaml"):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(pathopt.InputError) as e:
        load_experiment(path)
    return e.value


# --------------------------------------------------------------------------------------------
# schema errors name the file, the line and the key

def test_unknown_key_names_file_line_and_key_path(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace("nodes: 3, density: 8, maxeval", "nodes: 3, densty: 8, maxeval"))
    assert e.path == str(tmp_path / "exp.yaml") and e.line == 5
    assert e.field == "methods[1].densty"
    assert str(e).startswith(f"{tmp_path / 'exp.yaml'}:5: methods[1].densty: unknown key")


def test_unknown_top_level_key(tmp_path, tiny):
    e = _error(tmp_path, TINY + "workers: 3\n")
    assert (e.line, e.field, e.reason) == (8, "workers", "unknown key")


def test_wrong_type_names_the_element(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace("seeds: [1]", "seeds:\n  - 1\n  - two"))
    assert (e.line, e.field) == (8, "seeds[1]")
    assert "valid integer" in e.reason and "'two'" in e.reason


def test_option_below_its_bound(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace("nodes: 3, density: 8, iterations", "nodes: 0, density: 8, iterations"))
    assert (e.line, e.field) == (4, "methods[0].nodes")
    assert "greater than or equal to 1" in e.reason


def test_time_budget_in_an_experiment(tmp_path, tiny):
    ok = tmp_path / "ok.yaml"
    ok.write_text(TINY.replace("maxeval: 40,", "maxeval: 40, time_budget: 30, vel_scale: 0.5,"))
    task = load_experiment(ok).tasks[1]
    assert dict(task.options)["time_budget"] == 30 and dict(task.options)["vel_scale"] == 0.5
    e = _error(tmp_path, TINY.replace("maxeval: 40,", "maxeval: 40, time_budget: soon,"))
    assert (e.line, e.field) == (5, "methods[1].time_budget") and "expected movej, none" in e.reason
    e = _error(tmp_path, TINY.replace("maxeval: 40,", "maxeval: 40, vel_scale: 1.5,"))
    assert (e.line, e.field) == (5, "methods[1].vel_scale")
    # Below MoveJ's time on one of the sets: refused when the file is read, naming the set.
    e = _error(tmp_path, TINY.replace("maxeval: 40,", "maxeval: 40, time_budget: 1,"))
    assert (e.line, e.field) == (5, "methods[1].time_budget")
    assert "set 'a': 1 s is below MoveJ's" in e.reason


@pytest.mark.parametrize("change, where, needle", [
    (("seeds: [1]", "seeds: [1, -1]"), (6, "seeds[1]"), "must be at least 0, got -1"),
    (("coarse_density: 4}", "coarse_density: 4, coarse_share: 5}"), (5, "methods[1].coarse_share"),
     "must be in (0, 1), got 5"),
    (("nodes: 3, density: 8, maxeval", "nodes: 100000, density: 100000, maxeval"), (5, "methods[1].nodes"),
     "problem too large"),
])
def test_values_that_would_fail_in_a_worker_are_refused_when_the_file_is_read(tmp_path, tiny, change, where, needle):
    e = _error(tmp_path, TINY.replace(*change))
    assert (e.line, e.field) == where
    assert needle in e.reason


def test_unknown_method_and_algorithm(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace('"nlopt:LD_LBFGS"', '"nlopt:LD_LBFGZ"'))
    assert (e.line, e.field) == (5, "methods[1].method")
    assert "unknown NLopt algorithm 'LD_LBFGZ'" in e.reason and "LD_LBFGS" in e.reason
    e = _error(tmp_path, TINY.replace("method: anneal", "method: annealing"))
    assert (e.line, e.field) == (4, "methods[0].method") and "unknown method 'annealing'" in e.reason


def test_repeated_method_name(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace("name: lbfgs", "name: sa"))
    assert e.field == "methods" and "sa" in e.reason


def test_method_name_must_be_a_folder_name(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace("name: lbfgs", "name: ../x"))
    assert (e.line, e.field) == (5, "methods[1].name") and "label" in e.reason


def test_missing_targets_file_names_the_experiment_line(tmp_path, tiny):
    e = _error(tmp_path, TINY.replace("targets: sets.csv", "targets:\n  - sets.csv\n  - nowhere.csv"))
    assert (e.path, e.line, e.field) == (str(tmp_path / "exp.yaml"), 4, "targets[1]")
    assert "nowhere.csv" in e.reason and "does not exist" in e.reason


def test_missing_methods_and_unknown_robot(tmp_path, tiny):
    e = _error(tmp_path, "robot: irb140\ntargets: sets.csv\n")
    assert e.field == "methods" and "required" in e.reason
    e = _error(tmp_path, TINY.replace("robot: irb140", "robot: irb999"))
    assert (e.line, e.field) == (1, "robot") and "unknown robot 'irb999'" in e.reason


def test_robot_file_relative_to_the_experiment_and_its_errors(tmp_path, tiny):
    import shutil
    src = Path(pathopt.__file__).parent / "data" / "irb140.yaml"
    (tmp_path / "arms").mkdir()
    shutil.copy(src, tmp_path / "arms" / "arm.yaml")
    tiny.write_text(TINY.replace("robot: irb140", "robot: arms/arm.yaml"))
    exp = load_experiment(tiny)
    assert exp.robot_spec == str(tmp_path / "arms" / "arm.yaml") and exp.tasks[0].robot_spec == exp.robot_spec
    text = (tmp_path / "arms" / "arm.yaml").read_text().replace("convention: modified", "convention: sideways")
    (tmp_path / "arms" / "arm.yaml").write_text(text)
    with pytest.raises(pathopt.InputError) as e:
        load_experiment(tiny)
    assert e.value.path == str(tmp_path / "arms" / "arm.yaml") and e.value.field == "convention"


def test_no_output_folder_is_an_input_error(tmp_path, tiny, run_cli):
    tiny.write_text(TINY.replace("output: out\n", ""))
    r = run_cli("run", tiny)
    assert r.returncode == 2 and "no output folder" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = run_cli("run", tiny, "--workers", "0", "--out", tmp_path / "o")
    assert r.returncode == 2 and "--workers: must be at least 1" in r.stderr


def test_numbers_written_1e_minus_6_are_floats(tmp_path):
    spec, _ = parse_experiment_yaml("targets: x.csv\nmethods:\n  - {name: a, method: anneal, creg: 1e-6}\n")
    assert spec.methods[0].creg == 1e-6


def test_two_target_set_and_the_quintic_baseline(tmp_path):
    (tmp_path / "two.csv").write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n10,0,0,0,0,0\n")
    text = "targets: two.csv\nmethods:\n  - {name: a, method: anneal}\n"
    e = _error(tmp_path, text)
    assert (e.path, e.line) == (str(tmp_path / "two.csv"), 3) and "quintic baseline needs at least three" in e.reason
    (tmp_path / "exp.yaml").write_text(text + "baselines: [linear, cubic]\n")
    assert len(load_experiment(tmp_path / "exp.yaml").tasks) == 1


def test_relative_paths_are_resolved_against_the_experiment_file(tmp_path, tiny):
    exp = load_experiment(tiny)
    assert exp.output == tmp_path / "out"
    assert [s.id for s in exp.sets] == ["a", "b"]
    assert len(exp.tasks) == 4 and {t.folder for t in exp.tasks} == {"a/sa", "a/lbfgs", "b/sa", "b/lbfgs"}


def test_seed_suffix_when_several_seeds(tmp_path, tiny):
    tiny.write_text(TINY.replace("seeds: [1]", "seeds: [1, 7]"))
    exp = load_experiment(tiny)
    assert len(exp.tasks) == 8
    assert "a/sa-seed7" in {t.folder for t in exp.tasks}
    assert {dict(t.options)["seed"] for t in exp.tasks} == {1, 7}


# --------------------------------------------------------------------------------------------
# multi-set CSV

def test_multi_set_csv_keeps_each_set_and_its_file_lines(tmp_path):
    sets = read_target_sets(_multi_set_csv(tmp_path / "sets.csv"))
    assert [s.id for s in sets] == ["a", "b"]
    assert sets[0].targets.degrees == pytest.approx(SET1[:4], abs=1e-12)
    assert sets[1].targets.degrees == pytest.approx(SET1[6:], abs=1e-12)
    assert sets[0].targets.lines == (3, 4, 5, 6)
    assert sets[1].targets.lines == (9, 10, 11, 12)


def test_multi_set_csv_error_names_the_original_line(tmp_path):
    path = _multi_set_csv(tmp_path / "sets.csv")
    text = path.read_text().splitlines()
    text[9] = text[9].replace(text[9].split(",")[3], "abc")  # line 10: set b, q3
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(pathopt.InputError) as e:
        read_target_sets(path)
    assert (e.value.line, e.value.field) == (10, "set b, q3") and "abc" in e.value.reason


def test_multi_set_csv_rejects_a_split_set_and_a_one_target_set(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("set,q1,q2\na,0,0\na,1,1\nb,2,2\nb,3,3\na,4,4\n")
    with pytest.raises(pathopt.InputError) as e:
        read_target_sets(path)
    assert e.value.line == 6 and "appears again" in e.value.reason
    path.write_text("set,q1,q2\na,0,0\na,1,1\nb,2,2\n")
    with pytest.raises(pathopt.InputError) as e:
        read_target_sets(path)
    assert e.value.line == 4 and "at least two" in e.value.reason
    path.write_text("set,q1,q2\na,0,0,5\n")
    with pytest.raises(pathopt.InputError) as e:
        read_target_sets(path)
    assert (e.value.line, e.value.field) == (2, "row") and "4 fields" in e.value.reason


def test_single_set_file_is_one_set_named_by_its_stem(tmp_path, reference):
    sets = read_target_sets(reference("irb140_set1_targets.csv"))
    assert [s.id for s in sets] == ["irb140_set1_targets"]
    assert sets[0].targets.degrees == pytest.approx(SET1, abs=1e-12)


def test_shipped_examples_load(reference):
    root = Path(__file__).resolve().parents[2] / "examples"
    paper = load_experiment(root / "paper_case_study.yaml")
    assert paper.robot.name == "irb140-paper" and len(paper.tasks) == 1
    opts = dict(paper.tasks[0].options)
    assert (opts["method"], opts["nodes"], opts["density"], opts["creg"], opts["iterations"], opts["delta0_deg"],
            opts["delta_min_deg"]) == ("anneal", 20, 320, 1e-6, 100, 5, 0.1)
    assert paper.sets[0].targets.degrees == pytest.approx(read_target_sets(reference("irb140_set1_targets.csv"))[0]
                                                          .targets.degrees, abs=0)
    cmp = load_experiment(root / "compare_optimisers.yaml")
    assert [dict(t.options)["method"] for t in cmp.tasks] == ["anneal", "nlopt:LD_LBFGS", "nlopt:LD_SLSQP",
                                                             "nlopt:LN_BOBYQA", "nlopt:LD_LBFGS"]
    assert [dict(t.options).get("time_budget") for t in cmp.tasks] == [None] * 4 + ["none"]
    assert dict(paper.tasks[0].options)["time_budget"] == "none"  # the paper's objective


# --------------------------------------------------------------------------------------------
# pathopt run

_VOLATILE = {"seconds"}


def _numbers(out: Path):
    res = {}
    for p in sorted((out / "results").glob("*/*/summary.json")):
        s = json.loads(p.read_text())
        res[str(p.relative_to(out))] = {k: v for k, v in s.items() if k not in _VOLATILE}
    return res


def test_run_same_numbers_with_one_and_two_workers(tmp_path, tiny, run_cli):
    r1 = run_cli("run", tiny, "--workers", "1", "--out", tmp_path / "w1", "--no-report")
    assert r1.returncode == 0, r1.stderr
    assert (tmp_path / "w1" / "summary.csv").is_file() and not (tmp_path / "w1" / "report.md").exists()
    r2 = run_cli("run", tiny, "--workers", "2", "--out", tmp_path / "w2")
    assert r2.returncode == 0, r2.stderr
    a, b = _numbers(tmp_path / "w1"), _numbers(tmp_path / "w2")
    assert len(a) == 4 and a.keys() == b.keys()
    assert a == b
    for task in ("a/sa", "b/lbfgs"):
        for name in ("stations.csv", "history.csv"):
            assert (tmp_path / "w1" / "results" / task / name).read_bytes() == \
                (tmp_path / "w2" / "results" / task / name).read_bytes()
    s = a["results/a/sa/summary.json"]
    assert (s["set"], s["method_label"], s["seed"], s["method"], s["nodes"]) == ("a", "sa", 1, "anneal", 3)
    assert s["task"] == "a/sa" and len(s["task_fingerprint"]) == 64
    assert "4 run, 0 skipped" in r1.stdout
    assert (tmp_path / "w2" / "report.md").is_file()  # pathopt.report is part of this installation
    for out in ("w1", "w2"):
        leftovers = [p.name for p in (tmp_path / out / "results").glob("*/.*")]
        assert leftovers == []
        assert (tmp_path / out / "results" / "b" / "lbfgs" / "history.csv").is_file()


def test_resume_reruns_only_the_missing_task(tmp_path, tiny, run_cli):
    out = tmp_path / "out"
    assert run_cli("run", tiny, "--workers", "2", "--no-report").returncode == 0  # output: from the file
    before = {p: p.stat().st_mtime_ns for p in (out / "results").glob("*/*/summary.json")}
    assert len(before) == 4
    import shutil
    shutil.rmtree(out / "results" / "b" / "sa")
    time.sleep(0.05)
    r = run_cli("run", tiny, "--workers", "2", "--resume", "--no-report")
    assert r.returncode == 0, r.stderr
    assert "1 run, 3 skipped" in r.stdout
    after = {p: p.stat().st_mtime_ns for p in (out / "results").glob("*/*/summary.json")}
    assert after.keys() == before.keys()
    changed = [str(p.relative_to(out)) for p in after if after[p] != before[p]]
    assert changed == ["results/b/sa/summary.json"]


def test_resume_reruns_a_task_whose_settings_changed(tmp_path, tiny, run_cli):
    assert run_cli("run", tiny, "--workers", "2", "--no-report").returncode == 0
    tiny.write_text(TINY.replace("iterations: 15", "iterations: 16"))
    r = run_cli("run", tiny, "--workers", "2", "--resume", "--no-report")
    assert r.returncode == 0, r.stderr
    assert "2 run, 2 skipped" in r.stdout
    assert json.loads((tiny.parent / "out" / "results" / "a" / "sa" / "summary.json").read_text())["iterations"] == 16


def test_bad_experiment_file_exits_2_with_one_line(tmp_path, tiny, run_cli):
    tiny.write_text(TINY.replace('"nlopt:LD_LBFGS"', '"nlopt:NOPE"'))
    r = run_cli("run", tiny)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert f"pathopt: error: {tiny}:5: methods[1].method: unknown NLopt algorithm 'NOPE'" in r.stderr
    assert not (tmp_path / "out").exists()
    tiny.write_text("robot: [irb140\n")
    r = run_cli("run", tiny)
    assert r.returncode == 2 and "malformed YAML" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = run_cli("run", tmp_path / "missing.yaml")
    assert r.returncode == 2 and "missing.yaml" in r.stderr and "Traceback" not in r.stderr


def test_bad_targets_inside_the_csv_name_the_csv_line(tmp_path, tiny, run_cli):
    path = tmp_path / "sets.csv"
    text = path.read_text().splitlines()
    cells = text[8].split(",")
    cells[1] = "900"  # q1 of line 9 outside the limits
    text[8] = ",".join(cells)
    path.write_text("\n".join(text) + "\n")
    r = run_cli("run", tiny)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"{path}:9: q1: 900 deg is outside the joint limits" in r.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_keeps_finished_task_folders_and_exits_130(tmp_path, run_cli, sig):
    _multi_set_csv(tmp_path / "sets.csv")
    exp = tmp_path / "long.yaml"
    exp.write_text("targets: sets.csv\nmethods:\n"
                   "  - {name: quick, method: anneal, nodes: 3, density: 8, iterations: 5}\n"
                   "  - {name: slow, method: \"nlopt:LN_SBPLX\", maxtime: 120}\noutput: out\n")
    proc = subprocess.Popen([sys.executable, "-m", "pathopt", "run", str(exp), "--workers", "1", "--no-report"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    quick = tmp_path / "out" / "results" / "a" / "quick" / "summary.json"
    deadline = time.monotonic() + 60
    while not quick.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(1.0)  # well into the slow task
    t0 = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert time.monotonic() - t0 < 20
    assert "Traceback" not in stderr
    assert quick.is_file()
    assert not (tmp_path / "out" / "results" / "a" / "slow").exists()
    assert [p.name for p in (tmp_path / "out" / "results" / "a").iterdir()] == ["quick"]  # no temp folder left
    assert "1 run, 0 skipped (complete), 0 failed, 3 not run" in stdout


def _dies_on_b_lbfgs(task, results_dir, events=None, stop=None):
    """A task function whose worker process dies (no exception, no cleanup) on task b/lbfgs."""
    if task.folder == "b/lbfgs":
        os._exit(3)
    return run_task(task, results_dir, events, stop)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_dying_worker_costs_only_its_task(tmp_path, tiny, workers):
    exp = load_experiment(tiny)
    out = tmp_path / f"crash{workers}"
    report = run_experiment(exp, out, workers=workers, task_fn=_dies_on_b_lbfgs, show_bar=False)
    seen = (report.failed, report.done)  # shown when an assertion fails (a failure seen once under load)
    assert list(report.failed) == ["b/lbfgs"] and "died" in report.failed["b/lbfgs"], seen
    assert sorted(report.done) == ["a/lbfgs", "a/sa", "b/sa"], seen
    assert report.exit_code == 1
    assert sorted(str(p.parent.relative_to(out / "results")) for p in (out / "results").glob("*/*/summary.json")) \
        == ["a/lbfgs", "a/sa", "b/sa"]


def _raises_on_a_sa(task, results_dir, events=None, stop=None):
    if task.folder == "a/sa":
        raise RuntimeError("no luck\non two lines")
    return run_task(task, results_dir, events, stop)


def test_a_failing_task_is_reported_and_the_others_kept(tmp_path, tiny):
    exp = load_experiment(tiny)
    report = run_experiment(exp, tmp_path / "o", workers=2, task_fn=_raises_on_a_sa, show_bar=False)
    assert report.failed == {"a/sa": "RuntimeError: no luck on two lines"}
    assert sorted(report.done) == ["a/lbfgs", "b/lbfgs", "b/sa"] and report.exit_code == 1
    assert not (tmp_path / "o" / "results" / "a" / "sa").exists()


def test_summary_csv_has_one_row_per_complete_task(tmp_path, tiny):
    exp = load_experiment(tiny)
    out = tmp_path / "o"
    report = run_experiment(exp, out, workers=1, show_bar=False)
    assert report.exit_code == 0
    import csv
    rows = list(csv.DictReader(open(write_summary_csv(exp, out))))
    assert tuple(rows[0].keys()) == SUMMARY_COLUMNS
    assert [(r["set"], r["method"], r["seed"]) for r in rows] == [("a", "sa", "1"), ("a", "lbfgs", "1"),
                                                                 ("b", "sa", "1"), ("b", "lbfgs", "1")]
    s = json.loads((out / "results" / "b" / "lbfgs" / "summary.json").read_text())
    assert float(rows[3]["length_m"]) == s["length_m"] and float(rows[3]["cubic"]) == s["cubic"]
    assert int(rows[3]["evaluations"]) == s["evaluations"]
    assert float(rows[3]["cycle_time_s"]) == s["cycle_time_s"] and rows[3]["time_budget"] == "movej"
    assert float(rows[3]["cycle_time_vs_movej"]) <= 1.005
    # provenance: the targets file and its SHA-256
    import hashlib
    assert s["source"]["path"] == str((tiny.parent / "sets.csv").resolve())
    assert s["source"]["sha256"] == hashlib.sha256((tiny.parent / "sets.csv").read_bytes()).hexdigest()


def test_workers_die_with_a_killed_run(tmp_path):
    # SIGKILL of `pathopt run` (no chance to clean up): its workers and manager go with it.
    import psutil
    _multi_set_csv(tmp_path / "sets.csv")
    exp = tmp_path / "long.yaml"
    exp.write_text(TINY.replace("nodes: 3, density: 8, maxeval: 40, coarse_density: 4", "maxtime: 60")
                   .replace("nodes: 3, density: 8, iterations: 15", "iterations: 100000"))
    proc = subprocess.Popen([sys.executable, "-m", "pathopt", "run", str(exp), "--workers", "2", "--out",
                             str(tmp_path / "o")], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 60
    while len(parent.children(recursive=True)) < 3:  # the manager and two workers at least
        assert proc.poll() is None, "the run ended before its workers started"
        assert time.monotonic() < deadline, "the workers did not start"
        time.sleep(0.1)
    time.sleep(1.0)
    children = parent.children(recursive=True)
    proc.kill()
    proc.wait()
    gone, alive = psutil.wait_procs(children, timeout=10)
    assert not alive, [p.cmdline() for p in alive]
