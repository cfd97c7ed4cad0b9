"""Robots from presets, YAML files (DH tables) or URDF files.

A robot file is YAML (see ``pathopt/data/irb140.yaml``, the shipped example)::

    name: irb140
    description: optional free text
    convention: modified            # standard | modified (Craig 1989) DH
    units: {length: mm, angle: deg} # mm | m, deg | rad: every number in the file
    joints:                         # joints[0] is joint 1 (q1)
      - {a: 0, alpha: 0, d: 352, theta: 0, lower: -180, upper: 180, max_velocity: 200}
      - ...

An optional ``tool: [x, y, z]`` or ``[x, y, z, rx, ry, rz]`` (in the file's units) puts the TCP
there in the flange frame (the rotation: fixed axes x, then y, then z, as URDF's rpy); without it
the TCP is the flange.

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

A URDF file (``.urdf``) is read in C++ (urdfdom, kdl_parser: :meth:`pathopt.Robot.from_urdf_file`):
the chain from link ``base`` (default ``base_link``) to link ``tip`` (default ``tool0``), fixed
joints folded, limits and speeds from each joint's ``<limit>``. URDF has no accelerations: an
optional YAML beside it, named ``FILE.urdf.yaml``, gives them (and a tool)::

    units: {length: mm, angle: deg}
    max_acceleration: {joint_1: 1000, joint_2: 1000, ...}   # every chain joint or none
    tool: [0, 0, 150]                                       # optional, as above

Without accelerations they are assumed, 5 x speed per second, as for the presets. Xacro files
are refused (expand them first), and so are continuous and prismatic joints (by name).
"""
from __future__ import annotations

import math
import os
import re
from typing import Annotated, Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from pathopt._core import DhJoint, Error, Robot, parse_dh_convention
from pathopt._io import InputError, format_loc, load_yaml_mapping, read_text, yaml_line as _line

__all__ = ["JointSpec", "RobotFile", "UrdfSidecar", "Units", "load_robot", "load_urdf", "parse_robot_yaml",
           "robot", "tool_from_file_units"]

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


#: A tool: x, y, z (lengths) or x, y, z, rx, ry, rz (lengths, angles) in the flange frame.
ToolSpec = List[Finite]


def _check_tool(tool: Optional[List[float]]) -> Optional[List[float]]:
    if tool is not None and len(tool) not in (3, 6):
        raise ValueError(f"needs 3 numbers (x, y, z) or 6 (x, y, z, rx, ry, rz); got {len(tool)}")
    return tool


def tool_from_file_units(tool: Sequence[float], mm: bool, deg: bool) -> Tuple[np.ndarray, np.ndarray]:
    """``(offset [m], rpy [rad])`` of a tool given as 3 or 6 numbers in mm or m, deg or rad."""
    values = [float(v) for v in tool]
    offset = np.array([v / 1000.0 if mm else v for v in values[:3]])
    rpy = np.array([math.radians(v) if deg else v for v in values[3:]] or [0.0, 0.0, 0.0])
    return offset, rpy


