"""Robots from presets or YAML files.

A robot file is YAML (see ``pathopt/data/irb140.yaml``, the shipped example)::

    name: irb140
    description: optional free text
    convention: modified            # standard | modified (Craig 1989) DH
    units: {length: mm, angle: deg} # mm | m, deg | rad: every number in the file
    joints:                         # joints[0] is joint 1 (q1)
      - {a: 0, alpha: 0, d: 352, theta: 0, lower: -180, upper: 180, max_velocity: 200}
      - ...

Per joint ``a``, ``alpha``, ``d``, ``theta`` (the DH row: lengths and angles), ``lower`` <
``upper`` (joint limits, angles), optionally ``max_velocity`` (axis speed, angle per second;
for every joint or for none) and optionally ``max_acceleration`` (axis acceleration, angle per
second squared, e.g. deg/s^2; for every joint or for none, and only beside ``max_velocity``).
Speeds without accelerations give assumed accelerations of 5 x speed per second
(``pathopt._core.ASSUMED_ACCELERATION_PER_SPEED``; ``Robot.acceleration_assumed`` is then
true). No other keys are allowed. The file's units are converted once to the radians and
metres of :class:`pathopt.Robot`.

Errors are :class:`pathopt.InputError` naming the file, the line and the key:
``irb.yaml:12: joints[2].alpha: Input should be a finite number (got .nan)``.
"""
from __future__ import annotations

import math
import os
from typing import Annotated, Any, Callable, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from pathopt._core import DhJoint, Error, Robot, parse_dh_convention
from pathopt._io import InputError, read_text

__all__ = ["JointSpec", "RobotFile", "Units", "load_robot", "parse_robot_yaml", "robot"]

#: A finite number (int or float; strings, booleans, NaN and infinity are rejected).
Finite = Annotated[float, Field(allow_inf_nan=False, strict=True)]


class Units(BaseModel):
    """Units of every number in a robot file."""

    model_config = ConfigDict(extra="forbid", strict=True)

    length: Literal["mm", "m"]
    angle: Literal["deg", "rad"]


class JointSpec(BaseModel):
    """One revolute joint of a robot file, in the file's units (lengths; angles; angle/s; angle/s^2)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    a: Finite
    alpha: Finite
    d: Finite
    theta: Finite
    lower: Finite
    upper: Finite
    max_velocity: Optional[Annotated[Finite, Field(gt=0)]] = None
    max_acceleration: Optional[Annotated[Finite, Field(gt=0)]] = None

    @field_validator("upper")
    @classmethod
    def _upper_above_lower(cls, upper: float, info) -> float:
        lower = info.data.get("lower")
        if lower is not None and not upper > lower:
            raise ValueError(f"must be greater than lower ({lower:g}); got upper = {upper:g}")
        return upper

    @field_validator("max_acceleration")
    @classmethod
    def _acceleration_beside_speed(cls, acceleration: Optional[float], info) -> Optional[float]:
        # max_velocity is absent from info.data when it failed its own check: that error suffices.
        if acceleration is not None and "max_velocity" in info.data and info.data["max_velocity"] is None:
            raise ValueError("given without max_velocity (an axis acceleration needs the axis speed too)")
        return acceleration


class RobotFile(BaseModel):
    """The content of a robot file (validated; see the module docstring for the format)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    name: Annotated[str, Field(min_length=1)]
    description: Optional[str] = None
    convention: Literal["standard", "modified"]
    units: Units
    joints: Annotated[List[JointSpec], Field(min_length=1)]

    @field_validator("joints")
    @classmethod
    def _physically_possible(cls, joints: List[JointSpec]) -> List[JointSpec]:
        if all(j.a == 0 and j.d == 0 for j in joints):
            raise ValueError("the DH table is singular: every link length a and offset d is zero, "
                             "so the TCP never leaves the base origin")
        given = [i for i, j in enumerate(joints) if j.max_velocity is not None]
        if given and len(given) != len(joints):
            missing = ", ".join(f"joints[{i}]" for i, j in enumerate(joints) if j.max_velocity is None)
            raise ValueError(f"max_velocity must be given for every joint or for none; missing in {missing}")
        given = [i for i, j in enumerate(joints) if j.max_acceleration is not None]
        if given and len(given) != len(joints):
            missing = ", ".join(f"joints[{i}]" for i, j in enumerate(joints) if j.max_acceleration is None)
            raise ValueError(f"max_acceleration must be given for every joint or for none; missing in {missing}")
        return joints

    def to_robot(self) -> Robot:
        """The :class:`pathopt.Robot` of this file, converted to radians and metres."""
        mm = self.units.length == "mm"
        to_rad = math.radians if self.units.angle == "deg" else float

        def m(x: float) -> float:
            return x / 1000.0 if mm else float(x)  # x / 1000 (not x * 1e-3) is correctly rounded

        rows = [DhJoint(a=m(j.a), alpha=to_rad(j.alpha), d=m(j.d), theta=to_rad(j.theta)) for j in self.joints]
        lower = np.array([to_rad(j.lower) for j in self.joints])
        upper = np.array([to_rad(j.upper) for j in self.joints])
        speed = np.array([to_rad(j.max_velocity) for j in self.joints if j.max_velocity is not None])
        accel = np.array([to_rad(j.max_acceleration) for j in self.joints if j.max_acceleration is not None])
        return Robot(self.name, parse_dh_convention(self.convention), rows, lower, upper, speed, accel)


