"""Leg helpers shared by the swing and support planners."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hexdyn._checks import finite_array
from hexdyn.errors import InputError
from hexdyn.kinematics import apply_rows, inverse_jacobians

if TYPE_CHECKING:
    from hexdyn.kinematics import LegKinematics



def point3(name: str, value: object) -> np.ndarray:
    arr = finite_array(name, value)
    if arr.shape != (3,):
        raise InputError(f"{name} must have shape (3,), got {arr.shape}")
    return arr


def across(vectors: np.ndarray, unit_axes: np.ndarray) -> np.ndarray:
    """The part of vectors (..., 3) across unit axes (..., 3) or (3,): ``v - (v . u) u``."""
    return vectors - np.sum(vectors * unit_axes, axis=-1)[..., None] * unit_axes


def mirror_sign(kin: LegKinematics) -> float:
    """+1 for a leg whose angles are the paper's left-leg angles, -1 for a mirrored leg.

    A DH leg is mirrored when its first twist is negative; a leg without DH parameters (numeric
    kinematics) when it is on the right side.
    """
    alpha = getattr(kin, "alpha_rad", None)
    if alpha is None:
        return -1.0 if getattr(kin.leg, "side", None) == "right" else 1.0
    return 1.0 if np.sin(alpha[0]) >= 0.0 else -1.0


def leg_axes(kin: LegKinematics) -> tuple[np.ndarray, np.ndarray]:
    """The body's up axis and the leg's outward axis (body +y on the left), in the leg frame."""
    rotation = np.asarray(kin.hip_rotation_body, dtype=float)
    up = np.array([0.0, 0.0, 1.0]) @ rotation
    side = getattr(kin.leg, "side", None)
    if side == "left":
        outward = np.array([0.0, 1.0, 0.0]) @ rotation
    elif side == "right":
        outward = np.array([0.0, -1.0, 0.0]) @ rotation
    else:
        hip = np.asarray(kin.hip_position_body, dtype=float)
        if abs(hip[1]) < 1e-9:
            outward = np.zeros(3)
        else:
            outward = np.array([0.0, np.sign(hip[1]), 0.0]) @ rotation
    return up, outward


def solve_jacobian(
    kin: LegKinematics, q: np.ndarray, rhs: np.ndarray, t: np.ndarray | None
) -> np.ndarray:
    """Solve ``J(q) x = rhs`` per sample, (N, 3): :func:`inverse_jacobians` applied to ``rhs``."""
    return apply_rows(inverse_jacobians(kin, q, t), rhs)


def joints_following(
    kin: LegKinematics,
    position: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    t: np.ndarray,
    branch: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The joints that move a foot along a motion given in the leg frame, each (N, 3).

    ``q`` by inverse kinematics at every sample, ``qd = J^-1 p'`` and
    ``qdd = J^-1 (p'' - J' qd)``, with one Jacobian inverse a sample for both.
    """
    q = kin.ik(position, branch, time_s=t)
    inverse = inverse_jacobians(kin, q, t)
    qd = apply_rows(inverse, velocity)
    return q, qd, apply_rows(inverse, acceleration - kin.jdot_qdot(q, qd))
