"""The body's path and pose: crab walking, arcs, turning on the spot, body posture.

The planner works in the *walking frame* W: level ground at z = 0 (the ground plane's frame,
:mod:`hexdyn.terrain`), the walk starting at the origin along +x. A forward *profile*
(:mod:`hexdyn.trajectory.body`) gives the path coordinate ``u(t)``, the travel a support foot
makes relative to the body on a straight walk; the path maps it to the body's pose:

* straight: the body centre at ``(c u, y, h)`` (``y`` a diagonal sway, if any);
* an arc of radius ``R`` turning left (``sigma = +1``) or right (``sigma = -1``): the angle
  ``psi = c u / rho`` swept about the centre ``(0, sigma R)``, the body centre at
  ``(R sin psi, sigma R (1 - cos psi), h)`` and its path heading ``sigma psi`` (tangent to the
  arc); ``R = 0`` turns on the spot. ``rho`` is the largest horizontal distance from the turn
  centre to a nominal foot, so the farthest support foot travels ``c`` times the stroke;
* the body frame is yawed by ``-heading`` from the path heading (it walks at ``heading`` in its
  own frame: 90 degrees is crab walking to the left), then rolled, pitched and yawed by the
  posture offsets (``R = Rz(path heading - heading + yaw) Ry(pitch) Rx(roll)``), which may move
  smoothly (a quintic, rest to rest) from a start to an end set-point over the first cycle,
  with the height.

The *stroke scale* ``c`` (1 on a straight forward walk) keeps every support foot reachable:
see :func:`hexdyn.motion.plan_motion`. Each support foothold is the nominal foot placed in the
path's pose half a support's travel after touchdown (without the posture offsets, on the
ground), so the foot passes its nominal position halfway through its support.

A support foot fixed at ``f`` in W is at ``r = R^T (f - p)`` in the body frame, with
``r' = -R^T p' - w x r`` and ``r'' = -R^T p'' - w' x r - 2 w x r' - w x (w x r)`` (``w``,
``w'`` the body's angular velocity and acceleration in the body frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hexdyn._checks import as_times
from hexdyn.rotations import zyx_quaternions, zyx_rotations
from hexdyn.trajectory.body import BodyMotion, BodyTrajectory, LateralSway

Times = float | np.ndarray


def _smoothstep(t: np.ndarray, duration_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rest-to-rest quintic blend 0 -> 1 over ``[0, duration_s]`` and its derivatives."""
    tau = np.clip(t / duration_s, 0.0, 1.0)
    inside = (t > 0.0) & (t < duration_s)
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    sd = np.where(inside, 30.0 * tau**2 * (1.0 - tau) ** 2 / duration_s, 0.0)
    sdd = np.where(
        inside, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration_s**2, 0.0
    )
    return s, sd, sdd


