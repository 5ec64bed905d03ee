"""The Meshcat scene of a replay: objects, materials, camera and one animation clip per object.

:func:`draw_scene` sends everything to a ``meshcat.Visualizer`` (live, through the loopback
server, or recorded for the HTML export). The scene tree::

    /meshcat/robot/<geometry>            the URDF visuals, animated (position, quaternion)
    /meshcat/skeleton/<piece>            the skeleton, where meshes are missing (same tracks)
    /meshcat/ground                      a square of floor under the feet' track
    /meshcat/ground_grid                 grid lines on it, at the support feet's height
    /meshcat/forces/<leg>/shaft|head     force arrows of the support feet (scale = |F|)
    /meshcat/friction_cones/<leg>        friction cones of half-angle atan(mu)
    /meshcat/support_polygon/edge<k>     the support polygon, one segment per corner
    /meshcat/com_projection              the centre of mass projected on the ground
    /meshcat/payload                     with a payload: a cube fixed to the trunk, animated
    /meshcat/simulated/<geometry>        with a simulation: the simulated robot, ghosted
    /meshcat/contact_forces/<leg>/...    with a simulation: MuJoCo's contact forces

Each animated object gets its own clip of tracks with keyframes in seconds
(``times``/``values`` arrays, float32, three.js ``KeyframeTrack`` format). Visibility tracks
(``.visible``) have keys only where a leg switches between swing and support. Every clip
ends on the last frame, so all clips loop in step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hexdyn.errors import ViewerError
from hexdyn.rotations import (
    matrix_quaternions,
    quaternion_matrices,
    shortest_arc_quaternions,
    z_onto_quaternions,
    zyx_rotations,
)
from hexdyn.viz.frames import ReplayFrames

# Colours of the overlays (RGB in [0, 1]); the legend in the page uses the same ones.
FORCE_RGB = (0.85, 0.10, 0.15)
CONE_RGB = (0.15, 0.75, 0.30)
CONE_OPACITY = 0.30
POLYGON_RGB = (1.00, 0.85, 0.10)
COM_RGB = (0.80, 0.15, 0.80)
GROUND_RGB = (0.80, 0.82, 0.85)
GROUND_OPACITY = 0.6
GRID_RGB = (0.35, 0.37, 0.40)
#: The simulated robot: one tint, translucent, over the planned one; MuJoCo's forces.
GHOST_RGB = (0.20, 0.45, 0.95)
GHOST_OPACITY = 0.45
CONTACT_FORCE_RGB = (0.10, 0.25, 0.85)
#: The payload: a cube of this density (water's), centred on the payload's centre of mass.
PAYLOAD_RGB = (0.45, 0.30, 0.15)
PAYLOAD_DENSITY_KG_M3 = 1000.0

_INTERPOLATE_DISCRETE = 2300  # THREE.InterpolateDiscrete
_EXT_FLOAT32 = 0x17  # the Meshcat viewer's msgpack extension for a Float32Array
_X, _Z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ReplayStyle:
    """Sizes of the overlays of a replay.

    Attributes:
        force_scale_m_per_N: length of a force arrow per newton, m/N.
        cone_height_m: height of a friction cone, m (its radius is mu times that).
        marker_m: the size unit of the markers, m: arrow shaft radius is 0.01 of it, the
            centre-of-mass disc radius 0.025, the polygon's line radius 0.005.
    """

    force_scale_m_per_N: float
    cone_height_m: float
    marker_m: float

    @classmethod
    def for_frames(
        cls,
        frames: ReplayFrames,
        force_scale_m_per_N: float | None = None,
        cone_height_m: float | None = None,
    ) -> ReplayStyle:
        """Sizes that suit the robot.

        Marker size and cone height follow the robot's footprint; by default the largest
        foot force is drawn a quarter of the footprint long.
        """
        footprint = frames.footprint_m
        if force_scale_m_per_N is None:
            largest = frames.max_force_N
            force_scale_m_per_N = 0.25 * footprint / largest if largest > 0 else 0.01
        if cone_height_m is None:
            cone_height_m = 0.12 * footprint
        return cls(float(force_scale_m_per_N), float(cone_height_m), float(footprint))


# --------------------------------------------------------------------------- placements
def _translation(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def _turned(rotation: np.ndarray) -> np.ndarray:
    """The placement (4, 4) of a rotation (3, 3)."""
    out = np.eye(4)
    out[:3, :3] = rotation
    return out


def _rot_x(angle: float) -> np.ndarray:
    return _turned(zyx_rotations(0.0, 0.0, angle))


def _rot_z(angle: float) -> np.ndarray:
    return _turned(zyx_rotations(angle, 0.0, 0.0))


def _color(rgb: tuple[float, ...]) -> int:
    r, g, b = (round(255 * min(max(c, 0.0), 1.0)) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


# --------------------------------------------------------------------------- animation
class TrackAnimation:
    """A Meshcat animation built from arrays: one clip of keyframe tracks per object path.

    It has the ``lower()`` that ``meshcat.commands.SetAnimation`` calls, and so replaces
    ``meshcat.animation.Animation`` (which stores one Python dict per key) for long
    replays.
    """

    def __init__(self, t_s: np.ndarray) -> None:
        self.t_s = np.asarray(t_s, dtype=float)
        self._clips: dict[str, list[dict[str, Any]]] = {}

    @staticmethod
    def _floats(values: np.ndarray) -> Any:
        import umsgpack

        arr = np.ascontiguousarray(np.asarray(values, dtype="<f4").ravel())
        return umsgpack.Ext(_EXT_FLOAT32, arr.tobytes())

    def add(
        self,
        path: str,
        prop: str,
        jstype: str,
        values: np.ndarray,
        *,
        discrete: bool = False,
    ) -> None:
        """Key a property at every frame.

        Args:
            path: the object's path, e.g. ``"/meshcat/robot/trunk_0"``.
            prop: ``"position"``, ``"quaternion"`` or ``"scale"``.
            jstype: three.js track type, ``"vector3"`` or ``"quaternion"``.
            values: (F, 3) or (F, 4).
            discrete: hold each value until the next frame instead of interpolating.
        """
        track: dict[str, Any] = {
            "name": "." + prop,
            "type": jstype,
            "times": self._floats(self.t_s),
            "values": self._floats(values),
        }
        if discrete:
            track["interpolation"] = _INTERPOLATE_DISCRETE
        self._clips.setdefault(path, []).append(track)

    def add_visibility(self, path: str, visible: np.ndarray) -> None:
        """Key ``.visible`` where it changes (and at the first and last frame)."""
        visible = np.asarray(visible, dtype=bool)
        keys = [0]
        keys += [int(i) for i in np.flatnonzero(visible[1:] != visible[:-1]) + 1]
        if keys[-1] != len(visible) - 1:
            keys.append(len(visible) - 1)
        self._clips.setdefault(path, []).append(
            {
                "name": ".visible",
                "type": "boolean",
                "times": [float(self.t_s[k]) for k in keys],
                "values": [bool(visible[k]) for k in keys],
            }
        )

    def lower(self) -> list[dict[str, Any]]:
        """The ``animations`` field of Meshcat's ``set_animation`` command."""
        return [
            {"path": path, "clip": {"fps": 1.0, "name": "default", "tracks": tracks}}
            for path, tracks in self._clips.items()
        ]


