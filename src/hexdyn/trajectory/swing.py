"""Swing trajectories of one leg: from lift-off to touchdown through a raised middle point.

The paper (section 3.1, eq. 8, Table 3) plans each swing joint as a quintic in time through
the lift-off angles, the angles at a middle point, and the touchdown angles, with a velocity at
each of the three. Everything here is in the *leg frame* (the hip frame of
:mod:`hexdyn.kinematics`), in rad and m, with time measured from lift-off
(``tau = t - t_lift``, 0 to ``duration_s``), as in the paper's Table 3.

The middle point is the midpoint of the lift-off and touchdown foot positions, raised by
``step_height_m`` along the body's up axis and pushed ``lateral_offset_m`` outwards (away from
the body's sagittal plane, perpendicular to the stroke). The defaults, 0.025 m and 0.037 m, give
the paper's middle point (0, 0.230, -0.115) m from the support line y = 0.193 m, z = -0.14 m.

Middle velocity. The paper states no rule for its middle joint velocities (-24, +6, +0.25)
deg/s; they are recovered from Table 3. No simple rule reproduces them: joint 1's is 1.8 times
its mean swing velocity (-40 deg / 3 s), but joints 2 and 3 start and end at the same angle, so
any rule built on ``(q_end - q_start) / T`` gives them 0, and a symmetric foot path would too.
They correspond to a foot velocity at the middle of about (0.096, 0.012, 0.015) m/s: the foot
is still rising (the paper's foot peaks 0.0271 m up at t = 1.77 s, not at 1.5 s) and still
moving outwards. So the middle velocity is a choice (:data:`MIDDLE_VELOCITY_RULES`):

* ``"paper"`` (default): the paper's joint velocities, scaled by ``3 s / duration_s`` (the
  same path, traversed faster or slower) and negated on right legs (whose angles are the
  negated mirror of the left legs'). Exactly the paper's for its 3 s swing.
* ``"cartesian"``: the foot crosses the middle point moving parallel to the stroke at
  ``1.875 * stroke / duration_s`` (the peak speed of a minimum-jerk stroke), mapped to joint
  velocities by the inverse Jacobian; a reasonable choice for other robots.
* an explicit ``(3,)`` array of joint velocities, rad/s.

:func:`plan_swing` plans the paper's joint-space quintic, or with ``space="cartesian"`` moves the
foot along a Cartesian quintic through the same three points (inverse kinematics at every
sample), which puts the apex exactly at the middle point.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from hexdyn._checks import as_times, finite_float, nonnegative_float, positive_float
from hexdyn.errors import InputError, ParameterError, TrajectoryError
from hexdyn.trajectory._legs import (
    across,
    joints_following,
    leg_axes,
    mirror_sign,
    point3,
    solve_jacobian,
)
from hexdyn.trajectory.polynomial import poly_states, quintic_through

if TYPE_CHECKING:
    from hexdyn.kinematics import LegKinematics

#: The spaces a swing is planned in: the joints' (the paper's quintic per joint) or the foot's.
SWING_SPACES = ("joint", "cartesian")
#: Ways to choose the joint velocities at the middle of a swing.
MIDDLE_VELOCITY_RULES = ("paper", "cartesian")

#: The paper's middle-of-swing joint velocities for a left leg, rad/s, for a 3 s swing.
PAPER_MIDDLE_VELOCITY_RAD_S = np.radians([-24.0, 6.0, 0.25])
#: The swing time the paper's middle velocities belong to, s.
PAPER_SWING_TIME_S = 3.0
#: Peak speed of a minimum-jerk stroke over its mean speed.
MIN_JERK_PEAK_RATIO = 1.875


@dataclass(frozen=True)
class SwingParams:
    """How a swing is shaped; one value serves every leg.

    Args:
        step_height_m: rise of the middle point above the midpoint of lift-off and touchdown,
            m, >= 0 (the paper: 0.025 m).
        lateral_offset_m: outward shift of the middle point, m (the paper: 0.037 m; negative
            pulls the foot inwards).
        middle_velocity: ``"paper"``, ``"cartesian"`` (see the module docstring) or a ``(3,)``
            sequence of joint velocities at the middle, rad/s (stored as a tuple).
        middle_fraction: when the middle point is reached, as a fraction of the swing time, in
            (0, 1) (the paper: 0.5).
        branch: inverse-kinematics branch, ``"knee_up"`` (the paper's) or ``"knee_down"``.

    Raises:
        ParameterError: if a number is not finite or out of range.
        InputError: if ``middle_velocity`` is an unknown rule or not 3 finite numbers.
    """

    step_height_m: float = 0.025
    lateral_offset_m: float = 0.037
    middle_velocity: str | tuple[float, float, float] = "paper"
    middle_fraction: float = 0.5
    branch: str = "knee_up"

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "step_height_m", nonnegative_float("step_height_m", self.step_height_m, " m")
        )
        object.__setattr__(
            self, "lateral_offset_m", finite_float("lateral_offset_m", self.lateral_offset_m, " m")
        )
        fraction = finite_float("middle_fraction", self.middle_fraction)
        if not 0.0 < fraction < 1.0:
            raise ParameterError(
                "middle_fraction",
                self.middle_fraction,
                f"middle_fraction must be in (0, 1) (0.5 is mid-swing), got {fraction}",
            )
        object.__setattr__(self, "middle_fraction", fraction)
        rule = self.middle_velocity
        if isinstance(rule, str):
            if rule not in MIDDLE_VELOCITY_RULES:
                raise InputError(
                    f"unknown middle_velocity rule {rule!r}; valid: "
                    f"{', '.join(MIDDLE_VELOCITY_RULES)}, or 3 joint velocities in rad/s"
                )
        else:
            values = np.asarray(rule, dtype=float)
            if values.shape != (3,) or not np.all(np.isfinite(values)):
                raise InputError(
                    "middle_velocity must be 'paper', 'cartesian' or 3 finite joint velocities "
                    f"(rad/s), got {rule!r}"
                )
            object.__setattr__(self, "middle_velocity", tuple(float(v) for v in values))
        if self.branch not in ("knee_up", "knee_down"):
            raise InputError(f"unknown IK branch {self.branch!r}; valid: knee_up, knee_down")


class SwingTrajectory(NamedTuple):
    """One leg's swing sampled at given times (leg frame).

    Attributes:
        tau_s: ``(N,)`` sample times since lift-off, s.
        q: ``(N, 3)`` joint angles, rad.
        qd: ``(N, 3)`` joint velocities, rad/s.
        qdd: ``(N, 3)`` joint accelerations, rad/s^2.
        foot_leg: ``(N, 3)`` foot position in the leg frame, m (forward kinematics of ``q``).
        coeffs: ``(3, 6)`` quintic coefficients in powers of ``tau`` (lowest first): of the
            joint angles (rad) for a joint-space swing, of the foot position (m) for a
            Cartesian swing.
        space: ``"joint"`` or ``"cartesian"``.
        q_middle: ``(3,)`` joint angles at the middle point, rad.
        qd_middle: ``(3,)`` joint velocities at the middle point, rad/s.
    """

    tau_s: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    foot_leg: np.ndarray
    coeffs: np.ndarray
    space: str
    q_middle: np.ndarray
    qd_middle: np.ndarray


def swing_middle_point(
    p_lift_leg: Sequence[float] | np.ndarray,
    p_touch_leg: Sequence[float] | np.ndarray,
    *,
    step_height_m: float,
    lateral_offset_m: float,
    up_leg: Sequence[float] | np.ndarray = (0.0, 0.0, 1.0),
    outward_leg: Sequence[float] | np.ndarray = (0.0, 1.0, 0.0),
) -> np.ndarray:
    """The middle point of a swing, leg frame, m.

    ``midpoint + step_height_m * up + lateral_offset_m * outward``, where ``outward`` is the
    given outward direction made horizontal and perpendicular to the stroke.

    Args:
        p_lift_leg: ``(3,)`` foot position at lift-off, m.
        p_touch_leg: ``(3,)`` foot position at touchdown, m.
        step_height_m: rise above the midpoint, m.
        lateral_offset_m: outward shift, m.
        up_leg: ``(3,)`` the body's up direction in the leg frame.
        outward_leg: ``(3,)`` the outward direction in the leg frame (+y for the paper's left
            legs, -y for the right legs).

    Returns:
        ``(3,)`` the middle point, m.

    Raises:
        InputError: if a shape is wrong, or a lateral offset is asked for along an outward
            direction that is vertical or along the stroke.
    """
    p0 = point3("p_lift_leg", p_lift_leg)
    p1 = point3("p_touch_leg", p_touch_leg)
    return swing_middle_points(
        p0[None, :],
        p1[None, :],
        step_height_m=step_height_m,
        lateral_offset_m=lateral_offset_m,
        up_leg=point3("up_leg", up_leg),
        outward_leg=point3("outward_leg", outward_leg),
    )[0]


def swing_middle_points(
    p_lift_leg: np.ndarray,
    p_touch_leg: np.ndarray,
    *,
    step_height_m: float,
    lateral_offset_m: float,
    up_leg: np.ndarray,
    outward_leg: np.ndarray,
) -> np.ndarray:
    """The middle points of many swings at once; see :func:`swing_middle_point`.

    Args:
        p_lift_leg: ``(n, 3)`` foot positions at lift-off, leg frame, m.
        p_touch_leg: ``(n, 3)`` foot positions at touchdown, leg frame, m.
        step_height_m: rise above the midpoints, m.
        lateral_offset_m: outward shift, m.
        up_leg: ``(3,)`` the body's up direction in the leg frame, or ``(n, 3)`` one per
            swing (swings of several legs, each in its own leg's frame).
        outward_leg: ``(3,)`` or ``(n, 3)`` the outward direction in the leg frame.

    Returns:
        ``(n, 3)`` the middle points, m.

    Raises:
        InputError: a lateral offset is asked for along an outward direction that is vertical
            or along a stroke.
    """
    p0 = np.asarray(p_lift_leg, dtype=float)
    p1 = np.asarray(p_touch_leg, dtype=float)
    up = np.asarray(up_leg, dtype=float)
    out = np.asarray(outward_leg, dtype=float)
    stroke = p1 - p0
    # one up and outward direction per swing (a shared (3,) one broadcast to every swing)
    up = np.broadcast_to(up, stroke.shape)
    up = up / np.sqrt(np.sum(up * up, axis=-1))[:, None]
    out = across(np.broadcast_to(out, stroke.shape), up)
    stroke_h = across(stroke, up)
    along_out = np.sum(stroke_h * out, axis=-1)
    norm_s2 = np.sum(stroke_h * stroke_h, axis=-1)
    share = np.where(np.sqrt(norm_s2) > 1e-12, along_out / np.maximum(norm_s2, 1e-300), 0.0)
    out_n = out - share[:, None] * stroke_h
    norm_o = np.sqrt(np.sum(out_n * out_n, axis=-1))
    flat = norm_o < 1e-9
    if np.any(flat):
        if lateral_offset_m != 0.0:
            raise InputError(
                "the outward direction has no horizontal component across the stroke (a leg "
                "on the body's centre line?); set lateral_offset_m = 0, or give outward_leg"
            )
        out_n[flat] = 0.0
    out_n = out_n / np.where(flat, 1.0, norm_o)[:, None]
    return 0.5 * (p0 + p1) + step_height_m * up + lateral_offset_m * out_n


def middle_joint_velocities(
    kin: LegKinematics,
    params: SwingParams,
    stroke_leg: np.ndarray,
    duration_s: float,
    foot_to_joint: Callable[[np.ndarray], np.ndarray],
) -> np.ndarray:
    """The joint velocities at the middle of many swings of one leg, rad/s, ``(n, 3)``.

    The rule of ``params.middle_velocity`` (see the module docstring), for ``n`` swings at once.

    Args:
        kin: the leg's kinematics.
        params: the swing's shape.
        stroke_leg: ``(n, 3)`` touchdown minus lift-off foot positions, leg frame, m.
        duration_s: the swing time, s, > 0.
        foot_to_joint: maps ``(n, 3)`` foot velocities at the middle points (m/s) to joint
            velocities (the inverse Jacobians there); used by the ``"cartesian"`` rule.
    """
    legs = np.zeros(np.shape(stroke_leg)[0], dtype=np.intp)
    return swing_middle_joint_velocities(
        (kin,), legs, params, stroke_leg, duration_s, foot_to_joint
    )


def swing_middle_joint_velocities(
    kins: Sequence[LegKinematics],
    leg: np.ndarray,
    params: SwingParams,
    stroke_leg: np.ndarray,
    duration_s: float,
    foot_to_joint: Callable[[np.ndarray], np.ndarray],
    *,
    mirror: np.ndarray | None = None,
) -> np.ndarray:
    """The joint velocities at the middle of many swings of several legs, rad/s, ``(n, 3)``.

    As :func:`middle_joint_velocities`, swing ``j`` being one of leg ``kins[leg[j]]``.

    Args:
        kins: the legs' kinematics.
        leg: ``(n,)`` index into ``kins`` of each swing's leg.
        params: the swing's shape.
        stroke_leg: ``(n, 3)`` touchdown minus lift-off foot positions, each in its leg's
            frame, m.
        duration_s: the swing time, s, > 0.
        foot_to_joint: maps ``(n, 3)`` foot velocities at the middle points (m/s) to joint
            velocities (the inverse Jacobians there); used by the ``"cartesian"`` rule.
        mirror: ``(len(kins),)`` each leg's :func:`mirror_sign`, where the caller has them
            (default: from ``kins``).
    """
    rule = params.middle_velocity
    shape = np.shape(stroke_leg)
    if rule == "paper":
        scale = PAPER_SWING_TIME_S / duration_s
        if mirror is None:
            mirror = np.array([mirror_sign(kin) for kin in kins])
        velocity = mirror[leg][:, None] * PAPER_MIDDLE_VELOCITY_RAD_S * scale
        return np.broadcast_to(velocity, shape).copy()
    if rule == "cartesian":
        return foot_to_joint(MIN_JERK_PEAK_RATIO * np.asarray(stroke_leg) / duration_s)
    return np.broadcast_to(np.asarray(rule, dtype=float), shape).copy()


def _foot_to_joint(kin: LegKinematics, q: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Maps ``(n, 3)`` foot velocities at joint angles ``q`` ``(n, 3)`` to joint velocities."""
    return lambda v_leg: solve_jacobian(kin, q, v_leg, None)


def _joint_velocity_from_foot(
    kin: LegKinematics, q: np.ndarray, v_leg: object, name: str
) -> np.ndarray:
    if v_leg is None:
        return np.zeros(3)
    return _foot_to_joint(kin, q[None, :])(point3(name, v_leg)[None, :])[0]


def _check_duration_and_times(
    duration_s: float, tau_s: Sequence[float] | np.ndarray
) -> tuple[float, np.ndarray]:
    duration = positive_float("duration_s", duration_s, " s", "the swing time")
    tau = as_times(tau_s, "tau_s")
    tol = 1e-9 * max(1.0, duration)
    outside = np.flatnonzero((tau < -tol) | (tau > duration + tol))
    if outside.size:
        raise TrajectoryError(
            f"swing sample times must lie in [0, {duration:g}] s after lift-off; "
            f"tau_s[{outside[0]}] = {tau[outside[0]]:g} s"
        )
    return duration, np.clip(tau, 0.0, duration)


def cartesian_middle_velocities(
    stroke_leg: np.ndarray, up_leg: np.ndarray, duration_s: float
) -> np.ndarray:
    """The foot velocity at the middle of Cartesian swings, (..., 3) m/s, leg frame.

    Along the horizontal part of the stroke (the stroke less its component along ``up_leg``)
    at ``1.875 * stroke / duration_s``, the peak speed of a minimum-jerk stroke.

    Args:
        stroke_leg: (..., 3) touchdown minus lift-off foot position, m.
        up_leg: (..., 3) the leg's unit up axis.
        duration_s: the swing time, s.
    """
    return MIN_JERK_PEAK_RATIO * across(stroke_leg, up_leg) / duration_s


def plan_swing(
    kin: LegKinematics,
    p_lift_leg: Sequence[float] | np.ndarray,
    p_touch_leg: Sequence[float] | np.ndarray,
    duration_s: float,
    tau_s: Sequence[float] | np.ndarray,
    params: SwingParams | None = None,
    *,
    space: str = "joint",
    v_lift_leg: Sequence[float] | np.ndarray | None = None,
    v_touch_leg: Sequence[float] | np.ndarray | None = None,
    v_middle_leg: Sequence[float] | np.ndarray | None = None,
) -> SwingTrajectory:
    """One swing from lift-off to touchdown through the middle point, in joint or foot space.

    ``space="joint"``, the paper's (eq. 8, Table 3): one quintic per joint through the joint
    angles at lift-off, middle and touchdown (inverse kinematics of the three foot positions),
    with the joint velocities at lift-off and touchdown from the foot velocities there (zero by
    default: with the paper's rest-to-rest body the support foot is at rest in the leg frame at
    both switching instants) and the middle velocity from ``params.middle_velocity``.

    ``space="cartesian"``: each foot coordinate is a quintic through the same three points; the
    joints follow by inverse kinematics at every sample, ``qd = J^-1 p'`` and
    ``qdd = J^-1 (p'' - J' qd)``. The middle velocity is ``v_middle_leg``, by default
    horizontal along the stroke at ``1.875 * stroke / duration_s``, so each coordinate of a
    symmetric swing is a minimum-jerk profile and the apex is exactly the middle point;
    ``params.middle_velocity`` is not used.

    Args:
        kin: the leg's kinematics (a :class:`hexdyn.kinematics.DHLeg` or ``NumericLeg``).
        p_lift_leg: ``(3,)`` foot position at lift-off, leg frame, m.
        p_touch_leg: ``(3,)`` foot position at touchdown, leg frame, m.
        duration_s: swing time, s, > 0.
        tau_s: ``(N,)`` sample times since lift-off, s, in ``[0, duration_s]``.
        params: the swing's shape; :class:`SwingParams` defaults (the paper's) when None.
        space: ``"joint"`` or ``"cartesian"`` (:data:`SWING_SPACES`).
        v_lift_leg: ``(3,)`` foot velocity at lift-off, leg frame, m/s (default zero).
        v_touch_leg: ``(3,)`` foot velocity at touchdown, leg frame, m/s (default zero).
        v_middle_leg: ``(3,)`` foot velocity at the middle point, leg frame, m/s; Cartesian
            swings only.

    Returns:
        :class:`SwingTrajectory` whose ``coeffs`` ``(3, 6)`` are in powers of ``tau`` (s): of
        the joint angles (rad) for a joint-space swing, of the foot position (m) for a
        Cartesian one.

    Raises:
        UnreachableTarget: a boundary or middle point, or (Cartesian) a sample of the foot path,
            is out of the leg's reach (the message gives its time since lift-off).
        JointLimitError: an IK solution is outside the joint limits.
        TrajectoryError: sample times outside the swing, or a singular Jacobian where a
            velocity must be mapped.
        ParameterError, InputError: bad numbers or shapes, an unknown ``space``, or
            ``v_middle_leg`` given for a joint-space swing.
    """
    if space not in SWING_SPACES:
        raise InputError(f"unknown swing space {space!r}; valid: {', '.join(SWING_SPACES)}")
    if space == "joint" and v_middle_leg is not None:
        raise InputError(
            "v_middle_leg sets a Cartesian swing's middle velocity; a joint-space swing takes "
            "it from params.middle_velocity (or pass space='cartesian')"
        )
    params = SwingParams() if params is None else params
    duration, tau = _check_duration_and_times(duration_s, tau_s)
    p0 = point3("p_lift_leg", p_lift_leg)
    p1 = point3("p_touch_leg", p_touch_leg)
    up, outward = leg_axes(kin)
    p_mid = swing_middle_point(
        p0,
        p1,
        step_height_m=params.step_height_m,
        lateral_offset_m=params.lateral_offset_m,
        up_leg=up,
        outward_leg=outward,
    )
    t_mid = params.middle_fraction * duration
    if space == "joint":
        q0, q_mid, q1 = kin.ik(np.stack([p0, p_mid, p1]), params.branch)
        qd0 = _joint_velocity_from_foot(kin, q0, v_lift_leg, "v_lift_leg")
        qd1 = _joint_velocity_from_foot(kin, q1, v_touch_leg, "v_touch_leg")
        qd_mid = middle_joint_velocities(
            kin, params, (p1 - p0)[None, :], duration, _foot_to_joint(kin, q_mid[None, :])
        )[0]
        coeffs = quintic_through(0.0, q0, qd0, t_mid, q_mid, qd_mid, duration, q1, qd1)
        states = poly_states(coeffs, tau)
        q, qd, qdd = states.position, states.velocity, states.acceleration
    else:
        v0 = np.zeros(3) if v_lift_leg is None else point3("v_lift_leg", v_lift_leg)
        v1 = np.zeros(3) if v_touch_leg is None else point3("v_touch_leg", v_touch_leg)
        if v_middle_leg is None:
            v_mid = cartesian_middle_velocities(p1 - p0, up, duration)
        else:
            v_mid = point3("v_middle_leg", v_middle_leg)
        coeffs = quintic_through(0.0, p0, v0, t_mid, p_mid, v_mid, duration, p1, v1)
        foot = poly_states(coeffs, tau)
        q, qd, qdd = joints_following(
            kin, foot.position, foot.velocity, foot.acceleration, tau, params.branch
        )
        q_mid = kin.ik(p_mid, params.branch)
        qd_mid = _foot_to_joint(kin, q_mid[None, :])(v_mid[None, :])[0]
    return SwingTrajectory(
        tau_s=tau,
        q=q,
        qd=qd,
        qdd=qdd,
        foot_leg=kin.fk(q),
        coeffs=coeffs,
        space=space,
        q_middle=q_mid,
        qd_middle=qd_mid,
    )


__all__ = [
    "MIDDLE_VELOCITY_RULES",
    "SWING_SPACES",
    "SwingParams",
    "SwingTrajectory",
    "cartesian_middle_velocities",
    "plan_swing",
    "swing_middle_point",
]