class RobotFile(BaseModel):
    """The content of a robot file (validated; see the module docstring for the format)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    name: Annotated[str, Field(min_length=1)]
    description: Optional[str] = None
    convention: Literal["standard", "modified"]
    units: Units
    joints: Annotated[List[JointSpec], Field(min_length=1)]
    tool: Optional[ToolSpec] = None
    #: The tool's collision shape: sphere:R, capsule:R or box:X,Y,Z [mm] (see pathopt.cell).
    tool_shape: Optional[str] = None
    #: The arm's collision geometry (see pathopt.cell), checked there.
    collision: Optional[Dict[str, Any]] = None

    @field_validator("tool")
    @classmethod
    def _tool_size(cls, tool: Optional[List[float]]) -> Optional[List[float]]:
        return _check_tool(tool)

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
        arm = Robot(self.name, parse_dh_convention(self.convention), rows, lower, upper, speed, accel)
        if self.tool is not None:
            arm = arm.with_tool(*tool_from_file_units(self.tool, mm, self.units.angle == "deg"))
        return arm


class UrdfSidecar(BaseModel):
    """``FILE.urdf.yaml``: what a URDF lacks (accelerations) and a tool, in the stated units."""

    model_config = ConfigDict(extra="forbid", strict=True)

    units: Units
    max_acceleration: Optional[Dict[str, Annotated[Finite, Field(gt=0)]]] = None
    tool: Optional[ToolSpec] = None
    tool_shape: Optional[str] = None  #: sphere:R, capsule:R or box:X,Y,Z [mm] (see pathopt.cell)

    @field_validator("tool")
    @classmethod
    def _tool_size(cls, tool: Optional[List[float]]) -> Optional[List[float]]:
        return _check_tool(tool)


# --------------------------------------------------------------------------------------------
# YAML with line numbers

def node_line(root: yaml.Node, loc: Sequence[Any], key_line: bool) -> int:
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
    return format_loc(loc) or "robot"


def describe_validation_error(error: dict) -> str:
    """A pydantic validation error of a YAML file as the one-line reason pathopt prints."""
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


def parse_robot_yaml(text: str, path: str = "<robot>") -> RobotFile:
    """Parse and validate the YAML text of a robot file; ``path`` names it in error messages.

    Raises :class:`pathopt.InputError` (``path:line: key: what``) for a YAML syntax error or the
    first validation error in file order (the message counts the others).
    """
    data, root = load_yaml_mapping(text, path, what="robot file", expected="name, convention, units, joints")
    return validate_located(RobotFile, data, root, path, root_field="robot")


def validate_located(model, data: dict, root: yaml.Node, path: str, *,
                     describe: Callable[[dict], str] = describe_validation_error, root_field: Optional[str] = None):
    """``model.model_validate(data)``; a validation failure becomes an :class:`InputError` for the
    first error in file order (``path:line: key.path: what``, counting the others). ``root`` is
    the YAML node tree of ``data``; ``root_field`` names an error of the whole document."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        errors = []
        for err in e.errors():
            loc = tuple(err["loc"])
            line = node_line(root, loc, key_line=err["type"] == "extra_forbidden")
            errors.append((line, loc, err))
        errors.sort(key=lambda t: t[0])
        line, loc, err = errors[0]
        more = len(errors) - 1
        reason = describe(err) + (f" (and {more} more error{'s' if more > 1 else ''})" if more else "")
        raise InputError(reason, path=path, line=line, field=_format_loc(loc) if loc else root_field) from None


_LOCATED = re.compile(r"^(?:(?P<line>\d+):)? (?P<reason>.*)$", re.S)


def _urdf_error(e: Error, path: str) -> InputError:
    """The core's one-line URDF error ("FILE:LINE: reason" or "FILE: reason") as an InputError."""
    text = str(e)
    m = _LOCATED.match(text[len(path) + 1:]) if text.startswith(path + ":") else None
    if m:
        return InputError(m["reason"], path=path, line=int(m["line"]) if m["line"] else None)
    return InputError(text, path=path)


def load_urdf(path: Union[str, os.PathLike], base: Optional[str] = None, tip: Optional[str] = None) -> Robot:
    """The :class:`pathopt.Robot` of a URDF file: the chain from link ``base`` (default
    ``base_link``) to link ``tip`` (default ``tool0``), with the accelerations and the tool of
    ``FILE.urdf.yaml`` when that file exists (see the module docstring).

    Raises :class:`pathopt.InputError` naming the file (and the line, where known) for every
    refusal of the URDF (see :meth:`pathopt.Robot.from_urdf_file`) or of its YAML.
    """
    name = os.fspath(path)
    read_text(name, "URDF file")  # unreadable, binary or not UTF-8: located like every other file
    try:
        arm = Robot.from_urdf_file(name, base or "base_link", tip or "tool0")
    except Error as e:
        raise _urdf_error(e, name) from None
    side = name + ".yaml"
    if not os.path.isfile(side):
        return arm
    data, root = load_yaml_mapping(read_text(side, "URDF's YAML"), side, what="URDF's YAML",
                                   expected="units, max_acceleration, tool")
    spec = validate_located(UrdfSidecar, data, root, side)
    deg = spec.units.angle == "deg"
    if spec.max_acceleration is not None:
        names = list(arm.joint_names)
        unknown = [k for k in spec.max_acceleration if k not in names]
        missing = [k for k in names if k not in spec.max_acceleration]
        if unknown or missing:
            what = (f"no joint {', '.join(repr(k) for k in unknown)} on the chain" if unknown
                    else f"missing for {', '.join(missing)}")
            raise InputError(f"{what} (give every chain joint: {', '.join(names)})", path=side,
                             line=node_line(root, ("max_acceleration",), False), field="max_acceleration")
        acc = np.array([math.radians(spec.max_acceleration[k]) if deg else spec.max_acceleration[k] for k in names])
        arm = arm.with_accelerations(acc)
    if spec.tool is not None:
        arm = arm.with_tool(*tool_from_file_units(spec.tool, spec.units.length == "mm", deg))
    return arm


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


