"""The cell file: obstacles around the robot, in its base frame, and the clearance the arm must keep.

A cell file is YAML, every number in its declared units::

    units: {length: mm, angle: deg}     # mm | m, deg | rad
    clearance: 10                       # optional, default 10 mm
    obstacles:
      - {name: table,  box: {size: [800, 600, 40]},          pose: [600, 0, 280, 0, 0, 0]}
      - {name: column, cylinder: {radius: 80, length: 1200}, pose: [-400, 300, 600, 0, 0, 0]}
      - {name: ball,   sphere: {radius: 50},                 pose: [500, -200, 500]}
      - {name: floor,  plane: {normal: [0, 0, 1], offset: 0}}   # solid where normal . p < offset
      - {name: jig,    mesh: {file: jig.stl, scale: 1},      pose: [x, y, z, rx, ry, rz]}

``pose`` is x, y, z (lengths) and optionally rx, ry, rz (angles): fixed-axis rotations about x, then
y, then z (URDF's ``rpy``); a box is centred on its pose, a cylinder's axis is its pose's z (centred).
A mesh ``file`` (STL binary or ASCII, OBJ: read by assimp) is relative to the cell file; ``scale``
multiplies its coordinates, which are then in the file's length unit (default scale 1). A mesh must
be closed (every edge shared by two triangles). Every problem is one line ``FILE:LINE: field: what``
(:class:`pathopt.InputError`).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import yaml

from pathopt import _core
from pathopt._io import InputError, file_problem, load_yaml_mapping, mapping_nodes, read_text, yaml_line

__all__ = ["CellFile", "DEFAULT_CLEARANCE_MM", "SHAPE_KEYS", "load_scene"]

#: The clearance when the cell file gives none [mm].
DEFAULT_CLEARANCE_MM = 10.0

#: The shape keys of an obstacle and their parameters.
SHAPE_KEYS = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",),
              "plane": ("normal", "offset"), "mesh": ("file", "scale")}

#: A length in metres above which a file declared in metres is surely in millimetres [m] (and below
#: which, in a file declared in millimetres, every size looks like metres [mm]).
_UNIT_SUSPECT_M = 100.0
_UNIT_SUSPECT_MM = 1.0


@dataclass
class CellFile:
    """A read cell file: the core's :class:`pathopt.Scene` (metres) and where each obstacle is."""
    path: str
    scene: Any                      #: :class:`pathopt._core.Scene`
    lines: Dict[str, int] = field(default_factory=dict)   #: obstacle name -> its line
    units: Dict[str, str] = field(default_factory=dict)
    clearance_mm: float = DEFAULT_CLEARANCE_MM

    @property
    def names(self) -> List[str]:
        return [o.name for o in self.scene.obstacles]


class _Reader:
    def __init__(self, path: str):
        self.path = path

    def fail(self, reason: str, node: Optional[yaml.Node], fld: str):
        raise InputError(reason, path=self.path, line=None if node is None else yaml_line(node), field=fld)

    def number(self, node: yaml.Node, fld: str, *, positive: bool = False, value: Any = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"expected a number, got {value!r}", node, fld)
        x = float(value)
        if not math.isfinite(x):
            self.fail(f"must be a finite number, got {value!r}", node, fld)
        if positive and not x > 0:
            self.fail(f"must be > 0, got {value!r}", node, fld)
        return x

    def numbers(self, node: yaml.Node, value: Any, fld: str, counts: Tuple[int, ...], *, positive=False) -> List[float]:
        if not isinstance(value, list) or len(value) not in counts:
            want = " or ".join(str(c) for c in counts)
            self.fail(f"expected a list of {want} numbers, got {value!r}", node, fld)
        items = node.value if isinstance(node, yaml.SequenceNode) else [node] * len(value)
        return [self.number(n, f"{fld}[{i}]", positive=positive, value=v) for i, (n, v) in enumerate(zip(items, value))]


