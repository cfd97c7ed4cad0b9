"""The local executor of ``pathopt run``: the tasks in ``spawn``ed worker processes.

Workers are ``concurrent.futures.ProcessPoolExecutor`` processes; they ignore SIGINT, report progress
through a ``multiprocessing.Manager().Queue()`` and stop their search when the main process sets the
stop event (Ctrl-C). A worker that dies costs only the task it was running: after a broken pool the
tasks that were in flight are re-run one at a time to find it. Local workers die with the run
(PR_SET_PDEATHSIG).
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import queue as queue_module
import signal
import sys
import traceback
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import Any, Callable, Dict, List, Sequence, Tuple

from pathopt.experiment import Task
from pathopt.tasks import RunReport, done_line

__all__ = ["STOP_GRACE_S", "ignore_sigint", "run_on_pool", "worker_init"]


def worker_init(threads: int) -> None:
    """Initialiser of the local pool's workers: :func:`ignore_sigint`, and ``threads`` for each task's
    search (``PATHOPT_THREADS``, unless the environment sets it already; a task's ``threads`` option
    wins over both; the result does not depend on it)."""
    os.environ.setdefault("PATHOPT_THREADS", str(threads))
    ignore_sigint()


def ignore_sigint() -> None:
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


def _run_pool(tasks: Sequence[Task], workers: int, ctx, fn, results_dir: str, events, stop, report: RunReport,
              display) -> Tuple[List[Task], List[Task]]:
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
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_init, initargs=(share,))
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
            display.finished(t.key, done_line(t.key, r["summary"]))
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


def run_on_pool(todo: List[Task], workers: int, task_fn: Callable[..., Dict[str, Any]], results: Path,
                report: RunReport, display) -> None:
    """Run ``todo`` on ``workers`` local processes, each task through ``task_fn(task, results_dir, events,
    stop)`` (a picklable module-level function), booking each in ``report`` and ``display``; a worker
    that dies fails only its own task (the tasks in flight run again one at a time to find it)."""
    ctx = multiprocessing.get_context("spawn")
    manager = SyncManager(ctx=ctx)
    manager.start(ignore_sigint)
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
        try:
            manager.shutdown()
        except Exception:
            pass