# --------------------------------------------------------------------------- drawing
def _geometry_object(shape: Any) -> tuple[Any, np.ndarray] | None:
    """A Meshcat geometry for a :class:`~hexdyn.viz.frames.VisualShape`, and its transform.

    The transform takes the Meshcat geometry's own frame to Pinocchio's (cylinders: three.js
    y axis -> z; meshes: the URDF's scale).
    """
    import meshcat.geometry as mg

    kind, size = shape.kind, shape.size_m
    if kind == "box":
        return mg.Box(list(size)), np.eye(4)
    if kind == "sphere":
        return mg.Sphere(size[0]), np.eye(4)
    if kind == "ellipsoid":
        return mg.Sphere(1.0), np.diag([*size, 1.0])
    if kind in ("cylinder", "capsule"):  # a capsule is drawn as its cylinder
        return mg.Cylinder(size[1], size[0]), _rot_x(math.pi / 2)
    if kind == "cone":  # Pinocchio's cone: apex at +z
        return mg.Cylinder(size[1], radiusTop=0.0, radiusBottom=size[0]), _rot_x(math.pi / 2)
    if kind == "mesh":
        loaders = {
            ".obj": mg.ObjMeshGeometry,
            ".dae": mg.DaeMeshGeometry,
            ".stl": mg.StlMeshGeometry,
        }
        loader = loaders[shape.mesh_path.suffix.lower()]
        geometry = loader.from_file(str(shape.mesh_path))
        return geometry, np.diag([*shape.mesh_scale, 1.0])
    return None


