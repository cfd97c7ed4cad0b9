"""Robot programs out: a result folder of ``pathopt optimize`` as RAPID, CSV or JSON.

A result folder holds ``stations.csv`` (segment, station, kind, q1..qn [deg]), ``samples.csv``
(segment, u, q1..qn [deg]) and ``summary.json``; :func:`read_result` checks all three.

- RAPID (:func:`rapid_module`): a module with one ``CONST jointtarget pN`` per station (6
  decimals of a degree, external axes 9E+09) and a PROC moving through them with
  ``MoveAbsJ pN\\NoEOffs, speed, zone, tool;`` — ``fine`` at the original targets (the stations of
  kind ``target``), the zone at the nodes. Lines stay under 80 characters. Read back with
  :func:`pathopt.read_program` it gives the original targets to 5e-7 deg.
- CSV: the sampled joint path (segment, u, q1..qn [deg]; u is the path parameter, target s at u = s).
- JSON: ``joints``, ``unit`` ("deg") and ``targets`` (so :func:`pathopt.read_program` reads it back
  as the original targets), the stations, the path shape, the spline description (natural
  cubic pieces on uniform knots: which stations each piece passes through and at which u) and the
  metrics of ``summary.json``.

Every problem with the folder is a :class:`pathopt.InputError` naming the file (and line).
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from pathopt._io import InputError, atomic_write

__all__ = ["FORMATS", "Result", "export", "read_result", "rapid_module", "samples_csv", "path_json",
           "check_rapid_name"]

#: Formats of :func:`export` and their default file names inside the result folder.
FORMATS = {"rapid": "{module}.mod", "csv": "path_samples.csv", "json": "path.json"}

#: Metrics copied from summary.json into the JSON export (those present).
_METRICS = ("robot", "method", "status", "message", "nodes", "density", "length_m", "J", "R", "creg_R",
            "segments", "linear", "cubic", "quintic", "straight_line_bound_m", "max_limit_violation_deg",
            "within_limits", "evaluations", "seconds", "initial", "time_budget", "cycle_time_s",
            "segment_cycle_times_s", "movej_time_s", "length_vs_movej", "cycle_time_vs_movej",
            "max_velocity_deg_s", "max_acceleration_deg_s2", "acceleration_assumed", "timing")

_RESERVED = {w.lower() for w in (
    "ALIAS AND BACKWARD CASE CONNECT CONST DEFAULT DIV DO ELSE ELSEIF ENDFOR ENDFUNC ENDIF ENDMODULE "
    "ENDPROC ENDRECORD ENDTEST ENDTRAP ENDWHILE ERROR EXIT FALSE FOR FROM FUNC GOTO IF INOUT LOCAL MOD "
    "MODULE NOSTEPIN NOT NOVIEW OR PERS PROC RAISE READONLY RECORD RETRY RETURN STEP SYSMODULE TEST THEN "
    "TO TRAP TRUE TRYNEXT UNDO VAR VIEWONLY WHILE WITH XOR").split()}
_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}\Z")
_STATION_NAME = re.compile(r"p\d+\Z", re.IGNORECASE)


@dataclass(frozen=True)
class Result:
    """A result folder read back. Angles in DEGREES, as in its files.

    ``stations``: M x n; ``kinds``: "target" or "node" per station; ``station_segments``: the
    segment column of stations.csv; ``samples``: K x n with ``sample_segments`` and ``u``;
    ``summary``: summary.json; ``names``: the joint names; ``path``: the folder.
    """
    path: str
    names: Tuple[str, ...]
    stations: np.ndarray
    kinds: Tuple[str, ...]
    station_segments: Tuple[int, ...]
    samples: np.ndarray
    sample_segments: Tuple[int, ...]
    u: np.ndarray
    summary: Dict[str, Any]

    @property
    def targets(self) -> np.ndarray:
        """The stations of kind ``target`` (the original targets) [deg]."""
        return self.stations[[k == "target" for k in self.kinds]]


def _read_table(path: Path, lead: Tuple[str, ...]) -> Tuple[Tuple[str, ...], List[Tuple[int, List[str]]]]:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"missing: {path.parent} is not a complete pathopt result folder "
                         f"(stations.csv, samples.csv, summary.json)", path=str(path)) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read: {getattr(e, 'strerror', None) or e}", path=str(path)) from None
    rows = [(n, r) for n, r in enumerate(csv.reader(io.StringIO(text)), start=1) if r]
    if not rows:
        raise InputError("empty file (an interrupted or incomplete result folder)", path=str(path))
    header = tuple(c.strip() for c in rows[0][1])
    if header[:len(lead)] != lead or len(header) <= len(lead):
        raise InputError(f"header {','.join(header)}, expected {','.join(lead)},q1,...", path=str(path), line=1,
                         field="header")
    body = rows[1:]
    for n, r in body:
        if len(r) != len(header):
            raise InputError(f"{len(r)} fields, the header has {len(header)}", path=str(path), line=n, field="row")
    return header, body


def _number(cell: str, path: Path, line: int, field: str) -> float:
    try:
        v = float(cell)
    except ValueError:
        raise InputError(f"not a number: '{cell}'", path=str(path), line=line, field=field) from None
    if not math.isfinite(v):
        raise InputError(f"not a finite number: '{cell}'", path=str(path), line=line, field=field)
    return v


def _integer(cell: str, path: Path, line: int, field: str) -> int:
    try:
        return int(cell)
    except ValueError:
        raise InputError(f"not an integer: '{cell}'", path=str(path), line=line, field=field) from None


def read_result(result_dir: Union[str, os.PathLike]) -> Result:
    """Read and check a result folder written by :func:`pathopt.optimize.write_results`.

    Raises :class:`pathopt.InputError` for a missing folder or file, an empty or malformed file,
    fewer than two target stations, or files that disagree on the joints."""
    folder = Path(result_dir)
    if not folder.is_dir():
        raise InputError("not a result folder (no such directory)" if not folder.exists()
                         else "not a result folder (not a directory)", path=str(folder))
    st_path, sm_path, su_path = folder / "stations.csv", folder / "samples.csv", folder / "summary.json"
    header, body = _read_table(st_path, ("segment", "station", "kind"))
    names = header[3:]
    stations, kinds, segs = [], [], []
    for n, r in body:
        segs.append(_integer(r[0], st_path, n, "segment"))
        index = _integer(r[1], st_path, n, "station")
        if index != len(stations):
            raise InputError(f"station {index}, expected {len(stations)} (stations are numbered 0, 1, ... in order)",
                             path=str(st_path), line=n, field="station")
        kind = r[2].strip()
        if kind not in ("target", "node"):
            raise InputError(f"kind '{kind}', expected 'target' or 'node'", path=str(st_path), line=n, field="kind")
        kinds.append(kind)
        stations.append([_number(c, st_path, n, name) for c, name in zip(r[3:], names)])
    if kinds.count("target") < 2 or kinds[0] != "target" or kinds[-1] != "target":
        raise InputError(f"{kinds.count('target')} target stations; a path starts and ends at a target and has "
                         f"at least two", path=str(st_path), line=body[-1][0] if body else 1)
    sm_header, sm_body = _read_table(sm_path, ("segment", "u"))
    if sm_header[2:] != names:
        raise InputError(f"joints {','.join(sm_header[2:])}, stations.csv has {','.join(names)}",
                         path=str(sm_path), line=1, field="header")
    if len(sm_body) < 2:
        raise InputError(f"{len(sm_body)} samples (an incomplete result folder)", path=str(sm_path))
    samples, sample_segs, u = [], [], []
    for n, r in sm_body:
        sample_segs.append(_integer(r[0], sm_path, n, "segment"))
        u.append(_number(r[1], sm_path, n, "u"))
        samples.append([_number(c, sm_path, n, name) for c, name in zip(r[2:], names)])
    try:
        summary = json.loads(su_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"missing: {folder} is not a complete pathopt result folder "
                         f"(stations.csv, samples.csv, summary.json)", path=str(su_path)) from None
    except json.JSONDecodeError as e:
        raise InputError(f"invalid JSON: {e.msg}", path=str(su_path), line=e.lineno) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read: {getattr(e, 'strerror', None) or e}", path=str(su_path)) from None
    if not isinstance(summary, dict):
        raise InputError("expected a JSON object", path=str(su_path))
    st = np.array(stations, dtype=float)
    sm = np.array(samples, dtype=float)
    return Result(str(folder), names, st, tuple(kinds), tuple(segs), sm, tuple(sample_segs),
                  np.array(u, dtype=float), summary)


def check_rapid_name(name: str, what: str) -> str:
    """``name`` if it is a valid RAPID identifier (a letter, then letters, digits and '_', at most
    32 characters, not a reserved word), else :class:`pathopt.InputError` naming ``what``."""
    if not isinstance(name, str) or not _IDENT.match(name):
        raise InputError(f"'{name}' is not a RAPID identifier (a letter, then letters, digits or '_', "
                         f"at most 32 characters)", field=what)
    if name.lower() in _RESERVED:
        raise InputError(f"'{name}' is a RAPID reserved word", field=what)
    return name


def _deg(v: float) -> str:
    s = f"{v:.6f}"
    return "0.000000" if s == "-0.000000" else s


def rapid_module(result: Result, *, speed: str = "v1000", zone: str = "z10", tool: str = "tool0",
                 module: str = "PathoptPath", proc: str = "main") -> str:
    """The RAPID module text of ``result`` (see the module docstring)."""
    check_rapid_name(module, "--module")
    check_rapid_name(proc, "--proc")
    for value, what in ((speed, "--speed"), (zone, "--zone"), (tool, "--tool")):
        check_rapid_name(value, what)
    for value, what in ((module, "--module"), (proc, "--proc")):
        if _STATION_NAME.match(value):
            raise InputError(f"'{value}' clashes with the station names p1, p2, ...", field=what)
    if len(result.names) != 6:
        raise InputError(f"a RAPID jointtarget holds six robot axes, the result has {len(result.names)} joints",
                         path=result.path)
    s = result.summary
    n_targets = result.kinds.count("target")
    n_nodes = len(result.kinds) - n_targets
    lines = [f"MODULE {module}"]
    comments = [
        f"Written by pathopt export from {Path(result.path).name or result.path}",
        f"robot {s.get('robot', '?')}, method {s.get('method', '?')}, shape {s.get('shape', '?')}",
        f"{len(result.kinds)} stations: {n_targets} targets (fine), {n_nodes} nodes ({zone})",
    ]
    if isinstance(s.get("length_m"), (int, float)):
        extra = (f", cubic spline {s['cubic']:.6f} m" if isinstance(s.get("cubic"), (int, float)) else "")
        comments.append(f"TCP path length {s['length_m']:.6f} m{extra}")
    if isinstance(s.get("cycle_time_s"), (int, float)) and isinstance(s.get("movej_time_s"), (int, float)):
        comments.append(f"cycle time {s['cycle_time_s']:.3f} s (MoveJ {s['movej_time_s']:.3f} s): time-optimal")
        comments.append("at the axis limits" + (", accelerations assumed 5 x speed/s" if s.get("acceleration_assumed")
                                                else "") + ";")
        comments.append("the controller's own motion planner will differ")
    comments.append("Joint angles in degrees; external axes unused (9E+09)")
    lines += ["  ! " + c for c in comments]
    lines.append("")
    ext = ",".join(["9E+09"] * 6)
    for i, row in enumerate(result.stations):
        kind = result.kinds[i]
        lines.append(f"  CONST jointtarget p{i + 1} := [  ! station {i}, {kind}, segment {result.station_segments[i]}")
        lines.append("    [" + ",".join(_deg(v) for v in row) + "],")
        lines.append(f"    [{ext}]];")
    lines.append("")
    lines.append(f"  PROC {proc}()")
    for i, kind in enumerate(result.kinds):
        z = "fine" if kind == "target" else zone
        lines.append(f"    MoveAbsJ p{i + 1}\\NoEOffs, {speed}, {z}, {tool};")
    lines.append("  ENDPROC")
    lines.append("ENDMODULE")
    return "\n".join(lines) + "\n"


def samples_csv(result: Result) -> str:
    """The sampled joint path as CSV: segment, u, q1..qn [deg]."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["segment", "u", *result.names])
    for seg, uu, row in zip(result.sample_segments, result.u, result.samples):
        w.writerow([seg, repr(float(uu)), *[repr(float(v)) for v in row]])
    return buf.getvalue()


