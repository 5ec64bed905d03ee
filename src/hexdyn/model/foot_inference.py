"""The foot point of a leg whose URDF has no foot frame, from the last link's geometry.

Many published descriptions end a leg at its last joint: the foot exists only as geometry on
the shank (a collision sphere at the tip, a cylinder, a mesh). The shank's origin is then the
knee or ankle axis, never a contact point. For such a leg the foot is, in this order:

1. the centre of a collision sphere at the tip: the sphere farthest from the link's origin,
   not around it (its centre farther than its radius from the origin) and at least half as
   far out as the link's farthest collision primitive;
2. the distal end of the link's collision primitives (box, cylinder, capsule), else of its
   visual ones: of each, the centre of the end face (a box: along its longest side; a cylinder
   or capsule: along its axis, a capsule's cap tip) farther from the link's origin; the
   farthest of these;
3. the same distal end of the bounding box of the link's mesh, where the mesh file is found;
4. else nothing, and the caller raises a ``ModelError`` naming the leg and the fix (a leg
   map's ``foot_offset``).

"Farthest" is measured from the link's origin (the last joint), ties broken by the distance
from the leg's hip. Every shape is read from the link and the links fixed to it (they move as
one body), each placed in the last joint's frame.

Mesh files are untrusted input: only STL, OBJ and DAE files, each at most
:data:`MAX_MESH_BYTES`, found on the local file system (a path relative to the URDF, an
absolute path, ``file://``, or ``package://NAME/...`` under a folder named ``NAME`` among the
URDF's ancestors or their children, or under the folders the caller names); a URL with any
other scheme is not fetched. They are read with trimesh (a declared dependency).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError
from hexdyn.model.urdf_values import MAX_LENGTH_M

if TYPE_CHECKING:  # pragma: no cover
    from hexdyn.model.robot import Leg, Robot

#: Largest mesh file read for a foot, bytes.
MAX_MESH_BYTES = 32_000_000
#: Mesh formats read for a foot (trimesh reads DAE only with pycollada installed).
MESH_SUFFIXES = (".stl", ".obj", ".dae")
#: How many folders up from the URDF a ``package://`` name is looked for.
PACKAGE_SEARCH_DEPTH = 6
#: Tolerance of "equally far", m.
_TIE_M = 1e-6


@dataclass(frozen=True)
class FootPoint:
    """Where a leg's foot is and how it was found.

    Attributes:
        point_joint_m: the foot point in the last joint's frame, m, (3,).
        source: where it came from, e.g. ``"centre of the collision sphere (radius 0.020 m)
            of link 'FL_shank'"``.
    """

    point_joint_m: np.ndarray
    source: str


@dataclass(frozen=True)
class _Shape:
    """One ``<collision>`` or ``<visual>`` shape, placed in the last joint's frame."""

    link: str
    tag: str
    kind: str
    placement: pin.SE3
    radius_m: float = 0.0
    length_m: float = 0.0
    size_m: np.ndarray | None = None
    mesh: str = ""
    scale: np.ndarray | None = None


def _numbers(text: str, count: int, what: str, link: str, path: Path) -> np.ndarray:
    parts = text.split()
    try:
        values = np.array([float(p) for p in parts], dtype=float)
    except ValueError:
        values = np.array([])
    if values.size != count or not np.all(np.isfinite(values)):
        raise ModelError(
            f"{path.name}: link {link!r}: {what} must be {count} finite number(s), got {text!r}"
        )
    if np.any(np.abs(values) > MAX_LENGTH_M):
        raise ModelError(
            f"{path.name}: link {link!r}: {what} {text!r} is beyond {MAX_LENGTH_M:g} m"
        )
    return values


def _placement(element: ET.Element, link: str, path: Path) -> pin.SE3:
    origin = element.find("origin")
    xyz, rpy = np.zeros(3), np.zeros(3)
    if origin is not None:
        if "xyz" in origin.attrib:
            xyz = _numbers(origin.attrib["xyz"], 3, "origin xyz", link, path)
        if "rpy" in origin.attrib:
            rpy = _numbers(origin.attrib["rpy"], 3, "origin rpy", link, path)
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _sizes(text: str, count: int, what: str, link: str, path: Path) -> np.ndarray:
    """:func:`_numbers` of a shape's radius, length or size: each >= 0 (m)."""
    values = _numbers(text, count, what, link, path)
    if np.any(values < 0.0):
        raise ModelError(
            f"{path.name}: link {link!r}: {what} must be >= 0 m, got {text!r}; fix the URDF "
            "or give the leg's foot_offset in a leg map"
        )
    return values


