"""``pathopt run``: every (set, method, seed) task of an experiment in worker processes.

Each task writes ``OUT/results/<set>/<method label>[-seed<k>]/`` (the seed suffix when the
experiment has more than one seed) as one unit (:func:`pathopt.result_folder.write_folder`: built
beside it with its manifest, swapped in whole), so a task folder is either complete or absent;
the leftovers of a killed run are put back or removed when its tasks run again. ``--resume`` skips tasks whose folder holds a summary.json with the same task
fingerprint (robot, targets, options, baselines). Each task seeds its optimiser from its own seed,
so the numbers do not depend on the worker count or the order the tasks ran in (methods with a
time budget, ``maxtime``, stop where the clock says and are the exception).

This module chooses the executor and books the outcome: the local pool (:mod:`pathopt.pool`:
``spawn``ed worker processes that ignore SIGINT, report progress through a manager queue and stop
their search when the main process sets the stop event; a worker that dies costs only the task it was
running), or a Dask cluster. Both run the same task function (:func:`pathopt.tasks.compute_task`).

With a Dask scheduler (``--scheduler``, the experiment's ``scheduler:`` or
``DASK_SCHEDULER_ADDRESS``) the same tasks run on that cluster instead (:mod:`pathopt.cluster`):
they send their files back and this process writes them. Either way the output folder is locked
for the run (:func:`pathopt.result_folder.output_lock`), and local workers die with the run (PR_SET_PDEATHSIG).

Exit codes: 0 all tasks done, 1 some task failed (the others are kept), 130 interrupted.
"""
from __future__ import annotations

import csv
import io
import os
import sys
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

from pathopt._io import InputError, atomic_write
from pathopt.cluster import connect, run_on_cluster
from pathopt.result_folder import check_out_dir, check_replaceable, folder_lock, mark_study, recover, remove_stale_temps
from pathopt.experiment import Experiment, Task
from pathopt.pool import run_on_pool
from pathopt.tasks import RunReport, compute_task, run_task, write_task_folder

__all__ = ["RunReport", "SUMMARY_COLUMNS", "compute_task", "experiment_inputs", "run_experiment", "run_task", "run_tasks",
           "task_is_complete", "write_summary_csv", "write_task_folder"]

#: Columns of the minimal ``OUT/summary.csv`` (written when ``pathopt.report`` is not there).
SUMMARY_COLUMNS = ("set", "method", "seed", "length_m", "cycle_time_s", "time_budget", "length_vs_movej",
                   "cycle_time_vs_movej", "movej_time_s", "J", "evaluations", "seconds", "max_limit_violation_deg",
                   "cubic", "quintic", "linear")

# --------------------------------------------------------------------------------------------
# In the main process

def task_is_complete(task: Task, results_dir: Path, why: Optional[Dict[str, str]] = None) -> bool:
    """True when the task's folder is a whole result folder (its manifest, sizes, hashes and content
    checked: :func:`pathopt.result_folder.read_result`) written for this very task (its fingerprint).
    ``why``: gets ``{task.key: reason}`` when a folder is there but damaged or another task's."""
    from pathopt.result_folder import read_result
    folder = results_dir / task.folder
    if not os.path.lexists(folder):
        return False
    try:
        res = read_result(folder)
    except (ValueError, OSError) as e:
        if why is not None:
            why[task.key] = " ".join(str(e).split())
        return False
    if res.summary.get("task_fingerprint") != task.fingerprint:
        if why is not None:
            why[task.key] = "written for other settings"
        return False
    return True


class _Display:
    """The progress bar (tqdm on stderr when it is a terminal) and the per-task lines."""

    def __init__(self, total: int, initial: int, show_bar: Optional[bool]):
        from tqdm import tqdm

        self._tqdm = tqdm
        self.bar = tqdm(total=total, initial=initial, unit="task", dynamic_ncols=True, file=sys.stderr,
                        disable=(None if show_bar is None else not show_bar),
                        bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} tasks [{elapsed}<{remaining}]{postfix}")
        self.best: Dict[str, float] = {}

    def progress(self, key: str, J: float) -> None:
        self.best[key] = J
        self._postfix()

    def _postfix(self) -> None:
        text = "  ".join(f"{k} J {v:.5f}" for k, v in sorted(self.best.items()))
        self.bar.set_postfix_str(text, refresh=True)

    def finished(self, key: str, line: str) -> None:
        self.best.pop(key, None)
        self._tqdm.write(line, file=sys.stdout)
        self.bar.update(1)
        self._postfix()

    def say(self, line: str) -> None:
        self._tqdm.write(line, file=sys.stdout)

    def close(self) -> None:
        self.bar.close()


