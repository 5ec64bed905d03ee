"""A payload carried by the trunk: an extra rigid mass added to the trunk's inertia.

The payload is added to a copy of the robot's Pinocchio model (``model.inertias[j] +=
pin.Inertia(...)`` on the joint that carries the trunk), so every dynamics term, the total mass
the paper's body wrench uses and the centre of mass include it; the robot itself is left as it
was. Its centre and inertia are given in the trunk (body) frame.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from hexdyn._checks import nonnegative_float
from hexdyn.errors import InputError
from hexdyn.model.robot import Robot
from hexdyn.rotations import rotate_vectors

if TYPE_CHECKING:  # the plan checks its payload with this module
    from hexdyn.plan import GaitPlan


@dataclass(frozen=True)
class Payload:
    """An extra mass rigidly attached to the trunk.

    Args:
        mass_kg: mass, kg, >= 0.
        com_body_m: (3,) its centre in the body frame, m.
        inertia_kgm2: None (a point mass), or its inertia about its centre in body axes,
            kg m^2: three principal values ``(Ixx, Iyy, Izz)`` or six
            ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)``; symmetric positive semi-definite.

    Raises:
        ParameterError: a negative or non-finite mass.
        InputError: a vector of the wrong length, NaN or inf, or an inertia that is not
            positive semi-definite or breaks the triangle inequality.
    """

    mass_kg: float = 0.0
    com_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia_kgm2: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass_kg", nonnegative_float("payload_kg", self.mass_kg, " kg"))
        com = np.asarray(self.com_body_m, dtype=float)
        if com.shape != (3,) or not np.isfinite(com).all():
            raise InputError(f"payload_com_m must be 3 finite numbers (m), got {self.com_body_m!r}")
        object.__setattr__(self, "com_body_m", tuple(float(c) for c in com))
        matrix = self.inertia_matrix
        eig = np.linalg.eigvalsh(matrix)
        scale = max(1e-12, float(np.abs(eig).max()))
        if eig[0] < -1e-9 * scale or any(
            eig[i] > eig[(i + 1) % 3] + eig[(i + 2) % 3] + 1e-9 * scale for i in range(3)
        ):
            raise InputError(
                f"payload_inertia_kgm2 {self.inertia_kgm2} has principal moments "
                f"{', '.join(f'{e:.4g}' for e in eig)} kg m^2: they must be >= 0 and each at "
                "most the sum of the other two (a rigid body's)"
            )

    @classmethod
    def of_plan(cls, plan: GaitPlan) -> Payload:
        """The payload of a plan's ``payload_kg``, ``payload_com_m``, ``payload_inertia_kgm2``."""
        return cls(plan.payload_kg, plan.payload_com_m, plan.payload_inertia_kgm2)

    @classmethod
    def of_info(cls, info: object) -> Payload:
        """The payload an analysis's ``info`` records (:func:`hexdyn.motion.motion_info`).

        Args:
            info: ``GaitAnalysis.info`` or a run's ``summary.json`` ``info``: ``payload_kg``,
                ``payload_com_m``, ``payload_inertia_kgm2``; no payload (0 kg) where it
                records none or is not a dict.

        Raises:
            InputError: the recorded payload is not readable (the message names the fault).
        """
        info = info if isinstance(info, dict) else {}
        if not info.get("payload_kg"):
            return cls(0.0, (0.0, 0.0, 0.0), None)
        inertia = info.get("payload_inertia_kgm2")
        try:
            return cls(
                info["payload_kg"],
                tuple(info.get("payload_com_m") or (0.0, 0.0, 0.0)),
                None if inertia is None else tuple(inertia),
            )
        except (TypeError, ValueError) as exc:
            raise InputError(f"the analysis's payload cannot be read: {exc}") from exc

    @property
    def inertia_matrix(self) -> np.ndarray:
        """(3, 3) rotational inertia about the payload's centre, body axes, kg m^2."""
        values = self.inertia_kgm2
        if values is None:
            return np.zeros((3, 3))
        v = np.asarray(values, dtype=float)
        if v.shape not in ((3,), (6,)) or not np.isfinite(v).all():
            raise InputError(
                "payload_inertia_kgm2 must be 3 or 6 finite numbers (kg m^2): (Ixx, Iyy, Izz) "
                f"or (Ixx, Iyy, Izz, Ixy, Ixz, Iyz), got {values!r}"
            )
        matrix = np.diag(v[:3])
        if v.shape == (6,):
            matrix[0, 1] = matrix[1, 0] = v[3]
            matrix[0, 2] = matrix[2, 0] = v[4]
            matrix[1, 2] = matrix[2, 1] = v[5]
        return matrix

    @property
    def empty(self) -> bool:
        """Whether there is nothing to carry (no mass)."""
        return self.mass_kg == 0.0


