"""Joint-space targets from CSV files (degrees in the file, radians in memory).

Format: ``#`` comment lines and blank lines anywhere; a header naming the joints
``q1,q2,...,qn``; then one target per row, joint angles in DEGREES::

    # set 1 of the paper
    q1,q2,q3,q4,q5,q6
    90.405,-12.224,44.548,63.158,-97.397,332.936
    ...

Every problem is a :class:`pathopt.InputError` naming the file, the line and the field.
"""
from __future__ import annotations

import csv
import math
import os
import re
from dataclasses import dataclass
from importlib import resources
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from pathopt._core import Robot
from pathopt._io import InputError, csv_cells, read_text

__all__ = ["Targets", "RadiansWarning", "as_joint_array", "check_limits", "default_targets", "looks_like_radians", "parse_targets",
           "read_targets"]

_JOINT_NAME = re.compile(r"q(\d+)\Z")


@dataclass(frozen=True)
class Targets:
    """Targets read from a file.

    ``q``: N x n array of joint angles in RADIANS (read-only), one target per row.
    ``names``: each target's name, as the program writes it (``jHome``, ``P[3]``, ``XP1``); ``t1``..``tN``
    (the row's number) where the file names none (CSV, JSON, an inline point). ``lines``: the 1-based
    file line of each row of ``q``. ``path``: the file the targets came from. ``joints``: the joint
    names (the CSV header, ``q1..qn`` by default). ``np.asarray(targets)`` is ``q``.
    """

    q: np.ndarray
    names: Tuple[str, ...] = ()
    lines: Tuple[int, ...] = ()
    path: str = ""
    joints: Tuple[str, ...] = ()

    def __post_init__(self) -> None:
        shape = np.shape(self.q)
        names = tuple(self.names) + ("",) * (shape[0] - len(self.names))
        object.__setattr__(self, "names", tuple(name or f"t{k + 1}" for k, name in enumerate(names)))
        if not self.joints:
            object.__setattr__(self, "joints", tuple(f"q{j + 1}" for j in range(shape[1] if len(shape) > 1 else 0)))

    def __array__(self, dtype=None, copy=None):
        return self.q if dtype is None else self.q.astype(dtype)

    def __len__(self) -> int:
        return self.q.shape[0]

    @property
    def degrees(self) -> np.ndarray:
        """The targets in DEGREES (N x n), as written in the file."""
        return np.degrees(self.q)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def parse_targets(text: str, path: str = "<targets>", robot: Optional[Robot] = None) -> Targets:
    """Parse the CSV ``text`` of a targets file (degrees) into :class:`Targets` (radians).

    ``path`` names the source in error messages. With ``robot``, the number of joints must match
    ``robot.dof``. Raises :class:`pathopt.InputError` naming ``path``, the line and the field.
    """
    header: Optional[Tuple[str, ...]] = None
    header_line = 0
    rows, lines = [], []
    last_line = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        last_line = number
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = csv_cells(stripped, path, number)
        if header is None:
            header_line = number
            if all(_is_number(c) for c in cells if c):
                raise InputError(f"expected a header of joint names q1..q{len(cells)} before the "
                                 f"targets, got numbers (the header line is missing)",
                                 path=path, line=number, field="header")
            for i, name in enumerate(cells):
                if not name:
                    raise InputError(f"column {i + 1} has no name", path=path, line=number, field="header")
                if name in cells[:i]:
                    raise InputError(f"duplicate joint name '{name}' (columns {cells.index(name) + 1} "
                                     f"and {i + 1})", path=path, line=number, field="header")
            if all(_JOINT_NAME.match(n) for n in cells):
                for i, name in enumerate(cells):
                    if name != f"q{i + 1}":
                        raise InputError(f"column {i + 1} is '{name}', expected 'q{i + 1}' (the columns "
                                         f"are joints q1..q{len(cells)} in order)",
                                         path=path, line=number, field="header")
            if robot is not None and len(cells) != robot.dof:
                raise InputError(f"{len(cells)} joint columns, robot '{robot.name}' has {robot.dof} joints",
                                 path=path, line=number, field="header")
            header = tuple(cells)
            continue
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} fields, the header (line {header_line}) has {len(header)} "
                             f"({', '.join(header)})", path=path, line=number, field="row")
        values = []
        for name, cell in zip(header, cells):
            if not cell:
                raise InputError("empty cell, expected a joint angle in degrees", path=path, line=number,
                                 field=name)
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"not a number: '{cell}' (expected a joint angle in degrees)",
                                 path=path, line=number, field=name) from None
            if not math.isfinite(value):
                raise InputError(f"not a finite number: '{cell}'", path=path, line=number, field=name)
            values.append(value)
        rows.append(values)
        lines.append(number)
    if header is None:
        raise InputError("no header and no targets (the file is empty or holds only comments)",
                         path=path, line=None if last_line == 0 else last_line)
    if len(rows) < 2:
        raise InputError(f"{len(rows)} target{'' if len(rows) == 1 else 's'}, a path needs at least two",
                         path=path, line=lines[-1] if lines else header_line, field="targets")
    q = np.radians(np.array(rows, dtype=float))
    q.setflags(write=False)
    return Targets(q=q, lines=tuple(lines), path=str(path), joints=header)