def _shape(element: ET.Element, tag: str, link: str, frame: pin.SE3, path: Path) -> _Shape | None:
    geometry = element.find("geometry")
    if geometry is None or len(geometry) == 0:
        return None
    node = geometry[0]
    placement = frame * _placement(element, link, path)
    attr = node.attrib
    what = f"<{tag}> <{node.tag}>"
    if node.tag == "sphere" and "radius" in attr:
        radius = float(_sizes(attr["radius"], 1, f"{what} radius", link, path)[0])
        return _Shape(link, tag, "sphere", placement, radius_m=radius)
    if node.tag in ("cylinder", "capsule") and "radius" in attr and "length" in attr:
        radius = float(_sizes(attr["radius"], 1, f"{what} radius", link, path)[0])
        length = float(_sizes(attr["length"], 1, f"{what} length", link, path)[0])
        return _Shape(link, tag, node.tag, placement, radius_m=radius, length_m=length)
    if node.tag == "box" and "size" in attr:
        size = _sizes(attr["size"], 3, f"{what} size", link, path)
        return _Shape(link, tag, "box", placement, size_m=size)
    if node.tag == "mesh" and attr.get("filename"):
        scale = np.ones(3)
        if "scale" in attr:
            parts = attr["scale"].split()
            scale = _numbers(attr["scale"], len(parts) if len(parts) in (1, 3) else 3,
                             f"{what} scale", link, path) * np.ones(3)
        return _Shape(link, tag, "mesh", placement, mesh=attr["filename"], scale=scale)
    return None


def link_shapes(
    xml: ET.Element, links: Sequence[tuple[str, pin.SE3]], path: Path
) -> list[_Shape]:
    """The collision and visual shapes of links, placed in their joint's frame.

    Args:
        xml: the URDF document.
        links: ``(link, placement of the link in the joint frame)``, e.g. the links of one
            moving body (:func:`hexdyn.model.inertias.body_links`).
        path: the URDF, for the messages.

    Raises:
        ModelError: a number of a shape that does not parse or is not finite.
    """
    elements = {element.attrib.get("name"): element for element in xml.findall("link")}
    shapes = []
    for link, frame in links:
        element = elements.get(link)
        if element is None:
            continue
        for tag in ("collision", "visual"):
            for item in element.findall(tag):
                shape = _shape(item, tag, link, frame, path)
                if shape is not None:
                    shapes.append(shape)
    return shapes


def _box_end(centre: pin.SE3, half: np.ndarray) -> list[np.ndarray]:
    """The two end-face centres of a box along its longest side, joint frame."""
    axis = int(np.argmax(half))
    offset = np.zeros(3)
    offset[axis] = half[axis]
    return [centre.act(offset), centre.act(-offset)]


def _ends(shape: _Shape) -> list[np.ndarray]:
    """The candidate distal points of a primitive, joint frame."""
    if shape.kind == "box" and shape.size_m is not None:
        return _box_end(shape.placement, shape.size_m / 2)
    if shape.kind in ("cylinder", "capsule"):
        reach = shape.length_m / 2 + (shape.radius_m if shape.kind == "capsule" else 0.0)
        tip = np.array([0.0, 0.0, reach])
        return [shape.placement.act(tip), shape.placement.act(-tip)]
    if shape.kind == "sphere":
        return [np.asarray(shape.placement.translation, dtype=float)]
    return []


def _farthest(points: list[tuple[np.ndarray, str]], hip: np.ndarray) -> tuple[np.ndarray, str]:
    best = max(
        points,
        key=lambda item: (
            round(float(np.linalg.norm(item[0])) / _TIE_M),
            float(np.linalg.norm(item[0] - hip)),
        ),
    )
    return np.asarray(best[0], dtype=float), best[1]


def _describe(shape: _Shape) -> str:
    if shape.kind == "sphere":
        return f"the {shape.tag} sphere (radius {shape.radius_m:.3f} m) of link {shape.link!r}"
    return f"the {shape.tag} {shape.kind} of link {shape.link!r}"


