"""The arm's body and the tool's, the cell around them, and the exact check of every path.

The arm's collision geometry comes from, in this order:

- a URDF robot: its links' ``<collision>`` elements (box, cylinder, sphere, mesh; ``package://PKG/...``
  resolved in the folders of ``package_paths``: ``DIR/PKG/...`` or, when DIR is named PKG, ``DIR/...``);
- a YAML robot file's ``collision:`` key (the format of the shipped preset files below);
- a preset: ``pathopt/data/collision/PRESET.yaml``, capsules per link (see those files for where their
  sizes come from);
- a YAML robot without ``collision:``: capsules from each joint's origin to the next one's, radius
  :data:`GENERATED_RADIUS_MM` (said so in the summary).

The collision file format (lengths in its units, each point in the frame of link ``link``: link 0 the
base, link k the link joint k moves)::

    units: {length: mm}
    links:
      - {link: 0, capsule: {from: [0, 0, 0], to: [0, 0, 352], radius: 120}}
      - {link: 4, sphere: {centre: [0, 0, 0], radius: 60}}
      - {link: 2, box: {size: [100, 80, 360], pose: [0, 0, 180, 0, 0, 0]}}
    allowed_pairs: [[3, 5]]        # links never checked against each other (besides neighbours)

The tool (``tool_shape`` in a robot file, ``--tool-shape``): ``sphere:R`` (at the TCP), ``capsule:R``
(from the flange to the TCP) or ``box:X,Y,Z`` (centred between flange and TCP, flange axes), in mm.
Without one, a robot with a tool gets a capsule of radius :data:`DEFAULT_TOOL_RADIUS_MM` from the
flange to the TCP. Links one joint apart are neighbours and never checked against each other; parts
that touch at the zero configuration are allowed pairs too (listed in the summary).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from pathopt import _core
from pathopt._io import InputError, file_problem, load_yaml_mapping, mapping_nodes, read_text

__all__ = ["Cell", "DEFAULT_TOOL_RADIUS_MM", "GENERATED_RADIUS_MM", "build_cell", "check_path", "parse_tool_shape",
           "clearance_record", "arm_body"]

#: Radius of the tool capsule when a tool is given without a shape [mm].
DEFAULT_TOOL_RADIUS_MM = 20.0
#: Radius of the capsules generated for a YAML robot without ``collision:`` [mm].
GENERATED_RADIUS_MM = 50.0

_DATA = os.path.join(os.path.dirname(__file__), "data", "collision")


# ------------------------------------------------------------------------------------ frames and links

def _joint_frames(robot: _core.Robot, cm: _core.CollisionModel) -> List[int]:
    """Frame index of link k (k = 0..dof): 0 for the base, else the frame after the segment of joint k."""
    seg = [i for i, j in enumerate(cm.joint_of_segment) if j >= 0] if hasattr(cm, "joint_of_segment") else None
    if seg is None:
        raise RuntimeError("joint_of_segment missing")
    return [0] + [s + 1 for s in seg]


def _frames_of(robot: _core.Robot) -> Tuple[_core.CollisionModel, List[int]]:
    cm = _core.CollisionModel(robot, _core.ArmBody(), _core.Scene())
    return cm, _joint_frames(robot, cm)


def _joint_origins_local(robot: _core.Robot) -> Tuple[List[int], List[np.ndarray], List[np.ndarray]]:
    """Link frames; each link's start point (its joint's origin) and end point (the next joint's origin, or the
    flange) in its own frame at q = 0 [m]."""
    cm, lf = _frames_of(robot)
    T = [np.asarray(t) for t in cm.frame_poses(np.zeros(robot.dof))]
    origins = [np.zeros(3)] + [(T[f - 1] @ np.append(cm.joint_origin(f - 1), 1.0))[:3] for f in lf[1:]]
    flange = T[len(T) - 1 - (1 if _has_tool(robot) else 0)][:3, 3]
    ends = origins[1:] + [flange]
    start_local, end_local = [], []
    for k, f in enumerate(lf):
        inv = np.linalg.inv(T[f])
        start_local.append((inv @ np.append(origins[k], 1.0))[:3])
        end_local.append((inv @ np.append(ends[k], 1.0))[:3])
    return lf, start_local, end_local


def _has_tool(robot: _core.Robot) -> bool:
    return bool(np.any(np.asarray(robot.tool_offset) != 0) or np.any(np.asarray(robot.tool_rpy) != 0))


def _link_name(k: int) -> str:
    return "base" if k == 0 else f"link{k}"


# ------------------------------------------------------------------------------------ collision files

def _fail(path, node, fld, reason):
    raise InputError(reason, path=path, line=None if node is None else node.start_mark.line + 1, field=fld)


def _num_list(path, node, value, fld, n, positive=False) -> List[float]:
    if not isinstance(value, list) or len(value) != n or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                                             for v in value):
        _fail(path, node, fld, f"expected {n} numbers, got {value!r}")
    out = [float(v) for v in value]
    if not all(math.isfinite(v) for v in out):
        _fail(path, node, fld, f"must be finite, got {value!r}")
    if positive and not all(v > 0 for v in out):
        _fail(path, node, fld, f"must be > 0, got {value!r}")
    return out


def _positive(path, node, value, fld) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or not value > 0:
        _fail(path, node, fld, f"must be a number > 0, got {value!r}")
    return float(value)


_PART_KEYS = {"capsule": ("from", "to", "radius"), "sphere": ("centre", "radius"), "box": ("size", "pose"),
              "cylinder": ("radius", "length", "pose")}


def parse_collision(data: Any, node: yaml.Node, path: str, robot: _core.Robot, fld: str = "collision"):
    """Parts ``[(link k, name, Shape in link k's frame)]`` and allowed link pairs of a collision mapping."""
    if not isinstance(data, dict):
        _fail(path, node, fld, "expected a mapping {units, links, allowed_pairs}")
    m = mapping_nodes(node)
    for k in data:
        if k not in ("units", "links", "allowed_pairs", "source"):
            _fail(path, m[k][0], f"{fld}.{k}", "unknown key (expected units, links, allowed_pairs, source)")
    units = data.get("units")
    if not isinstance(units, dict) or units.get("length") not in ("mm", "m") or set(units) - {"length", "angle"}:
        _fail(path, m.get("units", (node, node))[1], f"{fld}.units", "expected {length: mm|m[, angle: deg|rad]}")
    s = 1e-3 if units["length"] == "mm" else 1.0
    deg = units.get("angle", "deg") == "deg"
    links = data.get("links")
    ln = m.get("links", (node, node))[1]
    if not isinstance(links, list) or not links:
        _fail(path, ln, f"{fld}.links", "expected a non-empty list of link shapes")
    parts = []
    for i, (pn, item) in enumerate(zip(ln.value, links)):
        w = f"{fld}.links[{i}]"
        if not isinstance(item, dict):
            _fail(path, pn, w, "expected {link: K, SHAPE: {...}}")
        pm = mapping_nodes(pn)
        kinds = [k for k in item if k in _PART_KEYS]
        for k in item:
            if k not in _PART_KEYS and k != "link":
                _fail(path, pm[k][0], f"{w}.{k}", f"unknown key (expected link and one of {', '.join(_PART_KEYS)})")
        if len(kinds) != 1:
            _fail(path, pn, w, f"needs exactly one shape of {', '.join(_PART_KEYS)}")
        link = item.get("link")
        if isinstance(link, bool) or not isinstance(link, int) or not 0 <= link <= robot.dof:
            _fail(path, pm.get("link", (pn, pn))[1], f"{w}.link", f"expected a link number 0..{robot.dof}, got {link!r}")
        kind = kinds[0]
        sn, sv = pm[kind][1], item[kind]
        if not isinstance(sv, dict):
            _fail(path, sn, f"{w}.{kind}", f"expected a mapping of {', '.join(_PART_KEYS[kind])}")
        sm = mapping_nodes(sn)
        for k in sv:
            if k not in _PART_KEYS[kind]:
                _fail(path, sm[k][0], f"{w}.{kind}.{k}", f"unknown key (a {kind} has {', '.join(_PART_KEYS[kind])})")
        for k in _PART_KEYS[kind]:
            if k not in sv and k != "pose":
                _fail(path, sn, f"{w}.{kind}.{k}", "required key is missing")
        g = lambda k: sm[k][1]  # noqa: E731
        pose = np.eye(4)
        if "pose" in sv:
            p = sv["pose"]
            if not isinstance(p, list) or len(p) not in (3, 6):
                _fail(path, g("pose"), f"{w}.{kind}.pose", f"expected 3 or 6 numbers, got {p!r}")
            p = _num_list(path, g("pose"), p, f"{w}.{kind}.pose", len(p))
            rpy = [math.radians(v) if deg else v for v in p[3:]] or [0.0, 0.0, 0.0]
            pose = np.asarray(_core.pose_xyz_rpy(np.array(p[:3]) * s, np.array(rpy)))
        if kind == "capsule":
            a = np.array(_num_list(path, g("from"), sv["from"], f"{w}.capsule.from", 3)) * s
            b = np.array(_num_list(path, g("to"), sv["to"], f"{w}.capsule.to", 3)) * s
            shape = _core.Shape.capsule(a, b, _positive(path, g("radius"), sv["radius"], f"{w}.capsule.radius") * s)
        elif kind == "sphere":
            c = np.array(_num_list(path, g("centre"), sv["centre"], f"{w}.sphere.centre", 3)) * s
            shape = _core.Shape.sphere(_positive(path, g("radius"), sv["radius"], f"{w}.sphere.radius") * s, c)
        elif kind == "box":
            size = np.array(_num_list(path, g("size"), sv["size"], f"{w}.box.size", 3, positive=True)) * s
            shape = _core.Shape.box(size, pose)
        else:
            shape = _core.Shape.cylinder(_positive(path, g("radius"), sv["radius"], f"{w}.cylinder.radius") * s,
                                         _positive(path, g("length"), sv["length"], f"{w}.cylinder.length") * s, pose)
        parts.append((link, _link_name(link), shape))
    allowed = []
    pairs = data.get("allowed_pairs") or []
    an = m.get("allowed_pairs", (node, node))[1]
    if not isinstance(pairs, list):
        _fail(path, an, f"{fld}.allowed_pairs", "expected a list of [K, L] link pairs")
    for i, pr in enumerate(pairs):
        if (not isinstance(pr, list) or len(pr) != 2 or
                not all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= robot.dof for v in pr)):
            _fail(path, an, f"{fld}.allowed_pairs[{i}]", f"expected two link numbers 0..{robot.dof}, got {pr!r}")
        allowed.append((_link_name(pr[0]), _link_name(pr[1])))
    return parts, allowed, str(data.get("source", ""))


def _collision_file(path: str, robot: _core.Robot):
    data, root = load_yaml_mapping(read_text(path, "collision file"), path, what="collision file",
                                   expected="units, links, allowed_pairs")
    return parse_collision(data, root, path, robot, fld="collision")


def generated_points(robot: _core.Robot, radii_m: Sequence[float]):
    """Per link k: (start, end, radius) in link k's frame [m]: from joint k's origin to joint k + 1's (the last
    link to the flange). An end at the base origin (the mounting surface) is moved up by the radius along the
    capsule, so that the arm does not reach below its own base."""
    lf, a, b = _joint_origins_local(robot)
    cm, _ = _frames_of(robot)
    T = [np.asarray(t) for t in cm.frame_poses(np.zeros(robot.dof))]
    out = []
    for k in range(len(lf)):
        r = float(radii_m[min(k, len(radii_m) - 1)])
        p, q = a[k].copy(), b[k].copy()
        wp, wq = (T[lf[k]] @ np.append(p, 1))[:3], (T[lf[k]] @ np.append(q, 1))[:3]
        d = q - p
        L = np.linalg.norm(d)
        if L > 2 * r:
            if np.linalg.norm(wp) < 1e-9:
                p = p + r * d / L
            if np.linalg.norm(wq) < 1e-9:
                q = q - r * d / L
        out.append((k, p, q, r))
    return out


def generated_parts(robot: _core.Robot, radius_m: float):
    """Capsules from each joint's origin to the next one's (see :func:`generated_points`), one per link, in the
    link's frame (a sphere where the two coincide)."""
    parts = []
    for k, p, q, r in generated_points(robot, [radius_m]):
        if np.linalg.norm(q - p) < 1e-9:
            parts.append((k, _link_name(k), _core.Shape.sphere(r, p)))
        else:
            parts.append((k, _link_name(k), _core.Shape.capsule(p, q, r)))
    return parts


# ------------------------------------------------------------------------------------ URDF

class _Node:
    """An XML element with its line (expat gives the line; ElementTree's C parser does not)."""

    def __init__(self, tag: str, attrib: Dict[str, str], line: int):
        self.tag, self.attrib, self.line, self.children = tag, attrib, line, []

    def get(self, key: str, default=None):
        return self.attrib.get(key, default)

    def find(self, tag: str):
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str):
        return [c for c in self.children if c.tag == tag]

    def __iter__(self):
        return iter(self.children)

    def __len__(self):
        return len(self.children)


