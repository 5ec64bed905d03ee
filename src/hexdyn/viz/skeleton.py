"""A robot drawn from its kinematics alone: what a replay shows when the meshes are missing.

A URDF whose visuals are meshes behind ``package://`` of a package that is not installed, or
whose mesh files were left out, would otherwise be drawn as nothing. The skeleton needs only
the Pinocchio model and the legs:

- each leg's links as cylinders between consecutive joint origins, the last from the last
  joint to the foot frame's origin (segments shorter than 0.1 mm, e.g. between the coincident
  axes of a two-axis hip, are left out);
- each foot as a sphere at the foot frame's origin;
- the trunk as the convex hull of the hips (the legs' first joint origins) in the frame of the
  joint they hang from, a prism of thickness :data:`TRUNK_THICKNESS` of the footprint; with
  fewer than three hips not on a line, a cylinder between the two outermost ones.

Every piece is fixed in the frame of one joint, so it is placed at each frame like any URDF
visual: ``oMi[joint] * local``. Sizes follow the robot's footprint ``s`` (the largest distance
between two feet): link radius 0.012 s, foot radius 0.025 s.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from hexdyn.model.scratch import pinocchio_data
from hexdyn.rotations import quaternion_matrices, z_onto_quaternions
from hexdyn.stability import convex_hull_2d

#: Colour of the skeleton's links and trunk (grey-blue) and its feet (dark), RGBA in [0, 1].
LINK_RGBA = (0.45, 0.55, 0.70, 1.0)
FOOT_RGBA = (0.20, 0.22, 0.28, 1.0)
TRUNK_RGBA = (0.45, 0.55, 0.70, 0.85)
#: Sizes as fractions of the footprint.
LINK_RADIUS = 0.012
FOOT_RADIUS = 0.025
TRUNK_THICKNESS = 0.05
_MIN_SEGMENT_M = 1e-4


@dataclass(frozen=True)
class SkeletonPiece:
    """One piece of the skeleton, fixed in the frame of a joint.

    Attributes:
        name: e.g. ``"front_left_link1"``, ``"front_left_foot"``, ``"trunk"``.
        kind: ``"cylinder"`` (along its local z), ``"sphere"`` or ``"hull"``.
        size_m: cylinder (radius, length); sphere (radius,); hull: empty.
        rgba: colour and opacity.
        joint_id: the Pinocchio joint the piece moves with.
        local: the piece's placement in that joint's frame, (4, 4).
        vertices_m: hull corners in the piece's frame, m, (V, 3); empty otherwise.
        faces: hull triangles, indices into ``vertices_m``, (T, 3), counter-clockwise seen
            from outside; empty otherwise.
    """

    name: str
    kind: str
    size_m: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    joint_id: int
    local: np.ndarray
    vertices_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=int))


def segment_placement(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Placement (4, 4) of a z-axis cylinder centred between ``start`` and ``end``."""
    vec = np.asarray(end, float) - np.asarray(start, float)
    out = np.eye(4)
    out[:3, :3] = quaternion_matrices(z_onto_quaternions(vec / np.linalg.norm(vec)))
    out[:3, 3] = 0.5 * (np.asarray(start, float) + np.asarray(end, float))
    return out


def prism(corners_xy: np.ndarray, z_low: float, z_high: float) -> tuple[np.ndarray, np.ndarray]:
    """A closed prism over a convex polygon: vertices (2n, 3) and triangles (4n - 4, 3).

    Args:
        corners_xy: the polygon's corners, counter-clockwise, (n, 2), n >= 3.
        z_low: bottom face height.
        z_high: top face height.
    """
    n = len(corners_xy)
    low = np.column_stack([corners_xy, np.full(n, z_low)])
    high = np.column_stack([corners_xy, np.full(n, z_high)])
    vertices = np.concatenate([low, high])
    faces = [(0, k + 1, k) for k in range(1, n - 1)]  # bottom, seen from below
    faces += [(n, n + k, n + k + 1) for k in range(1, n - 1)]  # top
    for k in range(n):
        j = (k + 1) % n
        faces += [(k, j, n + j), (k, n + j, n + k)]
    return vertices, np.asarray(faces, dtype=int)