def _material(rgb: tuple[float, ...], opacity: float = 1.0) -> Any:
    import meshcat.geometry as mg

    return mg.MeshPhongMaterial(color=_color(rgb), opacity=float(opacity))


def _camera(vis: Any, frames: ReplayFrames) -> None:
    """Aim the default camera at the middle of the walk, from the front right, above.

    Far enough back to see the robot and its overlays over the whole cycle.
    """
    points = np.concatenate(
        [frames.geometry_world[..., :3, 3].reshape(-1, 3), frames.foot_world.reshape(-1, 3)]
    )
    low, high = points.min(axis=0), points.max(axis=0)
    low[2] = min(low[2], frames.ground_z_m)
    centre = 0.5 * (low + high)
    centre[2] = frames.ground_z_m + 0.3 * (high[2] - low[2])
    extent = max(float(np.linalg.norm(high - low)), frames.footprint_m, 0.1)
    offset = np.array([0.55, -0.95, 0.6])
    offset *= 1.1 * extent / np.linalg.norm(offset)
    vis["/Cameras/default"].set_transform(_translation(*centre))
    # the camera's frame is three.js's y-up: world (x, y, z) = (a, -c, b)
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )


def _two_frames(frames: ReplayFrames) -> ReplayFrames:
    """A one-frame replay as two equal frames, so that its clips have a duration."""
    twice = {
        name: np.repeat(getattr(frames, name), 2, axis=0)
        for name in (
            "sample_index",
            "geometry_world",
            "foot_world",
            "contact",
            "force_world",
            "com_world",
            "support_polygon",
            "skeleton_world",
            "payload_world",
        )
    }
    return replace(frames, t_s=np.array([0.0, 1.0 / frames.fps]), **twice)  # type: ignore[arg-type]


_TINY = 1e-6  # scale of a hidden or zero-length marker (three.js dislikes a zero scale)


def _visual_geometry(shape: Any) -> tuple[Any, np.ndarray] | None:
    """:func:`_geometry_object`, with a mesh that cannot be read said as a ViewerError."""
    try:
        return _geometry_object(shape)
    except (OSError, UnicodeDecodeError) as exc:
        raise ViewerError(f"cannot read the mesh of visual {shape.name!r}: {exc}") from exc


