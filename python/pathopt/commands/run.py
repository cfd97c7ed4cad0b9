"""``pathopt run EXPERIMENT.yaml``: every (set, method, seed) task of an experiment (:mod:`pathopt.runner`)."""
from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path
from typing import Optional

from pathopt._io import InputError
from pathopt.experiment import Experiment, load_experiment
from pathopt.result_folder import check_out_dir, folder_lock, publish_report
from pathopt.runner import experiment_inputs, run_task, run_tasks, write_summary_csv


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def run(args) -> int:
    """The ``pathopt run`` subcommand (see :func:`add_parser`)."""
    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be at least 1, got {args.workers}", field="--workers")
    exp = load_experiment(args.experiment)
    if args.out is not None:
        out = Path(args.out)
    elif exp.output is not None:
        out = exp.output
    else:
        raise InputError("no output folder: set 'output' in the experiment file or give --out", path=exp.path)
    from pathopt.cluster import connect, scheduler_address
    scheduler = scheduler_address(args.scheduler, exp)
    # The output folder, the cluster and the folder's lock before anything is printed or written: a
    # refusal is one line.
    check_out_dir(out, kind="study", inputs=experiment_inputs(exp))
    client = connect(scheduler) if scheduler else None
    try:
        with folder_lock(out, "pathopt run"):
            check_out_dir(out, kind="study", inputs=experiment_inputs(exp), locked=True)
            return _run_locked(args, exp, out, scheduler, client)
    finally:
        if client is not None:
            client.close()


def _run_locked(args, exp: Experiment, out: Path, scheduler: Optional[str], client) -> int:
    print(f"{exp.path}: robot {exp.robot.name}, {len(exp.sets)} set(s) x {len(exp.spec.methods)} method(s) x "
          f"{len(exp.spec.seeds)} seed(s) = {_count(len(exp.tasks), 'task')} -> {out}/results/", flush=True)
    if scheduler:
        print(f"  on the Dask cluster at {scheduler}", flush=True)
    t0 = time.monotonic()
    report = run_tasks(exp, out, args.workers, args.resume, run_task, None, client)
    seconds = time.monotonic() - t0
    print(f"{_count(len(exp.tasks), 'task')}: {len(report.done)} run, {len(report.skipped)} skipped (complete), "
          f"{len(report.failed)} failed, {len(exp.tasks) - len(report.done) - len(report.skipped) - len(report.failed)} "
          f"not run; {seconds:.1f} s")
    for key, why in report.failed.items():
        print(f"{'pathopt'}: error: task {key} failed: {why}", file=sys.stderr)
    if report.interrupted:
        print(f"pathopt: interrupted: finished task folders are in {out}/results/ (--resume runs the rest)",
              file=sys.stderr)
        return 130
    if not args.no_report and importlib.util.find_spec("pathopt.report") is not None:
        from pathopt._io import signals_received
        from pathopt.report import write_report  # another module's: present in this installation
        signals_before = len(signals_received())
        try:
            try:
                where = publish_report(out, write_report)  # whole or not at all
            except Exception:
                if len(signals_received()) > signals_before:  # the interrupt surfaced as another error
                    raise KeyboardInterrupt from None
                raise
        except KeyboardInterrupt:
            print(f"pathopt: interrupted while writing the report: the task folders are in {out}/results/, the "
                  f"previous report is unchanged (pathopt run --resume writes it)", file=sys.stderr)
            return 130
        except InputError as e:
            print(f"pathopt: error: the report: {' '.join(str(e).split())}", file=sys.stderr)
            return 2
        except Exception as e:
            print(f"pathopt: warning: the report failed ({type(e).__name__}: {' '.join(str(e).split())}); "
                  f"writing {out}/summary.csv instead", file=sys.stderr)
            print(f"summary: {publish_report(out, lambda d: write_summary_csv(exp, d))}")
            return 1
        print(f"report: {where}")
    else:
        print(f"results in {out}/results/<set>/<method>/; summary: "
              f"{publish_report(out, lambda d: write_summary_csv(exp, d))}")
    return report.exit_code


def add_parser(sub) -> None:
    """Register ``pathopt run`` on the subparsers ``sub`` of the pathopt command line."""
    r = sub.add_parser("run", help="run an experiment file: every (set, method, seed) in worker processes",
                       description="Run every (target set, method, seed) task of an experiment YAML file in "
                                   "worker processes; each writes OUT/results/<set>/<method>[-seed<k>]/ "
                                   "(summary.json, stations.csv, samples.csv, history.csv). Exit 0 when all "
                                   "tasks are done, 1 when some failed (the others are kept), 130 on Ctrl-C.")
    r.add_argument("experiment", metavar="EXPERIMENT", help="experiment YAML file")
    r.add_argument("--workers", type=int, default=None, help="worker processes (default: the CPU count)")
    r.add_argument("--resume", action="store_true",
                   help="skip tasks whose result folder is complete (same settings)")
    r.add_argument("--out", default=None, help="output folder (default: the file's 'output', relative to it)")
    r.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the tasks on the Dask cluster whose scheduler is at ADDRESS (tcp://HOST:PORT; "
                        "default: the experiment's 'scheduler', else $DASK_SCHEDULER_ADDRESS, else local processes)")
    r.add_argument("--no-report", action="store_true",
                   help="write only OUT/summary.csv, not the report (tables, figures, report.md)")
    r.set_defaults(func=run)
