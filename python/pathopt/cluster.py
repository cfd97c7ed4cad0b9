"""``pathopt run --scheduler ADDRESS``: the tasks of an experiment on a Dask cluster.

The tasks are the local run's (:func:`pathopt.tasks.compute_task`, each seeded from its own seed),
submitted through ``dask.distributed.Client``; each returns its result folder's files as text, and
this client writes them under ``OUT/results`` exactly as the local run does (one unit:
:func:`pathopt.result_folder.write_folder`) — the workers need no shared disk and write nothing.
Dask runs the task of a worker that dies again on another (the scheduler's ``allowed-failures``,
default 3); a task that raises fails alone. Ctrl-C cancels the futures, keeps the finished folders
and exits 130. Before anything is submitted, every worker is asked for its pathopt version: a
worker without pathopt, or with another version, is refused by name.
"""
from __future__ import annotations

import os
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any, Dict, List, Optional

from pathopt._io import InputError
from pathopt.experiment import Experiment, Task
from pathopt.tasks import RunReport, compute_task, done_line, write_task_folder

__all__ = ["CONNECT_TIMEOUT_S", "check_workers", "connect", "run_on_cluster", "scheduler_address"]

#: Seconds to reach the scheduler, and to wait for its first worker.
CONNECT_TIMEOUT_S = 10.0


def scheduler_address(option: Optional[str], exp: Optional[Experiment]) -> Optional[str]:
    """The scheduler to use: ``--scheduler``, else the experiment's ``scheduler:``, else the
    ``DASK_SCHEDULER_ADDRESS`` environment variable, else None (the local pool)."""
    for value in (option, getattr(getattr(exp, "spec", None), "scheduler", None),
                  os.environ.get("DASK_SCHEDULER_ADDRESS")):
        if value:
            return str(value)
    return None


def _pathopt_version() -> str:
    try:
        return version("pathopt")
    except PackageNotFoundError:
        return "none"


def connect(address: str, field: str = "--scheduler"):
    """A ``dask.distributed.Client`` on ``address`` with at least one worker, every worker checked to
    run this pathopt version. Raises :class:`pathopt.InputError` naming ``field`` within
    :data:`CONNECT_TIMEOUT_S` seconds when the scheduler cannot be reached, has no worker, or a worker
    lacks pathopt or runs another version."""
    from distributed import Client

    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"cannot reach the Dask scheduler at {address} within {CONNECT_TIMEOUT_S:g} s "
                         f"({type(e).__name__}: {' '.join(str(e).split())[:200]})", field=field) from None
    try:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except (TimeoutError, OSError):
            raise InputError(f"the Dask scheduler at {address} has no worker (waited {CONNECT_TIMEOUT_S:g} s; "
                             "start one with `dask worker " + address + "`)", field=field) from None
        check_workers(client, field)
    except BaseException:
        client.close()
        raise
    return client


def check_workers(client, field: str = "--scheduler") -> None:
    """Refuse, naming them, the workers of ``client`` that lack pathopt or run another version than this
    process (:class:`pathopt.InputError` naming ``field``)."""
    ours = _pathopt_version()
    # importlib.metadata.version is importable everywhere: a worker without pathopt answers with an error
    theirs = client.run(version, "pathopt", on_error="return")
    bad = {w: v for w, v in theirs.items() if v != ours}
    if bad:
        what = "; ".join(f"{w}: " + ("no pathopt installed" if isinstance(v, PackageNotFoundError)
                                     else f"pathopt {v}" if isinstance(v, str) else f"{type(v).__name__}: {v}")
                         for w, v in sorted(bad.items()))
        raise InputError(f"Dask workers that cannot run this pathopt {ours}: {what}", field=field)


def run_on_cluster(exp: Experiment, out: Path, todo: List[Task], client, report: RunReport, display) -> None:
    """Run ``todo`` on ``client``'s cluster, writing each finished task's folder under ``out/results``
    and booking it in ``report`` (a :class:`pathopt.tasks.RunReport`) and ``display``."""
    from distributed import as_completed


    results = out / "results"
    futures: Dict[Any, Task] = {}
    for t in todo:
        # pure=False: the same task submitted again (a --resume after a failure) runs again
        fut = client.submit(compute_task, t, key=f"pathopt-task-{t.fingerprint[:20]}-{t.key.replace('/', '_')}",
                            pure=False, retries=0)
        futures[fut] = t
    try:
        for fut in as_completed(list(futures), loop=client.loop):
            t = futures[fut]
            if fut.status != "finished":
                exc = fut.exception()
                why = f"{type(exc).__name__}: {exc}"
                if type(exc).__name__ == "KilledWorker":
                    why = "every Dask worker that ran it died (KilledWorker)"
                report.failed[t.key] = why
                display.finished(t.key, f"FAILED {t.key}: {why}")
                continue
            r = fut.result()
            write_task_folder(t, results, r.pop("files"))
            report.done.append(t.key)
            report.summaries[t.key] = r["summary"]
            display.finished(t.key, done_line(t.key, r["summary"]))
            fut.release()
    except KeyboardInterrupt:
        report.interrupted = True
        display.say("interrupted: cancelling the cluster's tasks (finished task folders are kept)")
        client.cancel([f for f in futures if not f.done()])