def _urdf_tree(path: str) -> _Node:
    import xml.parsers.expat as expat
    text = read_text(path, "URDF file")
    parser = expat.ParserCreate()
    stack: List[_Node] = []
    top: List[_Node] = []

    def start(tag, attrs):
        node = _Node(tag, attrs, parser.CurrentLineNumber)
        (stack[-1].children if stack else top).append(node)
        stack.append(node)

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    try:
        parser.Parse(text, True)
    except expat.ExpatError as e:
        raise InputError(f"malformed XML: {expat.ErrorString(e.code)}", path=path, line=e.lineno) from None
    return top[0]


def resolve_package(uri: str, urdf_path: str, package_paths: Sequence[str], line: int) -> str:
    """A URDF mesh file name as a path: ``package://PKG/REST`` in ``package_paths``, ``file://``, or relative to
    the URDF. Raises :class:`pathopt.InputError` at the URDF's line when it is not found."""
    if uri.startswith("package://"):
        rest = uri[len("package://"):]
        pkg, _, sub = rest.partition("/")
        tried = []
        for root in package_paths:
            for cand in (os.path.join(root, pkg, sub), os.path.join(root, sub) if os.path.basename(
                    os.path.normpath(root)) == pkg else None):
                if cand is None:
                    continue
                tried.append(cand)
                if os.path.isfile(cand):
                    return cand
        where = f" (looked in {', '.join(package_paths)})" if package_paths else " (give --package-path DIR)"
        raise InputError(f"{uri}: package '{pkg}' not found{where}", path=urdf_path, line=line, field="mesh")
    if uri.startswith("file://"):
        uri = uri[len("file://"):]
    p = uri if os.path.isabs(uri) else os.path.join(os.path.dirname(os.path.abspath(urdf_path)), uri)
    why = file_problem(p)
    if why is not None:
        raise InputError(f"mesh file {uri} {why}", path=urdf_path, line=line, field="mesh")
    return p