def _tip_sphere(shapes: list[_Shape], hip: np.ndarray) -> FootPoint | None:
    collisions = [s for s in shapes if s.tag == "collision"]
    spheres = [
        s for s in collisions
        if s.kind == "sphere" and np.linalg.norm(s.placement.translation) > s.radius_m
    ]
    if not spheres:
        return None
    reach = max(
        (float(np.linalg.norm(p)) for s in collisions if s.kind != "sphere" for p in _ends(s)),
        default=0.0,
    )
    point, label = _farthest(
        [(np.asarray(s.placement.translation), _describe(s)) for s in spheres], hip
    )
    if np.linalg.norm(point) < 0.5 * reach:
        return None
    return FootPoint(point, f"centre of {label}")


def _primitive_end(shapes: list[_Shape], hip: np.ndarray, tag: str) -> FootPoint | None:
    ends = [
        (point, _describe(s))
        for s in shapes
        if s.tag == tag and s.kind in ("box", "cylinder", "capsule")
        for point in _ends(s)
    ]
    if not ends:
        return None
    point, label = _farthest(ends, hip)
    return FootPoint(point, f"distal end of {label}")


def resolve_mesh(
    filename: str, urdf_path: Path, mesh_dirs: Sequence[Path] = ()
) -> tuple[Path | None, str]:
    """The local file of a URDF mesh reference, or None and why it is not found.

    Args:
        filename: the ``<mesh filename>``: a path, ``file://...`` or ``package://NAME/...``.
        urdf_path: the URDF (relative paths and package names are looked for from its folder).
        mesh_dirs: more folders holding packages (``DIR/NAME/...``) or the files themselves.
    """
    folder = urdf_path.resolve().parent
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        package, _, inner = rest.partition("/")
        candidates = []
        ancestors = [folder, *list(folder.parents)[:PACKAGE_SEARCH_DEPTH]]
        for base in [*map(Path, mesh_dirs), *ancestors]:
            if base.name == package:
                candidates.append(base / inner)
            candidates.append(base / package / inner)
        candidates += [Path(base) / inner for base in mesh_dirs]
    elif filename.startswith("file://"):
        candidates = [Path(filename[len("file://"):])]
    elif "://" in filename:
        return None, f"{filename!r} is a URL (hexdyn reads only local mesh files)"
    else:
        given = Path(filename)
        candidates = [given if given.is_absolute() else folder / given]
    for candidate in candidates:
        if candidate.is_file():
            return candidate, ""
    return None, f"mesh {filename!r} not found"


def mesh_bounds(path: Path) -> tuple[np.ndarray | None, str]:
    """The axis-aligned bounds (2, 3) of a mesh file in its own frame, or None and why."""
    if path.suffix.lower() not in MESH_SUFFIXES:
        return None, f"mesh {path.name}: only {', '.join(MESH_SUFFIXES)} files are read"
    size = path.stat().st_size
    if size > MAX_MESH_BYTES:
        return None, (
            f"mesh {path.name} is {size / 1e6:.3g} MB, above the {MAX_MESH_BYTES / 1e6:g} MB "
            "read for a foot"
        )
    try:
        import trimesh

        loaded = trimesh.load(str(path), force="mesh", process=False)
        bounds = np.asarray(loaded.bounds, dtype=float)
    except Exception as exc:  # trimesh raises many kinds on a bad file
        return None, f"mesh {path.name} cannot be read: {type(exc).__name__}: {exc}"[:300]
    if bounds.shape != (2, 3) or not np.all(np.isfinite(bounds)):
        return None, f"mesh {path.name} has no finite vertices"
    return bounds, ""


def _mesh_end(
    shapes: list[_Shape], hip: np.ndarray, urdf_path: Path, mesh_dirs: Sequence[Path]
) -> tuple[FootPoint | None, list[str]]:
    problems = []
    ends = []
    for shape in shapes:
        if shape.kind != "mesh":
            continue
        file, why = resolve_mesh(shape.mesh, urdf_path, mesh_dirs)
        if file is None:
            problems.append(why)
            continue
        bounds, why = mesh_bounds(file)
        if bounds is None:
            problems.append(why)
            continue
        scale = shape.scale if shape.scale is not None else np.ones(3)
        lo, hi = np.sort(np.stack([bounds[0] * scale, bounds[1] * scale]), axis=0)
        centre = shape.placement * pin.SE3(np.eye(3), (lo + hi) / 2)
        label = f"the bounding box of {shape.tag} mesh {file.name} of link {shape.link!r}"
        ends += [(point, label) for point in _box_end(centre, (hi - lo) / 2)]
    if not ends:
        return None, problems
    point, label = _farthest(ends, hip)
    return FootPoint(point, f"distal end of {label}"), problems


