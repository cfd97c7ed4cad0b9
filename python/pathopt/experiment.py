"""Experiment files: one YAML file naming a robot, target sets, methods and seeds.

An experiment file (see ``examples/paper_case_study.yaml``)::

    robot: irb140-paper                # preset name or robot YAML file (relative: to this file)
    targets: sets.csv                  # one CSV, or a list of CSVs (relative: to this file)
    baselines: [linear, cubic, quintic]  # default; any of linear, cubic, quintic, clamped
    methods:                           # one entry per method, its label unique
      - {name: anneal, method: anneal, nodes: 20, density: 320, iterations: 100}
      - {name: lbfgs, method: "nlopt:LD_LBFGS", maxtime: 3}
    seeds: [1, 2, 3]                   # default [1]
    output: ../results/study           # result folder (relative: to this file)
    scene: cell.yaml                   # optional: a cell file (relative: to this file), as --scene
    scheduler: tcp://10.0.0.5:8786     # optional: run the tasks on this Dask cluster

A method entry takes ``name`` (its label: letters, digits, ``._-``), ``method`` (``anneal`` or
``nlopt:ALGORITHM``) and any option of :data:`pathopt.optimize.DEFAULTS` except ``method`` and
``seed`` (the seed comes from ``seeds``), in the units of ``pathopt optimize`` (degrees where the
name says ``_deg``). Numbers may be written ``1e-6`` (plain YAML 1.1 would read that as text).

A targets CSV holds degrees. Either one set (header ``q1..qn``; the set id is the file's stem) or
many: a first column ``set`` (header ``set,q1..qn``), each set's rows together, the set id being
the cell. Every (set, method, seed) is one task of ``pathopt run`` (:mod:`pathopt.runner`).

Every problem is a :class:`pathopt.InputError` naming the file, the line and the key path:
``study.yaml:7: methods[1].nodes: Input should be a valid integer (got 'many')``.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Dict, List, Literal, Optional, Tuple, Type, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt, StrictStr, create_model, \
    field_validator

from pathopt._core import Error, Robot, interpolation_names, nlopt_algorithm_names, parse_path_shape
from pathopt._io import InputError, file_problem, format_loc, read_text
from pathopt.optimize import (BASELINES, DEFAULTS, MAXIMUM, MINIMUM, check_options, check_problem, parse_time_budget,
                              python_key)
from pathopt.robot_file import describe_validation_error, load_yaml_mapping, node_line, validate_located
from pathopt.targets import Targets, check_limits, parse_targets
from pathopt.usecases import RobotChoice, load_robot, read_targets_for

__all__ = ["Experiment", "ExperimentFile", "MethodSpec", "TargetSet", "Task", "load_experiment",
           "parse_experiment_yaml", "read_target_sets"]

#: Set ids and method labels become folder names: letters, digits, ``.``, ``_``, ``-``.
_LABEL_PATTERN = r"^[A-Za-z0-9_][A-Za-z0-9._-]*$"
_LABEL = re.compile(_LABEL_PATTERN[:-1] + r"\Z")

Label = Annotated[StrictStr, Field(pattern=_LABEL_PATTERN)]


def _option_type(name: str, default: Any) -> Any:
    # the bounds of pathopt optimize (MINIMUM, MAXIMUM), so that a bad value fails when the file is read
    if name == "time_budget":  # movej, none, "110%" or a number of seconds
        return Optional[Union[StrictStr, StrictInt, float]]
    if name in ("vel_scale", "acc_scale"):
        return Optional[Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]]
    if isinstance(default, bool):
        return Optional[StrictBool]
    if isinstance(default, int):  # within a C++ int unless MAXIMUM says otherwise (a bigger one is a TypeError there)
        return Optional[Annotated[StrictInt, Field(ge=MINIMUM.get(name, -2 ** 31), le=MAXIMUM.get(name, 2 ** 31 - 1))]]
    if isinstance(default, float):
        return Optional[Annotated[float, Field(ge=MINIMUM.get(name), allow_inf_nan=False)]]
    return Optional[StrictStr]


class _MethodBase(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    name: Label
    method: StrictStr

    @field_validator("method")
    @classmethod
    def _known_method(cls, method: str) -> str:
        if method == "anneal":
            return method
        if method.startswith("nlopt:"):
            algorithms = list(nlopt_algorithm_names())
            if method[len("nlopt:"):] in algorithms:
                return method
            raise ValueError(f"unknown NLopt algorithm '{method[len('nlopt:'):]}' (known: {', '.join(algorithms)})")
        raise ValueError(f"unknown method '{method}' (anneal or nlopt:ALGORITHM, e.g. nlopt:LD_LBFGS)")

    @field_validator("shape", check_fields=False)
    @classmethod
    def _known_shape(cls, shape: Optional[str]) -> Optional[str]:
        if shape is not None:
            try:
                parse_path_shape(shape)
            except Error as e:
                raise ValueError(str(e)) from None
        return shape

    @field_validator("time_budget", check_fields=False)
    @classmethod
    def _known_budget(cls, budget: Any) -> Any:
        if budget is not None:
            try:
                parse_time_budget(budget)
            except InputError as e:
                raise ValueError(e.reason) from None
        return budget

    def options(self) -> Dict[str, Any]:
        """The options given for this method (keys of DEFAULTS), ``method`` included."""
        out = {k: v for k, v in self.model_dump().items() if k != "name" and v is not None}
        return out


#: One method of an experiment: ``name``, ``method`` and any option of DEFAULTS but ``seed``.
MethodSpec: Type[_MethodBase] = create_model(
    "MethodSpec", __base__=_MethodBase,
    **{k: (_option_type(k, v), None) for k, v in DEFAULTS.items() if k not in ("method", "seed")})

Baseline = Literal[tuple(interpolation_names())]  # type: ignore[valid-type]


class ExperimentFile(BaseModel):
    """The content of an experiment file (validated; see the module docstring for the format)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    robot: Annotated[StrictStr, Field(min_length=1)] = "irb140"
    targets: Annotated[List[Annotated[StrictStr, Field(min_length=1)]], Field(min_length=1)]
    baselines: List[Baseline] = list(BASELINES)
    methods: Annotated[List[MethodSpec], Field(min_length=1)]  # type: ignore[valid-type]
    seeds: Annotated[List[StrictInt], Field(min_length=1)] = [1]
    output: Optional[Annotated[StrictStr, Field(min_length=1)]] = None
    #: A cell file (pathopt.scene; relative: to the experiment file): every task keeps clear of it, as --scene.
    scene: Optional[Annotated[StrictStr, Field(min_length=1)]] = None
    #: A Dask scheduler's address (tcp://HOST:PORT) to run the tasks on; `pathopt run --scheduler` wins.
    scheduler: Optional[Annotated[StrictStr, Field(min_length=1)]] = None

    @field_validator("targets", mode="before")
    @classmethod
    def _one_file_is_a_list(cls, value: Any) -> Any:
        return [value] if isinstance(value, str) else value

    @field_validator("baselines", "seeds")
    @classmethod
    def _no_repeats(cls, values: List[Any]) -> List[Any]:
        repeated = sorted(str(v) for v, n in Counter(values).items() if n > 1)  # linear: 20,000 seeds are quick
        if repeated:
            raise ValueError(f"repeated: {', '.join(repeated)}")
        return values

    @field_validator("methods")
    @classmethod
    def _unique_labels(cls, methods: List[Any]) -> List[Any]:
        names = [m.name for m in methods]
        repeated = sorted(n for n, k in Counter(names).items() if k > 1)
        if repeated:
            raise ValueError(f"method name(s) used twice: {', '.join(repeated)} (each name labels a result folder)")
        return methods