def _floats(text: Optional[str], n: int, path: str, line: int, fld: str, default=None) -> List[float]:
    if text is None:
        if default is None:
            raise InputError("required attribute is missing", path=path, line=line, field=fld)
        return list(default)
    try:
        v = [float(x) for x in text.split()]
    except ValueError:
        raise InputError(f"expected {n} numbers, got {text!r}", path=path, line=line, field=fld) from None
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise InputError(f"expected {n} finite numbers, got {text!r}", path=path, line=line, field=fld)
    return v


def urdf_parts(robot: _core.Robot, path: str, base: str, package_paths: Sequence[str]):
    """``[(frame, link name, Shape)]`` of the ``<collision>`` elements of the chain's links."""
    root = _urdf_tree(path)
    parts = []
    for link in root.findall("link"):
        name = link.get("name", "")
        cols = link.findall("collision")
        if not cols:
            continue
        try:
            frame = _core.link_frame(robot, name, base)
        except _core.Error:
            continue  # not on the chain
        for col in cols:
            o = col.find("origin")
            xyz = _floats(o.get("xyz") if o is not None else None, 3, path, col.line, "origin.xyz", (0, 0, 0))
            rpy = _floats(o.get("rpy") if o is not None else None, 3, path, col.line, "origin.rpy", (0, 0, 0))
            pose = np.asarray(_core.pose_xyz_rpy(np.array(xyz), np.array(rpy)))
            geo = col.find("geometry")
            if geo is None or len(list(geo)) != 1:
                raise InputError("<collision> needs one <geometry> with one shape", path=path, line=col.line,
                                 field=f"link {name}")
            g = list(geo)[0]
            where = f"link {name}: {g.tag}"
            if g.tag == "box":
                size = _floats(g.get("size"), 3, path, g.line, f"{where}.size")
                if not all(v > 0 for v in size):
                    raise InputError(f"size must be > 0, got {g.get('size')!r}", path=path, line=g.line, field=where)
                shape = _core.Shape.box(np.array(size), pose)
            elif g.tag in ("cylinder", "sphere"):
                r = _floats(g.get("radius"), 1, path, g.line, f"{where}.radius")[0]
                if not r > 0:
                    raise InputError(f"radius must be > 0, got {r:g}", path=path, line=g.line, field=where)
                if g.tag == "sphere":
                    shape = _core.Shape.sphere(r, pose[:3, 3])
                else:
                    length = _floats(g.get("length"), 1, path, g.line, f"{where}.length")[0]
                    if not length > 0:
                        raise InputError(f"length must be > 0, got {length:g}", path=path, line=g.line, field=where)
                    shape = _core.Shape.cylinder(r, length, pose)
            elif g.tag == "mesh":
                fn = g.get("filename")
                if not fn:
                    raise InputError("<mesh> needs a filename", path=path, line=g.line, field=where)
                scale = _floats(g.get("scale"), 3, path, g.line, f"{where}.scale", (1, 1, 1))
                if not all(v > 0 for v in scale):
                    raise InputError(f"scale must be > 0, got {g.get('scale')!r}", path=path, line=g.line, field=where)
                file = resolve_package(fn, path, package_paths, g.line)
                try:
                    mesh = _core.load_mesh(file, 1.0)
                except _core.Error as e:
                    raise InputError(str(e), path=path, line=g.line, field=where) from None
                if scale != [1.0, 1.0, 1.0]:
                    mesh = _core.make_mesh(np.asarray(mesh.vertices) * np.array(scale), np.asarray(mesh.triangles), file)
                shape = _core.Shape.from_mesh(mesh, pose)
            else:
                raise InputError(f"unknown collision shape <{g.tag}> (box, cylinder, sphere, mesh)", path=path,
                                 line=g.line, field=f"link {name}")
            parts.append((frame, name, shape))
    return parts


