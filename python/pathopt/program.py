"""Robot programs in: one reader for every target format, chosen by the file's ending.

- ``.csv`` (and any ending not listed here): the targets CSV (:func:`pathopt.read_targets`; degrees).
- ``.json``: the JSON targets file below (degrees or radians, as it says).
- ``.mod``, ``.modx``, ``.prg``, ``.sys``: an ABB RAPID module (:mod:`pathopt.programs.rapid`; degrees).
- ``.src`` (with its ``.dat``): KUKA KRL (:mod:`pathopt.programs.krl`; degrees).
- ``.ls``: FANUC TP (:mod:`pathopt.programs.fanuc`; degrees).
- ``.script``, ``.urscript``: URScript (:mod:`pathopt.programs.urscript`; radians).

JSON targets::

    {
      "joints": ["q1", "q2", "q3", "q4", "q5", "q6"],
      "unit": "deg",
      "targets": [[90.405, -12.224, 44.548, 63.158, -97.397, 332.936],
                  [86.176, 57.213, -86.94, -15.876, -31.008, 298.735]]
    }

``unit`` is required (``"deg"`` or ``"rad"``: a silent mix-up would move the robot 57 times too
far). ``joints`` is optional (default q1..qn); when present it names every column, like the CSV
header, and must be q1..qn in order if the names are all of that form. Other keys are ignored, so
the JSON written by ``pathopt export --format json`` reads back as its original targets. Errors
name the file, the line where the offending value starts and its JSON path, e.g.
``t.json:7: targets[3][2]: not a number: "abc"``.
"""
from __future__ import annotations

import json
import math
import os
import re
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from pathopt._core import Robot
from pathopt._io import InputError, read_text
from pathopt.programs import SUFFIXES as _MAKER_SUFFIXES, maker_of
from pathopt.targets import RadiansWarning, Targets, looks_like_radians, read_targets

__all__ = ["PROGRAM_SUFFIXES", "ProgramTargets", "parse_json_targets", "read_json_targets", "read_program"]

#: File name endings :func:`read_program` reads.
PROGRAM_SUFFIXES = (".csv", ".json") + tuple(e for ends in _MAKER_SUFFIXES.values() for e in ends)

_JOINT_NAME = re.compile(r"q(\d+)\Z")
_WS = re.compile(r"[ \t\n\r]*")


