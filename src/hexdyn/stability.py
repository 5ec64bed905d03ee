"""Static stability: the support polygon and the margin of the centre of mass over it.

The support polygon is the convex hull of the support feet projected on the ground (the world
xy plane). The static stability margin is the signed distance from the centre of mass's ground
projection to the polygon's boundary: positive inside, negative outside, m. With fewer than
three support feet the polygon has no area and the margin is minus the distance to the segment
or point (never positive).
"""

from __future__ import annotations

import itertools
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


def contact_groups(contact: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Samples grouped by contact pattern (which legs support).

    Args:
        contact: (n, n_legs) bool, True where a foot supports.

    Returns:
        ``(legs, samples)`` per pattern, in the order of the patterns' first samples:
        the supporting legs' indices and the indices of the samples with that pattern.
    """
    n, n_legs = contact.shape
    if n == 0:
        return []
    if n_legs <= 62:
        codes = contact.astype(np.int64) @ (np.int64(1) << np.arange(n_legs, dtype=np.int64))
    else:  # pragma: no cover - more legs than bits
        codes = np.unique(contact, axis=0, return_inverse=True)[1].ravel()
    order = np.argsort(codes, kind="stable")  # the samples of each pattern together, in order
    bounds = [0, *(np.flatnonzero(np.diff(codes[order])) + 1).tolist(), n]
    groups = [
        (np.flatnonzero(contact[order[start]]), order[start:stop])
        for start, stop in itertools.pairwise(bounds)
    ]
    groups.sort(key=lambda group: int(group[1][0]))
    return groups


def support_sets(
    groups: list[tuple[np.ndarray, np.ndarray]], n_samples: int, n_legs: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The contact groups of each number of support feet merged: one batch per number k.

    Args:
        groups: ``(legs, samples)`` per contact pattern, as :func:`contact_groups` gives.
        n_samples: the number of samples the groups index, N.
        n_legs: the number of legs they index.

    Returns:
        ``(samples (s,), legs (s, k))`` per number of support feet k, k ascending: the
        samples with k feet down and, row by row, the indices of their support legs.

    Raises:
        InputError: a group with feet down names samples or legs outside ``n_samples`` and
            ``n_legs`` (negative or beyond).
    """
    by_size: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    for legs, rows in groups:
        legs_array = np.asarray(legs)
        by_size.setdefault(legs_array.size, []).append((legs_array, np.asarray(rows)))
    sets = []
    for k, parts in sorted(by_size.items()):
        rows = np.concatenate([part_rows for _, part_rows in parts])
        patterns = np.array([part_legs for part_legs, _ in parts]).reshape(len(parts), k)
        if k and rows.size and (
            rows.min() < 0 or rows.max() >= n_samples or patterns.min() < 0
            or patterns.max() >= n_legs
        ):
            raise InputError(
                f"groups name samples {rows.min()} to {rows.max()} and legs {patterns.min()} "
                f"to {patterns.max()}, outside the {n_samples} samples and {n_legs} legs of "
                "contact (indices from 0); pass groups=contact_groups(contact) or None"
            )
        counts = [part_rows.size for _, part_rows in parts]
        sets.append((rows, np.repeat(patterns, counts, axis=0)))
    return sets


def _samples_last(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A C-contiguous copy of ``values`` (..., s) and which samples are finite, (s,) bool.

    The samples last and contiguous: every operation on the copy runs over the samples in
    stride-1 loops, whatever the layout of ``values`` (a transposed view of (s, ..., 2)). The
    copy is 0 at the samples that are not finite (their results are NaN).
    """
    out = np.ascontiguousarray(values, dtype=float)
    finite = np.isfinite(out).all(axis=tuple(range(out.ndim - 1)))
    if not finite.all():
        out[..., ~finite] = 0.0
    return out, finite


class _Polygons:
    """The support polygons of s samples with k >= 1 support feet each, for margins of points.

    What depends on the feet alone, computed once: the segment between each pair of feet, the
    ordered pairs that are edges of the hull (every other foot on their left, within
    :data:`TURN_TOL_M2`) and whether the hull has an area.

    Attributes:
        finite: (s,) bool, every (x, y) of the sample's feet finite.
        fx, fy: (k, s) the feet's x and y, m (0 where not finite).
        sx, sy, ex, ey: (pairs, s) each pair's segment, from (sx, sy) along (ex, ey), m.
        length2: (pairs, s) the segments' squared lengths, m^2 (1 for a point).
        ax, ay, abx, aby: (e, s) each ordered pair (a, b): foot a and the vector to b, m.
        norm: (e, s) the length of (abx, aby), m.
        is_edge: (e, s) bool, the pair is an edge of the hull, counter-clockwise.
        has_area: (s,) bool, the feet are not collinear.
    """

    def __init__(self, feet_xy: np.ndarray) -> None:
        """The polygons of the feet ``feet_xy`` (s, k, 2), m."""
        k = feet_xy.shape[1]
        (fx, fy), self.finite = _samples_last(feet_xy.transpose(2, 1, 0))
        self.fx, self.fy = fx, fy
        if k == 1:
            return
        # each pair of feet's segment: start (sx, sy), extent (ex, ey), squared length (pairs, s)
        a, b = np.nonzero(~np.eye(k, dtype=bool))  # ordered pairs of distinct feet
        i, j = a[a < b], b[a < b]
        self.sx, self.sy = fx[i], fy[i]
        self.ex, self.ey = fx[j] - fx[i], fy[j] - fy[i]
        length2 = self.ex * self.ex + self.ey * self.ey
        self.length2 = np.where(length2 > 0.0, length2, 1.0)
        # each ordered pair of distinct feet (a, b): an edge when every foot is on its left
        self.ax, self.ay = fx[a], fy[a]  # (e, s)
        self.abx, self.aby = fx[b] - fx[a], fy[b] - fy[a]
        turn = self.abx[:, None] * (fy[None] - self.ay[:, None]) - self.aby[:, None] * (
            fx[None] - self.ax[:, None]
        )
        self.has_area = np.any(np.abs(turn) > TURN_TOL_M2, axis=(0, 1))
        self.norm = np.sqrt(self.abx * self.abx + self.aby * self.aby)
        self.is_edge = (turn.min(axis=1) >= -TURN_TOL_M2) & (self.norm > 0.0)

    def margins(self, point_xy: np.ndarray) -> np.ndarray:
        """(s,) the margins, m, of one point (s, 2) per sample (its ground projection, m).

        The signed distance to the hull of the feet, positive inside; minus the distance to
        the nearest segment between two feet outside or when the feet are collinear; minus the
        distance to the foot for k = 1; NaN where an (x, y) is not finite.
        """
        (px, py), finite = _samples_last(point_xy.T)  # (s,) each
        finite &= self.finite
        if self.fx.shape[0] == 1:
            dx, dy = px - self.fx[0], py - self.fy[0]
            return np.where(finite, -np.sqrt(dx * dx + dy * dy), np.nan)
        # outside: the distance to the nearest segment between two feet
        along = ((px - self.sx) * self.ex + (py - self.sy) * self.ey) / self.length2
        along = np.clip(along, 0.0, 1.0)
        dx = px - (self.sx + along * self.ex)
        dy = py - (self.sy + along * self.ey)
        outside = np.sqrt(np.min(dx * dx + dy * dy, axis=0))
        # inside: the distance to the nearest edge of the hull
        with np.errstate(divide="ignore", invalid="ignore"):
            signed = (self.abx * (py - self.ay) - self.aby * (px - self.ax)) / self.norm
        inner = np.min(np.where(self.is_edge, signed, np.inf), axis=0)
        margin = np.where(self.has_area & (inner >= 0.0), inner, -outside)
        return np.where(finite, margin, np.nan)


class SupportPolygons:
    """The support polygons of N samples, built once for the margins of several points.

    The samples are taken by number of support feet k (:func:`support_sets`), all those of
    one k at once; :meth:`margins` gives the margins of a point per sample (the centre of mass,
    the ZMP) over the same polygons.

    Attributes:
        n_samples: N.
    """

    def __init__(
        self, foot_positions_world: np.ndarray, sets: list[tuple[np.ndarray, np.ndarray]]
    ) -> None:
        """The polygons of the feet (N, n_legs, 3), m, of the ``sets`` of :func:`support_sets`."""
        self.n_samples = foot_positions_world.shape[0]
        self._parts = [
            (rows, _Polygons(foot_positions_world[rows[:, None], legs, :2]))
            for rows, legs in sets
            if legs.shape[1]
        ]

    def margins(self, points_xy: np.ndarray) -> np.ndarray:
        """(N,) the signed distances, m, of one point (N, 2) per sample to its polygon.

        As :func:`support_margins`: positive inside, ``-inf`` with no foot down, NaN where an
        (x, y) of the point or of a support foot is not finite.
        """
        margin = np.full(self.n_samples, -np.inf)
        for rows, polygons in self._parts:
            margin[rows] = polygons.margins(points_xy[rows])
        return margin


def support_polygons(
    foot_positions_world: np.ndarray,
    contact: np.ndarray,
    *,
    groups: list[tuple[np.ndarray, np.ndarray]] | None = None,
) -> SupportPolygons:
    """The support polygons of N samples, for :func:`support_margins` of several points.

    Args:
        foot_positions_world: (N, n_legs, 3) foot positions, m, world frame.
        contact: (N, n_legs) bool, True where the foot supports.
        groups: ``contact_groups(contact)`` when already computed.

    Raises:
        InputError: the shapes do not agree, or ``groups`` names samples or legs outside
            them (negative or beyond).
    """
    feet = np.asarray(foot_positions_world, dtype=float)
    down = np.asarray(contact, dtype=bool)
    if feet.ndim != 3 or feet.shape[2] != 3 or down.shape != feet.shape[:2]:
        raise InputError(
            "foot_positions_world must have shape (N, n_legs, 3) and contact (N, n_legs), got "
            f"{feet.shape} and {down.shape}"
        )
    n, n_legs = down.shape
    sets = support_sets(contact_groups(down) if groups is None else groups, n, n_legs)
    return SupportPolygons(feet, sets)


def support_margins(
    com_world: np.ndarray,
    foot_positions_world: np.ndarray,
    contact: np.ndarray,
    *,
    groups: list[tuple[np.ndarray, np.ndarray]] | None = None,
    polygons: SupportPolygons | None = None,
) -> np.ndarray:
    """Static stability margins of many samples at once, m (positive inside), (N,).

    The same margin as :func:`hexdyn.stability.stability_margin`: the signed distance of the
    centre of mass's ground projection to the convex hull of the support feet (its boundary
    inside, the hull outside; minus the distance to the segment or point when the feet are
    collinear; ``-inf`` with no foot down), all the samples of a number of support feet at
    once (:class:`SupportPolygons`). An edge of the hull is a pair of feet with every other
    foot on its left (within :data:`TURN_TOL_M2`, the hull's collinearity tolerance); inside
    means on the left of every edge, and the distance outside is the distance to the nearest
    segment between two feet (all of them lie in the hull, the hull's edges among them). It is
    checked against :func:`stability_margin`, which builds the hull (Andrew's monotone chain).

    Args:
        com_world: (N, 3) centre of mass, m, world frame.
        foot_positions_world: (N, n_legs, 3) foot positions, m, world frame.
        contact: (N, n_legs) bool, True where the foot supports.
        groups: ``contact_groups(contact)`` when already computed.
        polygons: ``support_polygons(foot_positions_world, contact)`` when already built
            (``groups`` is then not used).

    Returns:
        (N,) margins, m; NaN where the (x, y) of the centre of mass or of a support foot is
        NaN or inf.

    Raises:
        InputError: the shapes do not agree (the polygons' samples among them), or ``groups``
            names samples or legs outside them (negative or beyond).
    """
    down = np.asarray(contact, dtype=bool)
    n = _check_margin_inputs(com_world, foot_positions_world, down)
    if polygons is None:
        polygons = support_polygons(foot_positions_world, down, groups=groups)
    elif polygons.n_samples != n:
        raise InputError(
            f"polygons are of {polygons.n_samples} samples, com_world of {n}: build them with "
            "support_polygons(foot_positions_world, contact)"
        )
    return polygons.margins(np.asarray(com_world, dtype=float)[:, :2])


def _check_margin_inputs(com: np.ndarray, feet: np.ndarray, contact: np.ndarray) -> int:
    """The number of samples N of :func:`support_margins`'s inputs, or InputError.

    Raises:
        InputError: com not (N, 3), feet not (N, n_legs, 3) or contact not (N, n_legs).
    """
    n = np.shape(com)[0] if np.ndim(com) else 0
    if np.shape(com) != (n, 3):
        raise InputError(f"com_world must have shape (N, 3), got {np.shape(com)}")
    n_legs = np.shape(feet)[1] if np.ndim(feet) == 3 else 0
    if np.shape(feet) != (n, n_legs, 3):
        raise InputError(
            f"foot_positions_world must have shape (N, n_legs, 3) = ({n}, n_legs, 3) with "
            f"N = {n} of com_world, got {np.shape(feet)}"
        )
    if contact.shape != (n, n_legs):
        raise InputError(
            f"contact must have shape ({n}, {n_legs}), the (N, n_legs) of "
            f"foot_positions_world {np.shape(feet)}, got {contact.shape}"
        )
    return n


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


__all__ = [
    "StabilityReport",
    "SupportPolygons",
    "contact_groups",
    "convex_hull_2d",
    "stability_margin",
    "stability_over_time",
    "support_margins",
    "support_polygons",
]