def infer_foot(
    xml: ET.Element,
    links: Sequence[tuple[str, pin.SE3]],
    hip_joint_m: np.ndarray,
    urdf_path: Path,
    mesh_dirs: Sequence[Path] = (),
) -> tuple[FootPoint | None, list[str]]:
    """The foot point of a leg from its last body's geometry (the module's rules).

    Args:
        xml: the URDF document.
        links: the links of the leg's last moving body and their placements in its joint's
            frame.
        hip_joint_m: the leg's hip (first joint) in that frame at the neutral pose, m, (3,)
            (breaks ties between equally distal points).
        urdf_path: the URDF, for relative mesh paths and the messages.
        mesh_dirs: more folders to look for meshes in.

    Returns:
        The foot point (None if the geometry gives none) and why meshes were not used.
    """
    shapes = link_shapes(xml, links, urdf_path)
    hip = np.asarray(hip_joint_m, dtype=float)
    found = _tip_sphere(shapes, hip)
    for tag in ("collision", "visual"):
        found = found or _primitive_end(shapes, hip, tag)
    if found is not None:
        return found, []
    return _mesh_end(shapes, hip, urdf_path, mesh_dirs)


def foot_frame_name(model: pin.Model, link: str) -> str:
    """A frame name for the inferred foot of ``link`` not yet in the model."""
    name = f"{link}_foot"
    taken = {frame.name for frame in model.frames}
    index = 1
    while name in taken:
        index += 1
        name = f"{link}_foot{index}"
    return name


def add_foot_frame(model: pin.Model, name: str, joint: int, point_joint_m: np.ndarray) -> int:
    """Add an operational frame at a foot point of a joint's body; its index.

    Args:
        model: the model (changed in place).
        name: the frame's name.
        joint: the parent joint.
        point_joint_m: the point in the joint's frame, m, (3,).
    """
    placement = pin.SE3(np.eye(3), np.asarray(point_joint_m, dtype=float))
    parent_frame = next(
        (i for i, f in enumerate(model.frames) if int(f.parentJoint) == joint
         and f.type == pin.FrameType.JOINT),
        0,
    )
    frame = pin.Frame(name, joint, parent_frame, placement, pin.FrameType.OP_FRAME)
    return int(model.addFrame(frame, False))


def added_foot_links(model: pin.Model, legs: Sequence[Leg]) -> list[tuple[str, str, np.ndarray]]:
    """The feet hexdyn added as operational frames, as links of the URDF would be.

    Returns:
        ``(foot frame name, the link of its joint's body, point in that link's frame (3,), m)``
        per leg whose foot frame is one hexdyn added.
    """
    out = []
    for leg in legs:
        frame = model.frames[leg.foot_frame_id]
        if frame.type != pin.FrameType.OP_FRAME:
            continue
        joint = int(frame.parentJoint)
        body = next(
            (f for f in model.frames if f.type == pin.FrameType.BODY
             and int(f.parentJoint) == joint and int(f.parentFrame) > 0
             and model.frames[int(f.parentFrame)].type == pin.FrameType.JOINT),
            None,
        )
        if body is None:  # pragma: no cover - a moving joint always has a child link
            continue
        point = np.asarray(body.placement.actInv(frame.placement.translation), dtype=float)
        out.append((frame.name, body.name, point))
    return out


def add_foot_links(root: ET.Element, robot: Robot) -> None:
    """Add each foot hexdyn inferred to a URDF document as a massless link on a fixed joint.

    For engines that read the URDF again (MuJoCo): the foot becomes a body of its own there,
    named as the Pinocchio foot frame.

    Args:
        root: the ``<robot>`` element (changed in place).
        robot: the robot whose feet are added.
    """
    for name, parent, point in added_foot_links(robot.model, robot.legs):
        ET.SubElement(root, "link", {"name": name})
        joint = ET.SubElement(root, "joint", {"name": f"{name}_fixed", "type": "fixed"})
        ET.SubElement(joint, "parent", {"link": parent})
        ET.SubElement(joint, "child", {"link": name})
        ET.SubElement(
            joint, "origin", {"xyz": " ".join(repr(float(x)) for x in point), "rpy": "0 0 0"}
        )


__all__ = [
    "MAX_MESH_BYTES",
    "FootPoint",
    "add_foot_frame",
    "add_foot_links",
    "foot_frame_name",
    "infer_foot",
    "resolve_mesh",
]