def read_targets(path: Union[str, os.PathLike], robot: Optional[Robot] = None) -> Targets:
    """Read a targets CSV file (joint angles in DEGREES) and return :class:`Targets`.

    ``Targets.q`` is the N x n numpy array of the targets IN RADIANS (``np.asarray`` of the
    result gives it too), ``.joints`` the header, ``.names`` the targets' (``t1``..``tN``), ``.lines`` each
    target's file line. With
    ``robot`` (a :class:`pathopt.Robot`) the joint count must match. Joint limits are checked
    separately by :func:`check_limits`.

    Raises :class:`pathopt.InputError` (a :class:`pathopt.Error`, hence ``ValueError``) naming
    file, line and field for: a missing or unreadable file, an empty file, a missing header,
    duplicate joint names, a row with the wrong number of fields, a non-numeric, NaN or infinite
    cell, fewer than two targets, or a joint count that does not match ``robot``.
    """
    name = os.fspath(path)
    return parse_targets(read_text(name, "targets"), name, robot)


def default_targets(robot: Optional[Robot] = None) -> Targets:
    """The paper's set-1 targets (Table 3: ten IRB140 targets), shipped with pathopt.

    Joint angles in RADIANS in ``.q`` (the embedded file holds degrees). Its ``path`` is
    ``pathopt/data/irb140_set1_targets.csv``.
    """
    resource = resources.files("pathopt").joinpath("data", "irb140_set1_targets.csv")
    return parse_targets(resource.read_text(encoding="utf-8"), "pathopt/data/irb140_set1_targets.csv", robot)


def as_joint_array(targets) -> np.ndarray:
    """The N x n joint angles [rad] of :class:`Targets` or an array; refused unless two-dimensional."""
    q = np.asarray(targets.q if isinstance(targets, Targets) else targets, dtype=float)
    if q.ndim != 2:
        raise InputError(f"targets must be an N x n array of joint angles [rad], got shape {q.shape}")
    return q


def check_limits(robot: Robot, targets, path: Optional[str] = None,
                 lines: Optional[Sequence[int]] = None) -> None:
    """Raise :class:`pathopt.InputError` if a target lies outside the robot's joint limits.

    ``targets``: :class:`Targets` or an N x n array IN RADIANS. The error names the file
    (``path``, default ``targets.path``), the target's line (``lines[k]``, default
    ``targets.lines``; without lines it names "target k", 1-based) and the joint, with its value
    and range IN DEGREES; it counts the other targets outside. Returns None when all are inside.
    """
    q = as_joint_array(targets)
    if isinstance(targets, Targets):
        path = targets.path if path is None else path
        lines = targets.lines if lines is None else lines
    if q.shape[1] != robot.dof:
        raise InputError(f"targets have {q.shape[1]} joints, robot '{robot.name}' has {robot.dof}",
                         path=path, field="targets")
    outside = [k for k in range(q.shape[0]) if robot.limit_violation(q[k]) > 0.0]
    if not outside:
        return
    k = outside[0]
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    excess = np.maximum(lower - q[k], q[k] - upper)
    j = int(np.argmax(excess))
    name = targets.joints[j] if isinstance(targets, Targets) else f"q{j + 1}"
    more = len(outside) - 1
    reason = (f"{math.degrees(q[k, j]):g} deg is outside the joint limits "
              f"[{math.degrees(lower[j]):g}, {math.degrees(upper[j]):g}] deg of robot '{robot.name}'"
              + (f" (and {more} more target{'s' if more > 1 else ''} outside the limits)" if more else ""))
    if lines is not None:
        raise InputError(reason, path=path, line=lines[k], field=name)
    raise InputError(reason, path=path, field=f"target {k + 1}, {name}")


class RadiansWarning(UserWarning):
    """A file read as DEGREES whose every value looks like radians (see :func:`looks_like_radians`)."""


def looks_like_radians(targets: Targets) -> Optional[str]:
    """A warning text when every joint value of ``targets`` (read from a file in DEGREES) lies
    within ±2π, as radians would, and at least one is non-zero; else None. A real program in
    degrees rarely keeps every joint within 6.3 deg, so this is a likely unit mix-up (the path would
    be 57 times too short)."""
    deg = targets.degrees
    if deg.size == 0 or not np.any(deg != 0.0) or np.max(np.abs(deg)) > 2.0 * math.pi:
        return None
    return (f"{targets.path}: every joint value lies within ±2π (largest |value| {np.max(np.abs(deg)):.4g}): "
            f"this looks like radians, but the file is read as degrees (write degrees, or JSON targets with "
            f"\"unit\": \"rad\")")