def path_json(result: Result) -> str:
    """The JSON description of the path (see the module docstring)."""
    s = result.summary
    shape = s.get("shape", "per_segment")
    target_idx = [i for i, k in enumerate(result.kinds) if k == "target"]
    n_seg = len(target_idx) - 1
    # Station i sits at u = segment + k / (z + 1) (samples.csv's parameter): uniform in the station
    # index between consecutive targets.
    knots = np.empty(len(result.kinds))
    for s_i in range(n_seg):
        a, b = target_idx[s_i], target_idx[s_i + 1]
        knots[a:b + 1] = s_i + np.arange(b - a + 1) / (b - a)
    if shape == "global":
        pieces = [{"segments": list(range(n_seg)), "stations": list(range(len(result.kinds))),
                   "knots": [float(v) for v in knots]}]
    else:
        pieces = [{"segments": [s_i], "stations": list(range(target_idx[s_i], target_idx[s_i + 1] + 1)),
                   "knots": [float(v) for v in knots[target_idx[s_i]:target_idx[s_i + 1] + 1]]}
                  for s_i in range(n_seg)]
    doc = {
        "format": "pathopt-path",
        "version": 1,
        "source": result.path,
        "joints": list(result.names),
        "unit": "deg",
        "targets": [[float(v) for v in row] for row in result.targets],
        "shape": shape,
        "stations": [{"station": i, "segment": result.station_segments[i], "kind": k,
                      "q": [float(v) for v in row]}
                     for i, (k, row) in enumerate(zip(result.kinds, result.stations))],
        "spline": {
            "type": "natural_cubic",
            "boundary": "q'' = 0 at both ends of every piece",
            "parameter": "u: target s at u = s, the stations between on uniform knots (as samples.csv)",
            "pieces": pieces,
        },
        "metrics": {k: s[k] for k in _METRICS if k in s},
    }
    return json.dumps(doc, indent=2) + "\n"