# --------------------------------------------------------------------------------------------
# YAML: 1e-6 is a number here too

class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-6`` / ``5E3`` (no dot) as floats, as people write them."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def _reason(err: dict) -> str:
    loc = tuple(err["loc"])
    if err["type"] == "too_short" and len(loc) == 1:
        return "must not be empty"
    if err["type"] == "string_pattern_mismatch":
        return (f"{err.get('input')!r} is not a valid label (letters, digits, '.', '_', '-'; "
                f"it names a result folder)")
    return describe_validation_error(err)


def parse_experiment_yaml(text: str, path: str = "<experiment>") -> Tuple[ExperimentFile, yaml.Node]:
    """Parse and validate the YAML text of an experiment file; ``path`` names it in messages.

    Returns the validated file and its YAML node tree (for the lines of later errors). Raises
    :class:`pathopt.InputError` (``path:line: key: what``) for a YAML syntax error or the first
    validation error in file order (the message counts the others).
    """
    data, root = load_yaml_mapping(text, path, what="experiment file", loader=_Loader,
                                   expected="robot, targets, methods, ...")
    return validate_located(ExperimentFile, data, root, path, describe=_reason), root


# --------------------------------------------------------------------------------------------
# Target sets

@dataclass(frozen=True)
class TargetSet:
    """One target set of an experiment: its id (a folder name) and its targets (radians in ``.q``,
    the file and the original file line of every row)."""

    id: str
    targets: Targets


