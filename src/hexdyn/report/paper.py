"""Every number section 5 of the paper states, beside hexdyn's (``hexdyn paper``).

The paper's configuration: the default hexapod, tripod gait, the paper's force model (eq. 11,
legs massless, minimum-norm least squares) and its least-squares support trajectories. Torque
magnitudes are compared (the paper prints them unsigned). ``docs/paper-reproduction.md``
explains each difference.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hexdyn.model.robot import Robot
from hexdyn.result import GaitAnalysis

MIDDLE_LEGS = (3, 4)
CORNER_LEGS = (1, 2, 5, 6)


def paper_analysis(robot: Robot | None = None, rate_hz: float = 100.0) -> GaitAnalysis:
    """The paper's configuration, analyzed: tripod, the paper's forces and support fits.

    Args:
        robot: the default hexapod, or a variant of it (``hexdyn urdf --set ...``): six legs
            that reach the paper's stance.
        rate_hz: sampling rate, Hz.
    """
    from dataclasses import replace

    from hexdyn.analysis import analyze
    from hexdyn.model.robot import load_robot
    from hexdyn.stance import default_plan

    robot = robot if robot is not None else load_robot()
    plan = replace(default_plan(robot), support_mode="paper")
    return analyze(robot, "tripod", force_model="paper", rate_hz=rate_hz, plan=plan)


def _support_abs(analysis: GaitAnalysis, legs: tuple[int, ...], joint: int) -> np.ndarray:
    """|tau| of joint ``joint`` (0-based) of the given legs (1-based) over their supports."""
    support = analysis.joint_in_support
    joint_leg = analysis.joint_leg_index
    values = []
    for number in legs:
        col = int(np.flatnonzero(joint_leg == number - 1)[joint])
        values.append(np.abs(analysis.tau[support[:, col], col]))
    return np.concatenate(values)


def comparison_rows(analysis: GaitAnalysis) -> list[dict[str, Any]]:
    """The rows of ``hexdyn paper``: quantity, unit, the paper's value, hexdyn's value.

    Args:
        analysis: an analysis of the paper's configuration (:func:`paper_analysis`).
    """
    forces = np.linalg.norm(analysis.foot_forces, axis=2)
    middle = [n - 1 for n in MIDDLE_LEGS]
    corner = [n - 1 for n in CORNER_LEGS]
    j2_middle = _support_abs(analysis, MIDDLE_LEGS, 1)
    j2_other = _support_abs(analysis, CORNER_LEGS, 1)
    j1_all = _support_abs(analysis, MIDDLE_LEGS + CORNER_LEGS, 0)
    j3_all = _support_abs(analysis, MIDDLE_LEGS + CORNER_LEGS, 2)
    vertical = analysis.foot_forces[..., 2].sum(axis=1)
    weight = analysis.robot.total_mass_kg * float(-analysis.robot.gravity_world[2])
    rows = [
        ("peak foot force, middle legs", "N", 19.7, float(forces[:, middle].max())),
        ("peak foot force, corner legs", "N", 15.9, float(forces[:, corner].max())),
        ("joint-2 support torque, middle legs, min", "N m", 1.830, float(j2_middle.min())),
        ("joint-2 support torque, middle legs, max", "N m", 2.055, float(j2_middle.max())),
        ("joint-2 support torque, other legs, min", "N m", 0.35, float(j2_other.min())),
        ("joint-2 support torque, other legs, max", "N m", 1.69, float(j2_other.max())),
        ("max joint-1 support torque, all legs", "N m", 0.22, float(j1_all.max())),
        ("max joint-3 support torque, all legs", "N m", 0.22, float(j3_all.max())),
        (
            "max joint-2 over max joint-1/3 support torque",
            "-",
            "8 to 9",
            float(max(j2_middle.max(), j2_other.max()) / max(j1_all.max(), j3_all.max())),
        ),
        ("sum of vertical foot forces, min", "N", "weight", float(vertical.min())),
        ("sum of vertical foot forces, max", "N", "weight", float(vertical.max())),
        ("weight of the robot", "N", "-", weight),
    ]
    return [
        {"quantity": q, "unit": u, "paper": p, "hexdyn": h}
        for q, u, p, h in rows
    ]


def format_rows(rows: list[dict[str, Any]]) -> str:
    """A plain-text table of :func:`comparison_rows`."""
    lines = [f"{'quantity':<48} {'unit':<5} {'paper':>8} {'hexdyn':>9}"]
    for row in rows:
        paper = row["paper"]
        paper_text = f"{paper:8.3f}" if isinstance(paper, float) else f"{paper:>8}"
        lines.append(f"{row['quantity']:<48} {row['unit']:<5} {paper_text} {row['hexdyn']:9.3f}")
    return "\n".join(lines)