@dataclass(frozen=True)
class Posture:
    """The body's roll, pitch and yaw offsets and height change, moving over ``change_s``.

    Attributes:
        rpy_start_rad: (roll, pitch, yaw) at t = 0, rad.
        rpy_end_rad: (roll, pitch, yaw) from ``change_s`` on, rad.
        height_change_m: the height added by ``change_s`` (0 at t = 0), m.
        change_s: duration of the smooth change, s, > 0.
    """

    rpy_start_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_end_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    height_change_m: float = 0.0
    change_s: float = 1.0

    def at(self, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(rpy, rpy', rpy'', dz, dz', dz'')``: (N, 3) rad and rad/s(^2), (N,) m and m/s(^2)."""
        s, sd, sdd = _smoothstep(t, self.change_s)
        start, end = np.asarray(self.rpy_start_rad), np.asarray(self.rpy_end_rad)
        step = end - start
        rpy = start + s[:, None] * step
        dh = self.height_change_m
        return rpy, sd[:, None] * step, sdd[:, None] * step, s * dh, sd * dh, sdd * dh


@dataclass(frozen=True)
class BodyFrames:
    """The body's orientation at some instants, walking frame (see the module docstring).

    Attributes:
        rotation: (N, 3, 3) body axes in W.
        angular_velocity_body: (N, 3) rad/s, body frame.
        angular_acceleration_body: (N, 3) rad/s^2, body frame (the derivative of the above).
        quaternion: (N, 4) the rotation as unit quaternions ``(x, y, z, w)``.
    """

    rotation: np.ndarray
    angular_velocity_body: np.ndarray
    angular_acceleration_body: np.ndarray
    quaternion: np.ndarray

    def to_body(self, vectors_w: np.ndarray, rows: np.ndarray | slice) -> np.ndarray:
        """W vectors (M, 3) at the instants ``rows`` in the body frame: ``R^T d``."""
        return np.einsum("nji,nj->ni", self.rotation[rows], vectors_w)

    def to_world(self, vectors_b: np.ndarray, rows: np.ndarray | slice) -> np.ndarray:
        """Body-frame vectors (M, 3) at the instants ``rows`` in W: ``R r``."""
        return np.einsum("nij,nj->ni", self.rotation[rows], vectors_b)

    def foot_velocity(
        self, r_b: np.ndarray, velocity_w: np.ndarray, rows: np.ndarray | slice
    ) -> np.ndarray:
        """A fixed foot's velocity relative to the body, body frame: ``-R^T p' - w x r``."""
        w = self.angular_velocity_body[rows]
        return -self.to_body(velocity_w, rows) - np.cross(w, r_b)

    def foot_acceleration(
        self,
        r_b: np.ndarray,
        rd_b: np.ndarray,
        acceleration_w: np.ndarray,
        rows: np.ndarray | slice,
    ) -> np.ndarray:
        """A fixed foot's acceleration relative to the body, body frame (module docstring)."""
        w = self.angular_velocity_body[rows]
        wd = self.angular_acceleration_body[rows]
        return (
            -self.to_body(acceleration_w, rows)
            - np.cross(wd, r_b)
            - 2.0 * np.cross(w, rd_b)
            - np.cross(w, np.cross(w, r_b))
        )


@dataclass(frozen=True)
class PosedPath:
    """The body's motion along a straight or curved path with a heading and posture.

    The same interface as :class:`~hexdyn.trajectory.body.BodyMotion` (``at``, ``path``,
    ``sway``, ``y_m``) plus :meth:`frames` and :meth:`footholds`; positions in the walking
    frame W (module docstring).

    Attributes:
        motion: the forward profile, height and sway.
        heading_rad: the walking direction in the body frame, rad.
        stroke_scale: ``c``, > 0.
        turn_radius_m: None (straight) or the arc's radius, m, >= 0.
        turn_sign: +1 turning left, -1 right.
        reach_radius_m: ``rho``, the farthest nominal foot from the turn centre, m (turning).
        support_travel: the path coordinate's travel over one support (the stroke), m.
        posture: the posture offsets.
    """

    motion: BodyMotion
    heading_rad: float = 0.0
    stroke_scale: float = 1.0
    turn_radius_m: float | None = None
    turn_sign: float = 1.0
    reach_radius_m: float = 1.0
    support_travel: float = 0.0
    posture: Posture = Posture()

    @property
    def sway(self) -> LateralSway | None:
        """The lateral sway (None: none)."""
        return self.motion.sway

    @property
    def y_m(self) -> float:
        """The body path's lateral position, m (W)."""
        return self.motion.y_m

    def with_sway(self, sway: LateralSway | None) -> PosedPath:
        """The same path with a lateral sway."""
        return replace(self, motion=replace(self.motion, sway=sway))

    def path(self) -> PosedPath:
        """The same path without the sway (the one the footholds are placed from)."""
        return self if self.sway is None else self.with_sway(None)

    def _planar(
        self, u: np.ndarray, ud: np.ndarray, udd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Path position, velocity, acceleration (N, 3) at height 0 and path heading, rad."""
        n = u.shape[0]
        p, pd, pdd = np.zeros((3, n, 3))
        c = self.stroke_scale
        if self.turn_radius_m is None:
            p[:, 0], pd[:, 0], pdd[:, 0] = c * u, c * ud, c * udd
            zero = np.zeros(n)
            return p, pd, pdd, zero, zero, zero
        radius, sigma, k = self.turn_radius_m, self.turn_sign, c / self.reach_radius_m
        psi, psid, psidd = k * u, k * ud, k * udd
        cos, sin = np.cos(psi), np.sin(psi)
        p[:, 0], p[:, 1] = radius * sin, sigma * radius * (1.0 - cos)
        pd[:, 0], pd[:, 1] = radius * cos * psid, sigma * radius * sin * psid
        pdd[:, 0] = radius * (cos * psidd - sin * psid**2)
        pdd[:, 1] = sigma * radius * (sin * psidd + cos * psid**2)
        return p, pd, pdd, sigma * psi, sigma * psid, sigma * psidd

    def at(self, t_s: Times, *, line_time_s: Times | None = None) -> BodyTrajectory:
        """The body's position, velocity and acceleration in W at ``t_s`` (N,) s.

        Args:
            t_s: (N,) times, s.
            line_time_s: with a diagonal sway, the times whose support line to follow.
        """
        t = as_times(t_s)
        u = self.motion.profile.evaluate(t)
        p, pd, pdd, _, _, _ = self._planar(u.position_m, u.velocity_mps, u.acceleration_mps2)
        if self.sway is not None:
            line_t = None if line_time_s is None else as_times(line_time_s)
            y, yd, ydd = self.sway.lateral(t, p[:, 0], pd[:, 0], pdd[:, 0], line_time_s=line_t)
            p[:, 1] += y
            pd[:, 1], pdd[:, 1] = yd, ydd
        p[:, 1] += self.motion.y_m
        _, _, _, dz, dzd, dzdd = self.posture.at(t)
        p[:, 2] = self.motion.height_m + dz
        pd[:, 2], pdd[:, 2] = dzd, dzdd
        return BodyTrajectory(t, p, pd, pdd)

    def frames(self, t_s: Times) -> BodyFrames:
        """The body's orientation, angular velocity and acceleration at ``t_s`` (N,) s."""
        t = as_times(t_s)
        u = self.motion.profile.evaluate(t)
        _, _, _, phi, phid, phidd = self._planar(
            u.position_m, u.velocity_mps, u.acceleration_mps2
        )
        rpy, rpyd, rpydd, _, _, _ = self.posture.at(t)
        yaw = phi - self.heading_rad + rpy[:, 2]
        yawd, yawdd = phid + rpyd[:, 2], phidd + rpydd[:, 2]
        rotation = zyx_rotations(yaw, rpy[:, 1], rpy[:, 0])
        # w = yaw' z + pitch' Rz y + roll' Rz Ry x (world axes of W), then in the body frame
        n = t.shape[0]
        ez = np.zeros((n, 3))
        ez[:, 2] = 1.0
        rz = zyx_rotations(yaw, np.zeros(n), np.zeros(n))
        a2 = rz[:, :, 1]
        a3 = rotation[:, :, 0]  # Rz Ry x = R x (Rx leaves x)
        pitchd, rolld = rpyd[:, 1:2], rpyd[:, 0:1]
        w_zy = yawd[:, None] * ez + pitchd * a2
        omega = w_zy + rolld * a3
        a2d = np.cross(yawd[:, None] * ez, a2)
        a3d = np.cross(w_zy, a3)
        alpha = (
            yawdd[:, None] * ez
            + rpydd[:, 1:2] * a2
            + pitchd * a2d
            + rpydd[:, 0:1] * a3
            + rolld * a3d
        )
        to_body = np.swapaxes(rotation, 1, 2)
        return BodyFrames(
            rotation=rotation,
            angular_velocity_body=np.einsum("nij,nj->ni", to_body, omega),
            angular_acceleration_body=np.einsum("nij,nj->ni", to_body, alpha),
            quaternion=zyx_quaternions(yaw, rpy[:, 1], rpy[:, 0]),
        )

    def footholds(self, touchdown_s: np.ndarray, nominal_body: np.ndarray) -> np.ndarray:
        """Footholds (P, 3) in W of supports starting at ``touchdown_s`` (P,) s.

        Args:
            touchdown_s: (P,) touchdown instants, s.
            nominal_body: (P, 3) each support's nominal foot, body frame, on the ground, m.
        """
        u = self.motion.profile.position(touchdown_s) + 0.5 * self.support_travel
        zero = np.zeros_like(u)
        p, _, _, phi, _, _ = self._planar(u, zero, zero)
        p[:, 2] = self.motion.height_m
        p[:, 1] += self.motion.y_m
        rotation = zyx_rotations(phi - self.heading_rad, zero, zero)
        return p + np.einsum("nij,nj->ni", rotation, nominal_body)


def turn_reach_radius_m(
    nominal_body: np.ndarray, heading_rad: float, radius_m: float, sign: float
) -> float:
    """The largest horizontal distance from the turn centre to a nominal foot, m.

    Args:
        nominal_body: (n_legs, 3) the nominal feet, body frame, m.
        heading_rad: the walking direction in the body frame, rad.
        radius_m: the turn radius, m.
        sign: +1 left, -1 right.
    """
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    # the centre lies radius_m to the left (right) of the walking direction, body frame
    centre = sign * radius_m * np.array([-s, c])
    return float(np.max(np.linalg.norm(nominal_body[:, :2] - centre, axis=1)))


__all__ = [
    "BodyFrames",
    "PosedPath",
    "Posture",
    "turn_reach_radius_m",
]