def _cells(line: str, path: Optional[str] = None, number: Optional[int] = None) -> List[str]:
    from pathopt._io import csv_cells
    return csv_cells(line, path, number)


def _join(cells: List[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(cells)
    return buf.getvalue()


def _split_sets(text: str, path: str, robot: Optional[Robot]) -> Optional[List[TargetSet]]:
    """The sets of a CSV whose first column is ``set``; None when the file has no set column."""
    lines = text.splitlines()
    header_at = None
    for i, raw in enumerate(lines):
        s = raw.strip()
        if s and not s.startswith("#"):
            header_at = i
            break
    if header_at is None:
        return None
    header = _cells(lines[header_at].strip(), path, header_at + 1)
    if not header or header[0] != "set":
        return None
    if len(header) < 2:
        raise InputError("the set column needs joint columns q1..qn after it", path=path, line=header_at + 1,
                         field="header")
    order: List[str] = []
    rows: Dict[str, List[Tuple[int, List[str]]]] = {}
    for i in range(header_at + 1, len(lines)):
        s = lines[i].strip()
        if not s or s.startswith("#"):
            continue
        cells = _cells(s, path, i + 1)
        if len(cells) != len(header):
            raise InputError(f"{len(cells)} fields, the header (line {header_at + 1}) has {len(header)} "
                             f"({', '.join(header)})", path=path, line=i + 1, field="row")
        sid = cells[0]
        if not sid:
            raise InputError("empty set id", path=path, line=i + 1, field="set")
        if not _LABEL.match(sid):
            raise InputError(f"set id {sid!r} is not a valid label (letters, digits, '.', '_', '-'; it names a "
                             f"result folder)", path=path, line=i + 1, field="set")
        if sid in rows and order[-1] != sid:
            first = rows[sid][0][0]
            raise InputError(f"set {sid!r} appears again after set {order[-1]!r} (its rows start on line {first}; "
                             f"keep each set's rows together)", path=path, line=i + 1, field="set")
        if sid not in rows:
            order.append(sid)
            rows[sid] = []
        rows[sid].append((i + 1, cells[1:]))
    if not order:
        raise InputError("a header and no targets", path=path, line=header_at + 1, field="targets")
    out = []
    for sid in order:
        # The set's own CSV with every row on its original line: parse_targets then names the
        # file's real lines.
        own = [""] * len(lines)
        own[header_at] = _join(header[1:])
        for number, cells in rows[sid]:
            own[number - 1] = _join(cells)
        try:
            targets = parse_targets("\n".join(own), path, robot)
        except InputError as e:
            field = e.field if e.field in (None, "header") else f"set {sid}, {e.field}"
            raise InputError(e.reason, path=e.path, line=e.line, field=field) from None
        out.append(TargetSet(sid, targets))
    return out


def _program_identity(program) -> Dict[str, Any]:
    """What a task's result depends on in its program beyond the targets: the tool and the kept segments."""
    from pathopt.programs import tool_record
    return {"tool": tool_record(program.tool), "tool_xyz": list(program.tool.xyz_m) if program.tool else None,
            "fixed": [k for k, m in enumerate(program.moves[:-1]) if not m.optimisable],
            "kinds": [m.kind for m in program.moves]}


def read_target_sets(path: Union[str, os.PathLike], robot: Optional[Robot] = None) -> List[TargetSet]:
    """The target sets of one CSV file (DEGREES in the file, radians in ``.targets.q``).

    With a first column ``set`` (header ``set,q1..qn``) the file holds many sets, each set's rows
    together, in file order; otherwise it is one set whose id is the file's stem. Errors are
    :class:`pathopt.InputError` naming the file, its line and the field, as
    :func:`pathopt.read_targets` does.
    """
    name = os.fspath(path)
    from pathopt.programs import maker_of
    if maker_of(name) is not None or name.lower().endswith(".json"):
        # A robot program (RAPID, KRL, FANUC TP, URScript) or JSON targets: one set, named by the file.
        sid = Path(name).stem
        if not _LABEL.match(sid):
            raise InputError(f"the file name gives the set id {sid!r}, not a valid label (letters, digits, '.', "
                             f"'_', '-')", path=name)
        return [TargetSet(sid, read_targets_for(robot, name)[1])]
    text = read_text(name, "targets")
    sets = _split_sets(text, name, robot)
    if sets is not None:
        return sets
    sid = Path(name).stem
    if not _LABEL.match(sid):
        raise InputError(f"the file name gives the set id {sid!r}, not a valid label (letters, digits, '.', '_', "
                         f"'-')", path=name)
    return [TargetSet(sid, parse_targets(text, name, robot))]


# --------------------------------------------------------------------------------------------
# The experiment

@dataclass(frozen=True)
class Task:
    """One (set, method, seed) of an experiment: what a worker needs to run it (picklable).

    ``targets_rad``: the set's targets in RADIANS (N x n nested tuples, as read from the file);
    ``options``: keyword options of :func:`pathopt.optimize.optimize_path` (seed included);
    ``folder``: the result folder relative to ``OUT/results``; ``fingerprint``: a hash of
    everything the result depends on (robot, targets, options, baselines), stored in
    summary.json so that ``--resume`` can tell a finished task from a stale one."""

    set_id: str
    label: str
    seed: int
    robot_spec: str
    targets_rad: Tuple[Tuple[float, ...], ...]
    options: Tuple[Tuple[str, Any], ...]
    baselines: Tuple[str, ...]
    folder: str
    fingerprint: str
    #: Where the targets came from (:func:`pathopt.programs.provenance`: path, SHA-256, format), or None
    source: Optional[Tuple[Tuple[str, Any], ...]] = None
    #: The robot program the targets are (:class:`pathopt.programs.Program`: its tool, the segments that keep
    #: its own motion, its Cartesian moves), or None: the same optimisation as ``pathopt optimize`` of it
    program: Any = field(default=None, compare=False, repr=False)
    #: The cell file every task keeps clear of (absolute path; pathopt.scene), or None
    scene: Optional[str] = None

    @property
    def key(self) -> str:
        """``<set>/<folder name>``: the task's name in messages."""
        return self.folder

    def extra(self) -> Dict[str, Any]:
        """What summary.json gets besides the run's own figures."""
        out = {"set": self.set_id, "label": self.folder.split("/", 1)[1], "method_label": self.label,
               "seed": self.seed, "robot_spec": self.robot_spec, "task": self.folder,
               "task_fingerprint": self.fingerprint}
        if self.source is not None:
            out["source"] = dict(self.source)
        return out


@dataclass(frozen=True)
class Experiment:
    """A loaded experiment: the validated file, its robot, its target sets and its tasks."""

    path: str
    spec: ExperimentFile
    robot: Robot
    robot_spec: str
    sets: Tuple[TargetSet, ...]
    tasks: Tuple[Task, ...]
    output: Optional[Path]


def _resolve(base: Path, name: str) -> Path:
    p = Path(os.path.expanduser(name))
    return p if p.is_absolute() else base / p


def _robot_identity(spec: str) -> str:
    """What the robot's results depend on: the preset name, or the robot file's content."""
    if spec in Robot.preset_names():
        return "preset:" + spec
    with open(spec, "rb") as f:
        return "file:" + hashlib.sha256(f.read()).hexdigest()


def load_experiment(path: Union[str, os.PathLike]) -> Experiment:
    """Read and check an experiment file: the schema, the robot, every targets file (inside the
    joint limits) and the task list. Raises :class:`pathopt.InputError` naming the file, line and
    key (an error inside a targets or robot file names that file's line instead)."""
    name = os.fspath(path)
    text = read_text(name, "experiment file")
    spec, root = parse_experiment_yaml(text, name)
    base = Path(name).resolve().parent

    def where(*loc: Any) -> Dict[str, Any]:
        return dict(path=name, line=node_line(root, loc, key_line=False), field=format_loc(loc))

    if spec.robot in Robot.preset_names():
        robot_spec = spec.robot
    else:
        robot_spec = str(_resolve(base, spec.robot))
        why = file_problem(robot_spec)
        if why is not None:
            raise InputError(f"unknown robot '{spec.robot}' (presets: {', '.join(Robot.preset_names())}; or a "
                             f"robot YAML file: {robot_spec} {why})", **where("robot"))
    try:
        robot = load_robot(RobotChoice(robot_spec))
    except InputError:
        raise
    except Error as e:
        raise InputError(str(e), **where("robot")) from None

    sets: List[TargetSet] = []
    for i, t in enumerate(spec.targets):
        file = _resolve(base, t)
        why = file_problem(file)
        if why is not None:
            raise InputError(f"targets file {str(file)!r} {why}", **where("targets", i))
        for s in read_target_sets(file, robot):
            clash = next((o for o in sets if o.id == s.id), None)
            if clash is not None:
                raise InputError(f"set id {s.id!r} of {s.targets.path} is also a set of {clash.targets.path} "
                                 f"(set ids name result folders)", **where("targets", i))
            check_limits(robot, s.targets)
            if "quintic" in spec.baselines and len(s.targets) < 3:
                raise InputError(f"set {s.id!r} has {len(s.targets)} targets; the quintic baseline needs at least "
                                 f"three (leave quintic out of 'baselines')", path=s.targets.path,
                                 line=s.targets.lines[-1], field="targets")
            sets.append(s)

    # Every method's options on every set, as optimize_path will check them (ranges, the time budget
    # against MoveJ's time, the problem's size), and the seeds: refused before anything runs.
    for k, seed in enumerate(spec.seeds):
        try:
            check_options({"seed": seed})
        except InputError as e:
            raise InputError(e.reason, **where("seeds", k)) from None
    for k, m in enumerate(spec.methods):
        options = {key: v for key, v in m.options().items() if key != "method"}
        for s in sets:
            try:
                check_problem(robot, s.targets.q, **options)
            except Error as e:
                key = getattr(e, "field", None) or python_key((getattr(e, "option", None) or "").split(",")[0])
                loc = ("methods", k, key) if key in options else ("methods", k)
                reason = getattr(e, "reason", None) or str(e)
                raise InputError(f"set {s.id!r}: {reason}", **where(*loc)) from None

    scene = None
    scene_id = None
    if spec.scene is not None:  # read and checked now (its own FILE:LINE on error), with the arm's body
        scene = str(_resolve(base, spec.scene))
        why = file_problem(scene)
        if why is not None:
            raise InputError(f"cell file {spec.scene!r} {why}", **where("scene"))
        from pathopt.cell import build_cell
        from pathopt.robot_file import robot_collision, robot_tool_shape
        build_cell(robot, scene, robot_spec=robot_spec, tool_shape=robot_tool_shape(robot_spec),
                   collision=robot_collision(robot_spec, robot))
        scene_id = hashlib.sha256(Path(scene).read_bytes()).hexdigest()

    robot_id = _robot_identity(robot_spec)
    suffix = len(spec.seeds) > 1
    tasks = []
    from pathopt.programs import provenance
    sources = {}
    for s in sets:
        path = s.targets.path
        if path and os.path.isfile(path) and path not in sources:
            sources[path] = tuple(provenance(path)["source"].items())
    for s in sets:
        q = tuple(tuple(float(v) for v in row) for row in s.targets.q)
        for m in spec.methods:
            for seed in spec.seeds:
                options = {**m.options(), "seed": seed}
                folder = f"{s.id}/{m.name}" + (f"-seed{seed}" if suffix else "")
                program = getattr(s.targets, "program", None)
                blob = json.dumps({"robot": robot_id, "targets_rad": q, "options": {**DEFAULTS, **options},
                                   "baselines": list(spec.baselines),
                                   **({"scene": scene_id} if scene_id is not None else {}),
                                   **({"program": _program_identity(program)} if program is not None else {})},
                                  sort_keys=True)
                tasks.append(Task(set_id=s.id, label=m.name, seed=seed, robot_spec=robot_spec, targets_rad=q,
                                  options=tuple(sorted(options.items())), baselines=tuple(spec.baselines),
                                  folder=folder, fingerprint=hashlib.sha256(blob.encode()).hexdigest(),
                                  source=sources.get(s.targets.path), program=program, scene=scene))
    output = None if spec.output is None else _resolve(base, spec.output)
    return Experiment(path=name, spec=spec, robot=robot, robot_spec=robot_spec, sets=tuple(sets),
                      tasks=tuple(tasks), output=output)
