"""Leg helpers shared by the swing and support planners."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hexdyn.errors import InputError, TrajectoryError
from hexdyn.trajectory._checks import finite_array

if TYPE_CHECKING:
    from hexdyn.kinematics import DHLeg


def point3(name: str, value: object) -> np.ndarray:
    arr = finite_array(name, value)
    if arr.shape != (3,):
        raise InputError(f"{name} must have shape (3,), got {arr.shape}")
    return arr


def mirror_sign(kin: DHLeg) -> float:
    """+1 for a leg whose angles are the paper's left-leg angles, -1 for a mirrored leg."""
    return 1.0 if np.sin(kin.alpha_rad[0]) >= 0.0 else -1.0


def leg_axes(kin: DHLeg) -> tuple[np.ndarray, np.ndarray]:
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


def solve_jacobian(kin: DHLeg, q: np.ndarray, rhs: np.ndarray, t: np.ndarray | None) -> np.ndarray:
    """Solve ``J(q) x = rhs`` per sample, (N, 3); TrajectoryError near a singularity."""
    jac = kin.jacobian(q)
    cond = np.linalg.cond(jac)
    bad = ~np.isfinite(cond) | (cond > 1e8)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        when = f" at t = {t[i]:.4f} s" if t is not None else ""
        raise TrajectoryError(
            f"leg {kin.leg.number}: the foot Jacobian is singular{when} (condition number "
            f"{cond[i]:.3g}, q = {np.degrees(q[i]).round(3).tolist()} deg); the leg is stretched "
            "or folded: move the footholds inwards or change the body height"
        )
    return np.linalg.solve(jac, rhs[..., None])[..., 0]
