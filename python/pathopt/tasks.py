"""One task of an experiment, wherever it runs (:mod:`pathopt.pool`: local worker processes;
:mod:`pathopt.cluster`: a Dask cluster), and how its outcome is booked (:class:`RunReport`).

A task computes its result folder's files (:func:`compute_task`, the function a worker runs), the
process that owns the output folder writes them (:func:`write_task_folder`), each seeded from the
task's own seed, so the numbers do not depend on where or in what order the tasks ran.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Union

from pathopt.experiment import Task

__all__ = ["RunReport", "compute_task", "done_line", "run_task", "write_task_folder"]

#: Seconds between two progress messages of one worker.
_PROGRESS_EVERY = 0.25


def compute_task(task: Task, events: Any = None, stop: Any = None) -> Dict[str, Any]:
    """Run one task; returns ``{"status": "done", "summary": {...}, "files": {name: text}}`` (the
    result folder's files, formatted, not written) or ``{"status": "interrupted"}`` (``stop`` was
    set). ``events`` (a queue or None) receives ``("progress", key, evaluations, best J, its length
    [m])``. The task function of both the local pool and a Dask cluster."""
    import numpy as np

    from pathopt.optimize import result_files
    from pathopt.usecases import Job, RobotChoice, load_robot, optimize_job, program_robot

    choice = RobotChoice(task.robot_spec)
    arm = load_robot(choice)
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
    prog = getattr(task, "program", None)
    if prog is not None:  # a robot program: its tool and its own motion, as optimize
        from pathopt.program import ProgramTargets
        targets = ProgramTargets(q=targets, names=prog.targets.names, lines=prog.targets.lines,
                                 path=prog.targets.path, joints=prog.targets.joints, program=prog)
    job = Job(robot=program_robot(arm, prog), targets=targets, program=prog, choice=choice,
              path=prog.targets.path if prog is not None else "")
    cell = None
    if getattr(task, "scene", None) is not None:  # the experiment's scene: as --scene, for the arm with its tool
        from pathopt.cell import build_cell
        from pathopt.robot_file import robot_collision, robot_tool_shape
        cell = build_cell(job.robot, task.scene, robot_spec=task.robot_spec, tool_shape=robot_tool_shape(task.robot_spec),
                          collision=robot_collision(task.robot_spec, job.robot))
    run = optimize_job(job, progress=progress, baselines=task.baselines, cell=cell, **dict(task.options))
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


def done_line(key: str, s: Dict[str, Any]) -> str:
    """The line that says a task is done, with its figures."""
    time = "" if s.get("cycle_time_s") is None else f"cycle time {s['cycle_time_s']:.4f} s, "
    return (f"done {key}: L {s['length_m']:.6f} m, {time}J {s['J']:.8f}, {s['evaluations']} evaluations, "
            f"{s['seconds']:.2f} s, largest limit violation {s['max_limit_violation_deg']:.4f} deg")