def _draw_robot(
    vis: Any,
    names: tuple[str, str],
    frames: ReplayFrames,
    animation: TrackAnimation,
    *,
    tint: tuple[float, float, float] | None = None,
    opacity: float | None = None,
) -> None:
    """The URDF visuals under ``vis[names[0]]``, the skeleton's pieces (if any) under ``names[1]``.

    One animated node per visual or piece, the shape in its child ``shape``; ``tint`` and
    ``opacity`` replace every colour and opacity (the ghost).
    """
    robot, skeleton = names
    parts: list[tuple[str, tuple[Any, ...], np.ndarray, Callable[[Any], Any]]] = [
        (robot, frames.shapes, frames.geometry_world, _visual_geometry)
    ]
    if frames.skeleton:
        parts.append((skeleton, frames.skeleton, frames.skeleton_world, _skeleton_geometry))
    for name, pieces, world, geometry_of in parts:
        root = vis[name]
        for k, piece in enumerate(pieces):
            made = geometry_of(piece)
            if made is None:  # pragma: no cover - compute_frames keeps known kinds only
                continue
            geometry, intrinsic = made
            rgba = _recolor(piece.rgba, tint, opacity)
            _place(root[piece.name], geometry, intrinsic, rgba, world[:, k], animation)


def _recolor(
    rgba: tuple[float, ...], tint: tuple[float, float, float] | None, opacity: float | None
) -> tuple[float, ...]:
    """``rgba`` with its colour and opacity replaced where given."""
    rgb = tuple(tint) if tint is not None else tuple(rgba[:3])
    return (*rgb, opacity if opacity is not None else rgba[3])


def _place(
    node: Any,
    geometry: Any,
    intrinsic: np.ndarray,
    rgba: tuple[float, ...],
    placement: np.ndarray,
    animation: TrackAnimation,
) -> None:
    """One animated object: the shape in the node's child ``shape``, the node keyed per frame.

    Args:
        node: the object's Meshcat node.
        geometry: its Meshcat geometry.
        intrinsic: the geometry's frame in the node's, (4, 4).
        rgba: colour and opacity.
        placement: the node's world placement at each frame, (F, 4, 4).
        animation: the animation the tracks go into.
    """
    node["shape"].set_object(geometry, _material(rgba[:3], rgba[3]))
    node["shape"].set_transform(intrinsic)
    node.set_transform(placement[0])
    path = node.path.lower()
    animation.add(path, "position", "vector3", placement[:, :3, 3])
    animation.add(path, "quaternion", "quaternion", matrix_quaternions(placement[:, :3, :3]))


def _skeleton_geometry(piece: Any) -> Any:
    """A Meshcat geometry for a :class:`~hexdyn.viz.skeleton.SkeletonPiece`, and its transform."""
    import meshcat.geometry as mg

    if piece.kind == "hull":
        return mg.TriangularMeshGeometry(piece.vertices_m, piece.faces), np.eye(4)
    if piece.kind == "sphere":
        return mg.Sphere(piece.size_m[0]), np.eye(4)
    return mg.Cylinder(piece.size_m[1], piece.size_m[0]), _rot_x(math.pi / 2)


def grid_step_m(extent_m: float) -> float:
    """A round grid spacing (1, 2 or 5 times a power of ten) giving about ten cells."""
    raw = max(extent_m, 1e-3) / 10.0
    power = 10.0 ** math.floor(math.log10(raw))
    return next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= raw)


def grid_lines(center_m: np.ndarray, extent_m: float, step_m: float) -> np.ndarray:
    """End points of a square grid's lines in the plane z = ``center_m[2]``, (3, 2 n_lines).

    Lines every ``step_m`` along x and y, on multiples of the step (world-fixed, so that
    the walk is seen moving over them), covering the square of side ``extent_m``.
    """
    half = 0.5 * extent_m
    low = np.floor((center_m[:2] - half) / step_m) * step_m
    high = np.ceil((center_m[:2] + half) / step_m) * step_m
    xs = np.arange(low[0], high[0] + 0.5 * step_m, step_m)
    ys = np.arange(low[1], high[1] + 0.5 * step_m, step_m)
    z = float(center_m[2])
    ends = [((x, low[1], z), (x, high[1], z)) for x in xs]
    ends += [((low[0], y, z), (high[0], y, z)) for y in ys]
    return np.asarray(ends, dtype=np.float32).reshape(-1, 3).T