def _relative(data: pin.Data, parent: int, child: pin.SE3) -> np.ndarray:
    return np.asarray((data.oMi[parent].inverse() * child).homogeneous)


def build_skeleton(
    model: pin.Model, legs: Sequence[Any], footprint_m: float
) -> tuple[SkeletonPiece, ...]:
    """The skeleton's pieces for a robot (see the module's description).

    Args:
        model: the robot's Pinocchio model (free-flyer root).
        legs: the robot's legs (``joint_ids``, ``foot_frame_id``, ``name``).
        footprint_m: the robot's footprint, m: the size unit of the pieces.

    Returns:
        The pieces: each leg's links and foot, then the trunk.
    """
    data = pinocchio_data(model)
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    unit = float(footprint_m) if footprint_m > 0 else 0.5
    link_r = LINK_RADIUS * unit
    pieces: list[SkeletonPiece] = []
    hips: list[np.ndarray] = []
    trunk_joint = 0
    for leg in legs:
        joint_ids = [int(j) for j in leg.joint_ids]
        foot_id = int(leg.foot_frame_id)
        name = str(leg.name)
        frame = model.frames[foot_id]
        foot_joint = int(frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent)
        trunk_joint = int(model.parents[joint_ids[0]])
        hips.append(_relative(data, trunk_joint, data.oMi[joint_ids[0]])[:3, 3])
        chain = [(a, data.oMi[b]) for a, b in itertools.pairwise(joint_ids)]
        chain.append((foot_joint, data.oMf[foot_id]))
        for k, (joint, child) in enumerate(chain, start=1):
            end = _relative(data, joint, child)[:3, 3]
            length = float(np.linalg.norm(end))
            if length < _MIN_SEGMENT_M:
                continue
            pieces.append(
                SkeletonPiece(
                    f"{name}_link{k}",
                    "cylinder",
                    (link_r, length),
                    LINK_RGBA,
                    joint,
                    segment_placement(np.zeros(3), end),
                )
            )
        local = np.eye(4)
        local[:3, 3] = _relative(data, foot_joint, data.oMf[foot_id])[:3, 3]
        pieces.append(
            SkeletonPiece(
                f"{name}_foot", "sphere", (FOOT_RADIUS * unit,), FOOT_RGBA, foot_joint, local
            )
        )
    pieces.extend(_trunk(np.asarray(hips).reshape(-1, 3), trunk_joint, unit))
    return tuple(pieces)


def _trunk(hips: np.ndarray, joint: int, unit: float) -> list[SkeletonPiece]:
    """The trunk: the prism over the hips' hull, or a bar between two hips."""
    if len(hips) == 0:
        return []
    corners = convex_hull_2d(hips[:, :2]) if len(hips) >= 3 else np.zeros((0, 2))
    z_mid = float(hips[:, 2].mean())
    if len(corners) >= 3:
        half = 0.5 * TRUNK_THICKNESS * unit
        vertices, faces = prism(corners, z_mid - half, z_mid + half)
        return [SkeletonPiece("trunk", "hull", (), TRUNK_RGBA, joint, np.eye(4), vertices, faces)]
    spread = np.linalg.norm(hips[:, None] - hips[None], axis=-1)
    i, j = np.unravel_index(int(np.argmax(spread)), spread.shape)
    if spread[i, j] < _MIN_SEGMENT_M:
        local = np.eye(4)
        local[:3, 3] = hips[0]
        return [
            SkeletonPiece("trunk", "sphere", (2 * FOOT_RADIUS * unit,), TRUNK_RGBA, joint, local)
        ]
    return [
        SkeletonPiece(
            "trunk",
            "cylinder",
            (2 * LINK_RADIUS * unit, float(spread[i, j])),
            TRUNK_RGBA,
            joint,
            segment_placement(hips[i], hips[j]),
        )
    ]
