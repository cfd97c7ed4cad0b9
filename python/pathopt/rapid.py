"""Joint targets from ABB RAPID modules (degrees in the module, radians in memory).

What is read::

    MODULE Demo
      ! comments run from '!' to the end of the line
      CONST jointtarget home := [[0,0,0,0,30,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
      PERS jointtarget p20 := [[10,-20.5,30,0,-1.5E-3,90],
                               [9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
      PROC main()
        MoveAbsJ home\\NoEOffs, v1000, fine, tool0;
        MoveAbsJ p20, v1000, z10, tool0;
        MoveAbsJ [[5,5,5,5,5,5],[9E9,9E9,9E9,9E9,9E9,9E9]], v100, z10, tool0;
      ENDPROC
    ENDMODULE

- ``CONST``/``PERS``/``VAR jointtarget`` declarations (module or routine level, ``LOCAL``/``TASK``
  allowed, one-dimensional arrays ``name{n}`` too), spanning lines; keywords and names are
  case-insensitive, as in RAPID.
- The targets are the ``MoveAbsJ`` instructions of one PROC in program (text) order: the PROC
  named by ``proc``, else the first PROC that has a ``MoveAbsJ``. A target is a declared name
  (``p20``, ``path{3}``) or an inline ``[[...],[...]]``. Switches and optional arguments
  (``\\NoEOffs``, ``\\Conc``, ``\\ID:=``, ``\\WObj:=``) are skipped. Without any ``MoveAbsJ`` in the
  module the ``jointtarget`` declarations are the targets, in declaration order.
- Not executed: procedure calls, IF/FOR/WHILE (every ``MoveAbsJ`` of the PROC counts once, in text
  order), assignments to jointtargets inside the PROC.
- ``MoveJ``/``MoveL``/``MoveC`` (and their DO/AO/Sync, ``TriggX``, ``SearchX`` variants) in the chosen
  PROC, or in a module without ``MoveAbsJ``, are an error: pathopt has no inverse kinematics and
  cannot read Cartesian robtargets.
- External axes: ``9E9`` (any spelling: ``9E9``, ``9E+09``, ``9e9``, ``9000000000``) means unused.
  Any other external-axis value is an ERROR by default (the path pathopt optimises is the six
  robot axes; a moving track or positioner would change the TCP path), or dropped with
  ``external_axes="ignore"``.

The line of each target (``Targets.lines``) is the line where its numbers are written: the
declaration for a named target, the ``MoveAbsJ`` for an inline one, so a
:func:`pathopt.check_limits` message points at the value to fix. Every problem is a
:class:`pathopt.InputError` ``FILE:LINE: field: message``.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple, Union

import numpy as np

from pathopt._core import Robot
from pathopt._io import InputError, read_text
from pathopt.targets import Targets

__all__ = ["RapidProgram", "parse_rapid", "read_rapid", "RAPID_SUFFIXES", "UNUSED_AXIS"]

#: File name endings read as RAPID modules.
RAPID_SUFFIXES = (".mod", ".modx", ".prg", ".sys")
#: The value RAPID uses for an unused axis (9E9) [deg].
UNUSED_AXIS = 9e9

_ROBOT_AXES = 6
_EXTERNAL_AXES = 6
_JOINT_NAMES = tuple(f"q{j + 1}" for j in range(_ROBOT_AXES))

_TOKEN = re.compile(r"""
    (?P<ws>[ \t\r\f\v]+)
  | (?P<nl>\n)
  | (?P<comment>![^\n]*)
  | (?P<string>"(?:[^"\\\n]|""|\\.)*")
  | (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<assign>:=)
  | (?P<punct>.)