# ------------------------------------------------------------------------------------ the tool

def parse_tool_shape(text: str, field: str = "--tool-shape") -> Tuple[str, List[float]]:
    """``sphere:R``, ``capsule:R`` or ``box:X,Y,Z`` [mm] as (kind, numbers in mm)."""
    kind, _, rest = str(text).partition(":")
    counts = {"sphere": 1, "capsule": 1, "box": 3}
    if kind not in counts:
        raise InputError(f"expected sphere:R, capsule:R or box:X,Y,Z (mm), got {text!r}", field=field)
    try:
        values = [float(v) for v in rest.split(",")]
    except ValueError:
        raise InputError(f"expected {kind}:" + ("R" if counts[kind] == 1 else "X,Y,Z") + f" in mm, got {text!r}",
                         field=field) from None
    if len(values) != counts[kind] or not all(math.isfinite(v) and v > 0 for v in values):
        raise InputError(f"expected {counts[kind]} positive number(s) after {kind}:, got {text!r}", field=field)
    return kind, values


def tool_parts(robot: _core.Robot, tool_shape: Optional[str], field: str = "--tool-shape"):
    if not _has_tool(robot) and tool_shape is None:
        return [], None
    cm, _ = _frames_of(robot)
    F = cm.frames
    tcp_frame = F - 1
    flange_frame = F - 2 if _has_tool(robot) else F - 1
    offset = np.asarray(robot.tool_offset, dtype=float)
    kind, v = parse_tool_shape(tool_shape, field) if tool_shape else ("capsule", [DEFAULT_TOOL_RADIUS_MM])
    desc = f"{kind}:{','.join(f'{x:g}' for x in v)}" + ("" if tool_shape else " (default: a tool without tool_shape)")
    if kind == "sphere":
        return [(tcp_frame, "tool", _core.Shape.sphere(v[0] / 1000.0, np.zeros(3)))], desc
    if kind == "capsule":
        if np.linalg.norm(offset) < 1e-9:
            return [(flange_frame, "tool", _core.Shape.sphere(v[0] / 1000.0, np.zeros(3)))], desc
        return [(flange_frame, "tool", _core.Shape.capsule(np.zeros(3), offset, v[0] / 1000.0))], desc
    pose = np.eye(4)
    pose[:3, 3] = 0.5 * offset
    return [(flange_frame, "tool", _core.Shape.box(np.array(v) / 1000.0, pose))], desc


