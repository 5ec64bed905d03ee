"""What the replay draws, frame by frame: pure NumPy and Pinocchio, no viewer involved.

:func:`compute_frames` samples an analysis at a fixed frame rate and computes, for every frame,
the world placement of each visual geometry of the robot, the foot positions, the foot forces,
the contact state, the centre of mass and the support polygon. The Meshcat scene
(:mod:`hexdyn.viz.scene`) only turns these arrays into animation tracks, so everything here can
be tested without a browser or Meshcat.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from hexdyn.errors import InputError, ViewerError
from hexdyn.model.scratch import pinocchio_data
from hexdyn.stability import convex_hull_2d
from hexdyn.viz.meshes import EmbeddedMesh, MeshPath, checked_mesh_dirs, vet_visual_meshes
from hexdyn.viz.skeleton import SkeletonPiece, build_skeleton


@dataclass(frozen=True)
class VisualShape:
    """One visual geometry of the robot, as read from the URDF by Pinocchio.

    Attributes:
        name: the geometry's name in Pinocchio's visual GeometryModel (e.g. ``"trunk_0"``).
        kind: ``"box"``, ``"cylinder"``, ``"sphere"``, ``"capsule"``, ``"cone"``,
            ``"ellipsoid"`` or ``"mesh"``.
        size_m: the shape's dimensions, m: box (x, y, z) side lengths; cylinder, capsule and
            cone (radius, length) along the shape's z axis; sphere (radius,); ellipsoid radii
            (3,); mesh: empty.
        rgba: colour and opacity from the URDF material, each in [0, 1], (4,).
        mesh_path: the mesh file (``kind == "mesh"`` only).
        mesh_scale: the URDF's mesh scale, (3,).
    """

    name: str
    kind: str
    size_m: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    mesh_path: Path | None = None
    mesh_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class ReplayFrames:
    """An analysis resampled for display at a fixed frame rate.

    ``F`` frames, ``G`` visual geometries, ``L`` legs.

    Attributes:
        fps: frames per second of the replay.
        t_s: time of each frame from the start of the analysis, s, (F,).
        sample_index: index into the analysis arrays of the sample shown at each frame (the
            nearest sample in time), (F,).
        shapes: the robot's visual geometries, in Pinocchio's order (G of them).
        geometry_world: world placement of each geometry at each frame, homogeneous
            matrices, (F, G, 4, 4).
        foot_world: foot positions (origin of each leg's foot frame), m, world frame, (F, L, 3).
        contact: True where a foot is in support, (F, L).
        force_world: force of the ground on each foot, N, world frame, (F, L, 3).
        com_world: the whole robot's centre of mass, m, world frame, (F, 3).
        ground_z_m: height of the ground plane, m: the median height of the supporting feet
            (0 when no foot is ever in support).
        support_polygon: for each frame the legs (indices into ``robot.legs``) at the corners of
            the support polygon, counter-clockwise seen from above, padded with -1, (F, L).
            The convex hull of the supporting feet in the horizontal plane; fewer than three
            corners when fewer than three feet (or only collinear feet) support the robot.
        leg_labels: ``"<number> <name>"`` of each leg, (L,).
        mu: the friction coefficient, or None when the analysis has none.
        footprint_m: largest distance between two feet in the first frame, m: the size the
            markers (arrows, cones, discs) are scaled to.
        skipped: names of visual geometries that cannot be drawn, with the reason.
        meshes: the mesh files drawn (and so embedded in an HTML export), each once.
        missing: the meshes that cannot be found (``"link L, mesh M: reason"``); when there
            are any, or no visual can be drawn, the robot is also drawn as a skeleton.
        skeleton: the skeleton's pieces (S of them; none when every visual is drawn), see
            :mod:`hexdyn.viz.skeleton`.
        skeleton_world: world placement of each piece at each frame, (F, S, 4, 4).
        ground_center_m: the point of the ground under the middle of the feet's track, m,
            world frame, (3,): its z is ``ground_z_m``.
        ground_extent_m: side of the square of ground that holds every foot position, m.
        ground_normal_world: the ground's unit normal, world frame, (3,): vertical, or the
            analysis's ``info["ground_normal_world"]`` (a sloped ground); the plane passes
            through ``ground_center_m``, which lies at the median of the support feet's
            distances along the normal.
        payload_kg: the mass the analysis added to the trunk (``info["payload_kg"]``), kg; 0
            for none.
        payload_com_m: its centre in the trunk frame (``info["payload_com_m"]``), m, (3,).
        payload_world: world placement of the payload, fixed to the trunk frame at
            ``payload_com_m`` and turned with it, at each frame, (F, 4, 4); (F, 0, 0) without
            a payload.
        model_notes: what every report of the robot must say about its model (the implausible
            mass properties accepted with ``allow_implausible_inertia``), one line each.
    """

    fps: float
    t_s: np.ndarray
    sample_index: np.ndarray
    shapes: tuple[VisualShape, ...]
    geometry_world: np.ndarray = field(repr=False)
    foot_world: np.ndarray = field(repr=False)
    contact: np.ndarray = field(repr=False)
    force_world: np.ndarray = field(repr=False)
    com_world: np.ndarray = field(repr=False)
    ground_z_m: float = 0.0
    support_polygon: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), int), repr=False)
    leg_labels: tuple[str, ...] = ()
    mu: float | None = None
    footprint_m: float = 0.5
    skipped: tuple[str, ...] = ()
    meshes: tuple[EmbeddedMesh, ...] = ()
    missing: tuple[str, ...] = ()
    skeleton: tuple[SkeletonPiece, ...] = ()
    skeleton_world: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 4, 4)), repr=False)
    ground_center_m: np.ndarray = field(default_factory=lambda: np.zeros(3), repr=False)
    ground_extent_m: float = 1.0
    ground_normal_world: np.ndarray = field(
        default_factory=lambda: np.array([0.0, 0.0, 1.0]), repr=False
    )
    payload_kg: float = 0.0
    payload_com_m: np.ndarray = field(default_factory=lambda: np.zeros(3), repr=False)
    payload_world: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)), repr=False)
    model_notes: tuple[str, ...] = ()

    def ground_height_m(self, xy: np.ndarray) -> np.ndarray:
        """Height of the ground plane above points ``xy`` (..., 2), m."""
        n = self.ground_normal_world
        offset = float(n @ self.ground_center_m)
        return (offset - np.asarray(xy)[..., 0] * n[0] - np.asarray(xy)[..., 1] * n[1]) / n[2]

    @property
    def n_frames(self) -> int:
        """Number of frames F."""
        return int(self.t_s.shape[0])

    @property
    def n_legs(self) -> int:
        """Number of legs L."""
        return int(self.contact.shape[1])

    @property
    def duration_s(self) -> float:
        """Time from the first to the last frame, s."""
        return float(self.t_s[-1] - self.t_s[0]) if self.n_frames else 0.0

    @property
    def max_force_N(self) -> float:
        """Largest foot-force magnitude over all frames and supporting feet, N."""
        magnitude = np.linalg.norm(self.force_world, axis=-1) * self.contact
        return float(magnitude.max()) if magnitude.size else 0.0


# --------------------------------------------------------------------------- input checks
def _array(analysis: Any, name: str, dtype: type) -> np.ndarray:
    if not hasattr(analysis, name):
        raise InputError(
            f"the analysis has no attribute {name!r}; replay needs robot, t, q, contact, "
            "foot_forces and mu (see hexdyn.viz)"
        )
    try:
        arr: np.ndarray = np.asarray(getattr(analysis, name), dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise InputError(f"analysis.{name} cannot be read as an array of {dtype.__name__}") from exc
    if dtype is float and not np.all(np.isfinite(arr)):
        raise InputError(f"analysis.{name} contains NaN or inf")
    return arr


def checked_inputs(analysis: Any) -> dict[str, Any]:
    """Read and check the arrays of a duck-typed analysis (see :mod:`hexdyn.viz`).

    Returns:
        ``robot``, ``t``, ``q``, ``contact``, ``foot_forces`` and ``mu``, as arrays of checked
        shapes.

    Raises:
        InputError: an attribute is missing, has the wrong shape or holds NaN/inf.
    """
    robot = getattr(analysis, "robot", None)
    if robot is None or not hasattr(robot, "model") or not hasattr(robot, "legs"):
        raise InputError("analysis.robot must be a hexdyn Robot (with .model and .legs)")
    model = robot.model
    n_legs = len(robot.legs)
    t = _array(analysis, "t", float)
    if t.ndim != 1 or t.shape[0] < 1:
        raise InputError(f"analysis.t must have shape (N,) with N >= 1, got {t.shape}")
    n = t.shape[0]
    if n > 1 and np.any(np.diff(t) <= 0.0):
        raise InputError("analysis.t must increase strictly")
    q = _array(analysis, "q", float)
    if q.shape != (n, model.nq):
        raise InputError(f"analysis.q must have shape (N, nq) = ({n}, {model.nq}), got {q.shape}")
    contact = _array(analysis, "contact", bool)
    if contact.shape != (n, n_legs):
        raise InputError(
            f"analysis.contact must have shape (N, n_legs) = ({n}, {n_legs}), got {contact.shape}"
        )
    forces = _array(analysis, "foot_forces", float)
    if forces.shape != (n, n_legs, 3):
        raise InputError(
            f"analysis.foot_forces must have shape (N, n_legs, 3) = ({n}, {n_legs}, 3), "
            f"got {forces.shape}"
        )
    mu = getattr(analysis, "mu", None)
    if mu is not None:
        try:
            mu = float(mu)
        except (TypeError, ValueError) as exc:
            raise InputError(f"analysis.mu must be a number or None, got {mu!r}") from exc
        if not math.isfinite(mu) or mu <= 0.0:
            raise InputError(f"analysis.mu must be > 0 (or None for no cones), got {mu}")
    return {"robot": robot, "t": t, "q": q, "contact": contact, "foot_forces": forces, "mu": mu}


# --------------------------------------------------------------------------- geometry
def _shape_of(geometry_object: Any) -> tuple[str, tuple[float, ...]] | None:
    """(kind, size) of a Pinocchio geometry's primitive shape, or None if it is not one."""
    geom = geometry_object.geometry
    cls = type(geom).__name__
    if cls == "Box":
        return "box", tuple(float(x) for x in 2.0 * np.asarray(geom.halfSide))
    if cls == "Sphere":
        return "sphere", (float(geom.radius),)
    if cls in ("Cylinder", "Capsule", "Cone"):
        return cls.lower(), (float(geom.radius), 2.0 * float(geom.halfLength))
    if cls == "Ellipsoid":
        return "ellipsoid", tuple(float(x) for x in np.asarray(geom.radii))
    return None


def visual_shapes(
    robot: Any, mesh_dirs: Sequence[Path] = ()
) -> tuple[
    pin.GeometryModel,
    tuple[VisualShape, ...],
    tuple[str, ...],
    tuple[EmbeddedMesh, ...],
    tuple[str, ...],
]:
    """Read the robot's URDF visuals with Pinocchio, meshes only from where they may come.

    Each ``<mesh>`` is checked first (:func:`hexdyn.viz.meshes.vet_visual_meshes`): its file
    must lie under the URDF's folder, a folder of ``mesh_dirs`` or, for ``package://NAME``,
    the package's root, and be a mesh Meshcat loads; a refused mesh is left out with a
    warning, and Pinocchio never opens it.

    Args:
        robot: a hexdyn Robot (``.model``, ``.urdf_path``).
        mesh_dirs: further folders meshes may come from, resolved
            (:func:`hexdyn.viz.meshes.checked_mesh_dirs`).

    Returns:
        The visual GeometryModel, one :class:`VisualShape` per geometry object that can be
        drawn (same order as in the model, skipped ones left out), the descriptions of the
        visuals left out, the mesh files drawn (each once), and the meshes not found.

    Raises:
        ViewerError: the URDF's visuals cannot be read (a mesh file in an allowed folder not
            found, ...).
    """
    urdf = Path(robot.urdf_path)
    vetted = vet_visual_meshes(urdf, mesh_dirs)
    try:
        geom_model = pin.buildGeomFromUrdfString(
            robot.model, vetted.urdf_xml, pin.VISUAL, package_dirs=[]
        )
    except Exception as exc:
        detail = " ".join(str(exc).split())
        raise ViewerError(
            f"Pinocchio cannot read the visual geometry of {urdf} ({detail}); check the mesh "
            "files, or pass mesh_path= (--mesh-path) the folders that hold the URDF's meshes"
        ) from exc
    by_path = {mesh.path: mesh for mesh in vetted.embedded}
    shapes = []
    skipped = list(vetted.refused)
    drawn: dict[Path, EmbeddedMesh] = {}
    for obj in geom_model.geometryObjects:
        rgba = tuple(float(c) for c in np.clip(np.asarray(obj.meshColor, dtype=float), 0, 1))
        scale = tuple(float(s) for s in np.asarray(obj.meshScale, dtype=float))
        primitive = _shape_of(obj)
        if primitive is not None:
            kind, size = primitive
            shapes.append(VisualShape(obj.name, kind, size, rgba, None, scale))  # type: ignore[arg-type]
            continue
        mesh_path = Path(obj.meshPath).resolve() if obj.meshPath else None
        mesh = by_path.get(mesh_path) if mesh_path is not None else None
        if mesh is not None and mesh_path is not None:
            shapes.append(VisualShape(obj.name, "mesh", (), rgba, mesh_path, scale))  # type: ignore[arg-type]
            drawn[mesh_path] = mesh
            continue
        if mesh_path is not None:  # pragma: no cover - only vetted meshes reach Pinocchio
            reason = f"mesh {mesh_path} was not checked"
        else:
            reason = f"geometry type {type(obj.geometry).__name__} is not supported"
        skipped.append(f"{obj.name}: {reason}")
        warnings.warn(f"replay skips visual {obj.name!r}: {reason}", UserWarning, stacklevel=3)
    return geom_model, tuple(shapes), tuple(skipped), tuple(drawn.values()), vetted.missing


# --------------------------------------------------------------------------- support polygon
def convex_hull_xy(points_xy: np.ndarray) -> list[int]:
    """Indices of the convex hull's corners of 2-D points, counter-clockwise.

    The hull of :func:`hexdyn.stability.convex_hull_2d` (the one the stability margin is
    measured to): collinear points on an edge are left out; two distinct points give a
    two-corner "hull", one point (or several coincident ones) a single corner.

    Args:
        points_xy: (n, 2) points.
    """
    pts = np.asarray(points_xy, dtype=float)
    return [int(np.flatnonzero((pts == corner).all(axis=1))[0]) for corner in convex_hull_2d(pts)]


# --------------------------------------------------------------------------- main entry
def frame_indices(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times at ``fps`` over the span of ``t`` and the nearest sample of each.

    Returns:
        ``(t_frames_s, sample_index)``: frame times from the first sample, s, (F,), and the
        index of the sample nearest each frame, (F,).
    """
    span = float(t[-1] - t[0])
    n_frames = math.floor(span * fps + 1e-9) + 1
    t_frames = np.arange(n_frames) / fps
    if t_frames[-1] < span - 1e-9:  # end exactly on the last sample
        t_frames = np.append(t_frames, span)
    index = np.searchsorted(t - t[0], t_frames)
    index = np.clip(index, 0, len(t) - 1)
    previous = np.clip(index - 1, 0, len(t) - 1)
    closer = np.abs(t[previous] - t[0] - t_frames) <= np.abs(t[index] - t[0] - t_frames)
    index = np.where(closer, previous, index)
    return t_frames, index


def compute_frames(
    analysis: Any,
    *,
    fps: float = 30.0,
    mesh_path: MeshPath = None,
    package_dirs: MeshPath = None,
) -> ReplayFrames:
    """Resample an analysis at ``fps`` and compute what the replay draws at each frame.

    Args:
        analysis: an object with ``robot``, ``t``, ``q``, ``contact``, ``foot_forces`` and
            ``mu`` (see :mod:`hexdyn.viz`).
        fps: frames per second; each frame shows the analysis sample nearest in time.
        mesh_path: folders, besides the URDF's own, that meshes may be read from, and
            where ``package://NAME/...`` is looked up (as ``DIR/NAME`` or ``DIR`` named
            ``NAME``); one folder or several.
        package_dirs: the former name of ``mesh_path``; its folders are added to it.

    Returns:
        The :class:`ReplayFrames`.

    Raises:
        InputError: the analysis arrays have wrong shapes, NaN/inf, or ``fps <= 0``; a mesh
            folder does not exist.
        ViewerError: the URDF's visuals cannot be read.
    """
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be a positive number of frames per second, got {fps!r}")
    data_in = checked_inputs(analysis)
    robot = data_in["robot"]
    model: pin.Model = robot.model
    t_frames, index = frame_indices(data_in["t"], float(fps))
    mesh_dirs = checked_mesh_dirs(mesh_path) + checked_mesh_dirs(package_dirs)
    geom_model, shapes, skipped, meshes, missing = visual_shapes(robot, mesh_dirs)
    geom_ids = [geom_model.getGeometryId(s.name) for s in shapes]

    data = pinocchio_data(model)
    geom_data = pin.GeometryData(geom_model)
    q_all = data_in["q"]
    foot_ids = [leg.foot_frame_id for leg in robot.legs]
    n_frames, n_geom, n_legs = len(index), len(shapes), len(robot.legs)
    geometry_world = np.empty((n_frames, n_geom, 4, 4))
    foot_world = np.empty((n_frames, n_legs, 3))
    com_world = np.empty((n_frames, 3))
    payload_kg, payload_com = payload_of(analysis)
    trunk_id = _trunk_frame_id(robot) if payload_kg > 0.0 else None
    payload_world = np.empty((n_frames, 4, 4) if trunk_id is not None else (n_frames, 0, 0))
    payload_local = np.eye(4)
    payload_local[:3, 3] = payload_com
    for f, k in enumerate(index):
        q = q_all[k]
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geom_model, geom_data)
        if trunk_id is not None:
            payload_world[f] = data.oMf[trunk_id].homogeneous @ payload_local
        for g, gid in enumerate(geom_ids):
            geometry_world[f, g] = geom_data.oMg[gid].homogeneous
        for leg_i, fid in enumerate(foot_ids):
            foot_world[f, leg_i] = data.oMf[fid].translation
        com_world[f] = pin.centerOfMass(model, data, q, False)

    contact = data_in["contact"][index]
    force_world = data_in["foot_forces"][index]
    normal = ground_normal(analysis)
    support = foot_world[contact]
    offset = float(np.median(support @ normal)) if support.size else 0.0

    polygon = np.full((n_frames, n_legs), -1, dtype=int)
    for f in range(n_frames):
        legs_in = np.flatnonzero(contact[f])
        if legs_in.size == 0:
            continue
        hull = convex_hull_xy(foot_world[f, legs_in, :2])
        polygon[f, : len(hull)] = legs_in[hull]

    first = foot_world[0]
    spread = np.linalg.norm(first[:, None, :] - first[None, :, :], axis=-1)
    footprint = float(spread.max()) if spread.size else 0.0
    if not footprint > 1e-6:
        footprint = 0.5
    skeleton: tuple[SkeletonPiece, ...] = ()
    if missing or not shapes:
        skeleton = build_skeleton(model, robot.legs, footprint)
    skeleton_world = _place_skeleton(model, q_all[index], skeleton)
    center, extent = _ground_square(foot_world, normal, offset, footprint)
    ground_z = float(center[2])
    labels = tuple(f"{leg.number} {leg.name}" for leg in robot.legs)
    return ReplayFrames(
        fps=float(fps),
        t_s=t_frames,
        sample_index=index,
        shapes=shapes,
        geometry_world=geometry_world,
        foot_world=foot_world,
        contact=contact,
        force_world=force_world,
        com_world=com_world,
        ground_z_m=ground_z,
        support_polygon=polygon,
        leg_labels=labels,
        mu=data_in["mu"],
        footprint_m=footprint,
        skipped=skipped,
        meshes=meshes,
        missing=missing,
        skeleton=skeleton,
        skeleton_world=skeleton_world,
        ground_center_m=center,
        ground_extent_m=extent,
        ground_normal_world=normal,
        payload_kg=payload_kg,
        payload_com_m=payload_com,
        payload_world=payload_world,
        model_notes=tuple(str(n) for n in getattr(robot, "report_notes", ()) or ()),
    )


def payload_of(analysis: Any) -> tuple[float, np.ndarray]:
    """The payload of ``analysis.info``: its mass, kg, and its centre in the trunk frame, m.

    :meth:`hexdyn.payload.Payload.of_info`; (0, zeros) where the analysis carries none.

    Raises:
        InputError: the recorded payload is not readable.
    """
    from hexdyn.payload import Payload

    payload = Payload.of_info(getattr(analysis, "info", None))
    return payload.mass_kg, np.array(payload.com_body_m, dtype=float)


def _trunk_frame_id(robot: Any) -> int:
    """The Pinocchio frame of the robot's trunk (``robot.trunk_frame``), which a payload rides."""
    name = getattr(robot, "trunk_frame", None)
    model = robot.model
    if not isinstance(name, str) or not model.existFrame(name):
        raise InputError(
            f"the analysis carries a payload but its robot's trunk frame {name!r} is not a "
            "frame of the model"
        )
    return int(model.getFrameId(name))


def _place_skeleton(
    model: pin.Model, q_frames: np.ndarray, skeleton: Sequence[SkeletonPiece]
) -> np.ndarray:
    """World placements (F, S, 4, 4) of the skeleton's pieces at each frame's configuration."""
    out = np.empty((len(q_frames), len(skeleton), 4, 4))
    if not skeleton:
        return out
    data = pinocchio_data(model)
    for f, q in enumerate(q_frames):
        pin.forwardKinematics(model, data, q)
        for s, piece in enumerate(skeleton):
            out[f, s] = data.oMi[piece.joint_id].homogeneous @ piece.local
    return out


def _ground_square(
    foot_world: np.ndarray, normal: np.ndarray, offset: float, footprint_m: float
) -> tuple[np.ndarray, float]:
    """Centre (3,) on the plane ``normal . p = offset`` under the feet' track, and a side, m."""
    xy = foot_world[..., :2].reshape(-1, 2)
    low, high = xy.min(axis=0), xy.max(axis=0)
    cx, cy = 0.5 * (low + high)
    cz = (offset - normal[0] * cx - normal[1] * cy) / normal[2]
    extent = float(max(high - low)) / float(normal[2]) + footprint_m
    return np.array([cx, cy, cz]), extent


def ground_normal(analysis: Any) -> np.ndarray:
    """The ground's unit normal: ``analysis.info["ground_normal_world"]`` if given, else +z.

    Raises:
        InputError: the normal given is not three finite numbers of positive length pointing
            up (z > 0).
    """
    info = getattr(analysis, "info", None)
    value = info.get("ground_normal_world") if isinstance(info, dict) else None
    if value is None:
        return np.array([0.0, 0.0, 1.0])
    try:
        normal = np.asarray(value, dtype=float).reshape(3)
    except (TypeError, ValueError) as exc:
        raise InputError(f"info['ground_normal_world'] must be 3 numbers, got {value!r}") from exc
    length = float(np.linalg.norm(normal))
    if not (np.all(np.isfinite(normal)) and length > 1e-9 and normal[2] > 1e-6 * length):
        raise InputError(
            f"info['ground_normal_world'] must be a finite vector with z > 0, got {value!r}"
        )
    return normal / length
