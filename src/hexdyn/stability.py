"""Static stability: the support polygon and the margin of the centre of mass over it.

The support polygon is the convex hull of the support feet projected on the ground (the world
xy plane). The static stability margin is the signed distance from the centre of mass's ground
projection to the polygon's boundary: positive inside, negative outside, m. With fewer than
three support feet the polygon has no area and the margin is minus the distance to the segment
or point (never positive).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hexdyn.errors import InputError

#: Collinearity tolerance of the hull, m^2: a foot within it of an edge's line is on the line.
TURN_TOL_M2 = 1e-15


def convex_hull_2d(points_xy: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise, without repeated end point.

    Args:
        points_xy: (k, 2) points, m.

    Returns:
        (h, 2) hull vertices (Andrew's monotone chain); collinear points dropped.
    """
    pts = np.unique(np.asarray(points_xy, dtype=float), axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    lower: list[np.ndarray] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= TURN_TOL_M2:
            lower.pop()
        lower.append(p)
    upper: list[np.ndarray] = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= TURN_TOL_M2:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    denom = float(ab @ ab)
    s = 0.0 if denom == 0.0 else float(np.clip((p - a) @ ab / denom, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


def stability_margin(point_xy: np.ndarray, support_xy: np.ndarray) -> float:
    """Signed distance of a point from the support polygon's boundary, m (positive inside).

    Args:
        point_xy: (2,) the centre of mass's ground projection, m.
        support_xy: (k, 2) the support feet's ground projections, m.

    Returns:
        The margin, m; ``-inf`` with no support foot; NaN when the point or a support foot is
        not finite (no polygon or distance can be trusted then).
    """
    p = np.asarray(point_xy, dtype=float)
    feet = np.asarray(support_xy, dtype=float)
    if feet.size and not (np.isfinite(p).all() and np.isfinite(feet).all()):
        return float("nan")
    hull = convex_hull_2d(feet)
    if len(hull) == 0:
        return -np.inf
    if len(hull) == 1:
        return -float(np.linalg.norm(p - hull[0]))
    if len(hull) == 2:
        return -_segment_distance(p, hull[0], hull[1])
    edges = np.roll(hull, -1, axis=0) - hull
    rel = p - hull
    # signed distance to each edge's line, positive on the inner (left) side of a CCW hull
    signed = (edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]) / np.linalg.norm(edges, axis=1)
    if np.all(signed >= 0.0):
        return float(signed.min())
    return -min(
        _segment_distance(p, a, b) for a, b in zip(hull, np.roll(hull, -1, axis=0), strict=True)
    )


class StabilityReport(NamedTuple):
    """Static stability over a motion.

    Attributes:
        margin_m: (N,) signed margin per sample, m.
        unstable: (N,) bool, margin below zero.
        unstable_times_s: times of the unstable samples, s.
    """

    margin_m: np.ndarray
    unstable: np.ndarray
    unstable_times_s: np.ndarray

    @property
    def min_margin_m(self) -> float:
        """The smallest margin over the motion, m."""
        return float(np.min(self.margin_m))


def stability_over_time(
    t_s: np.ndarray,
    com_world: np.ndarray,
    foot_positions_world: np.ndarray,
    contact: np.ndarray,
) -> StabilityReport:
    """The static stability margin at every sample.

    Args:
        t_s: (N,) sample times, s.
        com_world: (N, 3) centre of mass, m, world frame.
        foot_positions_world: (N, n_legs, 3) foot positions, m, world frame.
        contact: (N, n_legs) bool, True where the foot supports.

    Returns:
        The :class:`StabilityReport`.
    """
    t = np.asarray(t_s, dtype=float)
    com = np.asarray(com_world, dtype=float)
    feet = np.asarray(foot_positions_world, dtype=float)
    down = np.asarray(contact, dtype=bool)
    n = len(t)
    if com.shape != (n, 3) or feet.ndim != 3 or feet.shape[0] != n or feet.shape[2] != 3:
        raise InputError(
            f"expected com_world (N, 3) and foot_positions_world (N, n_legs, 3) with N = {n}, "
            f"got {com.shape} and {feet.shape}"
        )
    if down.shape != feet.shape[:2]:
        raise InputError(f"contact must have shape {feet.shape[:2]}, got {down.shape}")
    margin = np.array(
        [stability_margin(com[i, :2], feet[i, down[i], :2]) for i in range(n)], dtype=float
    )
    unstable = margin < 0.0
    return StabilityReport(margin, unstable, t[unstable])