# ------------------------------------------------------------------------------------ the cell

@dataclass
class Cell:
    """The cell file, the arm's body and the collision model built from both for one robot."""
    model: Any                                  #: :class:`pathopt._core.CollisionModel`
    scene_file: Any = None                      #: :class:`pathopt.scene.CellFile` or None
    body_source: str = ""
    tool_shape: Optional[str] = None
    allowed_pairs: List[Tuple[str, str]] = field(default_factory=list)

    @property
    def clearance_m(self) -> float:
        return float(self.model.scene.clearance)

    def fit_lines(self) -> List[str]:
        reps = self.model.fit_report
        n = sum(r.spheres for r in reps)
        cov = min((r.coverage for r in reps), default=1.0)
        prot = max((r.protrusion for r in reps), default=0.0)
        return [f"arm model: {len(reps)} shapes ({self.body_source}), {n} spheres in the search, coverage "
                f"{100 * cov:.1f} % (worst shape), largest protrusion {1000 * prot:.1f} mm"]


def arm_body(robot: _core.Robot, robot_spec: Optional[str] = None, *, base: Optional[str] = None,
             package_paths: Sequence[str] = (), tool_shape: Optional[str] = None, collision: Any = None,
             tool_field: str = "--tool-shape"):
    """``(ArmBody, source text, tool text)`` for ``robot`` loaded from ``robot_spec`` (see the module docstring).
    ``collision``: a robot file's ``(parts, allowed, source)`` when it has a ``collision:`` key."""
    cm, lf = _frames_of(robot)
    spec = str(robot_spec) if robot_spec is not None else robot.name
    allowed: List[Tuple[str, str]] = []
    if spec.lower().endswith(".urdf"):
        raw = urdf_parts(robot, spec, base or "base_link", package_paths)
        parts = [(f, n, s) for f, n, s in raw]
        source = f"the URDF's <collision> elements ({len(parts)})"
    else:
        if collision is not None:
            p, allowed, src = collision
            source = src or "the robot file's collision key"
        elif spec in _core.Robot.preset_names() and os.path.isfile(os.path.join(_DATA, f"{spec}.yaml")):
            p, allowed, src = _collision_file(os.path.join(_DATA, f"{spec}.yaml"), robot)
            source = f"preset capsules data/collision/{spec}.yaml" + (f": {src}" if src else "")
        else:
            p = generated_parts(robot, GENERATED_RADIUS_MM / 1000.0)
            source = (f"generated: capsules of radius {GENERATED_RADIUS_MM:g} mm between the joint origins "
                      "(no collision geometry given)")
        parts = [(lf[k], n, s) for k, n, s in p]
    tparts, tdesc = tool_parts(robot, tool_shape, tool_field)
    body = _core.ArmBody()
    body.parts = [_core.BodyPart(n, f, s) for f, n, s in parts + tparts]
    # Parts touching at the zero configuration are allowed pairs (they touch by construction).
    probe = _core.CollisionModel(robot, _with_allowed(body, allowed), _core.Scene())
    q0 = np.clip(np.zeros(robot.dof), robot.lower, robot.upper)
    for _ in range(len(probe.self_pairs)):
        c = probe.distance(q0)
        if not c.obstacle.startswith("self:") or c.distance > 0:
            break
        allowed.append((c.link, c.obstacle[len("self:"):]))
        probe = _core.CollisionModel(robot, _with_allowed(body, allowed), _core.Scene())
    return _with_allowed(body, allowed), source, tdesc


def _with_allowed(body, allowed):
    b = _core.ArmBody()
    b.parts = list(body.parts)
    b.allowed_pairs = list(allowed)
    return b


def build_cell(robot: _core.Robot, scene: Optional[str] = None, *, robot_spec: Optional[str] = None,
               base: Optional[str] = None, package_paths: Sequence[str] = (), tool_shape: Optional[str] = None,
               collision: Any = None, clearance_mm: Optional[float] = None) -> Cell:
    """The :class:`Cell` of ``robot`` in the cell file ``scene`` (None: no obstacles, the arm's body only)."""
    from pathopt.scene import load_scene
    sf = load_scene(scene) if scene is not None else None
    body, source, tdesc = arm_body(robot, robot_spec, base=base, package_paths=package_paths, tool_shape=tool_shape,
                                   collision=collision)
    sc = sf.scene if sf is not None else _core.Scene()
    if clearance_mm is not None:
        sc.clearance = clearance_mm / 1000.0
    try:
        model = _core.CollisionModel(robot, body, sc)
    except _core.Error as e:
        raise InputError(str(e), path=scene) from None
    return Cell(model=model, scene_file=sf, body_source=source, tool_shape=tdesc, allowed_pairs=list(body.allowed_pairs))