def with_payload(robot: Robot, payload: Payload) -> Robot:
    """The robot with the payload added to its trunk (the robot itself unchanged).

    The copy is kept with the robot (:meth:`Robot.derived`), one per payload, so repeated
    analyses with the same payload share its derived kinematics and layouts.

    Args:
        robot: the robot.
        payload: the payload; an empty one returns ``robot`` itself.

    Returns:
        A :class:`Robot` whose model's trunk inertia includes the payload.
    """
    if payload.empty:
        return robot
    key = f"payload {payload.mass_kg!r} {payload.com_body_m!r} {payload.inertia_kgm2!r}"
    return robot.derived(key, lambda: _add_to_trunk(robot, payload))


def _add_to_trunk(robot: Robot, payload: Payload) -> Robot:
    model = pin.Model(robot.model)  # a copy
    frame = model.frames[model.getFrameId(robot.trunk_frame)]
    joint = int(frame.parentJoint)
    placement = frame.placement  # trunk frame in the joint's frame
    rotation = np.asarray(placement.rotation)
    com_joint = placement.act(np.asarray(payload.com_body_m))
    inertia_joint = rotation @ payload.inertia_matrix @ rotation.T
    model.inertias[joint] = model.inertias[joint] + pin.Inertia(
        payload.mass_kg, com_joint, inertia_joint
    )
    return dataclasses.replace(robot, model=model)


def payload_centre_shift_m(robot_mass_kg: float, payload: Payload) -> np.ndarray:
    """(3,) how far the payload moves the trunk's point of application, body frame, m.

    The paper's model puts the whole mass at the body's centre; with a payload the mass
    ``m + m_p`` sits at ``m_p c_p / (m + m_p)`` from it (``c_p`` the payload's centre).
    """
    total = robot_mass_kg + payload.mass_kg
    if payload.empty or not math.isfinite(total) or total <= 0.0:
        return np.zeros(3)
    return payload.mass_kg * np.asarray(payload.com_body_m) / total


def payload_offset_world(
    plan: GaitPlan,
    total_mass_kg: float,
    quaternions_xyzw: np.ndarray,
    angular_velocity_body: np.ndarray | None = None,
    angular_acceleration_body: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The shift of the trunk's mass centre by the payload and its acceleration, world frame.

    :func:`payload_centre_shift_m` ``s`` (with ``total_mass_kg`` the robot's mass with the
    payload) turned by the body's orientations ``quaternions_xyzw`` (N, 4); a point fixed in
    the body there accelerates by ``R (w' x s + w x (w x s))`` more than the body's centre
    (``w``, ``w'`` the body's angular velocity and acceleration (N, 3), body frame; None: 0).

    Returns:
        ``(offset, acceleration)``: (N, 3) m and (N, 3) m/s^2.
    """
    payload = Payload.of_plan(plan)
    shift = payload_centre_shift_m(total_mass_kg - payload.mass_kg, payload)
    return body_point_world(shift, quaternions_xyzw, angular_velocity_body,
                            angular_acceleration_body)


def body_point_world(
    point_body: np.ndarray,
    quaternions_xyzw: np.ndarray,
    angular_velocity_body: np.ndarray | None = None,
    angular_acceleration_body: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A point fixed in the body: its offset from the body's origin and extra acceleration.

    ``s = point_body`` turned by the body's orientations ``quaternions_xyzw`` (N, 4), and
    ``R (w' x s + w x (w x s))`` (``w``, ``w'`` the body's angular velocity and acceleration
    (N, 3), body frame; None: 0), both world frame.

    Returns:
        ``(offset, acceleration)``: (N, 3) m and (N, 3) m/s^2.
    """
    shift = np.asarray(point_body, dtype=float)
    quaternions = np.asarray(quaternions_xyzw, dtype=float)
    offset = rotate_vectors(quaternions, shift)
    n = quaternions.shape[0]
    w = np.zeros((n, 3)) if angular_velocity_body is None else angular_velocity_body
    wd = np.zeros((n, 3)) if angular_acceleration_body is None else angular_acceleration_body
    extra = np.cross(wd, shift) + np.cross(w, np.cross(w, shift))
    return offset, rotate_vectors(quaternions, extra)


def parse_payload(text: str) -> tuple[float, tuple[float, float, float]]:
    """``"MASS@X,Y,Z"`` (kg, m; ``"@..."`` optional) as ``(mass_kg, com_body_m)``.

    Raises:
        InputError: not of that form, or a number that is not finite.
    """
    mass_text, _, where = str(text).partition("@")
    try:
        mass = float(mass_text)
        parts: Sequence[float] = [float(c) for c in where.split(",")] if where else [0.0] * 3
    except ValueError as exc:
        raise InputError(
            f"--payload {text!r}: expected MASS or MASS@X,Y,Z (kg, body frame m), e.g. "
            "1.0@0,0,0.05"
        ) from exc
    if len(parts) != 3 or not all(math.isfinite(v) for v in (mass, *parts)):
        raise InputError(
            f"--payload {text!r}: expected MASS@X,Y,Z with finite numbers (kg, m), e.g. "
            "1.0@0,0,0.05"
        )
    return mass, (parts[0], parts[1], parts[2])


__all__ = [
    "Payload",
    "body_point_world",
    "parse_payload",
    "payload_centre_shift_m",
    "payload_offset_world",
    "with_payload",
]