# --------------------------------------------------------------------------------------------
# YAML with line numbers

def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1


def _check_duplicate_keys(node: yaml.Node, path: str, loc: Tuple[Any, ...] = ()) -> None:
    if isinstance(node, yaml.MappingNode):
        seen = {}
        for key, value in node.value:
            k = key.value if isinstance(key, yaml.ScalarNode) else None
            if k is not None and k in seen:
                raise InputError(f"duplicate key '{k}' (first on line {seen[k]})", path=path,
                                 line=_line(key), field=_format_loc(loc + (k,)))
            if k is not None:
                seen[k] = _line(key)
            _check_duplicate_keys(value, path, loc + ((k if k is not None else "?"),))
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _check_duplicate_keys(item, path, loc + (i,))


def _node_line(root: yaml.Node, loc: Sequence[Any], key_line: bool) -> int:
    """Line of the node at ``loc`` (a pydantic error location); the deepest existing node's line
    when ``loc`` leads nowhere (a missing key is reported on its mapping's line). With
    ``key_line`` the line of the key itself (for an unknown key)."""
    node = root
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode) and key.value == part:
                    if key_line and part == loc[-1]:
                        return _line(key)
                    node = value
                    break
            else:
                return _line(node)
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and 0 <= part < len(node.value):
            node = node.value[part]
        else:
            return _line(node)
    return _line(node)