def run_experiment(exp: Experiment, out: Path, workers: Optional[int] = None, resume: bool = False,
                   task_fn: Callable[..., Dict[str, Any]] = run_task, show_bar: Optional[bool] = None,
                   scheduler: Optional[str] = None) -> RunReport:
    """Run every task of ``exp`` into ``out/results`` on ``workers`` processes (default
    ``os.cpu_count()``), or with ``scheduler`` (a Dask scheduler's address) on that cluster
    (:mod:`pathopt.cluster`); with ``resume`` the complete task folders are kept and their tasks
    skipped. ``task_fn(task, results_dir, events, stop)`` runs one task in a local worker (a
    picklable module-level function; default :func:`run_task`). ``show_bar``: None = when stderr is a
    terminal. The output folder is locked for the run (:func:`output_lock`)."""
    client = None
    if scheduler:
        client = connect(scheduler)  # before the lock and any folder: an unreachable cluster writes nothing
    try:
        check_out_dir(out, kind="study", inputs=experiment_inputs(exp))
        with folder_lock(out, "pathopt run"):
            check_out_dir(out, kind="study", inputs=experiment_inputs(exp), locked=True)
            return run_tasks(exp, out, workers, resume, task_fn, show_bar, client)
    finally:
        if client is not None:
            client.close()


def experiment_inputs(exp: Experiment) -> List[str]:
    """The files an experiment reads (its own file, the robot file, the targets files): the output folder
    may not hold them."""
    out = [exp.path]
    if os.path.isfile(exp.robot_spec):
        out.append(exp.robot_spec)
    out.extend(s.targets.path for s in exp.sets if s.targets.path and os.path.isfile(s.targets.path))
    return out


def run_tasks(exp: Experiment, out: Path, workers: Optional[int], resume: bool,
              task_fn: Callable[..., Dict[str, Any]], show_bar: Optional[bool], client) -> RunReport:
    """The tasks of ``exp`` into ``out/results`` (the output folder checked and locked by the caller, as
    :func:`run_experiment` does): on ``client``'s Dask cluster, else on ``workers`` local processes."""
    results = out / "results"
    report = RunReport()
    todo: List[Task] = []
    damaged: Dict[str, str] = {}
    for t in exp.tasks:
        if resume and task_is_complete(t, results, damaged):
            report.skipped.append(t.key)
        else:
            todo.append(t)
    for t in todo:  # before anything is written: no task folder replaces files pathopt did not write
        if os.path.islink(results) or os.path.islink(results / t.set_id):
            raise InputError("a symbolic link inside the output folder: pathopt does not write through links",
                             path=str(results / t.set_id))
        check_replaceable(results / t.folder, field=None, result_names=True)
    mark_study(out)
    remove_stale_temps(out)
    workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    display = _Display(len(exp.tasks), len(report.skipped), show_bar)
    if report.skipped:
        display.say(f"resume: {len(report.skipped)} of {len(exp.tasks)} tasks complete already, skipped")
    for key, why in damaged.items():
        display.say(f"resume: {key} is damaged or stale ({why}): computed again")
    if not todo:
        display.close()
        return report
    results.mkdir(parents=True, exist_ok=True)
    for t in todo:  # leftovers of a killed run (never a live process's): put back or removed
        recover(results / t.folder)
    try:  # the executor: the Dask cluster of ``client``, else the local pool
        if client is not None:
            run_on_cluster(exp, out, todo, client, report, display)
        else:
            run_on_pool(todo, workers, task_fn, results, report, display)
    except KeyboardInterrupt:
        report.interrupted = True
    finally:
        display.close()
    return report


def write_summary_csv(exp: Experiment, out: Path) -> Path:
    """``out/summary.csv``: one row per complete task of ``exp`` (columns :data:`SUMMARY_COLUMNS`;
    metres, seconds, degrees)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    from pathopt._io import load_json, read_bytes
    for t in exp.tasks:
        try:
            s = load_json(read_bytes(out / "results" / t.folder / "summary.json", "summary", limit=64 << 20,
                                     follow=False).decode("utf-8"), None)
        except (OSError, ValueError):
            continue
        if not isinstance(s, dict) or s.get("task_fingerprint") != t.fingerprint:
            continue
        row = {**s, "set": t.set_id, "method": t.label, "seed": t.seed}
        w.writerow(["" if row.get(c) is None else (repr(row[c]) if isinstance(row[c], float) else row[c])
                    for c in SUMMARY_COLUMNS])
    return atomic_write(out / "summary.csv", buf.getvalue())