def robot_tool_shape(spec: Any) -> Optional[str]:
    """The ``tool_shape`` of a YAML robot file or of a URDF's ``FILE.urdf.yaml`` (None for a preset or
    without one); checked (:func:`pathopt.cell.parse_tool_shape`, the file's line on error)."""
    name = os.fspath(spec) if isinstance(spec, (str, os.PathLike)) else None
    if name is None:
        return None
    path = name + ".yaml" if _is_urdf(name) else name
    if name in Robot.preset_names() or not os.path.isfile(path):
        return None
    data, root = load_yaml_mapping(read_text(path, "robot file"), path, what="robot file", expected="keys")
    shape = data.get("tool_shape")
    if shape is None:
        return None
    from pathopt.cell import parse_tool_shape
    try:
        parse_tool_shape(shape, "tool_shape")
    except InputError as e:
        raise InputError(e.reason, path=path, line=node_line(root, ("tool_shape",), False), field="tool_shape") from None
    return str(shape)


def robot_collision(spec: Any, robot: Robot):
    """The ``collision:`` of a YAML robot file as (parts, allowed pairs, source), or None."""
    name = os.fspath(spec) if isinstance(spec, (str, os.PathLike)) else None
    if name is None or _is_urdf(name) or name in Robot.preset_names() or not os.path.isfile(name):
        return None
    data, root = load_yaml_mapping(read_text(name, "robot file"), name, what="robot file", expected="keys")
    if data.get("collision") is None:
        return None
    node = next(v for k, v in root.value if getattr(k, "value", None) == "collision")
    from pathopt.cell import parse_collision
    return parse_collision(data["collision"], node, name, robot)


def _looks_like_file(name: str) -> bool:
    return (name.lower().endswith((".yaml", ".yml", ".urdf", ".xacro")) or os.sep in name
            or (os.altsep is not None and os.altsep in name))


def _is_urdf(name: str) -> bool:
    return name.lower().endswith((".urdf", ".xacro"))


def _with_tool(arm: Robot, tool: Optional[Sequence[float]]) -> Robot:
    if tool is None:
        return arm
    values = [float(v) for v in tool]
    if len(values) not in (3, 6) or not all(math.isfinite(v) for v in values):
        raise Error(f"tool: needs 3 or 6 finite numbers (x, y, z [m], rx, ry, rz [rad]); got {list(tool)!r}")
    return arm.with_tool(np.array(values[:3]), np.array(values[3:] or [0.0, 0.0, 0.0]))


def robot(name_or_path: Union[str, os.PathLike, Robot] = "irb140", *, base: Optional[str] = None,
          tip: Optional[str] = None, tool: Optional[Sequence[float]] = None) -> Robot:
    """A :class:`pathopt.Robot` from a preset name, a YAML robot file or a URDF file: the one
    entry point the command line, the experiment files and Python share.

    Presets (``Robot.preset_names()``): ``"irb140"`` (the real ABB IRB140, the default),
    ``"irb140-paper"`` (the paper's Table 2 read as standard DH, which its figures use),
    ``"irb120"``, ``"ur5e"``, ``"kr6-r900"`` (from the makers' published data). Anything ending in
    ``.urdf`` is read as URDF (``base``/``tip`` links, defaults ``base_link``/``tool0``; see
    :func:`load_urdf`); anything else ending in ``.yaml``/``.yml``, containing a path separator,
    given as a path object, or naming an existing file that is not a preset is read as a YAML robot
    file (see :func:`load_robot`). ``tool``: 3 or 6 numbers, x, y, z [m] and rx, ry, rz [rad] in the
    flange frame; it replaces the file's tool. A Robot is returned unchanged (with ``tool`` applied).
    Raises :class:`pathopt.Error` for an unknown name or ``base``/``tip`` given for a robot that is
    not a URDF file.
    """
    if isinstance(name_or_path, Robot):
        arm, urdf = name_or_path, False
    else:
        name = os.fspath(name_or_path) if isinstance(name_or_path, os.PathLike) else str(name_or_path)
        presets = list(Robot.preset_names())
        urdf = _is_urdf(name)
        if urdf:
            arm = load_urdf(name, base, tip)
        elif isinstance(name_or_path, os.PathLike):
            arm = load_robot(name)
        elif name.lower() in presets and not os.path.isfile(name):
            arm = Robot.preset(name.lower())   # preset names are case-insensitive: IRB140, UR5e
        elif _looks_like_file(name) or os.path.isfile(name):
            arm = load_robot(name)
        else:
            raise Error(f"unknown robot '{name}' (presets: {', '.join(presets)}; or the path of a YAML or "
                        f"URDF robot file)")
    if not urdf and (base is not None or tip is not None):
        raise Error("base and tip name links of a URDF file; this robot is not one")
    return _with_tool(arm, tool)
