"""The optimisers from Python and the `pathopt optimize` command: result files, determinism, limits."""
import csv
import json
import subprocess
import sys

import numpy as np
import pytest

import pathopt
from pathopt.optimize import optimize_path, write_results

SMALL = dict(nodes=3, density=10)


def test_paper_iteration_zero_through_the_python_api():
    run = optimize_path(pathopt.robot("irb140-paper"), np.asarray(pathopt.default_targets()), method="anneal",
                        iterations=0)
    s = run.summary()
    assert s["length_m"] == pytest.approx(10.55109201, abs=5e-9)
    assert s["creg_R"] == pytest.approx(2.682e-5, abs=5e-9)
    assert s["cubic"] == pytest.approx(11.12497264, abs=2e-8)


def test_anneal_same_seed_same_bits_and_never_worse_than_start():
    arm = pathopt.robot("irb140-paper")
    q = np.asarray(pathopt.default_targets())
    a = optimize_path(arm, q, method="anneal", iterations=20, temperature=0.3, seed=7, **SMALL)
    b = optimize_path(arm, q, method="anneal", iterations=20, temperature=0.3, seed=7, **SMALL)
    assert a.result.x.tobytes() == b.result.x.tobytes()
    assert a.result.best.J <= a.result.initial.J


def test_the_bend_search_reaches_the_issue_figure_at_a_fixed_budget():
    # Set 1 on irb140-paper at the paper's z = 20 and density 320, inside the limits: the defaults
    # (bend search, screening, polish) get below 8.815 m in 10,000 evaluations (about 2 s here), the
    # single start from the straight line does not (the basin of segment 9 alone costs it 13 mm).
    arm = pathopt.robot("irb140-paper")
    q = np.asarray(pathopt.default_targets())
    bent = optimize_path(arm, q, maxeval=10000, time_budget="none").summary()
    straight = optimize_path(arm, q, maxeval=10000, global_starts=0, time_budget="none").summary()
    assert bent["length_m"] < 8.815 and bent["within_limits"]
    assert straight["length_m"] > 8.815
    assert bent["segments"][8] < straight["segments"][8] - 0.01


def test_never_worse_than_the_straight_start_at_any_budget():
    # Seeded random sets of six targets inside the limits, the CLI's search against L-BFGS from the
    # straight start alone under the same evaluation budget. At 1000 evaluations the bend search has no
    # room (two starts of 100 evaluations in a quarter of a segment's budget) and steps aside: the same
    # search, the same bits. Above, it may misjudge a basin in the screening, by at most 0.5 % here.
    # Before the bend search was sized by the budget, sets 3 and 7 came out 5.4 % and 1.6 % longer at
    # 1000 evaluations, one set of eight 115 mm longer at 6000.
    arm = pathopt.robot("irb140")
    lo, hi = np.asarray(arm.lower), np.asarray(arm.upper)
    worst = 0.0
    for k in range(8):
        q = lo + (hi - lo) * (0.1 + 0.8 * np.random.default_rng(100 + k).random((6, arm.dof)))
        for budget in (1000, 6000):
            full = optimize_path(arm, q, maxeval=budget, time_budget="none", density=48, baselines=())
            straight = optimize_path(arm, q, maxeval=budget, time_budget="none", density=48, global_starts=0,
                                     baselines=())
            J, J0 = full.result.best.J, straight.result.best.J
            if budget == 1000:
                assert full.result.x.tobytes() == straight.result.x.tobytes(), k
            assert J <= J0 * 1.005, (k, budget, J, J0)
            worst = max(worst, J / J0 - 1)
    assert worst < 0.005


def test_the_global_shape_starts_from_the_per_segment_bend_search():
    arm = pathopt.robot("irb140-paper")
    q = np.asarray(pathopt.default_targets())
    warm = optimize_path(arm, q, maxeval=600, shape="global", **SMALL).summary()
    assert warm["global_starts"] == 16 and warm["message"].startswith("per-segment warm start")
    plain = optimize_path(arm, q, maxeval=600, shape="global", global_starts=0, **SMALL).summary()
    assert "warm start" not in plain["message"]


def test_lbfgs_respects_the_sampled_limits_and_beats_linear():
    arm = pathopt.robot("irb140-paper")
    run = optimize_path(arm, np.asarray(pathopt.default_targets()), maxeval=1500, nodes=5, density=12,
                        time_budget="none")
    s = run.summary()
    assert s["within_limits"] and s["max_limit_violation_deg"] <= 1e-7
    assert s["length_m"] < s["linear"] - 1.0
    assert s["length_m"] > s["straight_line_bound_m"]