# ------------------------------------------------------------------------------------ checks

def check_path(cell: Cell, Q: np.ndarray, segment: Sequence[int], u: Sequence[float]):
    """The exact (FCL) check of a sampled joint path (rows in path order, linear between rows)."""
    return cell.model.check_path(np.ascontiguousarray(Q, dtype=float), [int(s) for s in segment],
                                 [float(x) for x in u])


def linear_rows(targets: np.ndarray):
    """The program's own motion (linear in the joints) as rows, segment, u for :func:`check_path`."""
    q = np.asarray(targets, dtype=float)
    S = len(q) - 1
    rows = np.repeat(q, 2, axis=0)[1:-1]
    seg = np.repeat(np.arange(S), 2)
    u = np.array([s + f for s in range(S) for f in (0.0, 1.0)])
    return rows, seg, u


def spline_rows(q: np.ndarray, interpolation: str, density: int):
    """A joint interpolation of the targets ``q`` (``cubic``, ``quintic``, ...) sampled ``density`` times per
    segment, as rows, segment, u for :func:`check_path`; ``linear``: the targets themselves."""
    q = np.asarray(q, dtype=float)
    if interpolation == "linear":
        return linear_rows(q)
    sp = _core.JointSpline(_core.parse_interpolation(interpolation), q)
    parts = [np.asarray(sp.sample_segment(s, density)) for s in range(len(q) - 1)]
    seg = [s for s, p in enumerate(parts) for _ in range(len(p))]
    u = [s + f for s, p in enumerate(parts) for f in np.linspace(0, 1, len(p))]
    return np.vstack(parts), seg, u


def _mm(v: float) -> Optional[float]:
    return None if not math.isfinite(v) else round(1000.0 * v, 4)


def clearance_record(check, clearance_m: float, time_of=None) -> Dict[str, Any]:
    """summary.json's record of one exact check: min_clearance_mm, segment_clearance_mm, closest, ..."""
    c = check.closest
    closest = None
    if c.segment >= 0:
        closest = {"segment": c.segment + 1, "u": c.u, "t_s": None if time_of is None else time_of(c.segment, c.u),
                   "link": c.link, "obstacle": c.obstacle, "distance_mm": _mm(c.distance),
                   "point_arm_mm": [round(1000 * float(v), 3) for v in c.point_arm],
                   "point_obstacle_mm": [round(1000 * float(v), 3) for v in c.point_obstacle]}
    return {
        "min_clearance_mm": _mm(c.distance),
        "clearance_mm": round(1000.0 * clearance_m, 6),
        "clear": bool(c.distance >= clearance_m - 1e-9),
        "segment_clearance_mm": [_mm(s.distance) for s in check.segments],
        "closest": closest,
        "clearance_lower_bound_mm": _mm(check.lower_bound),
        "checked_configurations": int(check.configurations),
        "max_step_mm": _mm(check.max_step),
    }


def contact_line(check, what: str) -> str:
    c = check.closest
    depth = -1000.0 * c.distance
    return (f"{what} hits the cell: segment {c.segment + 1} (u = {c.u - c.segment:.3f} of it), link {c.link} in "
            f"{c.obstacle}, {depth:.1f} mm deep")


# ------------------------------------------------------------------------------------ the search and the run

#: Samples per segment of the program's own TCP path that the corridor follows [-].
CORRIDOR_SAMPLES = 64
#: Samples per segment of the program's own TCP path that the corridor's check after the search measures to [-].
CORRIDOR_CHECK_SAMPLES = 512
#: The search keeps this much (at most a tenth of the corridor) inside the corridor [mm].
CORRIDOR_SEARCH_INSET_MM = 1.0
#: Samples per segment at which the baselines (cubic, quintic) are checked; linear in the joints between them
#: (and subdivided there to the exact check's 1 mm step) [-].
BASELINE_CHECK_DENSITY = 256


def program_tcp_paths(robot: _core.Robot, q: np.ndarray, samples: int = CORRIDOR_SAMPLES) -> List[np.ndarray]:
    """Per segment the program's own TCP path (linear in the joints), ``samples + 1`` points [m]."""
    f = np.linspace(0.0, 1.0, samples + 1)[:, None]
    return [np.ascontiguousarray(robot.tcp_positions(q[s] + f * (q[s + 1] - q[s]))) for s in range(len(q) - 1)]


def wire_problem(po, robot: _core.Robot, q: np.ndarray, cell: Optional[Cell], corridor_mm: Optional[float]) -> None:
    """Puts the clearance term (the cell's spheres) and the TCP corridor on the ProblemOptions ``po``."""
    if cell is not None:
        po.collision = cell.model
    if corridor_mm is not None:
        if not (isinstance(corridor_mm, (int, float)) and math.isfinite(corridor_mm) and corridor_mm > 0):
            raise InputError(f"must be a positive number of mm, got {corridor_mm!r}", field="--corridor")
        # the search aims a little inside, so that its soft hinge does not leave the corridor itself
        inner = corridor_mm - min(CORRIDOR_SEARCH_INSET_MM, 0.1 * corridor_mm)
        po.corridor = _core.Corridor(inner / 1000.0, program_tcp_paths(robot, q))