def _tilt(normal: np.ndarray) -> np.ndarray:
    """The rotation (4, 4) turning +z onto the ground's normal (about the horizontal axis)."""
    return _turned(quaternion_matrices(z_onto_quaternions(np.asarray(normal, dtype=float))))


def _draw_ground(vis: Any, frames: ReplayFrames, style: ReplayStyle) -> None:
    """The ground under the feet: a grid at the support feet and a square of floor.

    Meshcat's own grid (20 m, at z = 0 of its root) is hidden: it lies at the world's zero,
    not under a robot whose feet stand elsewhere. hexdyn's grid is drawn in the robot's frame,
    in the ground plane through the support feet (tilted on a slope), over the feet' track
    plus a footprint of margin; the floor is a thin slab whose top is just below it, so that
    the grid and the support polygon stay on top.
    """
    import meshcat.geometry as mg

    vis["/Grid"].set_property("visible", False)
    center = np.asarray(frames.ground_center_m, dtype=float)
    place = _translation(*center) @ _tilt(frames.ground_normal_world)
    side = frames.ground_extent_m
    thickness = 0.004 * style.marker_m
    node = vis["ground"]
    node.set_object(mg.Box([side, side, thickness]), _material(GROUND_RGB, GROUND_OPACITY))
    node.set_transform(place @ _translation(0.0, 0.0, -0.75 * thickness))
    # the grid in the plane's own frame (x, y along it), at the world's multiples of the
    # step when level
    local_center = np.array([center[0], center[1], 0.0]) if _level(frames) else np.zeros(3)
    lines = grid_lines(local_center, side, grid_step_m(side))
    if not _level(frames):
        lines = (place[:3, :3] @ lines + center[:, None]).astype(np.float32)
    else:
        lines[2] = center[2]
    vis["ground_grid"].set_object(
        mg.LineSegments(mg.PointsGeometry(lines), mg.LineBasicMaterial(color=_color(GRID_RGB)))
    )


def _level(frames: ReplayFrames) -> bool:
    return bool(frames.ground_normal_world[2] > 1.0 - 1e-12)


def _draw_forces(
    root: Any,
    frames: ReplayFrames,
    style: ReplayStyle,
    animation: TrackAnimation,
    rgb: tuple[float, float, float] = FORCE_RGB,
) -> None:
    """Force arrows from the support feet, hidden in swing.

    A shaft (a unit cylinder along z, scaled to its length) and a head (a cone, shrunk for
    arrows shorter than it).
    """
    import meshcat.geometry as mg

    unit = style.marker_m
    head_len, head_radius = 0.04 * unit, 0.022 * unit
    feet = frames.foot_world
    magnitude = np.linalg.norm(frames.force_world, axis=-1)
    shown = frames.contact & (magnitude > 1e-9)
    direction = frames.force_world / np.maximum(magnitude, 1e-12)[..., None]
    direction[~shown] = (0.0, 0.0, 1.0)
    length = np.where(shown, magnitude * style.force_scale_m_per_N, 0.0)
    head = np.minimum(head_len, length)
    shaft = np.maximum(length - head, _TINY)
    quat = z_onto_quaternions(direction)
    material = _material(rgb)
    for leg_i, label in enumerate(frames.leg_labels):
        leg_node = root[label.replace(" ", "_")]
        shaft_node = leg_node["shaft"]
        shaft_node["shape"].set_object(mg.Cylinder(1.0, 0.01 * unit), material)
        shaft_node["shape"].set_transform(_translation(0, 0, 0.5) @ _rot_x(math.pi / 2))
        path = shaft_node.path.lower()
        animation.add(path, "position", "vector3", feet[:, leg_i])
        animation.add(path, "quaternion", "quaternion", quat[:, leg_i])
        scale = np.ones((frames.n_frames, 3))
        scale[:, 2] = shaft[:, leg_i]
        animation.add(path, "scale", "vector3", scale)
        animation.add_visibility(path, shown[:, leg_i])

        head_node = leg_node["head"]
        head_node["shape"].set_object(
            mg.Cylinder(head_len, radiusTop=0.0, radiusBottom=head_radius), material
        )
        head_node["shape"].set_transform(_translation(0, 0, head_len / 2) @ _rot_x(math.pi / 2))
        path = head_node.path.lower()
        base = feet[:, leg_i] + direction[:, leg_i] * (length - head)[:, leg_i, None]
        animation.add(path, "position", "vector3", base)
        animation.add(path, "quaternion", "quaternion", quat[:, leg_i])
        head_scale = np.maximum(head[:, leg_i] / head_len, _TINY)
        animation.add(path, "scale", "vector3", np.repeat(head_scale[:, None], 3, axis=1))
        animation.add_visibility(path, shown[:, leg_i])


