"""Dynamic stability: the zero-moment point (ZMP) of the whole robot and its support margin.

The static margin (:mod:`hexdyn.stability`) asks whether the centre of mass stands over the
support polygon; on two feet the polygon is a segment and that margin is never positive, yet a
trot is balanced while the ZMP stays on the segment. The ZMP is the point of the ground about
which the wrench the feet must apply (the base rows of Pinocchio's RNEA: gravity, the centre of
mass's acceleration and the legs' swing included) has no horizontal moment; point feet that
push can carry that wrench only if the ZMP lies in the convex hull of the support feet. The
dynamic margin is the ZMP's signed distance to that hull (positive inside; minus the distance
to the segment on two feet, zero on it; as :func:`hexdyn.stability.support_margins`), on the
plane at the support feet's mean height.
"""

from __future__ import annotations

import numpy as np

from hexdyn.errors import InputError
from hexdyn.rotations import quaternion_matrices
from hexdyn.stability import SupportPolygons, support_margins
from hexdyn.trajectory.balance import zmp_on_ground

#: A ZMP closer than this to the support polygon counts as on it, m (a trot's ZMP on its
#: diagonal is planned to 2e-5 m, :data:`hexdyn.balance.TOLERANCE_M`).
ZMP_TOLERANCE_M = 1e-4


def base_wrench_world(q: np.ndarray, base_rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The free flyer's rows of RNEA (base frame) as a world force and moment about the base.

    Args:
        q: (N, nq) configurations, Pinocchio's free-flyer layout.
        base_rows: (N, 6) the first six entries of ``rnea``: force (N) then moment (N·m) about
            the base origin, base frame.

    Returns:
        ``(force (N, 3) N, moment (N, 3) N·m)``, world frame, the moment about the base origin.
    """
    rotation = quaternion_matrices(np.asarray(q, dtype=float)[:, 3:7])
    rows = np.asarray(base_rows, dtype=float)
    force = np.einsum("nij,nj->ni", rotation, rows[:, :3])
    moment = np.einsum("nij,nj->ni", rotation, rows[:, 3:6])
    return force, moment


def support_ground_z(feet_world: np.ndarray, contact: np.ndarray) -> np.ndarray:
    """(N,) the mean height of the support feet, m (0 where no foot is down)."""
    count = contact.sum(axis=1)
    total = np.sum(feet_world[..., 2] * contact, axis=1)
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def zmp_world(
    q: np.ndarray, base_rows: np.ndarray, feet_world: np.ndarray, contact: np.ndarray
) -> np.ndarray:
    """(N, 2) the whole robot's ZMP, m, on the plane of the support feet's mean height.

    NaN where the wrench does not push the robot up (no foot can carry it).

    Args:
        q: (N, nq) configurations.
        base_rows: (N, 6) RNEA's free-flyer rows (base frame).
        feet_world: (N, n_legs, 3) the feet, m.
        contact: (N, n_legs) bool.
    """
    force, moment = base_wrench_world(q, base_rows)
    ground = support_ground_z(feet_world, contact)
    return zmp_on_ground(force, moment, np.asarray(q, dtype=float)[:, :3], ground)


def dynamic_margins(
    q: np.ndarray,
    base_rows: np.ndarray,
    feet_world: np.ndarray,
    contact: np.ndarray,
    *,
    groups: list[tuple[np.ndarray, np.ndarray]] | None = None,
    polygons: SupportPolygons | None = None,
) -> np.ndarray:
    """(N,) the signed distance of the ZMP to the support polygon, m (positive inside).

    Args:
        q: (N, nq) configurations.
        base_rows: (N, 6) RNEA's free-flyer rows (base frame).
        feet_world: (N, n_legs, 3) the feet, m, world.
        contact: (N, n_legs) bool.
        groups: ``contact_groups(contact)`` when already computed.
        polygons: ``support_polygons(feet_world, contact)`` when already built (those of the
            static margins: ``groups`` is then not used).

    Returns:
        The margins; ``-inf`` with no foot down, NaN where the ZMP does not exist.

    Raises:
        InputError: the shapes do not agree.
    """
    n = np.shape(q)[0] if np.ndim(q) == 2 else -1
    if np.shape(base_rows) != (n, 6):
        raise InputError(
            f"base_rows must have shape (N, 6) with the N = {n} of q, got {np.shape(base_rows)}"
        )
    zmp = zmp_world(q, base_rows, feet_world, contact)
    point = np.column_stack([zmp, np.zeros(n)])
    return support_margins(point, feet_world, contact, groups=groups, polygons=polygons)


__all__ = [
    "ZMP_TOLERANCE_M",
    "base_wrench_world",
    "dynamic_margins",
    "support_ground_z",
    "zmp_world",
]
