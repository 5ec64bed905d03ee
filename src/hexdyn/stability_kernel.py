"""Compiled static stability margins: the centre of mass against the support feet's hull.

:func:`support_margins_of_group` computes, sample by sample in compiled code (numba, compiled
on first use and cached on disk), the margin of :func:`hexdyn.analysis.support_margins` for
the samples of one contact pattern: the signed distance, m, of the centre of mass's ground
projection to the convex hull of the support feet (positive inside); NaN for a sample whose
centre of mass or support foot has a non-finite (x, y).

The wrapper converts its inputs to C-contiguous float64 and int64 arrays (one compiled variant)
but checks no index: ``rows`` and ``legs`` must lie within the arrays (as
:func:`hexdyn.analysis.support_margins` checks).
"""

from __future__ import annotations

import numba
import numpy as np

from hexdyn._kernel_arrays import check_output
from hexdyn.stability import TURN_TOL_M2


@numba.njit(cache=True)
def _group_margins_kernel(  # pragma: no cover - compiled; tested through support_margins_of_group
    com: np.ndarray,
    feet: np.ndarray,
    rows: np.ndarray,
    legs: np.ndarray,
    turn_tol: float,
    margin: np.ndarray,
) -> None:
    k = legs.shape[0]
    fx = np.empty(k)
    fy = np.empty(k)
    for s in range(rows.shape[0]):
        sample = rows[s]
        px = com[sample, 0]
        py = com[sample, 1]
        finite = np.isfinite(px) and np.isfinite(py)
        for j in range(k):
            fx[j] = feet[sample, legs[j], 0]
            fy[j] = feet[sample, legs[j], 1]
            finite = finite and np.isfinite(fx[j]) and np.isfinite(fy[j])
        if not finite:
            margin[sample] = np.nan
            continue
        if k == 1:
            dx = px - fx[0]
            dy = py - fy[0]
            margin[sample] = -np.sqrt(dx * dx + dy * dy)
            continue
        # outside: the distance to the nearest segment between two feet
        outside2 = np.inf
        for i in range(k):
            for j in range(i + 1, k):
                ex = fx[j] - fx[i]
                ey = fy[j] - fy[i]
                length2 = ex * ex + ey * ey
                along = ((px - fx[i]) * ex + (py - fy[i]) * ey) / (
                    length2 if length2 > 0.0 else 1.0
                )
                along = min(max(along, 0.0), 1.0)
                dx = px - (fx[i] + along * ex)
                dy = py - (fy[i] + along * ey)
                outside2 = min(outside2, dx * dx + dy * dy)
        # inside: the distance to the nearest edge of the hull, every foot on its left
        has_area = False
        inner = np.inf
        for a in range(k):
            for b in range(k):
                if a == b:
                    continue
                abx = fx[b] - fx[a]
                aby = fy[b] - fy[a]
                lowest = np.inf
                for c in range(k):
                    turn = abx * (fy[c] - fy[a]) - aby * (fx[c] - fx[a])
                    lowest = min(lowest, turn)
                    if abs(turn) > turn_tol:
                        has_area = True
                norm = np.sqrt(abx * abx + aby * aby)
                if lowest >= -turn_tol and norm > 0.0:
                    signed = (abx * (py - fy[a]) - aby * (px - fx[a])) / norm
                    inner = min(inner, signed)
        margin[sample] = inner if has_area and inner >= 0.0 else -np.sqrt(outside2)


def support_margins_of_group(
    com_world: np.ndarray,
    foot_positions_world: np.ndarray,
    rows: np.ndarray,
    legs: np.ndarray,
    margin: np.ndarray,
) -> None:
    """Margins, m, of the samples ``rows`` supported by the feet ``legs``, written in place.

    Unchecked: the indices must be valid (``rows < N``, ``legs < n_legs``, ``k >= 1``).

    Args:
        com_world: (N, 3) centre of mass, m, world frame.
        foot_positions_world: (N, n_legs, 3) foot positions, m, world frame.
        rows: (s,) int, the samples.
        legs: (k,) int, k >= 1, the support feet of every one of them.
        margin: (N,) float64 margins, m; ``margin[rows]`` is written: the signed distance of
            the centre of mass's (x, y) to the hull of the feet's (x, y), positive inside,
            minus the distance to the nearest segment between two feet outside (or when the
            feet are collinear within :data:`TURN_TOL_M2`); NaN where one of those (x, y) is
            NaN or inf.

    Raises:
        InputError: ``margin`` is not a C-contiguous float64 array (it would not be written).
    """
    check_output(margin, "margin")
    _group_margins_kernel(
        np.ascontiguousarray(com_world, dtype=float),
        np.ascontiguousarray(foot_positions_world, dtype=float),
        np.ascontiguousarray(rows, dtype=np.int64),
        np.ascontiguousarray(legs, dtype=np.int64),
        TURN_TOL_M2,
        margin,
    )


__all__ = ["TURN_TOL_M2", "support_margins_of_group"]