def _format_loc(loc: Sequence[Any]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "robot"


def _describe(error: dict) -> str:
    kind = error["type"]
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "too_short" and tuple(error["loc"]) == ("joints",):
        return "no joints (the DH table needs at least one row)"
    msg = error["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
        return msg
    value = error.get("input")
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            pass
        else:
            return (f"{msg}, got the string {value!r} (YAML reads 1e3 as text: write 1.0e3, "
                    f"or remove the quotes)")
    if isinstance(value, (dict, list)):
        return msg
    return f"{msg} (got {value!r})"


def load_yaml_mapping(text: str, path: str, *, what: str, expected: str,
                      loader: type = yaml.SafeLoader) -> Tuple[dict, yaml.Node]:
    """``(data, root node)`` of a one-document YAML text that must be a mapping. Every YAML
    problem (unprintable characters, syntax, duplicate keys, empty file, not a mapping) is an
    :class:`InputError` naming ``path`` and, where YAML knows it, the line. ``what`` names the
    kind of file and ``expected`` its keys, for the messages."""
    try:
        # The reader rejects unprintable characters as soon as it is made: inside the try.
        yaml_loader = loader(text)
    except yaml.YAMLError as e:
        raise InputError(f"malformed YAML: {e}", path=path) from None
    try:
        try:
            root = yaml_loader.get_single_node()
            if root is None:
                raise InputError(f"the {what} is empty (expected {expected})", path=path, line=1)
            _check_duplicate_keys(root, path)
            data = yaml_loader.construct_document(root)
        except yaml.MarkedYAMLError as e:
            mark = e.problem_mark or e.context_mark
            problem = " ".join(str(x) for x in (e.context, e.problem) if x)
            raise InputError(f"malformed YAML: {problem}", path=path,
                             line=None if mark is None else mark.line + 1) from None
        except yaml.YAMLError as e:
            raise InputError(f"malformed YAML: {e}", path=path) from None
    finally:
        yaml_loader.dispose()
    if not isinstance(data, dict):
        raise InputError(f"expected a mapping of {expected}; got {type(data).__name__}",
                         path=path, line=_line(root))
    return data, root


def parse_robot_yaml(text: str, path: str = "<robot>") -> RobotFile:
    """Parse and validate the YAML text of a robot file; ``path`` names it in error messages.

    Raises :class:`pathopt.InputError` (``path:line: key: what``) for a YAML syntax error or the
    first validation error in file order (the message counts the others).
    """
    data, root = load_yaml_mapping(text, path, what="robot file", expected="name, convention, units, joints")
    return validate_located(RobotFile, data, root, path, root_field="robot")


def validate_located(model, data: dict, root: yaml.Node, path: str, *,
                     describe: Callable[[dict], str] = _describe, root_field: Optional[str] = None):
    """``model.model_validate(data)``; a validation failure becomes an :class:`InputError` for the
    first error in file order (``path:line: key.path: what``, counting the others). ``root`` is
    the YAML node tree of ``data``; ``root_field`` names an error of the whole document."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        errors = []
        for err in e.errors():
            loc = tuple(err["loc"])
            line = _node_line(root, loc, key_line=err["type"] == "extra_forbidden")
            errors.append((line, loc, err))
        errors.sort(key=lambda t: t[0])
        line, loc, err = errors[0]
        more = len(errors) - 1
        reason = describe(err) + (f" (and {more} more error{'s' if more > 1 else ''})" if more else "")
        raise InputError(reason, path=path, line=line, field=_format_loc(loc) if loc else root_field) from None


def load_robot(path: Union[str, os.PathLike]) -> Robot:
    """The :class:`pathopt.Robot` of a YAML robot file (file units converted to radians, metres).

    Raises :class:`pathopt.InputError` for an unreadable or malformed file, naming file and line.
    """
    name = os.fspath(path)
    text = read_text(name, "robot file")
    spec = parse_robot_yaml(text, name)
    try:
        return spec.to_robot()
    except Error as e:  # the core's own checks (e.g. too many joints)
        raise InputError(str(e), path=name, field="joints") from None


def _looks_like_file(name: str) -> bool:
    return (name.lower().endswith((".yaml", ".yml")) or os.sep in name
            or (os.altsep is not None and os.altsep in name))


def robot(name_or_path: Union[str, os.PathLike, Robot] = "irb140") -> Robot:
    """A :class:`pathopt.Robot` from a preset name or a YAML robot file.

    Presets (``Robot.preset_names()``): ``"irb140"`` (the real ABB IRB140, the default) and
    ``"irb140-paper"`` (the paper's Table 2 read as standard DH, which its figures use). Anything
    ending in ``.yaml``/``.yml``, containing a path separator, given as a path object, or naming
    an existing file that is not a preset is read as a robot file (see :func:`load_robot`).
    A Robot is returned unchanged. Raises :class:`pathopt.Error` for an unknown name.
    """
    if isinstance(name_or_path, Robot):
        return name_or_path
    if isinstance(name_or_path, os.PathLike):
        return load_robot(name_or_path)
    name = str(name_or_path)
    presets = list(Robot.preset_names())
    if name in presets:
        return Robot.preset(name)
    if _looks_like_file(name) or os.path.isfile(name):
        return load_robot(name)
    raise Error(f"unknown robot '{name}' (presets: {', '.join(presets)}; or the path of a YAML robot file)")
