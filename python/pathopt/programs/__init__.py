"""Robot programs as the controllers run them: one program model, one module per maker.

- :mod:`pathopt.programs.rapid`: ABB RAPID (``.mod``, ``.modx``, ``.prg``, ``.sys``), ``MoveAbsJ``;
- :mod:`pathopt.programs.krl`: KUKA KRL (``.src`` with its ``.dat``), ``PTP`` to ``AXIS``/``E6AXIS``;
- :mod:`pathopt.programs.fanuc`: FANUC TP (``.ls``), ``J P[n]`` to joint-representation points;
- :mod:`pathopt.programs.urscript`: Universal Robots URScript (``.script``), ``movej`` (radians).

Each module has ``parse(text, path, **options) -> Program`` and ``write(stations, ...) -> str``.
:func:`read` picks the module by the file's ending. Only joint moves are read (pathopt has no
inverse kinematics): a Cartesian move is refused with its line. Degrees in :class:`Move`
(the file boundary), radians in ``Program.targets.q``.
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from pathopt._io import InputError
from pathopt.targets import Targets

__all__ = ["Move", "Program", "Station", "MAKERS", "MOTION", "SUFFIXES", "gain_line", "maker_of", "provenance", "read",
           "sha256", "targets_of"]


@dataclass(frozen=True)
class Move:
    """One joint move of a program, as written.

    ``name``: the point's name in the program (``"jt10"``, ``"XP1"``, ``"P[3]"``, ``"q1"``) or None
    for an inline point; ``q_deg``: the robot axes [deg]; ``line``: the line where the numbers are
    written; ``move_line``: the line of the move instruction; ``speed``: the speed as the maker
    writes it (``"v1000"``, ``"100%"``, ``"VEL 100"``, ``"v=1.05"``), None when not given;
    ``zone``: the approximation as written (``"z10"``, ``"CNT50"``, ``"C_PTP"``, ``"r=0.01"``) or
    None; ``fine``: the robot stops at the point; ``tool``: the tool as written or None.
    """
    name: Optional[str]
    q_deg: Tuple[float, ...]
    line: int
    move_line: int
    speed: Optional[str] = None
    zone: Optional[str] = None
    fine: bool = True
    tool: Optional[str] = None


@dataclass(frozen=True)
class Program:
    """A robot program read by a maker's reader.

    ``maker``: "rapid", "krl", "fanuc" or "urscript"; ``name``: the program's own name (MODULE,
    DEF, /PROG, def) or None; ``routine``: the routine whose moves were read (RAPID PROC) or None;
    ``moves``: the joint moves in program order; ``targets``: the same points as
    :class:`pathopt.Targets` (RADIANS); ``path``: the file; ``text``: the file's text (the lines
    around the moves, kept for writing the program back).
    """
    maker: str
    name: Optional[str]
    routine: Optional[str]
    moves: Tuple[Move, ...]
    targets: Targets
    path: str
    text: str = field(default="", repr=False)


@dataclass(frozen=True)
class Station:
    """One point of an exported path: ``name``, ``q_deg`` [deg], ``kind`` ("target" or "node"),
    ``segment``; ``source``: the program's move at a target (its speed, zone, tool) or None;
    ``seconds``: the time of the move that ends here (the time law's), or None."""
    name: str
    q_deg: Tuple[float, ...]
    kind: str
    segment: int
    source: Optional[Move] = None
    seconds: Optional[float] = None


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


def read(path: Union[str, os.PathLike], robot=None, **options) -> Program:
    """Read the robot program ``path`` by its ending (see :data:`SUFFIXES`). ``options`` go to the
    maker's reader (RAPID: ``proc``, ``external_axes``; FANUC: ``j23``). With ``robot`` the joint
    count must be six. Raises :class:`pathopt.InputError` ``FILE:LINE: field: message``."""
    name = os.fspath(path)
    maker = maker_of(name)
    if maker is None:
        raise InputError(f"not a robot program (endings: "
                         f"{', '.join(e for ends in SUFFIXES.values() for e in ends)})", path=name)
    if robot is not None and robot.dof != 6:
        what = {"rapid": "a RAPID jointtarget holds", "krl": "a KRL E6AXIS holds", "fanuc": "a FANUC GP1 holds",
                "urscript": "a URScript joint position holds"}[maker]
        raise InputError(f"{what} 6 robot axes, robot '{robot.name}' has {robot.dof} joints", path=name)
    return _makers()[maker].read(name, **options)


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


def targets_of(moves: Sequence[Move], path: str, *, what: str = "targets") -> Targets:
    """The moves as :class:`pathopt.Targets` (RADIANS, joint names q1..q6, each point's line);
    at least two moves."""
    if len(moves) < 2:
        line = moves[0].move_line if moves else None
        raise InputError(f"{len(moves)} joint move{'' if len(moves) == 1 else 's'}, a path needs at least two",
                         path=path, line=line, field=what)
    q = np.radians(np.array([m.q_deg for m in moves], dtype=float))
    q.setflags(write=False)
    return Targets(q=q, names=tuple(f"q{j + 1}" for j in range(6)), lines=tuple(m.line for m in moves),
                   path=str(path))


def check_external(points, path: str, what: str = "external axis") -> None:
    """``points``: (label, line, values) per point; refuse external axes that move between points
    (pathopt optimises the six robot axes: a moving track or positioner changes the TCP path)."""
    first = None
    for label, line, values in points:
        if not values:
            continue
        if first is None:
            first = (label, values)
            continue
        for j, (a, b) in enumerate(zip(first[1], values)):
            if abs(a - b) > 1e-9:
                raise InputError(f"{what} {j + 1} moves ({b:g} here, {a:g} at {first[0]}): pathopt optimises "
                                 f"the six robot axes only and would ignore a moving external axis",
                                 path=path, line=line, field=label)


def split_commas(text: str) -> List[str]:
    """``text`` split at the commas outside ``()``, ``[]`` and ``{}``, each part stripped (an empty last
    part dropped): the arguments of a URScript call, the components of a KRL aggregate."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip():
        parts.append(cur.strip())
    return parts


def fmt(v: float, decimals: int = 6) -> str:
    """A number with ``decimals`` decimals, never ``-0``."""
    s = f"{v:.{decimals}f}"
    return s[1:] if s.lstrip("-").strip("0.") == "" and s.startswith("-") else s