def _draw_friction_cones(
    root: Any, frames: ReplayFrames, style: ReplayStyle, animation: TrackAnimation
) -> None:
    """Friction cones of half-angle atan(mu): apex at the foot, axis the ground's normal."""
    import meshcat.geometry as mg

    height = style.cone_height_m
    mu = float(frames.mu or 0.0)
    cone = mg.Cylinder(height, radiusTop=mu * height, radiusBottom=0.0)
    material = _material(CONE_RGB, CONE_OPACITY)
    for leg_i, label in enumerate(frames.leg_labels):
        node = root[label.replace(" ", "_")]
        node["shape"].set_object(cone, material)
        node["shape"].set_transform(_translation(0, 0, height / 2) @ _rot_x(math.pi / 2))
        node.set_transform(_tilt(frames.ground_normal_world))
        path = node.path.lower()
        animation.add(path, "position", "vector3", frames.foot_world[:, leg_i])
        animation.add_visibility(path, frames.contact[:, leg_i])


def _draw_support_polygon(
    root: Any, frames: ReplayFrames, style: ReplayStyle, animation: TrackAnimation
) -> None:
    """The support polygon as n_legs segments: edge k runs from corner k to corner k + 1.

    Its tracks hold each frame's value (the support feet stand still), so that an edge never
    sweeps across the ground when the polygon changes.
    """
    import meshcat.geometry as mg

    unit = style.marker_m
    feet, polygon = frames.foot_world, frames.support_polygon
    n_frames = frames.n_frames
    corners = (polygon >= 0).sum(axis=1)
    lift = np.array([0.0, 0.0, 0.002 * unit])  # above the grid
    material = _material(POLYGON_RGB)
    for k in range(frames.n_legs):
        start = np.zeros((n_frames, 3))
        end = np.zeros((n_frames, 3))
        visible = np.zeros(n_frames, dtype=bool)
        for f in range(n_frames):
            m = int(corners[f])
            n_edges = m if m >= 3 else (1 if m == 2 else 0)
            if k < n_edges:
                start[f] = feet[f, polygon[f, k]]
                end[f] = feet[f, polygon[f, (k + 1) % m]]
                visible[f] = True
            elif f > 0:  # hidden: stay where it was
                start[f], end[f] = start[f - 1], end[f - 1]
        vec = end - start
        length = np.linalg.norm(vec, axis=-1)
        along = vec / np.maximum(length, _TINY)[:, None]
        along[length <= _TINY] = (1.0, 0.0, 0.0)
        node = root[f"edge{k}"]
        node["shape"].set_object(mg.Cylinder(1.0, 0.005 * unit), material)
        node["shape"].set_transform(_translation(0.5, 0, 0) @ _rot_z(-math.pi / 2))
        path = node.path.lower()
        scale = np.ones((n_frames, 3))
        scale[:, 0] = np.maximum(length, _TINY)
        animation.add(path, "position", "vector3", start + lift, discrete=True)
        x_to_along = shortest_arc_quaternions(_X, along, _Z)  # -x: half a turn about z
        animation.add(path, "quaternion", "quaternion", x_to_along, discrete=True)
        animation.add(path, "scale", "vector3", scale, discrete=True)
        animation.add_visibility(path, visible)


