#!/usr/bin/env python
"""The Dask cluster's per-task overhead against the local pool (README, "Batches on a Dask cluster").

Starts a scheduler and two one-thread workers on loopback (``dask scheduler``, ``dask worker``), then
runs one experiment of TASKS evaluation-bounded L-BFGS tasks of about a second each twice, in the
same process: on the local pool (2 worker processes) and on the cluster; both results are checked to
be the same files. Prints both wall times and the difference per task.

    python scripts/bench-cluster.py [--tasks 8] [--maxeval 4000]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pathopt
from pathopt.experiment import load_experiment
from pathopt.runner import run_experiment


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", type=int, default=8, help="tasks (seeds of one method on set 1; default 8)")
    ap.add_argument("--maxeval", type=int, default=4000, help="evaluations per task (default 4000)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        rows = ["q1,q2,q3,q4,q5,q6"] + [",".join(repr(float(v)) for v in r) for r in pathopt.default_targets().degrees]
        (d / "set1.csv").write_text("\n".join(rows) + "\n")
        (d / "exp.yaml").write_text(f"robot: irb140\ntargets: set1.csv\nmethods:\n  - {{name: lbfgs, method: "
                                    f"\"nlopt:LD_LBFGS\", nodes: 10, density: 80, maxeval: {args.maxeval}}}\n"
                                    f"seeds: [{', '.join(str(k + 1) for k in range(args.tasks))}]\n")
        exp = load_experiment(d / "exp.yaml")
        sf = d / "scheduler.json"
        procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                   "--port", "0", "--no-dashboard", "--scheduler-file", str(sf)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
        try:
            while not (sf.exists() and sf.stat().st_size):
                time.sleep(0.1)
            address = json.loads(sf.read_text())["address"]
            procs += [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                                        "1", "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                      for _ in range(2)]
            from distributed import Client
            with Client(address) as c:
                c.wait_for_workers(2, timeout=60)
            t0 = time.perf_counter()
            run_experiment(exp, d / "local", workers=2, show_bar=False)
            t_local = time.perf_counter() - t0
            t0 = time.perf_counter()
            run_experiment(exp, d / "cluster", scheduler=address, show_bar=False)
            t_cluster = time.perf_counter() - t0
        finally:
            for p in procs:
                p.terminate()
        same = all((d / "local" / "results" / t.folder / "samples.csv").read_bytes()
                   == (d / "cluster" / "results" / t.folder / "samples.csv").read_bytes() for t in exp.tasks)
        print(f"{args.tasks} tasks of {args.maxeval} evaluations, 2 workers: local pool {t_local:.2f} s, Dask cluster "
              f"{t_cluster:.2f} s (connecting included): {1000 * (t_cluster - t_local) / args.tasks:+.0f} ms per task; "
              f"same files: {same}")


if __name__ == "__main__":
    main()
