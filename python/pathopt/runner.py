"""``pathopt run``: every (set, method, seed) task of an experiment in worker processes.

Each task writes ``OUT/results/<set>/<method label>[-seed<k>]/`` (the seed suffix when the
experiment has more than one seed) as one unit (:func:`pathopt.result_folder.write_folder`: built
beside it with its manifest, swapped in whole), so a task folder is either complete or absent;
the leftovers of a killed run are put back or removed when its tasks run again. ``--resume`` skips tasks whose folder holds a summary.json with the same task
fingerprint (robot, targets, options, baselines). Each task seeds its optimiser from its own seed,
so the numbers do not depend on the worker count or the order the tasks ran in (methods with a
time budget, ``maxtime``, stop where the clock says and are the exception).

Workers are ``spawn``ed processes (``concurrent.futures.ProcessPoolExecutor``); they ignore
SIGINT, report progress through a ``multiprocessing.Manager().Queue()`` and stop their search
when the main process sets the stop event (Ctrl-C). A worker that dies costs only the task it was
running: after a broken pool the tasks that were in flight are re-run one at a time to find it.

With a Dask scheduler (``--scheduler``, the experiment's ``scheduler:`` or
``DASK_SCHEDULER_ADDRESS``) the same tasks run on that cluster instead (:mod:`pathopt.cluster`):
they send their files back and this process writes them. Either way the output folder is locked
for the run (:func:`output_lock`), and local workers die with the run (PR_SET_PDEATHSIG).

Exit codes: 0 all tasks done, 1 some task failed (the others are kept), 130 interrupted.
"""
from __future__ import annotations

import concurrent.futures as cf
import csv
import io
import json
import multiprocessing
import os
import queue as queue_module
import signal
import sys
import time
import traceback
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from pathopt._io import InputError, atomic_write
from pathopt.result_folder import (check_out_dir, check_replaceable, folder_lock, mark_study, output_lock,
                                   recover, remove_stale_temps)
from pathopt.experiment import Experiment, Task

__all__ = ["RunReport", "SUMMARY_COLUMNS", "compute_task", "experiment_inputs", "run_experiment", "run_task", "run_tasks",
           "task_is_complete", "write_summary_csv", "write_task_folder"]

#: Columns of the minimal ``OUT/summary.csv`` (written when ``pathopt.report`` is not there).
SUMMARY_COLUMNS = ("set", "method", "seed", "length_m", "cycle_time_s", "time_budget", "length_vs_movej",
                   "cycle_time_vs_movej", "movej_time_s", "J", "evaluations", "seconds", "max_limit_violation_deg",
                   "cubic", "quintic", "linear")

#: Seconds between two progress messages of one worker.
_PROGRESS_EVERY = 0.25


# --------------------------------------------------------------------------------------------
# In the worker

def _worker_init(threads: int) -> None:
    """Initialiser of the local pool's workers: :func:`_ignore_sigint`, and ``threads`` for each task's
    search (``PATHOPT_THREADS``, unless the environment sets it already; a task's ``threads`` option
    wins over both; the result does not depend on it)."""
    os.environ.setdefault("PATHOPT_THREADS", str(threads))
    _ignore_sigint()


