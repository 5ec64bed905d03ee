"""The best designs of a sweep: the Pareto front of mass and peak torque, and its figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hexdyn.report.pareto import draw_front
from hexdyn.report.pareto import pareto_mask as front_of


def pareto_mask(cost_a: np.ndarray, cost_b: np.ndarray) -> np.ndarray:
    """(n,) bool: the points no other point beats in both costs (lower is better).

    :func:`hexdyn.report.pareto.pareto_mask` of the points whose two costs are finite; NaN
    costs are never on the front.
    """
    a, b = np.asarray(cost_a, dtype=float), np.asarray(cost_b, dtype=float)
    finite = np.isfinite(a) & np.isfinite(b)
    mask = np.zeros(a.shape, dtype=bool)
    if finite.any():
        mask[finite] = front_of(np.column_stack([a[finite], b[finite]]), [True, True])
    return mask


def best_designs(rows: Any) -> Any:
    """The Pareto-optimal ``ok`` rows of mass and peak torque, sorted by mass (a DataFrame)."""
    ok = rows[rows["status"] == "ok"]
    mask = pareto_mask(ok["mass_kg"].to_numpy(), ok["peak_torque_Nm"].to_numpy())
    return ok[mask].sort_values(["mass_kg", "design"], kind="stable")


def write_pareto_figure(rows: Any, path: Path) -> Path:
    """``pareto.png``: peak torque against mass, the front marked; cost of transport too.

    The second panel (cost of transport against mass) is drawn when any design has one.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hexdyn.fileio import atomic_write

    ok = rows[rows["status"] == "ok"]
    failed = len(rows) - len(ok)
    cot = ok["cost_of_transport"].to_numpy(dtype=float)
    panels = 2 if np.isfinite(cot).any() else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.0 * panels, 4.5), squeeze=False)
    mass = ok["mass_kg"].to_numpy(dtype=float)
    for ax, (values, label) in zip(
        axes[0],
        [(ok["peak_torque_Nm"].to_numpy(dtype=float), "peak joint torque |τ| (N·m)"),
         (cot, "cost of transport")],
        strict=False,
    ):
        front = pareto_mask(mass, values)
        draw_front(ax, np.column_stack([mass, values]), front, x_name="total mass (kg)",
                   y_name=label)
    title = f"{len(ok)} designs analysed"
    if failed:
        title += f", {failed} without results"
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)
    plt.close(fig)
    return path