def _draw_com(
    node: Any, frames: ReplayFrames, style: ReplayStyle, animation: TrackAnimation
) -> None:
    """The centre of mass projected on the ground, a flat disc."""
    import meshcat.geometry as mg

    unit = style.marker_m
    node["shape"].set_object(mg.Cylinder(0.004 * unit, 0.025 * unit), _material(COM_RGB))
    node["shape"].set_transform(_rot_x(math.pi / 2))
    ground = frames.com_world.copy()
    ground[:, 2] = frames.ground_height_m(ground[:, :2]) + 0.004 * unit
    animation.add(node.path.lower(), "position", "vector3", ground)


def payload_side_m(mass_kg: float) -> float:
    """Side of the cube that draws a payload: its volume at :data:`PAYLOAD_DENSITY_KG_M3`, m.

    1 kg is a cube of 0.1 m, 8 kg one of 0.2 m.
    """
    return float((mass_kg / PAYLOAD_DENSITY_KG_M3) ** (1.0 / 3.0))


def _draw_payload(node: Any, frames: ReplayFrames, animation: TrackAnimation) -> None:
    """The payload: a cube at its centre of mass, fixed to the trunk (placed and turned with it)."""
    import meshcat.geometry as mg

    side = payload_side_m(frames.payload_kg)
    rgba = (*PAYLOAD_RGB, 1.0)
    _place(node, mg.Box([side, side, side]), np.eye(4), rgba, frames.payload_world, animation)


def draw_scene(
    vis: Any,
    frames: ReplayFrames,
    style: ReplayStyle,
    *,
    loop: bool = True,
    play: bool = True,
    simulated: ReplayFrames | None = None,
) -> TrackAnimation:
    """Send a replay's objects, camera and animation to a ``meshcat.Visualizer``.

    Args:
        vis: the visualizer (its window may be live or recording).
        frames: what to draw, from :func:`hexdyn.viz.frames.compute_frames`.
        style: sizes of the overlays.
        loop: repeat the cycle forever, else play it once.
        play: start playing at once.
        simulated: the simulated walk (same frame times as ``frames``): drawn ghosted over
            the planned robot, with MuJoCo's contact forces as arrows.

    Returns:
        The animation sent (a one-frame analysis is shown still, as two equal frames).

    Raises:
        ViewerError: a mesh file cannot be read.
    """
    if simulated is not None and simulated.n_frames != frames.n_frames:
        raise ViewerError(
            f"the simulated walk has {simulated.n_frames} frames, the planned one "
            f"{frames.n_frames}: simulate the same samples as the analysis"
        )
    if frames.n_frames < 2:
        frames = _two_frames(frames)
        simulated = _two_frames(simulated) if simulated is not None else None
    animation = TrackAnimation(frames.t_s)
    vis["/Axes"].set_property("visible", False)
    _camera(vis, frames)
    _draw_ground(vis, frames, style)
    _draw_robot(vis, ("robot", "skeleton"), frames, animation)
    _draw_forces(vis["forces"], frames, style, animation)
    if frames.mu is not None:
        _draw_friction_cones(vis["friction_cones"], frames, style, animation)
    _draw_support_polygon(vis["support_polygon"], frames, style, animation)
    _draw_com(vis["com_projection"], frames, style, animation)
    if frames.payload_kg > 0.0:
        _draw_payload(vis["payload"], frames, animation)
    if simulated is not None:
        ghost = {"tint": GHOST_RGB, "opacity": GHOST_OPACITY}
        _draw_robot(vis, ("simulated", "simulated_skeleton"), simulated, animation, **ghost)  # type: ignore[arg-type]
        _draw_forces(vis["contact_forces"], simulated, style, animation, CONTACT_FORCE_RGB)
    vis.set_animation(animation, play=play, repetitions=math.inf if loop else 1)
    return animation