def _ignore_sigint() -> None:
    """Initialiser of the worker and manager processes: Ctrl-C is the main process's to handle, and a
    worker dies with its parent (Linux: PR_SET_PDEATHSIG), so a killed ``pathopt run`` leaves no
    process behind that keeps writing into the output folder."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        import ctypes
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the request was in place
        os._exit(1)


def compute_task(task: Task, events: Any = None, stop: Any = None) -> Dict[str, Any]:
    """Run one task; returns ``{"status": "done", "summary": {...}, "files": {name: text}}`` (the
    result folder's files, formatted, not written) or ``{"status": "interrupted"}`` (``stop`` was
    set). ``events`` (a queue or None) receives ``("progress", key, evaluations, best J, its length
    [m])``. The task function of both the local pool and a Dask cluster."""
    import numpy as np

    from pathopt.optimize import optimize_path, result_files
    from pathopt.robot_file import robot as load_robot

    arm = load_robot(task.robot_spec)
    last = [0.0]
    stopped = [False]

    def progress(iteration: int, J: float, L: float) -> bool:
        now = time.monotonic()
        if now - last[0] >= _PROGRESS_EVERY:
            last[0] = now
            if stop is not None and stop.is_set():
                stopped[0] = True
                return False
            if events is not None:
                events.put(("progress", task.key, int(iteration), float(J), float(L)))
        return True

    targets = np.array(task.targets_rad, dtype=float)
    if getattr(task, "program", None) is not None:  # a robot program: its tool and its own motion, as optimize
        from pathopt.program import ProgramTargets
        prog = task.program
        targets = ProgramTargets(q=targets, names=prog.targets.names, lines=prog.targets.lines,
                                 path=prog.targets.path, program=prog)
    run = optimize_path(arm, targets, progress=progress, baselines=task.baselines, **dict(task.options))
    if stopped[0] or (stop is not None and stop.is_set()):
        return {"status": "interrupted"}
    return {"status": "done", "summary": run.summary(task.extra()), "files": result_files(run, task.extra())}


def write_task_folder(task: Task, results_dir: Union[str, os.PathLike], files: Dict[str, str]) -> Path:
    """Write a task's files as ``results_dir/<task.folder>``, one unit (:func:`pathopt.optimize.write_files`:
    built beside it with its manifest, swapped in whole), so the folder is complete or absent."""
    from pathopt.optimize import write_files

    return write_files(files, Path(results_dir) / task.folder)


def run_task(task: Task, results_dir: str, events: Any = None, stop: Any = None) -> Dict[str, Any]:
    """Run one task and write its result folder under ``results_dir`` (:func:`compute_task`, then
    :func:`write_task_folder`); returns ``{"status": "done", "summary": {...}}`` or
    ``{"status": "interrupted"}`` (nothing is written)."""
    r = compute_task(task, events, stop)
    if r["status"] == "done":
        write_task_folder(task, results_dir, r.pop("files"))
    return r


def _worker(fn: Callable[..., Dict[str, Any]], task: Task, results_dir: str, events: Any,
            stop: Any) -> Dict[str, Any]:
    try:
        if events is not None:
            events.put(("start", task.key, os.getpid()))
        return fn(task, results_dir, events, stop)
    except Exception as e:  # the task failed; the worker lives on
        detail = " ".join(str(e).split()) or type(e).__name__
        return {"status": "failed", "error": f"{type(e).__name__}: {detail}",
                "traceback": traceback.format_exc()}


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


@dataclass
class RunReport:
    """What ``run_experiment`` did: task keys done, skipped (complete already), failed (with the
    reason), and whether it was interrupted."""

    done: List[str] = field(default_factory=list)
    skipped: List[str] = field(default_factory=list)
    failed: Dict[str, str] = field(default_factory=dict)
    interrupted: bool = False
    summaries: Dict[str, Dict[str, Any]] = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        return 130 if self.interrupted else (1 if self.failed else 0)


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


def _done_line(key: str, s: Dict[str, Any]) -> str:
    time = "" if s.get("cycle_time_s") is None else f"cycle time {s['cycle_time_s']:.4f} s, "
    return (f"done {key}: L {s['length_m']:.6f} m, {time}J {s['J']:.8f}, {s['evaluations']} evaluations, "
            f"{s['seconds']:.2f} s, largest limit violation {s['max_limit_violation_deg']:.4f} deg")


def _run_pool(tasks: Sequence[Task], workers: int, ctx, fn, results_dir: str, events, stop, report: RunReport,
              display: _Display) -> Tuple[List[Task], List[Task]]:
    """Run ``tasks`` on ``workers`` processes. Returns (in flight, not started) when the pool broke
    (a worker died), else ([], [])."""
    started: Dict[str, int] = {}
    by_key = {t.key: t for t in tasks}

    def drain() -> None:
        while True:
            try:
                msg = events.get_nowait()
            except (queue_module.Empty, EOFError, OSError):
                return
            if msg[0] == "start":
                started[msg[1]] = msg[2]
            elif msg[0] == "progress" and msg[1] in by_key and msg[1] not in report.done:
                display.progress(msg[1], msg[3])

    # Each worker's searches get its share of the cores (two workers on two cores: one thread each).
    share = max(1, (os.cpu_count() or 1) // workers)
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init, initargs=(share,))
    futures: Dict[cf.Future, Task] = {}
    finished: set = set()

    def collect(fut: cf.Future) -> bool:
        """Book a finished future; False when it carries the broken pool."""
        t = futures[fut]
        if fut.cancelled():
            return True
        if fut.exception() is not None:
            if isinstance(fut.exception(), BrokenProcessPool):
                return False
            r = {"status": "failed", "error": f"{type(fut.exception()).__name__}: {fut.exception()}"}
        else:
            r = fut.result()
        finished.add(t.key)
        if r["status"] == "done":
            report.done.append(t.key)
            report.summaries[t.key] = r["summary"]
            display.finished(t.key, _done_line(t.key, r["summary"]))
        elif r["status"] == "failed":
            report.failed[t.key] = r["error"]
            display.finished(t.key, f"FAILED {t.key}: {r['error']}")
        return True

    broken = False
    try:
        for t in tasks:
            futures[ex.submit(_worker, fn, t, results_dir, events, stop)] = t
        pending = set(futures)
        while pending:
            done, pending = cf.wait(pending, timeout=0.2, return_when=cf.FIRST_COMPLETED)
            drain()
            for fut in done:
                broken = not collect(fut) or broken
            if broken:
                # every other future completes now (the executor fails them): keep what finished
                for fut in cf.wait(pending)[0]:
                    collect(fut)
                break
    except KeyboardInterrupt:
        from pathopt._io import signals_deferred
        report.interrupted = True
        with signals_deferred():  # a second Ctrl-C/SIGTERM does not cut the stop short
            try:
                stop.set()
            except Exception:  # noqa: BLE001 - the manager may be gone already
                pass
            for fut in futures:
                fut.cancel()
            display.say("interrupted: stopping the running tasks (finished task folders are kept)")
            _stop_pool(ex, futures)
            for fut, t in futures.items():  # tasks that finished while we were stopping are kept
                if fut.done() and not fut.cancelled() and t.key not in finished:
                    try:
                        collect(fut)
                    except Exception:  # noqa: BLE001 - a killed worker's future
                        pass
        return [], []
    ex.shutdown(wait=True, cancel_futures=True)
    if not broken:
        return [], []
    drain()
    left = [t for t in tasks if t.key not in finished]
    in_flight = [t for t in left if t.key in started]
    not_started = [t for t in left if t.key not in started]
    if not in_flight:  # no start message came: every task left is a suspect
        in_flight, not_started = not_started, []
    return in_flight, not_started


#: Seconds the running tasks get to stop after Ctrl-C/SIGTERM before their workers are killed.
STOP_GRACE_S = 2.0


def _stop_pool(ex: cf.ProcessPoolExecutor, futures) -> None:
    """Stop the pool within :data:`STOP_GRACE_S`: the running tasks see the stop event and return; a
    worker that has not by then is killed (its task folder is never half-written: a task writes its
    folder as one unit, a kill leaves the old folder or a leftover the next run tidies)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())  # before shutdown() forgets them
    ex.shutdown(wait=False, cancel_futures=True)
    cf.wait([f for f in futures if not f.cancelled()], timeout=STOP_GRACE_S)
    for p in procs:
        if p.is_alive():
            try:
                p.kill()
            except Exception:  # noqa: BLE001
                pass
    for p in procs:
        p.join(timeout=1.0)
    try:
        ex.shutdown(wait=False, cancel_futures=True)
    except Exception:  # noqa: BLE001
        pass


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
        from pathopt.cluster import connect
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
    if client is not None:
        from pathopt.cluster import run_on_cluster
        try:
            run_on_cluster(exp, out, todo, client, report, display)
        except KeyboardInterrupt:
            report.interrupted = True
        finally:
            display.close()
        return report
    ctx = multiprocessing.get_context("spawn")
    manager = SyncManager(ctx=ctx)
    manager.start(_ignore_sigint)
    try:
        events = manager.Queue()
        stop = manager.Event()
        queue_: List[Tuple[List[Task], int]] = [(todo, workers)]
        while queue_ and not report.interrupted:
            tasks, n = queue_.pop(0)
            in_flight, not_started = _run_pool(tasks, n, ctx, task_fn, str(results), events, stop, report, display)
            if len(in_flight) == 1 or (in_flight and n == 1):
                for t in in_flight:
                    report.failed[t.key] = "the worker process died while running it"
                    display.finished(t.key, f"FAILED {t.key}: the worker process died while running it")
            else:
                # which one killed its worker is not known: each runs again alone
                queue_[:0] = [([t], 1) for t in in_flight]
            if not_started:
                queue_.append((not_started, min(n, len(not_started))))
    except KeyboardInterrupt:
        report.interrupted = True
    finally:
        display.close()
        try:
            manager.shutdown()
        except Exception:
            pass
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