def check_program(cell: Cell, q: np.ndarray, allow_contact: bool):
    """The exact check of the program's own motion; a contact stops the run (InputError, exit 2) unless allowed."""
    rows, seg, u = linear_rows(q)
    chk = check_path(cell, rows, seg, u)
    if chk.closest.distance < 0 and not allow_contact:
        where = cell.scene_file.path if cell.scene_file is not None else None
        raise InputError(contact_line(chk, "the program's own motion") +
                         ": the cell file or the program is wrong (--allow-program-contact to go on)", path=where)
    return chk


def _samples(problem, x):
    Q, seg, u = problem.samples(x)
    return np.asarray(Q), np.asarray(seg), np.asarray(u, dtype=float)


class PatchedResult:
    """An optimiser result whose nodes were changed after the search (segments that keep the program's own
    motion): the attributes of :class:`pathopt._core.OptimizerResult`, ``best`` re-evaluated."""

    def __init__(self, result, problem, x):
        self.x = np.asarray(x, dtype=float)
        self.best = problem.evaluate(self.x)
        for k in ("initial", "status", "message", "evaluations", "seconds", "history"):
            setattr(self, k, getattr(result, k))


def segment_clearance(cell: Cell, problem, x) -> List[float]:
    """Per segment of ``problem`` at nodes ``x``, the exact (FCL) smallest clearance of its samples [m]."""
    chk = check_path(cell, *_samples(problem, np.asarray(x, dtype=float)))
    return [float(sc.distance) for sc in chk.segments]


def guard_run(cell: Cell, problem, result, q: np.ndarray, baselines: Dict[str, Any], allow_contact: bool):
    """The exact check of the result, the program's own motion and the baselines. A segment of the result below
    the clearance keeps the program's own motion (its nodes on the straight joint line: MoveJ's path) and is
    listed; returns (the result, possibly patched; the summary record)."""
    c = cell.clearance_m
    prog = check_path(cell, *linear_rows(q))
    x = np.asarray(result.x, dtype=float).copy()
    x0 = np.asarray(problem.initial_nodes(), dtype=float)
    nv = problem.options.nodes * problem.robot.dof
    kept: List[int] = []
    chk = check_path(cell, *_samples(problem, x))
    for _ in range(3):  # a global spline couples neighbours: re-check after each patch
        bad = [s for s, sc in enumerate(chk.segments) if sc.distance < c - 1e-9 and s not in kept
               and prog.segments[s].distance > sc.distance]
        if not bad:
            break
        for s in bad:
            x[s * nv:(s + 1) * nv] = x0[s * nv:(s + 1) * nv]
            kept.append(s)
        chk = check_path(cell, *_samples(problem, x))
    if kept:
        result = PatchedResult(result, problem, x)
    record = clearance_record(chk, c)
    record["scene"] = None if cell.scene_file is None else os.path.abspath(cell.scene_file.path)
    record["kept_program_motion"] = sorted(s + 1 for s in kept)
    record["program_clearance"] = clearance_record(prog, c)
    for name in ("cubic", "quintic"):
        if name in baselines:
            rows, seg, u = spline_rows(q, name, BASELINE_CHECK_DENSITY)
            bc = check_path(cell, rows, seg, u)
            baselines[name]["min_clearance_mm"] = _mm(bc.closest.distance)
            baselines[name]["max_step_mm"] = _mm(bc.max_step)
            baselines[name]["clear"] = bool(bc.closest.distance >= c - 1e-9)
    if "linear" in baselines:
        baselines["linear"]["min_clearance_mm"] = _mm(prog.closest.distance)
        baselines["linear"]["max_step_mm"] = _mm(prog.max_step)
    reps = cell.model.fit_report
    record["arm_model"] = {"source": cell.body_source, "tool_shape": cell.tool_shape,
                           "spheres": int(sum(r.spheres for r in reps)),
                           "coverage": min((r.coverage for r in reps), default=1.0),
                           "allowed_pairs": [list(p) for p in cell.allowed_pairs],
                           "exact_check": "FCL 0.7 distance on the exact shapes, every arm point moving at most 1 mm "
                                          "between checked configurations (max_step_mm; clearance_lower_bound_mm "
                                          "bounds what lies between)"}
    return result, record


