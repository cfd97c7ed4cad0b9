"""Robot programs as the controllers run them: one program model, one module per maker.

- :mod:`pathopt.programs.rapid`: ABB RAPID (``.mod``, ``.modx``, ``.prg``, ``.sys``);
- :mod:`pathopt.programs.krl`: KUKA KRL (``.src`` with its ``.dat``);
- :mod:`pathopt.programs.fanuc`: FANUC TP (``.ls``);
- :mod:`pathopt.programs.urscript`: Universal Robots URScript (``.script``).

A program is its text (issue 19): :class:`Program.moves` holds EVERY motion instruction of the
routine in text order, joint and Cartesian (the IK solution of a pose in ``q_deg``), each with the
span of text it occupies and the straight-line block it is in; everything else (I/O, waits, logic,
comments) stays in :attr:`Program.text` and is written back byte for byte. A segment may be
reshaped only between two joint moves of one block (:func:`mark_segments`).

Each module has ``parse(text, path, **options) -> Program``, ``rewrite(program, nodes) -> {file:
text}`` (the source with the optimised moves replaced, :func:`rewrite_text`) and ``write(stations,
...) -> str`` (a motion-only program in that maker's form). :func:`read` picks the module by the
file's ending. Degrees in :class:`Move` (the file boundary), radians in ``Program.targets.q``.

The model (:class:`Move`, :class:`Program`, ...) lives in :mod:`pathopt.programs.model`, the text
helpers in :mod:`pathopt.programs.text`, what the KRL, FANUC and URScript readers share in
``_cartesian``; the maker modules import those, never this package, which re-exports them.
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import replace
from typing import Dict, Optional, Union

from pathopt._io import InputError
from pathopt.programs.model import (KINDS, Move, Program, Station, ToolFrame, check_external, mark_segments,  # noqa: F401
                                    matrix_pose, matrix_quat, node_segments, pose_matrix, quat_matrix, resolve_tool,
                                    robot_with_tool, summary_tool_line, targets_of, tool_line, tool_option,
                                    tool_record)
from pathopt.programs.text import (fit_name, fmt, indent_of, newline_of, rewrite_text, split_commas,  # noqa: F401
                                   split_outside, unique_name)

__all__ = ["Move", "Program", "Station", "ToolFrame", "KINDS", "MAKERS", "MOTION", "SUFFIXES", "gain_line",
           "maker_of", "mark_segments", "provenance", "read", "rewrite_text", "sha256", "targets_of", "unique_name"]


def _makers() -> Dict[str, object]:
    from pathopt.programs import fanuc, krl, rapid, urscript
    return {"rapid": rapid, "krl": krl, "fanuc": fanuc, "urscript": urscript}


#: File endings of each maker's programs.
SUFFIXES = {"rapid": (".mod", ".modx", ".prg", ".sys"), "krl": (".src",), "fanuc": (".ls",),
            "urscript": (".script", ".urscript")}
#: The makers.
MAKERS = tuple(SUFFIXES)


def maker_of(path: Union[str, os.PathLike]) -> Optional[str]:
    """The maker whose programs end like ``path`` does, or None (CSV, JSON, ...)."""
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    return next((m for m, ends in SUFFIXES.items() if suffix in ends), None)


def read(path: Union[str, os.PathLike], robot=None, *, tool: Optional["ToolFrame"] = None, **options) -> Program:
    """Read the robot program ``path`` by its ending (see :data:`SUFFIXES`). ``robot``: the
    :class:`pathopt.Robot` (six joints; the inverse kinematics of Cartesian targets needs it);
    ``tool``: a :class:`ToolFrame` that replaces the program's own tool (``--tool``); ``options`` go
    to the maker's reader (RAPID: ``proc``, ``external_axes``, ``data_modules``; FANUC: ``j23``).
    The program's TCP (:attr:`Program.tool`) is resolved by :func:`resolve_tool`. Raises
    :class:`pathopt.InputError` ``FILE:LINE: field: message``."""
    import inspect
    name = os.fspath(path)
    maker = maker_of(name)
    if maker is None:
        raise InputError(f"not a robot program (endings: "
                         f"{', '.join(e for ends in SUFFIXES.values() for e in ends)})", path=name)
    if robot is not None and robot.dof != 6:
        what = {"rapid": "a RAPID jointtarget holds", "krl": "a KRL E6AXIS holds", "fanuc": "a FANUC GP1 holds",
                "urscript": "a URScript joint position holds"}[maker]
        raise InputError(f"{what} 6 robot axes, robot '{robot.name}' has {robot.dof} joints", path=name)
    module = _makers()[maker]
    accepts = inspect.signature(module.parse).parameters
    extra = {}
    if "robot" in accepts:
        extra["robot"] = robot
    if "tool" in accepts:
        extra["tool"] = tool
    prog = module.read(name, **extra, **options)
    resolved = resolve_tool(prog, tool)
    if resolved is not prog.tool:
        prog = replace(prog, tool=resolved)
    return prog


def writer(maker: str):
    """The module of ``maker`` (its ``write``)."""
    return _makers()[maker]


def sha256(path: Union[str, os.PathLike]) -> str:
    """The SHA-256 of a file's bytes, hex (provenance in summary.json)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


def provenance(path: Union[str, os.PathLike], **options) -> Dict[str, object]:
    """summary.json's record of where the targets came from: ``{"source": {"path": absolute path,
    "sha256": hex, "format": maker or "csv"/"json", "options": reader options}}``."""
    name = os.fspath(path)
    ending = os.path.splitext(name)[1].lower()
    fmt_ = maker_of(name) or ("json" if ending == ".json" else "csv")
    out: Dict[str, object] = {"path": os.path.abspath(name), "sha256": sha256(name), "format": fmt_}
    if options:
        out["options"] = dict(options)
    return {"source": out}


#: The joint move of each maker's language (the program's own motion: joint-linear).
MOTION = {"rapid": "MoveAbsJ", "krl": "PTP", "fanuc": "J", "urscript": "movej"}


def gain_line(summary: Dict[str, object], path: Optional[str] = None) -> str:
    """One line: how much shorter the result is than the program's own motion (joint-linear
    interpolation, the ``linear`` baseline), and than the cubic spline; or that it is not."""
    move = MOTION.get(maker_of(path) or "", "MoveJ") if path else "MoveJ"
    own, length, cubic = summary.get("linear"), summary.get("length_m"), summary.get("cubic")
    if not isinstance(own, (int, float)) or not isinstance(length, (int, float)) or own <= 0:
        return "the program's own motion has length 0 (every target is the same): nothing to shorten"
    cub = (f", {100.0 * (cubic - length) / cubic:.2f} % shorter than the cubic spline"
           if isinstance(cubic, (int, float)) and cubic > 0 else "")
    if length >= own:
        return (f"NO SHORTER than the program's own motion ({move}, joint-linear: {own:.6f} m){cub}; "
                f"pathopt export refuses it without --force")
    return f"{100.0 * (own - length) / own:.2f} % shorter than the program's own motion ({move}, joint-linear: " \
           f"{own:.6f} m){cub}"
