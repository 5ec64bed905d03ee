"""Pareto fronts of a sweep's designs, and their plots.

A design is on the front of two (or more) objectives when no other design is at least as good
in every objective and strictly better in one ("better" is smaller for an objective minimized,
larger for one maximized). :func:`pareto_mask` sorts the designs by the first objective and
sweeps once for two objectives, O(n log n); for more it compares every pair, O(n^2 k).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np

from hexdyn.errors import InputError


def pareto_mask(values: np.ndarray, minimize: Sequence[bool]) -> np.ndarray:
    """Which designs are on the Pareto front.

    Args:
        values: objective values, one row per design, (n, k), finite.
        minimize: per objective, True if smaller is better, (k,).

    Returns:
        (n,) bool, True for the non-dominated designs (equal designs are all kept).

    Raises:
        InputError: shapes disagree or a value is not finite.
    """
    points = np.asarray(values, dtype=float)
    if points.ndim != 2 or points.shape[1] != len(minimize) or points.shape[1] < 1:
        raise InputError(
            f"pareto_mask needs values of shape (n, {len(minimize)}), got {points.shape}"
        )
    if not np.all(np.isfinite(points)):
        raise InputError("pareto_mask: every objective value must be finite")
    signs = np.where(np.asarray(minimize, dtype=bool), 1.0, -1.0)
    cost = points * signs  # all minimized now
    n = len(cost)
    if cost.shape[1] == 2:
        order = np.lexsort((cost[:, 1], cost[:, 0]))
        mask = np.zeros(n, dtype=bool)
        best_y = np.inf
        k = 0
        while k < n:  # designs of equal x: the group's best y decides
            group = [order[k]]
            while k + len(group) < n and cost[order[k + len(group)], 0] == cost[order[k], 0]:
                group.append(order[k + len(group)])
            y = cost[group[0], 1]
            if y < best_y:
                for g in group:
                    mask[g] = cost[g, 1] == y
                best_y = y
            k += len(group)
        return mask
    at_least = np.all(cost[:, None, :] <= cost[None, :, :], axis=-1)  # [i, j]: i <= j
    strictly = np.any(cost[:, None, :] < cost[None, :, :], axis=-1)
    dominated = np.any(at_least & strictly, axis=0)
    return ~dominated


def draw_front(
    ax: Any,
    points: np.ndarray,
    mask: np.ndarray,
    *,
    x_name: str,
    y_name: str,
    labels: Sequence[str] | None = None,
) -> None:
    """Draw designs (grey) and their Pareto front (red, joined in x order) on a Matplotlib axes.

    Args:
        ax: the axes.
        points: (n, 2) the designs' two objectives.
        mask: (n,) bool, the front (:func:`pareto_mask`).
        x_name: axis label of the first objective (its unit in it).
        y_name: axis label of the second.
        labels: each design's name (n,); the front's first 30 are written beside them.
    """
    ax.scatter(points[~mask, 0], points[~mask, 1], s=12, color="0.6", label="designs")
    front = points[mask]
    order = np.argsort(front[:, 0], kind="stable")
    ax.plot(
        front[order, 0],
        front[order, 1],
        "o-",
        color="tab:red",
        markersize=5,
        label=f"Pareto front ({int(mask.sum())})",
    )
    if labels is not None:
        for i in np.flatnonzero(mask)[:30]:
            ax.annotate(
                str(labels[i]), points[i], fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
    ax.set_xlabel(x_name)
    ax.set_ylabel(y_name)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def pareto_png(
    x: np.ndarray,
    y: np.ndarray,
    labels: Sequence[str],
    *,
    x_name: str,
    y_name: str,
    minimize: tuple[bool, bool] = (True, True),
    title: str = "",
) -> tuple[bytes, np.ndarray]:
    """A scatter of the designs with their Pareto front, as PNG bytes.

    Args:
        x: first objective per design, (n,).
        y: second objective per design, (n,).
        labels: each design's name (its index), (n,); the front's designs are labelled.
        x_name: axis label of ``x`` (the column name, with its unit suffix).
        y_name: axis label of ``y``.
        minimize: whether smaller is better, per objective.
        title: the plot's title.

    Returns:
        The PNG, and the front's mask (n,).
    """
    from matplotlib.figure import Figure

    points = np.column_stack([x, y]).astype(float)
    mask = pareto_mask(points, minimize)
    fig = Figure(figsize=(6.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    draw_front(ax, points, mask, x_name=x_name, y_name=y_name, labels=labels)
    ax.set_title(title or f"{y_name} against {x_name}")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return buffer.getvalue(), mask


def objective_pairs(
    results: Sequence[str], known: dict[str, bool], mass_columns: Sequence[str] = ("mass_kg",)
) -> list[tuple[str, str]]:
    """The pairs of result columns to plot: the mass against each other objective first.

    At most three pairs: the robot's mass (the first of ``mass_columns`` present) against the
    other known objectives, in ``known``'s order, then pairs of those; a sweep with fewer than
    two known objectives gets its first two numeric results.
    """
    present = [c for c in known if c in results]
    mass = next((c for c in mass_columns if c in present), None)
    others = [c for c in present if c not in mass_columns]
    pairs: list[tuple[str, str]] = [(mass, c) for c in others] if mass else []
    pairs += [(a, b) for i, a in enumerate(others) for b in others[i + 1 :]]
    if not pairs and len(results) >= 2:
        pairs = [(results[0], results[1])]
    return pairs[:3]
