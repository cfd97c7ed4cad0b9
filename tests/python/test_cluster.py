"""`pathopt run --scheduler`: the tasks on a real Dask scheduler with real workers on loopback
(subprocesses): the same files as the local run, a killed worker costs no task, clear refusals."""
import json
import os
import signal
import subprocess
import sys
import time
from importlib.metadata import PackageNotFoundError
from pathlib import Path

import pytest

import pathopt
from cli_checks import assert_one_line_error
from pathopt.cluster import check_workers
from pathopt.result_folder import output_lock

SET1 = pathopt.default_targets().degrees


def _experiment(tmp_path: Path, methods: str, name: str = "exp.yaml") -> Path:
    lines = ["set,q1,q2,q3,q4,q5,q6"]
    lines += ["a," + ",".join(repr(float(v)) for v in row) for row in SET1[:4]]
    lines += ["b," + ",".join(repr(float(v)) for v in row) for row in SET1[5:9]]
    (tmp_path / "sets.csv").write_text("\n".join(lines) + "\n")
    exp = tmp_path / name
    exp.write_text(f"robot: irb140\ntargets: sets.csv\nmethods:\n{methods}seeds: [1, 2]\n")
    return exp


#: Evaluation-bounded methods: their results must not depend on where they ran.
BOUNDED = """\
  - {name: sa, method: anneal, nodes: 3, density: 8, iterations: 15, temperature: 0.05}
  - {name: lbfgs, method: "nlopt:LD_LBFGS", nodes: 3, density: 8, maxeval: 300, coarse_density: 4}
"""


class Cluster:
    """A scheduler and ``n`` workers (one thread each, no nanny: a killed worker stays dead)."""

    def __init__(self, folder: Path, n: int):
        self.procs = []
        sf = folder / "scheduler.json"
        env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
        self.procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(sf)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=env))
        deadline = time.monotonic() + 60
        while not (sf.exists() and sf.stat().st_size > 0):
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.2)
        self.address = json.loads(sf.read_text())["address"]
        self.workers = [subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", self.address, "--nthreads", "1", "--no-nanny",
             "--no-dashboard", "--name", f"w{i}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
            for i in range(n)]
        self.procs += self.workers
        from distributed import Client
        with Client(self.address, timeout=30) as c:
            c.wait_for_workers(n, timeout=60)

    def close(self):
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask"), 2)
    yield c
    c.close()


def _files(folder: Path):
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not p.name.startswith("."):
            rel = p.relative_to(folder).as_posix()
            if p.name == "summary.json":
                s = json.loads(p.read_text())
                s.pop("seconds")  # the clock's: the only figure that may differ
                out[rel] = s
            elif p.name == "manifest.json":
                m = json.loads(p.read_text())
                m["files"].pop("summary.json")  # its hash holds the seconds
                out[rel] = m
            else:
                out[rel] = p.read_bytes()
    return out


def test_cluster_run_writes_the_same_files_as_the_local_run(cluster, tmp_path, run_cli):
    exp = _experiment(tmp_path, BOUNDED)
    local = run_cli("run", exp, "--out", tmp_path / "local", "--workers", "2", "--no-report")
    assert local.returncode == 0, local.stderr
    remote = run_cli("run", exp, "--out", tmp_path / "remote", "--scheduler", cluster.address, "--no-report")
    assert remote.returncode == 0, remote.stderr
    assert f"on the Dask cluster at {cluster.address}" in remote.stdout
    a, b = _files(tmp_path / "local" / "results"), _files(tmp_path / "remote" / "results")
    assert len(a) == 8 * 6  # 2 sets x 2 methods x 2 seeds, five files and the manifest each
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], k
    # the environment variable names the scheduler too; --resume skips what is complete
    env_run = subprocess.run([sys.executable, "-m", "pathopt", "run", str(exp), "--out", str(tmp_path / "remote"),
                              "--resume", "--no-report"], capture_output=True, text=True, timeout=120,
                             env={**os.environ, "DASK_SCHEDULER_ADDRESS": cluster.address})
    assert env_run.returncode == 0, env_run.stderr
    assert "on the Dask cluster" in env_run.stdout and "8 skipped" in env_run.stdout


def test_a_worker_killed_mid_run_costs_no_task(tmp_path):
    c = Cluster(tmp_path, 2)
    try:
        # tasks of about a second each: one worker is killed while it runs one
        exp = _experiment(tmp_path, '  - {name: lbfgs, method: "nlopt:LD_LBFGS", nodes: 8, density: 40, '
                                    'maxeval: 2500}\n')
        proc = subprocess.Popen([sys.executable, "-m", "pathopt", "run", str(exp), "--out", str(tmp_path / "o"),
                                 "--scheduler", c.address, "--no-report"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        from distributed import Client
        with Client(c.address, timeout=30) as client:
            deadline = time.monotonic() + 60
            while not any(client.processing().values()):
                assert time.monotonic() < deadline, "no task started"
                time.sleep(0.05)
        c.workers[0].send_signal(signal.SIGKILL)
        out, err = proc.communicate(timeout=240)
        assert proc.returncode == 0, err
        assert c.workers[0].poll() is not None  # it did die
        folders = sorted(p.parent.relative_to(tmp_path / "o" / "results").as_posix()
                         for p in (tmp_path / "o" / "results").rglob("summary.json"))
        assert folders == ["a/lbfgs-seed1", "a/lbfgs-seed2", "b/lbfgs-seed1", "b/lbfgs-seed2"]
        assert "4 run, 0 skipped (complete), 0 failed" in out
    finally:
        c.close()


def test_an_unreachable_scheduler_is_a_clear_error_and_writes_nothing(tmp_path, run_cli):
    exp = _experiment(tmp_path, BOUNDED)
    t0 = time.monotonic()
    proc = run_cli("run", exp, "--out", tmp_path / "o", "--scheduler", "tcp://127.0.0.1:9")
    assert time.monotonic() - t0 < 40
    assert_one_line_error(proc, "--scheduler: cannot reach the Dask scheduler at tcp://127.0.0.1:9")
    assert not (tmp_path / "o").exists()


def test_workers_without_pathopt_or_with_another_version_are_named():
    class FakeClient:
        def run(self, fn, *args, on_error):
            assert on_error == "return"
            return {"tcp://10.0.0.1:1": PackageNotFoundError("pathopt"), "tcp://10.0.0.2:2": "0.0.9",
                    "tcp://10.0.0.3:3": fn(*args)}
    with pytest.raises(pathopt.InputError) as e:
        check_workers(FakeClient())
    msg = str(e.value)
    assert msg.startswith("--scheduler: Dask workers that cannot run this pathopt")
    assert "tcp://10.0.0.1:1: no pathopt installed" in msg and "tcp://10.0.0.2:2: pathopt 0.0.9" in msg
    assert "10.0.0.3" not in msg  # the worker that has this version is fine


def test_a_second_run_into_the_same_folder_is_refused(tmp_path, run_cli):
    exp = _experiment(tmp_path, BOUNDED)
    out = tmp_path / "o"
    with output_lock(out):
        proc = run_cli("run", exp, "--out", out, "--workers", "1")
        assert_one_line_error(proc, f"{out}: another pathopt run (pid {os.getpid()}) is writing into this folder")
    assert not (out / "results").exists()
    # released: the next run goes ahead
    proc = run_cli("run", exp, "--out", out, "--workers", "2", "--no-report")
    assert proc.returncode == 0, proc.stderr