def export(result_dir: Union[str, os.PathLike], format: str = "rapid", out: Optional[Union[str, os.PathLike]] = None,
           **options: Any) -> Path:
    """Export the result folder ``result_dir`` as ``format`` ("rapid", "csv" or "json") to ``out``
    (default: inside the folder, :data:`FORMATS`), written atomically. ``options`` (RAPID only):
    ``speed``, ``zone``, ``tool``, ``module``, ``proc`` of :func:`rapid_module`. Returns the file."""
    if format not in FORMATS:
        raise InputError(f"unknown format '{format}', expected one of {', '.join(FORMATS)}", field="--format")
    if format != "rapid" and options:
        raise InputError(f"{', '.join(sorted(options))}: RAPID options, not for --format {format}")
    if format == "rapid":
        # Check the names before touching the folder, so a typo fails first.
        for key in ("module", "proc", "speed", "zone", "tool"):
            if key in options:
                check_rapid_name(options[key], "--" + key)
    result = read_result(result_dir)
    if format == "rapid":
        text = rapid_module(result, **options)
    elif format == "csv":
        text = samples_csv(result)
    else:
        text = path_json(result)
    target = Path(out) if out is not None else Path(result_dir) / FORMATS[format].format(
        module=options.get("module", "PathoptPath"))
    try:
        return atomic_write(target, text)
    except OSError as e:
        raise InputError(f"cannot write: {e.strerror or e}", path=str(target)) from None