def corridor_deviation(robot: _core.Robot, q: np.ndarray, Q: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Per segment, the largest distance of a TCP sample (rows of ``Q`` in segment ``seg``) from the program's own
    TCP path of that segment (linear in the joints, :data:`CORRIDOR_CHECK_SAMPLES` chords) [m]."""
    own = program_tcp_paths(robot, q, CORRIDOR_CHECK_SAMPLES)
    P = np.asarray(robot.tcp_positions(np.ascontiguousarray(Q, dtype=float)))
    out = np.zeros(len(q) - 1)
    for s in range(len(q) - 1):
        pts = P[seg == s]
        if not len(pts):
            continue
        a, b = own[s][:-1], own[s][1:]
        ab = b - a
        l2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
        worst = 0.0
        for chunk in range(0, len(pts), 512):
            p = pts[chunk:chunk + 512, None, :]
            t = np.clip(np.einsum("pij,ij->pi", p - a, ab) / l2, 0.0, 1.0)
            d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2).min(axis=1)
            worst = max(worst, float(d.max()))
        out[s] = worst
    return out


def guard_corridor(problem, result, q: np.ndarray, corridor_mm: float):
    """The check after the search of ``--corridor MM``: every TCP sample of the result within MM of the program's
    own TCP path. A segment outside keeps the program's own motion (its nodes on the straight joint line) and is
    listed; returns (the result, possibly patched; the summary record)."""
    limit = corridor_mm / 1000.0
    robot = problem.robot
    x = np.asarray(result.x, dtype=float).copy()
    x0 = np.asarray(problem.initial_nodes(), dtype=float)
    nv = problem.options.nodes * robot.dof
    kept: List[int] = []
    found: List[int] = []
    for _ in range(4):  # a global spline couples neighbours: re-check after each patch
        Q, seg, _u = _samples(problem, x)
        dev = corridor_deviation(robot, q, Q, seg)
        bad = [s for s in range(len(dev)) if dev[s] > limit * (1 + 1e-9) and s not in kept]
        if not found:
            found = [s + 1 for s in bad]
        if not bad:
            break
        for s in bad:
            x[s * nv:(s + 1) * nv] = x0[s * nv:(s + 1) * nv]
            kept.append(s)
    if kept:
        result = PatchedResult(result, problem, x)
    return result, {"corridor_mm": float(corridor_mm),
                    "corridor_max_deviation_mm": round(1000.0 * float(dev.max(initial=0.0)), 4),
                    "corridor_segment_deviation_mm": [round(1000.0 * float(v), 4) for v in dev],
                    "corridor_clear": bool(dev.max(initial=0.0) <= limit * (1 + 1e-9)),
                    "corridor_outside_after_search": found,
                    "kept_program_motion": sorted(s + 1 for s in kept)}


def time_of_closest(run) -> Optional[float]:
    """The time [s] at the closest approach in the timed optimised path: the trajectory sample nearest in the
    joints to the path at the closest point's u, in that segment's piece."""
    rec = run.cell_record.get("closest")
    if not rec or run.timing is None:
        return None
    Q, seg, u = _samples(run.problem, run.result.x)
    s = rec["segment"] - 1
    m = seg == s
    qc = np.array([np.interp(rec["u"], u[m], Q[m][:, j]) for j in range(Q.shape[1])])
    pieces = run.timing.pieces
    if run.problem.options.shape == _core.PathShape.PerSegment and len(pieces) == len(run.problem.targets) - 1:
        t0 = sum(p.duration for p in pieces[:s])
        tr = pieces[s].trajectory
    else:
        t0, tr = 0.0, run.timing.trajectory
    k = int(np.argmin(np.linalg.norm(np.asarray(tr.q) - qc, axis=1)))
    return float(t0 + tr.t[k])


def bench_collision(repeats: int = 5) -> Dict[str, Any]:
    """One evaluation (J and dJ/dx) of set 1 on the IRB140 with a 150 mm tool, against 10 primitives, with
    and without the clearance term: the best of ``repeats`` of each (CPU time of the evaluating thread) [s]
    and their ratio."""
    import time
    robot = _core.Robot.preset("irb140").with_tool(np.array([0.0, 0.0, 0.15]), np.zeros(3))
    q = np.asarray(__import__("pathopt").read_program(os.path.join(os.path.dirname(__file__), "data", "irb140_set1_targets.csv"), robot=robot), dtype=float)
    sc = _core.Scene()
    obs = []
    for i in range(10):
        a = 2 * math.pi * i / 10
        c = np.array([0.7 * math.cos(a), 0.7 * math.sin(a), 0.2 + 0.08 * i])
        kind = i % 3
        shape = (_core.Shape.sphere(0.08, c) if kind == 0 else
                 _core.Shape.box(np.array([0.15, 0.1, 0.2]), np.asarray(_core.pose_xyz_rpy(c, np.zeros(3)))) if kind == 1
                 else _core.Shape.cylinder(0.06, 0.3, np.asarray(_core.pose_xyz_rpy(c, np.zeros(3)))))
        obs.append(_core.Obstacle(f"o{i}", shape))
    sc.obstacles = obs
    body, _, _ = arm_body(robot, "irb140")
    model = _core.CollisionModel(robot, body, sc)
    po = _core.recommended_problem_options()
    plain = _core.Problem(robot, q, po)
    po.collision = model
    withc = _core.Problem(robot, q, po)
    x = np.asarray(plain.initial_nodes())

    def once(p):  # the CPU time of this thread (the evaluation runs in it): a busy machine does not count
        t = time.thread_time()
        p.evaluate_with_gradient(x)
        return time.thread_time() - t
    once(plain), once(withc)
    # alternated, so that what a busy machine does to caches hits both alike; the best of each
    times = [(once(plain), once(withc)) for _ in range(repeats)]
    t0, t1 = min(t for t, _ in times), min(t for _, t in times)
    return {"spheres": len(model.spheres), "obstacles": len(obs), "without_s": t0, "with_s": t1, "ratio": t1 / t0,
            "samples_length": int(plain.samples_per_evaluation), "clearance_density": int(po.clearance.density)}