def test_result_files_are_complete(tmp_path):
    arm = pathopt.robot("irb140")
    run = optimize_path(arm, np.asarray(pathopt.default_targets()), maxeval=200, **SMALL)
    write_results(run, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("method", "length_m", "J", "R", "segments", "linear", "cubic", "quintic",
                "straight_line_bound_m", "evaluations", "seconds", "max_limit_violation_deg"):
        assert key in summary
    assert len(summary["segments"]) == 9
    assert sum(summary["segments"]) == pytest.approx(summary["length_m"], rel=1e-12)
    rows = list(csv.DictReader(open(tmp_path / "samples.csv")))
    per = (SMALL["nodes"] + 1) * SMALL["density"] + 1
    assert len(rows) == 9 * per
    targets = pathopt.default_targets().degrees
    for s in range(9):
        first, last = rows[s * per], rows[s * per + per - 1]
        assert int(first["segment"]) == s
        assert [float(first[f"q{j + 1}"]) for j in range(6)] == pytest.approx(list(targets[s]), abs=1e-9)
        assert [float(last[f"q{j + 1}"]) for j in range(6)] == pytest.approx(list(targets[s + 1]), abs=1e-9)
    # the length re-measured from the samples file equals the reported length
    Q = np.radians(np.array([[float(r[f"q{j + 1}"]) for j in range(6)] for r in rows]))
    total = sum(pathopt.polyline_length(arm, Q[s * per:(s + 1) * per]) for s in range(9))
    assert total == pytest.approx(summary["length_m"], abs=1e-9)
    stations = list(csv.DictReader(open(tmp_path / "stations.csv")))
    assert len(stations) == 9 * (SMALL["nodes"] + 1) + 1
    assert len(list(csv.DictReader(open(tmp_path / "history.csv")))) == summary["evaluations"]


def test_unknown_method_is_a_clean_error(tmp_path):
    with pytest.raises(pathopt.Error, match="unknown NLopt algorithm"):
        optimize_path(pathopt.robot(), np.asarray(pathopt.default_targets()), method="nlopt:LD_NOPE", maxeval=5)


def _set1(tmp_path):
    path = tmp_path / "set1.csv"
    path.write_text("q1,q2,q3,q4,q5,q6\n" + "\n".join(",".join(repr(float(v)) for v in row)
                                                     for row in pathopt.default_targets().degrees) + "\n")
    return path


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pathopt", *args], capture_output=True, text=True)


def test_cli_optimize_writes_the_folder(tmp_path):
    src = _set1(tmp_path)
    r = _cli("optimize", str(src), "--robot", "irb140-paper", "--nodes", "3", "--density", "8",
             "--maxeval", "300", "--out", str(tmp_path / "res"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert "shorter than the cubic spline" in r.stdout
    assert json.loads((tmp_path / "res" / "summary.json").read_text())["robot"] == "irb140-paper"


@pytest.mark.parametrize("args, needle", [
    (["--method", "simplex"], "unknown method"),
    (["--method", "nlopt:LD_NOPE"], "unknown NLopt algorithm"),
    (["--nodes", "0"], "--nodes"),
    (["--shape", "spiral"], "unknown path shape"),
])
def test_cli_optimize_bad_options(tmp_path, args, needle):
    src = _set1(tmp_path)
    r = _cli("optimize", str(src), "--maxeval", "5", "--out", str(tmp_path / "res"), *args)
    assert r.returncode == 2
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "res" / "summary.json").exists()


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_interrupt_keeps_the_best_so_far(tmp_path, signame):
    """Ctrl-C (SIGINT) or SIGTERM during a long search: exit 130, a complete summary.json with
    status interrupted and the progress made kept, no temporary files left."""
    import signal
    import time

    src = _set1(tmp_path)
    out = tmp_path / "res"
    # How long this machine, as loaded as it is now, takes to import and time the baselines: the same
    # run with one evaluation. The signal comes that long plus 2 s after the start, well into the search.
    started = time.monotonic()
    warm = subprocess.run([sys.executable, "-m", "pathopt", "optimize", str(src), "--robot", "irb140-paper",
                           "--maxeval", "1", "--coarse-density", "0", "--out", str(tmp_path / "warm"), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert warm.returncode == 0, warm.stderr
    setup_s = time.monotonic() - started
    proc = subprocess.Popen([sys.executable, "-m", "pathopt", "optimize", str(src), "--robot", "irb140-paper",
                             "--maxtime", "120", "--coarse-density", "0", "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(setup_s + 2.0)  # import, baselines, then well into the search
    proc.send_signal(getattr(signal, signame))
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert summary["length_m"] < summary["linear"]  # the progress made before the interrupt is kept
    assert summary["seconds"] < 60
    assert sorted(p.name for p in out.iterdir()) == ["history.csv", "manifest.json", "samples.csv", "stations.csv",
                                                      "summary.json", "trajectory.csv"]


def test_progress_callback_reaches_python_and_can_stop():
    calls = []

    def progress(iteration, J, L):
        calls.append((iteration, J, L))
        return len(calls) < 3

    run = optimize_path(pathopt.robot("irb140-paper"), np.asarray(pathopt.default_targets()), progress=progress,
                        maxtime=60.0, coarse_density=0, nodes=20, density=40)
    assert len(calls) == 3
    assert run.result.status.name == "Interrupted"
    assert run.result.seconds < 30
    Js = [c[1] for c in calls]
    assert Js == sorted(Js, reverse=True)  # best-so-far never gets worse


def test_gil_is_released_while_optimising():
    import threading

    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.01)

    t = threading.Thread(target=ticker)
    t.start()
    run = optimize_path(pathopt.robot("irb140-paper"), np.asarray(pathopt.default_targets()), maxtime=1.0,
                        coarse_density=0, nodes=20, density=40)
    stop.set()
    t.join()
    assert run.result.status.name == "MaxTime"
    # The Python thread kept running during the 1 s search (with the GIL held it would tick once or
    # twice); a loose bound, as a loaded machine may run it less often than every 10 ms.
    assert len(ticks) > 5


def test_bench_commands_print_their_ratios():
    r = _cli("bench", "objective", "--repeats", "1", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["samples"] == 9 * (21 * 320 + 1)
    assert d["J"] == pytest.approx(10.55109201 + 2.682e-5, abs=1e-8)
    assert d["eval_ms"] > 0 and d["kdl_eval_ms"] > 0 and d["grad_ms"] > 0
    assert d["time_eval_ratio"] == pytest.approx(d["time_eval_ms"] / d["eval_ms"])
    r = _cli("bench", "optimizers", "--methods", "anneal,nlopt:LD_LBFGS", "--budget", "0.5", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert [row["method"] for row in rows] == ["anneal", "nlopt:LD_LBFGS"]
    straight = pathopt.tool_path_length("irb140-paper", pathopt.default_targets().q, "linear", 21 * 320).total  # the start, sampled as the search samples it
    assert all(0.0 < row["length_m"] <= straight * (1 + 1e-6) for row in rows)  # what 0.5 s reaches varies
    assert rows[1]["time_budget"] == "movej" and rows[1]["cycle_time_s"] <= 1.005 * rows[1]["movej_time_s"]
    r = _cli("bench", "optimizers", "--methods", "nlopt:LD_LBFGS", "--budget", "0.5", "--time-budget", "none")
    assert r.returncode == 0, r.stderr
    assert "time budget none" in r.stdout and "| method | length [m] | cycle time [s] |" in r.stdout
    r = _cli("bench", "optimizers", "--methods", "nlopt:LD_LBFGS", "--budget", "0.5", "--global-starts", "0")
    assert r.returncode == 0, r.stderr
    assert "--global-starts 0" in r.stdout and "| `nlopt:LD_LBFGS` |" in r.stdout


def test_bench_search_and_scaling_print_their_baselines():
    r = _cli("bench", "search", "--budget", "0.2", "--long", "0.4", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["every_core"]["threads"] == 0 and d["one_thread"]["threads"] == 1
    # What a time budget reaches depends on the machine's load: only what holds at any budget is asserted
    # (never longer than the straight start, the budget kept, a violation measured); bench prints the rest:
    # even the limit violation of a search cut off mid-step is a figure of the load (0.0105 deg seen once).
    straight = pathopt.tool_path_length("irb140-paper", pathopt.default_targets().q, "linear", 21 * 320).total  # the start, sampled as the search samples it
    for run in ("every_core", "one_thread", "one_thread_long"):
        assert 0.0 <= d[run]["max_violation_deg"] < 180.0 and d[run]["status"] == "MaxTime"
        assert 0.0 < d[run]["length_m"] <= straight * (1 + 1e-6)
    r = _cli("bench", "scaling", "--evaluations", "300", "--big-targets", "40")
    assert r.returncode == 0, r.stderr
    assert "ratio 91 / 10 targets at 10 x the evaluations" in r.stdout
    assert "46 targets, " in r.stdout and "peak memory" in r.stdout  # 40 rounded up to 5 passes of set 1
    r = _cli("bench", "scaling", "--evaluations", "10")
    assert r.returncode == 2 and "--evaluations" in r.stderr and "Traceback" not in r.stderr


def test_there_and_back_repeats_the_set_s_own_segments():
    from pathopt.bench import there_and_back

    q = np.asarray(pathopt.default_targets())
    long = there_and_back(q, 10)
    assert long.shape == (91, 6)
    assert (long[:10] == q).all() and (long[9:19] == q[::-1]).all() and (long[18:28] == q).all()



@pytest.mark.parametrize("problem, optimizer, option", [
    (dict(nodes=0), {}, "nodes"),
    (dict(density=0), {}, "density"),
    (dict(w_limits=-1.0), {}, "w_limits"),
    (dict(nodes=100000, density=100000), {}, "nodes,density"),
    ({}, dict(bend_modes=65), "bend_modes"),
    ({}, dict(global_starts=-1), "global_starts"),
    ({}, dict(method="nlopt:LD_NOPE"), "method"),
    ({}, dict(method="anneal", delta_min=-1.0), "delta_min"),
])
def test_core_refusals_name_the_option(problem, optimizer, option):
    # A stable field, not a message to parse: the CLI turns it into the flag's name.
    from pathopt import _core
    po = _core.ProblemOptions()
    po.nodes, po.density = 3, 8
    for k, v in problem.items():
        setattr(po, k, v)
    q = np.ascontiguousarray(np.asarray(pathopt.default_targets()))
    with pytest.raises(pathopt.Error) as e:
        p = _core.Problem(pathopt.robot("irb140-paper"), q, po)
        oo = _core.OptimizerOptions()
        oo.maxeval = 10
        for k, v in optimizer.items():
            setattr(oo, k, v)
        _core.optimize(p, oo)
    assert e.value.option == option
    assert pathopt.Error("raised in Python").option is None


def test_cli_python_and_cpp_defaults_are_one_set():
    # DEFAULTS come from the core's recommended options; the CLI's flags must not drift from them.
    from pathopt import _core
    from pathopt.cli import build_parser
    from pathopt.options import flag as _flag
    from pathopt.optimize import DEFAULTS
    args = vars(build_parser().parse_args(["optimize", "t.csv", "--out", "o"]))
    for key, value in DEFAULTS.items():
        name = _flag(key)[2:].replace("-", "_")  # the argparse destination of the option's flag
        if key == "decompose":
            assert args["no_decompose"] is (not value)
        elif key == "time_budget":  # not passed unless given: movej for a robot with axis speeds, else none
            assert args["time_budget"] is None and value == "movej"
        elif key == "threads":  # not passed unless given: $PATHOPT_THREADS, else 0 (one per core)
            assert args["threads"] is None and value == 0
        elif name in args:
            assert args[name] == value, key
    o = _core.recommended_optimizer_options()
    assert (o.global_starts, o.vector_storage, o.coarse_density) == (16, 120, 24)
    assert DEFAULTS["restart_sigma_deg"] == 30.0 and DEFAULTS["limit_margin_deg"] == 0.02


def test_threads_come_from_the_option_then_the_environment(monkeypatch, tmp_path):
    from pathopt.optimize import build_problem

    arm = pathopt.robot("irb140-paper")
    q = np.asarray(pathopt.default_targets())
    monkeypatch.delenv("PATHOPT_THREADS", raising=False)
    assert build_problem(arm, q, {})[2].threads == 0
    monkeypatch.setenv("PATHOPT_THREADS", "1")
    assert build_problem(arm, q, {})[2].threads == 1
    assert build_problem(arm, q, {"threads": 3})[2].threads == 3
    monkeypatch.setenv("PATHOPT_THREADS", "two")
    with pytest.raises(pathopt.InputError, match="PATHOPT_THREADS"):
        build_problem(arm, q, {})
    # pathopt run's workers get their share of the cores, unless the environment says
    code = "import os; from pathopt import pool; pool.worker_init(1); print(os.environ['PATHOPT_THREADS'])"
    env = {k: v for k, v in __import__("os").environ.items() if k != "PATHOPT_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.stdout.strip() == "1", out.stderr
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**env, "PATHOPT_THREADS": "2"})
    assert out.stdout.strip() == "2", out.stderr
    # the command line reads it too, unless --threads says
    targets = str(_set1(tmp_path))
    r = subprocess.run([sys.executable, "-m", "pathopt", "optimize", targets, "--out", "o", "--maxeval", "50"],
                       capture_output=True, text=True, env={**env, "PATHOPT_THREADS": "two"}, cwd=tmp_path)
    assert r.returncode == 2 and "PATHOPT_THREADS: must be a whole number" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()
    r = subprocess.run([sys.executable, "-m", "pathopt", "optimize", targets, "--out", "o", "--maxeval", "50",
                        "--threads", "1"], capture_output=True, text=True, env={**env, "PATHOPT_THREADS": "two"},
                       cwd=tmp_path)
    assert r.returncode == 0, r.stderr