# --------------------------------------------------------------------------------------------
# pathopt export (registered by pathopt.cli)

def add_command(sub) -> None:
    """Register ``pathopt export`` on the argparse subparsers ``sub``."""
    e = sub.add_parser("export", help="a result folder as a RAPID module, CSV samples or JSON",
                       description="Write the optimised path of a result folder (pathopt optimize --out) as "
                                   "an ABB RAPID module (one jointtarget per station, MoveAbsJ through them, "
                                   "fine at the targets, the zone at the nodes), the sampled joint path as "
                                   "CSV, or a JSON description (stations, spline, metrics). Degrees.")
    e.add_argument("result", metavar="RESULT_DIR", help="folder with stations.csv, samples.csv, summary.json")
    e.add_argument("--format", default="rapid", choices=list(FORMATS), help="rapid (default), csv or json")
    e.add_argument("--out", default=None,
                   help="output file (default: RESULT_DIR/PathoptPath.mod, path_samples.csv or path.json)")
    e.add_argument("--speed", default=None, help="RAPID speeddata (default v1000)")
    e.add_argument("--zone", default=None, help="RAPID zonedata at the nodes (default z10; targets are fine)")
    e.add_argument("--tool", default=None, help="RAPID tooldata (default tool0)")
    e.add_argument("--module", default=None, help="RAPID module name (default PathoptPath)")
    e.add_argument("--proc", default=None, help="RAPID PROC name (default main)")
    e.set_defaults(func=_cmd_export)


def _cmd_export(args) -> int:
    options = {k: getattr(args, k) for k in ("speed", "zone", "tool", "module", "proc")
               if getattr(args, k) is not None}
    target = export(args.result, args.format, args.out, **options)
    print(f"wrote {target} ({args.format})")
    return 0