""", re.VERBOSE)

_CARTESIAN = re.compile(r"(move[jlc](do|ao|go|sync)?|trigg[jlc]|search[lc]|arc[lc][12]?)\Z")
_ROUTINE_START = {"proc": "endproc", "func": "endfunc", "trap": "endtrap"}
_DECLARATION = {"const", "pers", "var"}


@dataclass(frozen=True)
class _Tok:
    kind: str   # "number", "ident", "string", "assign", "punct", "end"
    text: str
    line: int

    @property
    def low(self) -> str:
        return self.text.lower()


def _tokenize(text: str, path: str) -> List[_Tok]:
    out: List[_Tok] = []
    line = 1
    skipping = False  # between %%% header markers of old .prg files
    # Drop the %%% ... %%% header blocks line-wise first (they are not RAPID).
    kept = []
    for raw in text.split("\n"):
        if raw.strip() == "%%%":
            skipping = not skipping
            kept.append("")
            continue
        kept.append("" if skipping else raw)
    text = "\n".join(kept)
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind == "nl":
            line += 1
        elif kind in ("ws", "comment"):
            pass
        elif kind == "punct" and m.group() == '"':
            raise InputError("unterminated string", path=path, line=line)
        else:
            out.append(_Tok(kind, m.group(), line))
    out.append(_Tok("end", "end of file", line))
    return out


@dataclass(frozen=True)
class _Value:
    """One jointtarget: six robot axes and six external axes [deg], and where it was written."""
    robax: Tuple[float, ...]
    extax: Tuple[float, ...]
    ext_text: Tuple[str, ...]
    line: int


@dataclass
class _Decl:
    name: str
    line: int
    values: List[_Value]  # one element, or n for an array name{n}
    is_array: bool


@dataclass
class _Move:
    instruction: str
    line: int
    name: Optional[str]       # declared name, or None for an inline target
    index: Optional[int]      # array index (1-based) or None
    value: Optional[_Value]   # the inline target
    args: Tuple[str, ...] = ()  # the arguments after the target as written: speed, zone, tool (switches kept)


@dataclass(frozen=True)
class RapidTool:
    """A ``tooldata`` declaration: ``robhold``, the TCP offset in the flange frame [mm] and its
    orientation quaternion (q1..q4 = w, x, y, z), and its line."""
    name: str
    robhold: bool
    xyz_mm: Tuple[float, float, float]
    quaternion: Tuple[float, float, float, float]
    line: int

    def tool(self) -> Tuple[float, ...]:
        """x, y, z [m] and the rotation about fixed x, y, z [rad] (``pathopt.robot(..., tool=)``)."""
        w, x, y, z = self.quaternion
        n = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / n, x / n, y / n, z / n
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return tuple(v / 1000.0 for v in self.xyz_mm) + (roll, pitch, yaw)


_TOOLDATA = re.compile(r"^\[(TRUE|FALSE),\[\[([^\[\]]*)\],\[([^\[\]]*)\]\],", re.IGNORECASE)


@dataclass(frozen=True)
class RapidProgram:
    """A RAPID module read by :func:`parse_rapid`.

    ``targets``: the :class:`pathopt.Targets` (RADIANS in ``.q``, the line of each target's
    numbers in ``.lines``). ``target_names``: each target's RAPID name (``"p20"``, ``"path{3}"``,
    or ``None`` for an inline one). ``move_lines``: the line of each target's ``MoveAbsJ`` (the
    declaration line when the targets are the declarations). ``module``, ``proc``: the module and
    PROC names (``proc`` is None when the declarations were used).
    """
    targets: Targets
    target_names: Tuple[Optional[str], ...]
    move_lines: Tuple[int, ...]
    module: Optional[str]
    proc: Optional[str]
    move_args: Tuple[Tuple[str, ...], ...] = ()  # per target: speed, zone, tool as written ("v1000\\T:=2", "z10", "tool0")
    tools: Tuple[RapidTool, ...] = ()  # the module's tooldata declarations


class _Parser:
    def __init__(self, tokens: List[_Tok], path: str):
        self.toks = tokens
        self.i = 0
        self.path = path

    def error(self, reason: str, tok: Optional[_Tok] = None, field: Optional[str] = None) -> InputError:
        tok = tok or self.peek()
        return InputError(reason, path=self.path, line=tok.line, field=field)

    def peek(self, ahead: int = 0) -> _Tok:
        return self.toks[min(self.i + ahead, len(self.toks) - 1)]

    def next(self) -> _Tok:
        tok = self.peek()
        self.i = min(self.i + 1, len(self.toks) - 1)
        return tok

    def expect(self, text: str, what: str, field: Optional[str] = None) -> _Tok:
        tok = self.peek()
        if tok.text != text:
            raise self.error(f"{what}: expected '{text}', got '{tok.text}'", tok, field)
        return self.next()

    def skip_to_semicolon(self) -> None:
        depth = 0
        while True:
            tok = self.peek()
            if tok.kind == "end":
                raise self.error("missing ';' at the end of the statement", tok)
            if tok.text in "[({":
                depth += 1
            elif tok.text in "])}":
                depth -= 1
            elif tok.text == ";" and depth <= 0:
                self.next()
                return
            self.next()

    # -- aggregates -------------------------------------------------------------------------
    def aggregate(self, field: str):
        """``[a, b, ...]`` of numbers or nested aggregates -> nested lists of (value, text, token)."""
        self.expect("[", "malformed jointtarget (expected [[j1,...,j6],[e1,...,e6]])", field)
        items = []
        while True:
            tok = self.peek()
            if tok.text == "[":
                items.append(self.aggregate(field))
            else:
                sign = ""
                if tok.text in "+-" and tok.kind == "punct":
                    sign = "-" if tok.text == "-" else ""
                    self.next()
                    tok = self.peek()
                if tok.kind == "number":
                    self.next()
                    items.append((float(sign + tok.text), sign + tok.text, tok))
                elif tok.kind in ("ident", "string"):
                    raise self.error(f"non-numeric value '{tok.text}' (expected a joint angle in degrees)",
                                     tok, field)
                else:
                    raise self.error(f"malformed jointtarget: unexpected '{tok.text}' "
                                     f"(expected [[j1,...,j6],[e1,...,e6]])", tok, field)
            sep = self.next()
            if sep.text == "]":
                return items
            if sep.text != ",":
                if sep.kind in ("ident", "number", "string"):
                    raise self.error(f"non-numeric value near '{sep.text}' (expected a joint angle in degrees)",
                                     sep, field)
                raise self.error(f"malformed jointtarget: expected ',' or ']', got '{sep.text}'", sep, field)

    def jointtarget(self, field: str) -> _Value:
        start = self.peek()
        agg = self.aggregate(field)
        shape = "[[j1,j2,j3,j4,j5,j6],[e1,e2,e3,e4,e5,e6]]"
        if (len(agg) != 2 or not all(isinstance(part, list) for part in agg)
                or any(isinstance(v, list) for part in agg for v in part)):
            raise InputError(f"malformed jointtarget: expected {shape}", path=self.path, line=start.line,
                             field=field)
        rob, ext = agg
        if len(rob) != _ROBOT_AXES:
            raise InputError(f"malformed jointtarget: {len(rob)} robot axes, expected {_ROBOT_AXES} ({shape})",
                             path=self.path, line=start.line, field=field)
        if len(ext) != _EXTERNAL_AXES:
            raise InputError(f"malformed jointtarget: {len(ext)} external axes, expected {_EXTERNAL_AXES} "
                             f"({shape})", path=self.path, line=start.line, field=field)
        for j, (v, text, tok) in enumerate(rob):
            if not math.isfinite(v):
                raise self.error(f"robot axis {j + 1}: not a finite number: '{text}'", tok, field)
            if _unused(v):
                raise self.error(f"robot axis {j + 1} is {text} (the unused-axis value); pathopt needs "
                                 f"all six robot axes", tok, field)
        return _Value(tuple(v for v, _, _ in rob), tuple(v for v, _, _ in ext),
                      tuple(t for _, t, _ in ext), start.line)

    # -- statements ---------------------------------------------------------------------------
    def declaration(self, decls: Dict[str, _Decl], robtargets: Dict[str, int],
                    tools: Optional[Dict[str, RapidTool]] = None) -> None:
        keyword = self.next()
        type_tok = self.next()
        if type_tok.kind != "ident":
            raise self.error(f"malformed {keyword.text} declaration: expected a data type, got '{type_tok.text}'",
                             type_tok)
        name_tok = self.next()
        if name_tok.kind != "ident":
            raise self.error(f"malformed {keyword.text} {type_tok.text} declaration: expected a name, got "
                             f"'{name_tok.text}'", name_tok)
        kind = type_tok.low
        if kind == "robtarget":
            robtargets[name_tok.low] = name_tok.line
        if kind == "tooldata" and tools is not None and self.peek().kind == "assign":
            self.next()
            start, text, depth = self.peek(), "", 0
            while not (self.peek().text == ";" and depth <= 0):
                tok = self.next()
                if tok.kind == "end":
                    raise self.error("missing ';' at the end of the statement", tok)
                depth += (tok.text in "[({") - (tok.text in "])}")
                text += tok.text
            self.next()
            m = _TOOLDATA.match(text)
            try:
                xyz = tuple(float(v) for v in m.group(2).split(",")) if m else ()
                quat = tuple(float(v) for v in m.group(3).split(",")) if m else ()
            except ValueError:
                xyz = quat = ()
            if len(xyz) != 3 or len(quat) != 4 or not all(math.isfinite(v) for v in xyz + quat) or \
                    not any(quat):
                raise InputError("malformed tooldata (expected [robhold,[[x,y,z],[q1,q2,q3,q4]],[load...]])",
                                 path=self.path, line=start.line, field=name_tok.text)
            tools[name_tok.low] = RapidTool(name_tok.text, m.group(1).upper() == "TRUE", xyz, quat, start.line)
            return
        if kind != "jointtarget":
            self.skip_to_semicolon()
            return
        name = name_tok.text
        size = None
        if self.peek().text == "{":
            self.next()
            dim = self.next()
            if dim.kind != "number" or not dim.text.isdigit() or int(dim.text) < 1:
                raise self.error(f"malformed declaration: jointtarget array size '{dim.text}' is not a positive "
                                 f"integer (only one-dimensional arrays are read)", dim, name)
            size = int(dim.text)
            self.expect("}", "malformed declaration (only one-dimensional arrays are read)", name)
        values: List[_Value] = []
        if self.peek().kind == "assign":
            self.next()
            if size is None:
                if self.peek().kind == "ident":
                    ref = self.next()
                    if ref.low not in decls or decls[ref.low].is_array or not decls[ref.low].values:
                        raise self.error(f"'{ref.text}' is not a jointtarget declared above with a value", ref, name)
                    src = decls[ref.low].values[0]
                    values = [_Value(src.robax, src.extax, src.ext_text, ref.line)]
                else:
                    values = [self.jointtarget(name)]
            else:
                self.expect("[", "malformed declaration: an array value is [jointtarget, ...]", name)
                while True:
                    values.append(self.jointtarget(f"{name}{{{len(values) + 1}}}"))
                    sep = self.next()
                    if sep.text == "]":
                        break
                    if sep.text != ",":
                        raise self.error(f"malformed declaration: expected ',' or ']', got '{sep.text}'", sep, name)
                if len(values) != size:
                    raise InputError(f"malformed declaration: {len(values)} jointtargets for an array of {size}",
                                     path=self.path, line=name_tok.line, field=name)
        elif keyword.low != "var":
            raise self.error(f"malformed declaration: {keyword.text} jointtarget needs a value "
                             f"(':= [[...],[...]]')", self.peek(), name)
        tok = self.peek()
        if tok.text != ";":
            raise self.error(f"malformed declaration: expected ';', got '{tok.text}'", tok, name)
        self.next()
        if name.lower() in decls:
            raise InputError(f"jointtarget '{name}' is declared twice (first on line {decls[name.lower()].line})",
                             path=self.path, line=name_tok.line, field=name)
        decls[name.lower()] = _Decl(name, name_tok.line, values, size is not None)

    def move_abs_j(self, instruction: _Tok) -> _Move:
        # Optional arguments before the target: MoveAbsJ \Conc, p10, ...
        while self.peek().text == "\\":
            self.next()
            self.next()
            if self.peek().text == ",":
                self.next()
        tok = self.peek()
        field = instruction.text
        if tok.text == "[":
            move = _Move(instruction.text, instruction.line, None, None, self.jointtarget(field))
        elif tok.kind == "ident":
            self.next()
            index = None
            if self.peek().text == "{":
                self.next()
                idx = self.next()
                if idx.kind != "number" or not idx.text.isdigit():
                    raise self.error(f"array index '{idx.text}' of '{tok.text}' must be an integer literal", idx,
                                     field)
                index = int(idx.text)
                self.expect("}", f"array index of '{tok.text}'", field)
            move = _Move(instruction.text, instruction.line, tok.text, index, None)
        else:
            raise self.error(f"expected a jointtarget name or [[j1,...,j6],[e1,...,e6]], got '{tok.text}'", tok,
                             field)
        after = self.peek()
        if after.text not in ("\\", ",", ";"):
            raise self.error(f"expected a jointtarget name or [[j1,...,j6],[e1,...,e6]] as the first argument, "
                             f"got an expression ('{after.text}' after '{tok.text}')", after, field)
        # The arguments after the target, split at the top-level commas: [target switches], speed, zone, tool.
        groups: List[List[str]] = [[]]
        depth = 0
        while True:
            t = self.peek()
            if t.kind == "end":
                raise self.error("missing ';' at the end of the statement", t)
            self.next()
            if t.text == ";" and depth <= 0:
                break
            if t.text in "[({":
                depth += 1
            elif t.text in "])}":
                depth -= 1
            if t.text == "," and depth <= 0:
                groups.append([])
            else:
                groups[-1].append(t.text)
        move.args = tuple("".join(g) for g in groups[1:])
        return move


def _unused(v: float) -> bool:
    return math.isclose(v, UNUSED_AXIS, rel_tol=1e-9)


def parse_rapid(text: str, path: str = "<rapid>", robot: Optional[Robot] = None, *,
                proc: Optional[str] = None, external_axes: str = "error") -> RapidProgram:
    """Parse the RAPID module ``text`` (degrees) into a :class:`RapidProgram` (radians in
    ``.targets.q``). ``path`` names the source in errors; ``robot`` must have six joints;
    ``proc``: the PROC whose ``MoveAbsJ`` are the targets (default: the first with one);
    ``external_axes``: ``"error"`` (default) or ``"ignore"`` for external axes other than 9E9.
    Raises :class:`pathopt.InputError` ``FILE:LINE: field: message``."""
    if external_axes not in ("error", "ignore"):
        raise InputError(f"external_axes must be 'error' or 'ignore', got '{external_axes}'")
    if robot is not None and robot.dof != _ROBOT_AXES:
        raise InputError(f"a RAPID jointtarget holds {_ROBOT_AXES} robot axes, robot '{robot.name}' has "
                         f"{robot.dof} joints", path=path)
    tokens = _tokenize(text, path)
    p = _Parser(tokens, path)
    decls: Dict[str, _Decl] = {}
    robtargets: Dict[str, int] = {}
    tools: Dict[str, RapidTool] = {}
    procs: List[Tuple[str, int, List[_Move], List[_Tok]]] = []  # name, line, MoveAbsJ, Cartesian moves
    module: Optional[str] = None
    routine: Optional[str] = None  # the end keyword of the routine we are in
    depth = 0
    prev: Optional[_Tok] = None
    while True:
        tok = p.peek()
        if tok.kind == "end":
            break
        low = tok.low
        if tok.kind == "ident" and prev is not None and prev.text == ".":
            p.next()  # a record component, e.g. p10.robax.rax_1
        elif tok.kind == "punct" and tok.text in "([{":
            depth += 1
            p.next()
        elif tok.kind == "punct" and tok.text in ")]}":
            depth -= 1
            p.next()
        elif tok.kind != "ident":
            p.next()
        elif low == "module" and module is None:
            p.next()
            if p.peek().kind == "ident":
                module = p.next().text
        elif low in _DECLARATION and depth <= 0:
            p.declaration(decls, robtargets, tools)
        elif low in _ROUTINE_START and routine is None:
            p.next()
            if low == "func":
                p.next()  # the return type
            name = p.next()
            routine = _ROUTINE_START[low]
            procs.append((name.text if low == "proc" else "", name.line, [], []))
        elif routine is not None and low == routine:
            routine = None
            depth = 0
            p.next()
        elif routine is not None and low == "moveabsj":
            p.next()
            procs[-1][2].append(p.move_abs_j(tok))
        elif routine is not None and _CARTESIAN.match(low):
            procs[-1][3].append(tok)
            p.next()
        else:
            p.next()
        prev = tok

    chosen = None
    if proc is not None:
        for entry in procs:
            if entry[0] and entry[0].lower() == proc.lower():
                chosen = entry
                break
        if chosen is None:
            names = ", ".join(e[0] for e in procs if e[0]) or "none"
            raise InputError(f"no PROC named '{proc}' (the module has: {names})", path=path, field="proc")
        if not chosen[2] and not chosen[3]:
            raise InputError(f"PROC {chosen[0]} has no MoveAbsJ instruction", path=path, line=chosen[1],
                             field=chosen[0])
    else:
        chosen = next((e for e in procs if e[0] and e[2]), None)  # PROCs only, not FUNC/TRAP
        if chosen is None:
            cartesian = next((e for e in procs if e[0] and e[3]), None)
            if cartesian is not None:
                chosen = cartesian
    if chosen is not None and chosen[3]:
        tok = chosen[3][0]
        raise InputError(f"{tok.text} moves to a Cartesian robtarget: pathopt cannot read Cartesian "
                         f"robtargets (it has no inverse kinematics); program the targets as jointtargets "
                         f"with MoveAbsJ", path=path, line=tok.line, field=tok.text)

    values: List[_Value] = []
    names: List[Optional[str]] = []
    move_lines: List[int] = []
    move_args: List[Tuple[str, ...]] = []
    if chosen is not None:
        for move in chosen[2]:
            move_args.append(move.args)
            if move.value is not None:
                values.append(move.value)
                names.append(None)
            else:
                key = move.name.lower()
                if key not in decls:
                    if key in robtargets:
                        reason = (f"'{move.name}' is a robtarget (line {robtargets[key]}): MoveAbsJ needs a "
                                  f"jointtarget, and pathopt cannot read Cartesian robtargets")
                    else:
                        known = ", ".join(d.name for d in decls.values()) or "none"
                        reason = f"unknown jointtarget '{move.name}' (declared jointtargets: {known})"
                    raise InputError(reason, path=path, line=move.line, field=move.instruction)
                decl = decls[key]
                label = decl.name
                if decl.is_array != (move.index is not None):
                    what = (f"'{decl.name}' is an array of {len(decl.values) or 'unset'} jointtargets: "
                            f"write {decl.name}{{k}}") if decl.is_array else f"'{decl.name}' is not an array"
                    raise InputError(what, path=path, line=move.line, field=move.instruction)
                if not decl.values:
                    raise InputError(f"jointtarget '{decl.name}' (line {decl.line}) has no value in the module",
                                     path=path, line=move.line, field=move.instruction)
                if move.index is not None:
                    if not 1 <= move.index <= len(decl.values):
                        raise InputError(f"index {move.index} is outside {decl.name}{{1..{len(decl.values)}}}",
                                         path=path, line=move.line, field=move.instruction)
                    label = f"{decl.name}{{{move.index}}}"
                    values.append(decl.values[move.index - 1])
                else:
                    values.append(decl.values[0])
                names.append(label)
            move_lines.append(move.line)
    else:
        for decl in decls.values():
            for k, v in enumerate(decl.values):
                values.append(v)
                names.append(f"{decl.name}{{{k + 1}}}" if decl.is_array else decl.name)
                move_lines.append(v.line)
                move_args.append(())
    if not values:
        if decls or procs or module:
            raise InputError("no targets: the module has no MoveAbsJ and no jointtarget declaration with a value",
                             path=path, line=tokens[-1].line)
        raise InputError("empty module: no MODULE, no jointtarget and no MoveAbsJ", path=path)
    for v, label in zip(values, names):
        for j, (e, text) in enumerate(zip(v.extax, v.ext_text)):
            if not _unused(e) and external_axes == "error":
                raise InputError(f"external axis e{j + 1} is {text}, not 9E9 (unused): pathopt optimises the six "
                                 f"robot axes only and would ignore a moving external axis "
                                 f"(read with external_axes='ignore' to drop it)", path=path, line=v.line,
                                 field=label or "inline jointtarget")
    if len(values) < 2:
        raise InputError(f"{len(values)} target, a path needs at least two", path=path, line=values[0].line,
                         field="targets")
    q = np.radians(np.array([v.robax for v in values], dtype=float))
    q.setflags(write=False)
    targets = Targets(q=q, names=_JOINT_NAMES, lines=tuple(v.line for v in values), path=str(path))
    return RapidProgram(targets, tuple(names), tuple(move_lines), module,
                        chosen[0] if chosen is not None else None, tuple(move_args), tuple(tools.values()))


def program_tool(program: RapidProgram, path: str = "<rapid>") -> Optional[RapidTool]:
    """The ``tooldata`` the module's moves name (their tool argument), or None when they name ``tool0``
    or a tool the module does not declare (it lives in another module: pass it as ``--tool``). Moves
    naming two different declared tools, or a stationary tool (``robhold`` FALSE), are refused:
    pathopt optimises one TCP held by the robot."""
    declared = {t.name.lower(): t for t in program.tools}
    named = []
    for args, line in zip(program.move_args, program.move_lines):
        tool = args[2].split("\\")[0].strip() if len(args) > 2 else ""
        if tool.lower() in declared and all(t.name.lower() != tool.lower() for t, _ in named):
            named.append((declared[tool.lower()], line))
    if not named:
        return None
    if len(named) > 1:
        (a, _), (b, line) = named[0], named[1]
        raise InputError(f"the moves use two tools, {a.name} and {b.name}: pathopt optimises the path of one "
                         f"TCP (split the program, or give --tool)", path=path, line=line, field=b.name)
    tool, _ = named[0]
    if not tool.robhold:
        raise InputError(f"tooldata {tool.name} is a stationary tool (robhold FALSE): pathopt needs a tool the "
                         f"robot holds", path=path, line=tool.line, field=tool.name)
    return tool


def read_rapid(path: Union[str, os.PathLike], robot: Optional[Robot] = None, *, proc: Optional[str] = None,
               external_axes: str = "error") -> Targets:
    """Read the joint targets of a RAPID module file (``.mod``, ``.modx``, ``.prg``, ``.sys``;
    DEGREES in the file) and return :class:`pathopt.Targets` (RADIANS in ``.q``, joint names
    q1..q6, the line of each target's numbers in ``.lines``). See the module docstring for what is
    read; :func:`parse_rapid` gives the names and MoveAbsJ lines as well."""
    return parse_rapid(_read_text(path), os.fspath(path), robot, proc=proc, external_axes=external_axes).targets


def _read_text(path: Union[str, os.PathLike]) -> str:
    # RobotWare writes ISO-8859-1 modules: Latin-1 is read when the file is not UTF-8.
    text = read_text(path, "program", latin1_fallback=True)
    return text.replace("\r\n", "\n").replace("\r", "\n")