def _line(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _walk(text: str, pos: int, decoder: json.JSONDecoder, path: str):
    """Decode the JSON value at ``pos``; objects and arrays keep the start offset of each member:
    returns (value, end, starts) with starts a dict key/index -> (offset, starts of the child)."""
    pos = _WS.match(text, pos).end()
    ch = text[pos:pos + 1]
    if ch == "{":
        out: Dict[str, Any] = {}
        starts: Dict[Any, Any] = {}
        pos = _WS.match(text, pos + 1).end()
        if text[pos:pos + 1] == "}":
            return out, pos + 1, starts
        while True:
            key, pos = decoder.raw_decode(text, _WS.match(text, pos).end())
            pos = _WS.match(text, pos).end()
            pos += 1  # ':' (the whole text already parsed as JSON)
            vstart = _WS.match(text, pos).end()
            value, pos, child = _walk(text, vstart, decoder, path)
            out[key] = value
            starts[key] = (vstart, child)
            pos = _WS.match(text, pos).end()
            if text[pos] == "}":
                return out, pos + 1, starts
            pos += 1  # ','
    if ch == "[":
        items: List[Any] = []
        starts = {}
        pos = _WS.match(text, pos + 1).end()
        if text[pos:pos + 1] == "]":
            return items, pos + 1, starts
        while True:
            vstart = _WS.match(text, pos).end()
            value, pos, child = _walk(text, vstart, decoder, path)
            starts[len(items)] = (vstart, child)
            items.append(value)
            pos = _WS.match(text, pos).end()
            if text[pos] == "]":
                return items, pos + 1, starts
            pos += 1
    value, end = decoder.raw_decode(text, pos)
    return value, end, {}


def parse_json_targets(text: str, path: str = "<json>", robot: Optional[Robot] = None) -> Targets:
    """Parse JSON targets ``text`` into :class:`pathopt.Targets` (RADIANS in ``.q``, the line
    of each target in ``.lines``). Raises :class:`pathopt.InputError` naming the file, the line
    and the JSON path (``targets[3][2]``)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    decoder = json.JSONDecoder()
    if not text.strip():
        raise InputError("empty file, expected a JSON object with \"unit\" and \"targets\"", path=path)
    from pathopt._io import check_json_nesting
    check_json_nesting(text, path)  # before the recursive parser and _walk see it
    try:
        json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"invalid JSON: {e.msg} (column {e.colno})", path=path, line=e.lineno) from None
    doc, _, starts = _walk(text, 0, decoder, path)

    def where(*keys):
        node = (_WS.match(text, 0).end(), starts)
        for k in keys:
            node = node[1][k]
        return _line(text, node[0])

    def err(reason, *keys, field=None):
        label = field if field is not None else "".join(
            (f"[{k}]" if isinstance(k, int) else (k if i == 0 else f".{k}")) for i, k in enumerate(keys))
        return InputError(reason, path=path, line=where(*keys), field=label or None)

    if not isinstance(doc, dict):
        raise err(f"expected a JSON object with \"unit\" and \"targets\", got {_json_type(doc)}")
    if "targets" not in doc:
        raise err("missing key \"targets\" (a list of targets, each a list of joint angles)", field="targets")
    if "unit" not in doc:
        raise err("missing key \"unit\": \"deg\" or \"rad\"", field="unit")
    unit = doc["unit"]
    if unit not in ("deg", "rad"):
        raise err(f"expected \"deg\" or \"rad\", got {json.dumps(unit)}", "unit")
    rows = doc["targets"]
    if not isinstance(rows, list):
        raise err(f"expected a list of targets, got {_json_type(rows)}", "targets")
    names: Optional[Tuple[str, ...]] = None
    if "joints" in doc:
        joints = doc["joints"]
        if not isinstance(joints, list) or not joints:
            raise err("expected a non-empty list of joint names", "joints")
        for i, n in enumerate(joints):
            if not isinstance(n, str) or not n.strip():
                raise err(f"expected a joint name, got {json.dumps(n)}", "joints", i)
            if n in joints[:i]:
                raise err(f"duplicate joint name \"{n}\"", "joints", i)
        if all(_JOINT_NAME.match(n) for n in joints):
            for i, n in enumerate(joints):
                if n != f"q{i + 1}":
                    raise err(f"\"{n}\", expected \"q{i + 1}\" (the joints are q1..q{len(joints)} in order)",
                              "joints", i)
        names = tuple(joints)
    width = len(names) if names is not None else None
    values = []
    for k, row in enumerate(rows):
        if not isinstance(row, list):
            raise err(f"expected a list of joint angles, got {_json_type(row)}", "targets", k)
        if width is None:
            width = len(row)
        if len(row) != width:
            source = "\"joints\" has" if names is not None else "targets[0] has"
            raise err(f"{len(row)} joint angles, {source} {width}", "targets", k)
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise err(f"not a number: {json.dumps(v)} (expected a joint angle in {unit})", "targets", k, j)
            if not math.isfinite(v):
                raise err(f"not a finite number: {v}", "targets", k, j)
        values.append([float(v) for v in row])
    if names is None:
        names = tuple(f"q{j + 1}" for j in range(width or 0))
    if robot is not None and len(names) != robot.dof:
        raise err(f"{len(names)} joints, robot '{robot.name}' has {robot.dof}",
                  *(("joints",) if "joints" in doc else ("targets",)))
    if len(values) < 2:
        raise err(f"{len(values)} target{'' if len(values) == 1 else 's'}, a path needs at least two", "targets")
    q = np.array(values, dtype=float)
    if unit == "deg":
        q = np.radians(q)
    q.setflags(write=False)
    lines = tuple(where("targets", k) for k in range(len(values)))
    return Targets(q=q, lines=lines, path=str(path), joints=names)


def _json_type(v) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(v), "a number")


def read_json_targets(path: Union[str, os.PathLike], robot: Optional[Robot] = None) -> Targets:
    """Read a JSON targets file (see the module docstring) and return :class:`pathopt.Targets`
    (RADIANS in ``.q``)."""
    name = os.fspath(path)
    return parse_json_targets(read_text(name, "targets"), name, robot)


@dataclass(frozen=True)
class ProgramTargets(Targets):
    """The targets of a robot program (:class:`pathopt.Targets`: RADIANS in ``.q``) with the program
    they came from (``.program``: :class:`pathopt.programs.Program`: every move, which segments may
    be reshaped, the resolved tool). :func:`pathopt.optimize.optimize_path` given these keeps the
    program's own motion where the program says so and measures with the program's tool."""
    program: Any = field(default=None, repr=False, compare=False)


def read_program(path: Union[str, os.PathLike], robot: Optional[Robot] = None, *, tool=None,
                 **options) -> Targets:
    """Read the targets of a robot program, by the file's ending: ``.csv`` or any other ending not
    listed here (targets CSV, degrees), ``.json`` (JSON targets, ``"unit"`` says), ``.mod``/``.modx``/
    ``.prg``/``.sys`` (ABB RAPID module, degrees; ``options``: ``proc=``, ``external_axes=``,
    ``data_modules=`` of :func:`pathopt.programs.rapid.parse`), ``.src`` (KUKA KRL with its ``.dat``),
    ``.ls`` (FANUC TP; ``options``: ``j23=``), ``.script`` (URScript, radians): see
    :mod:`pathopt.programs`. Every motion instruction of a program is a target, joint or Cartesian
    (the inverse kinematics of ``robot`` gives a Cartesian target's joints). ``tool``: a
    :class:`pathopt.programs.ToolFrame` (or X, Y, Z [m], RX, RY, RZ [rad]) replacing the program's.

    Returns :class:`pathopt.Targets` with the joint angles in RADIANS in ``.q`` and each target's
    file line in ``.lines`` (a robot program: :class:`ProgramTargets`, with ``.program``). A file in
    degrees whose every value lies within ±2π issues a :class:`pathopt.targets.RadiansWarning` (it
    looks like radians). With ``robot`` the joint count must match. Raises
    :class:`pathopt.InputError` ``FILE:LINE: field: message``.
    """
    name = os.fspath(path)
    suffix = os.path.splitext(name)[1].lower()
    maker = maker_of(name)
    if tool is not None and not hasattr(tool, "xyz_m"):
        from pathopt.programs import tool_option
        tool = tool_option(tool)
    if maker is not None:
        from pathopt.programs import read
        prog = read(name, robot, tool=tool, **options)
        t = prog.targets
        targets = ProgramTargets(q=t.q, names=t.names, lines=t.lines, path=t.path, joints=t.joints, program=prog)
    elif options:
        raise InputError(f"options {', '.join(sorted(options))} apply to robot programs only (RAPID modules only: "
                         f"proc, external_axes, data_modules; FANUC .ls only: j23)", path=name)
    elif suffix == ".json":
        targets = read_json_targets(name, robot)
        if _json_unit(name) == "rad":
            return targets
    else:
        targets = read_targets(name, robot)  # .csv, and any other ending, as before read_program existed
    if maker != "urscript":  # URScript is radians by definition
        message = looks_like_radians(targets)
        if message is not None:
            warnings.warn(message, RadiansWarning, stacklevel=2)
    return targets


def _json_unit(name: str) -> Optional[str]:
    try:
        from pathopt._io import load_json
        doc = load_json(read_text(name, "targets"), name)
        return doc.get("unit") if isinstance(doc, dict) else None
    except (ValueError, AttributeError):
        return None