def load_scene(path: str) -> CellFile:
    """Read and check the cell file ``path`` (see the module docstring): every obstacle built in the
    robot's base frame in metres, meshes read and checked. Raises :class:`pathopt.InputError`."""
    name = os.fspath(path)
    text = read_text(name, "cell file")
    data, root = load_yaml_mapping(text, name, what="cell file", expected="units, clearance, obstacles")
    r = _Reader(name)
    keys = mapping_nodes(root)
    for k, (kn, _) in keys.items():
        if k not in ("units", "clearance", "obstacles", "description", "name"):
            r.fail("unknown key (expected units, clearance, obstacles)", kn, k)
    if "units" not in keys:
        r.fail("required key is missing (units: {length: mm, angle: deg})", root, "units")
    un, uv = keys["units"][1], data["units"]
    if not isinstance(uv, dict):
        r.fail("expected {length: mm|m, angle: deg|rad}", un, "units")
    for k in uv:
        if k not in ("length", "angle"):
            r.fail("unknown key (expected length, angle)", un, f"units.{k}")
    if uv.get("length") not in ("mm", "m"):
        r.fail(f"expected mm or m, got {uv.get('length')!r}", un, "units.length")
    if uv.get("angle") not in ("deg", "rad"):
        r.fail(f"expected deg or rad, got {uv.get('angle')!r}", un, "units.angle")
    mm, deg = uv["length"] == "mm", uv["angle"] == "deg"
    to_m = (lambda x: x / 1000.0) if mm else float
    to_rad = math.radians if deg else float
    clearance = DEFAULT_CLEARANCE_MM if mm else DEFAULT_CLEARANCE_MM / 1000.0
    if "clearance" in keys:
        clearance = r.number(keys["clearance"][1], "clearance", value=data["clearance"])
        if clearance < 0:
            r.fail(f"must be >= 0, got {data['clearance']!r}", keys["clearance"][1], "clearance")
    scene = _core.Scene()
    scene.clearance = to_m(clearance)
    out = CellFile(path=name, scene=scene, units=dict(uv), clearance_mm=to_m(clearance) * 1000.0)
    if "obstacles" not in keys:
        r.fail("required key is missing (a list of obstacles)", root, "obstacles")
    on, ov = keys["obstacles"][1], data["obstacles"]
    if ov is None:
        ov = []
    if not isinstance(ov, list) or not isinstance(on, (yaml.SequenceNode, yaml.ScalarNode)):
        r.fail("expected a list of obstacles", on, "obstacles")
    obstacles = []
    sizes: List[Tuple[float, yaml.Node, str]] = []  # every length as written, for the unit check
    for i, (node, item) in enumerate(zip(getattr(on, "value", []), ov)):
        where = f"obstacles[{i}]"
        if not isinstance(item, dict):
            r.fail("expected a mapping {name: ..., SHAPE: {...}, pose: [...]}", node, where)
        m = mapping_nodes(node)
        shapes = [k for k in item if k in SHAPE_KEYS]
        for k in item:
            if k not in SHAPE_KEYS and k not in ("name", "pose"):
                r.fail(f"unknown key (expected name, pose and one shape of {', '.join(SHAPE_KEYS)})", m[k][0],
                       f"{where}.{k}")
        if len(shapes) != 1:
            r.fail(f"needs exactly one shape key of {', '.join(SHAPE_KEYS)}, got "
                   f"{', '.join(shapes) if shapes else 'none'}", node, where)
        kind = shapes[0]
        oname = item.get("name", f"{kind}{i + 1}")
        if not isinstance(oname, str) or not oname:
            r.fail("expected a non-empty text", m.get("name", (node, node))[1], f"{where}.name")
        if oname in out.lines:
            r.fail(f"duplicate obstacle name (first on line {out.lines[oname]})", m.get("name", (node, node))[1],
                   f"{where}.name")
        out.lines[oname] = yaml_line(node)
        where = f"obstacles[{i}] ({oname})"
        sn, sv = m[kind][1], item[kind]
        if not isinstance(sv, dict):
            r.fail(f"expected a mapping of {', '.join(SHAPE_KEYS[kind])}", sn, f"{where}.{kind}")
        sm = mapping_nodes(sn)
        for k in sv:
            if k not in SHAPE_KEYS[kind]:
                r.fail(f"unknown key (a {kind} has {', '.join(SHAPE_KEYS[kind])})", sm[k][0], f"{where}.{kind}.{k}")
        required = {"mesh": ("file",), "plane": ("normal",)}.get(kind, SHAPE_KEYS[kind])
        for k in required:
            if k not in sv:
                r.fail("required key is missing", sn, f"{where}.{kind}.{k}")
        pose = np.eye(4)
        if "pose" in item:
            if kind == "plane":
                r.fail("a plane has no pose (give its normal and offset)", m["pose"][1], f"{where}.pose")
            p = r.numbers(m["pose"][1], item["pose"], f"{where}.pose", (3, 6))
            for v, n in zip(p[:3], getattr(m["pose"][1], "value", [])):
                sizes.append((abs(v), n, f"{where}.pose"))
            xyz = np.array([to_m(v) for v in p[:3]])
            rpy = np.array([to_rad(v) for v in p[3:]] or [0.0, 0.0, 0.0])
            pose = np.asarray(_core.pose_xyz_rpy(xyz, rpy))
        elif kind != "plane":
            r.fail("required key is missing (x, y, z[, rx, ry, rz])", node, f"{where}.pose")
        f = lambda k: f"{where}.{kind}.{k}"  # noqa: E731
        if kind == "box":
            size = r.numbers(sm["size"][1], sv["size"], f("size"), (3,), positive=True)
            sizes += [(v, sm["size"][1], f("size")) for v in size]
            shape = _core.Shape.box(np.array([to_m(v) for v in size]), pose)
        elif kind == "sphere":
            rad = r.number(sm["radius"][1], f("radius"), positive=True, value=sv["radius"])
            sizes.append((rad, sm["radius"][1], f("radius")))
            shape = _core.Shape.sphere(to_m(rad), pose[:3, 3])
        elif kind == "cylinder":
            rad = r.number(sm["radius"][1], f("radius"), positive=True, value=sv["radius"])
            length = r.number(sm["length"][1], f("length"), positive=True, value=sv["length"])
            sizes += [(rad, sm["radius"][1], f("radius")), (length, sm["length"][1], f("length"))]
            shape = _core.Shape.cylinder(to_m(rad), to_m(length), pose)
        elif kind == "plane":
            normal = r.numbers(sm["normal"][1], sv["normal"], f("normal"), (3,))
            if math.sqrt(sum(v * v for v in normal)) == 0:
                r.fail("the normal must not be zero", sm["normal"][1], f("normal"))
            off = r.number(sm["offset"][1], f("offset"), value=sv["offset"]) if "offset" in sv else 0.0
            shape = _core.Shape.plane(np.array(normal, dtype=float), to_m(off))
        else:  # mesh
            fn, fv = sm["file"][1], sv["file"]
            if not isinstance(fv, str) or not fv:
                r.fail(f"expected a file name, got {fv!r}", fn, f("file"))
            scale = r.number(sm["scale"][1], f("scale"), positive=True, value=sv["scale"]) if "scale" in sv else 1.0
            file = fv if os.path.isabs(fv) else os.path.join(os.path.dirname(os.path.abspath(name)), fv)
            why = file_problem(file)
            if why is not None:
                r.fail(f"mesh file {fv} {why}", fn, f("file"))
            try:
                mesh = _core.load_mesh(file, to_m(scale))
            except _core.Error as e:
                r.fail(str(e).replace(file, fv), fn, f("file"))
            ext = np.ptp(np.asarray(mesh.vertices), axis=0) / to_m(1.0)
            sizes += [(float(v), fn, f("file")) for v in ext if v > 0]
            shape = _core.Shape.from_mesh(mesh, pose)
        obstacles.append(_core.Obstacle(oname, shape))
    # A cell in other units than it declares: a size of kilometres in metres, of micrometres in millimetres.
    lengths = [s for s in sizes if s[0] > 0]
    if lengths and not mm and max(s[0] for s in lengths) > _UNIT_SUSPECT_M:
        v, node, fld = max(lengths, key=lambda s: s[0])
        r.fail(f"{v:g} m: the file declares metres (units.length: m) but its numbers look like millimetres",
               node, fld)
    sized = [s for s in sizes if "pose" not in s[2]]
    if sized and mm and max(s[0] for s in sized) < _UNIT_SUSPECT_MM:
        v, node, fld = max(sized, key=lambda s: s[0])
        r.fail(f"every size is below 1 mm (largest {v:g} mm): the file declares millimetres "
               "(units.length: mm) but its numbers look like metres", node, fld)
    scene.obstacles = obstacles
    return out
