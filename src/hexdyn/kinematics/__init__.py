"""Leg kinematics: DH forward kinematics, closed-form inverse kinematics, foot Jacobians.

Every leg model of hexdyn lives in this package: the paper's DH leg and its closed forms, and
:class:`LegSet` / :class:`LegPoses` over several legs, here; the closed-form IK of 3R legs whose
last two axes are parallel in :mod:`hexdyn.kinematics.pair`; Pinocchio's forward kinematics and
Jacobians with a damped least-squares IK for any other chain in :mod:`hexdyn.kinematics.numeric`;
the leg frame's conversions in :mod:`hexdyn.kinematics.frame`.

Everything is vectorised over samples (leading dimensions). :func:`leg_kinematics` gives each
leg of a robot a :class:`DHLeg` (closed forms) where the leg is a 3R leg of the paper's DH
pattern, a :class:`~hexdyn.kinematics.pair.ParallelPairLeg` (closed-form IK) where its last two
joint axes are parallel, and a :class:`~hexdyn.kinematics.numeric.NumericLeg` (forward
kinematics and Jacobians, damped least-squares IK) otherwise; :class:`LegSet` evaluates points
of several legs in one call. Every leg kind has the same interface (``ik``, ``fk``,
``fk_body``, ``jacobian``, ``jdot_qdot``, ``reachable``, ``body_to_leg``, ``leg_to_body``,
``leg``, ``lower_rad``, ``upper_rad``, ``hip_position_body``, ``hip_rotation_body``).

Frames: the *leg frame* {0} sits at the hip (the first joint), with the orientation of that
joint's frame in the body frame (parallel to the body for the paper's hexapod). The *body
frame* is the trunk's frame. Positions are in metres, angles in radians.

The DH convention is the paper's (Tables 1-2, eqs. 1-4): ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i)
Rx(alpha_i)``. A leg whose URDF chain has that pattern (joint axes along z, each joint placed at
``Tz(d) Tx(a) Rx(alpha)`` of the previous link, the foot at ``Tx(a_3)`` of the last) with
``d = 0``, ``alpha_2 = alpha_3 = 0`` and ``alpha_1 = +-90 deg`` (the 3R insect leg) is read into
a :class:`DHLeg`, whose forward kinematics, Jacobian and ``J' qd`` are the explicit formulas of
eqs. 2-4 and their derivatives (kept equal to Pinocchio's by the tests).

Inverse kinematics (eqs. 5-7), with the paper's sign slips corrected (docs/kinematics.md):
``theta_1 = atan2(p_y, p_x)``; with ``X = sqrt(p_x^2 + p_y^2) - a_1`` and
``Y = p_z / sin(alpha_1)`` the femur and tibia form a planar 2R chain,
``theta_3 = -s acos(D)``, ``D = (X^2 + Y^2 - a_2^2 - a_3^2) / (2 a_2 a_3)``, and
``theta_2 = atan2(Y, X) - atan2(a_3 sin theta_3, a_2 + a_3 cos theta_3)``, where ``s = +1`` for
the knee-up branch (the paper's; ``theta_3 < 0`` on a left leg) times ``sign(sin alpha_1)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
import pinocchio as pin

from hexdyn._checks import require_robot
from hexdyn.errors import (
    InputError,
    JointLimitError,
    ModelError,
    TrajectoryError,
    UnreachableTarget,
)
from hexdyn.kinematics.frame import LegFrameMixin
from hexdyn.kinematics.numeric import NumericLeg, numeric_leg
from hexdyn.kinematics.pair import parallel_pair_leg
from hexdyn.model.robot import Leg, Robot
from hexdyn.model.scratch import pinocchio_data

BRANCHES = ("knee_up", "knee_down")
_TOL = 1e-9
_T = TypeVar("_T")


def _as_points(p: np.ndarray | list, name: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InputError(f"{name} must have shape (..., 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or inf")
    return arr


def _is_closed_pattern(a_m: np.ndarray, alpha_rad: np.ndarray, d_m: np.ndarray) -> bool:
    """Whether DH parameters are the paper's 3R insect leg, for which the closed forms apply.

    That is ``d = 0``, ``alpha_2 = alpha_3 = 0`` and ``alpha_1 = +-90 deg``.
    """
    return bool(
        np.allclose(d_m, 0.0, atol=_TOL)
        and np.allclose(alpha_rad[1:], 0.0, atol=_TOL)
        and abs(abs(np.sin(alpha_rad[0])) - 1.0) < _TOL
    )


def _dh_static(a: float, alpha: float, d: float) -> np.ndarray:
    """``Tz(d) Tx(a) Rx(alpha)`` as a 4x4 matrix."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array(
        [[1.0, 0.0, 0.0, a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]]
    )


@dataclass(frozen=True)
class DHLeg(LegFrameMixin):
    """A 3R leg in Denavit-Hartenberg form, with its hip placement and joint limits.

    Attributes:
        leg: the leg this describes (number, name, joints, foot frame).
        a_m: link lengths a_i, m, (3,) (the paper's L_1, L_2, L_3).
        alpha_rad: link twists alpha_i, rad, (3,).
        d_m: joint distances d_i, m, (3,).
        lower_rad, upper_rad: joint limits, rad, (3,).
        hip_position_body: leg-frame origin in the body frame, m, (3,).
        hip_rotation_body: leg-frame orientation in the body frame, (3, 3).
    """

    leg: Leg
    a_m: np.ndarray
    alpha_rad: np.ndarray
    d_m: np.ndarray
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    hip_position_body: np.ndarray = field(repr=False)
    hip_rotation_body: np.ndarray = field(repr=False)
    _params: tuple = field(init=False, repr=False, compare=False)
    _sign: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # The parameters are read once: the leg is treated as immutable (so is its model).
        if not _is_closed_pattern(self.a_m, self.alpha_rad, self.d_m):
            raise ModelError(
                f"leg {self.leg.number} ({self.leg.name}) is not a 3R leg of the paper's DH "
                "pattern (d = 0, alpha_2 = alpha_3 = 0, alpha_1 = +-90 deg); use "
                "hexdyn.kinematics.numeric_leg"
            )
        a1, a2, a3 = (float(x) for x in self.a_m)
        alpha1 = float(self.alpha_rad[0])
        object.__setattr__(self, "_params", (a1, a2, a3, np.cos(alpha1), np.sin(alpha1)))
        object.__setattr__(self, "_sign", float(np.sign(np.sin(alpha1))))

    # ----------------------------------------------------------------- structure
    @property
    def closed_form(self) -> bool:
        """True: a :class:`DHLeg` is always of the paper's 3R insect-leg pattern.

        Its forward kinematics, Jacobian and ``J' qd`` are the explicit formulas (eqs. 2-4 and
        their derivatives), its IK the closed form (eqs. 5-7, corrected).
        """
        return True

    @property
    def reach_m(self) -> float:
        """Largest distance of the foot from the femur joint, m (a_2 + a_3)."""
        return float(self.a_m[1] + self.a_m[2])

    # ----------------------------------------------------------------- forward
    def fk(self, q: np.ndarray) -> np.ndarray:
        """Foot position in the leg frame, m, (..., 3), from joint angles q (..., 3) rad."""
        return _closed_fk(self._params, _closed_trig(_as_points(q, "q")))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Foot Jacobian dp/dq in the leg frame, m/rad, (..., 3, 3) (column j = joint j)."""
        return _closed_jacobian(self._params, _closed_trig(_as_points(q, "q")))

    def jacobian_body(self, q: np.ndarray) -> np.ndarray:
        """Foot Jacobian in the body frame, (..., 3, 3)."""
        return self.hip_rotation_body @ self.jacobian(q)

    def jdot_qdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The foot acceleration at zero joint acceleration, ``J'(q, qd) qd``, m/s^2, (..., 3).

        Leg frame. Used for ``qdd = J^-1 (p'' - J' qd)``.
        """
        return _closed_jdot_qdot(
            self._params, _closed_trig(_as_points(q, "q")), _as_points(qd, "qd")
        )

    # ----------------------------------------------------------------- inverse
    def ik(
        self,
        p_leg: np.ndarray,
        branch: str = "knee_up",
        *,
        check_limits: bool = True,
        time_s: np.ndarray | None = None,
    ) -> np.ndarray:
        """Closed-form inverse kinematics (eqs. 5-7, corrected), vectorised.

        Args:
            p_leg: foot targets in the leg frame, m, (..., 3).
            branch: ``"knee_up"`` (the paper's configuration) or ``"knee_down"``.
            check_limits: raise when a solution is outside the joint limits.
            time_s: optional sample times (...,), s, named in error messages.

        Returns:
            Joint angles, rad, (..., 3).

        Raises:
            UnreachableTarget: a target is out of reach (names the leg, the target and the miss).
            JointLimitError: a solution is outside a joint's limits (names the joint and limit).
        """
        if branch not in BRANCHES:
            raise InputError(f"unknown IK branch {branch!r}; valid: {', '.join(BRANCHES)}")
        p = _as_points(p_leg, "p_leg")
        q, bad, dist = _closed_ik(self._params, self._sign, p, branch)
        if np.any(bad):
            self._raise_unreachable(p, dist, bad, time_s)
        if check_limits:
            self.check_limits(q, time_s=time_s)
        return q

    def ik_body(self, p_body: np.ndarray, branch: str = "knee_up", **kwargs: object) -> np.ndarray:
        """Inverse kinematics of body-frame targets (..., 3); see :meth:`ik`."""
        return self.ik(self.body_to_leg(_as_points(p_body, "p_body")), branch, **kwargs)  # type: ignore[arg-type]

    def reachable(self, p_leg: np.ndarray, *, check_limits: bool = True) -> np.ndarray:
        """(...,) whether each leg-frame target (..., 3) is reachable (within the limits).

        On the paper's knee-up branch, as :meth:`ik` solves it.
        """
        p = _as_points(p_leg, "p_leg")
        q, bad, _ = _closed_ik(self._params, self._sign, p, "knee_up")
        if check_limits:
            inside = (q >= self.lower_rad - 1e-12) & (q <= self.upper_rad + 1e-12)
            bad = bad | ~np.all(inside, axis=-1)
        return ~bad

    def check_limits(self, q: np.ndarray, *, time_s: np.ndarray | None = None) -> None:
        """Raise :class:`JointLimitError` for the first angle outside its joint's limits."""
        q = np.asarray(q, dtype=float)
        below = q < self.lower_rad - 1e-12
        above = q > self.upper_rad + 1e-12
        if not (np.any(below) or np.any(above)):
            return
        index = np.argwhere(below | above)[0]
        joint = int(index[-1])
        value = float(q[tuple(index)])
        when = ""
        if time_s is not None and q.ndim > 1:
            when = f" at t = {float(np.asarray(time_s)[tuple(index[:-1])]):.4f} s"
        name = self.leg.joint_names[joint]
        lo, hi = self.lower_rad[joint], self.upper_rad[joint]
        raise JointLimitError(
            name,
            value,
            lo,
            hi,
            f"leg {self.leg.number} ({self.leg.name}): joint {name!r} would be at "
            f"{np.degrees(value):.2f} deg{when}, outside its limits [{np.degrees(lo):.2f}, "
            f"{np.degrees(hi):.2f}] deg; move the target or widen the limit in the URDF",
        )

    def _raise_unreachable(
        self, p: np.ndarray, dist: np.ndarray, bad: np.ndarray, time_s: np.ndarray | None
    ) -> None:
        index = tuple(np.argwhere(bad)[0]) if bad.ndim else ()
        a2, a3 = self.a_m[1], self.a_m[2]
        d = float(dist[index])
        if d > a2 + a3:
            miss, how = d - (a2 + a3), f"beyond its reach of {a2 + a3:.3f} m"
        else:
            miss, how = abs(a2 - a3) - d, f"inside its minimum reach of {abs(a2 - a3):.3f} m"
        target = p[index]
        when = ""
        if time_s is not None:
            when = f" at t = {float(np.asarray(time_s)[index]):.4f} s"
        coords = ", ".join(f"{c:.4f}" for c in target)
        raise UnreachableTarget(
            self.leg.number,
            target,
            miss,
            f"leg {self.leg.number} ({self.leg.name}) target ({coords}) m (leg frame){when} is "
            f"{miss:.4f} m {how} (distance from the femur joint {d:.4f} m)",
            time_s=None if time_s is None else float(np.asarray(time_s)[index]),
        )


# --------------------------------------------------------------------------- closed form
# The paper's leg (d = 0, alpha_2 = alpha_3 = 0): with x = a2 c2 + a3 c23, y = a2 s2 + a3 s23
# and r = a1 + x, the foot is p = Rz(theta_1) (r, ca y, sa y) (ca, sa: cos and sin of alpha_1;
# ca = 0 for the paper's +-90 deg, kept so the formulas equal the DH product exactly), eqs. 2-4.
# ``params`` is (a1, a2, a3, ca, sa): floats for one leg, or per point a float where every leg
# has the same value and an (M,) array of each point's leg's value otherwise. ``trig`` is
# :func:`_closed_trig` of the joint angles, shared by the formulas evaluated at the same angles.
_Trig = tuple[np.ndarray, np.ndarray]


def _closed_trig(q: np.ndarray) -> _Trig:
    """The cosines and sines of theta_1, theta_2 and theta_2 + theta_3, each (3, ...)."""
    angles = np.moveaxis(q, -1, 0).copy()  # (theta_1, theta_2, theta_3) to ... theta_2 + theta_3
    angles[2] += angles[1]
    return np.cos(angles), np.sin(angles)


def _closed_fk(params: tuple, trig: _Trig) -> np.ndarray:
    """Foot positions (..., 3), leg frame, of the paper's leg (eqs. 2-4)."""
    a1, a2, a3, ca, sa = params
    (c1, c2, c23), (s1, s2, s23) = trig
    x = a2 * c2 + a3 * c23
    y = a2 * s2 + a3 * s23
    r = a1 + x
    out = np.empty((*c1.shape, 3))
    out[..., 0] = r * c1 - ca * y * s1
    out[..., 1] = r * s1 + ca * y * c1
    out[..., 2] = sa * y
    return out


def _closed_jacobian(params: tuple, trig: _Trig) -> np.ndarray:
    """Foot Jacobians dp/dq (..., 3, 3), leg frame, of the paper's leg."""
    a1, a2, a3, ca, sa = params
    (c1, c2, c23), (s1, s2, s23) = trig
    x3, y3 = a3 * c23, a3 * s23
    x = a2 * c2 + x3
    y = a2 * s2 + y3
    r = a1 + x
    out = np.empty((*c1.shape, 3, 3))
    # column 1: Rz' (r, ca y) = (-p_y, p_x, 0)
    out[..., 0, 0] = -(r * s1 + ca * y * c1)
    out[..., 1, 0] = r * c1 - ca * y * s1
    out[..., 2, 0] = 0.0
    # columns 2 and 3: d(x, y)/dtheta_2 = (-y, x), d(x, y)/dtheta_3 = (-y3, x3)
    out[..., 0, 1] = -y * c1 - ca * x * s1
    out[..., 1, 1] = -y * s1 + ca * x * c1
    out[..., 2, 1] = sa * x
    out[..., 0, 2] = -y3 * c1 - ca * x3 * s1
    out[..., 1, 2] = -y3 * s1 + ca * x3 * c1
    out[..., 2, 2] = sa * x3
    return out


def _closed_jdot_qdot(params: tuple, trig: _Trig, qd: np.ndarray) -> np.ndarray:
    """``J'(q, qd) qd`` (..., 3), leg frame, of the paper's leg: p'' at zero joint acceleration.

    With u = (r, ca y) and w1 = theta_1', p''_xy = Rz(theta_1) (u'' + 2 w1 S u' - w1^2 u)
    (S the 90 deg rotation) and p''_z = sa y''; x'' and y'' at zero joint acceleration are
    ``-(a2 (c2, s2) w2^2 + a3 (c23, s23) w23^2)`` with w2 = theta_2', w23 = theta_2' + theta_3'.
    """
    a1, a2, a3, ca, sa = params
    (c1, c2, c23), (s1, s2, s23) = trig
    w1, w2 = qd[..., 0], qd[..., 1]
    w23 = w2 + qd[..., 2]
    x = a2 * c2 + a3 * c23
    y = a2 * s2 + a3 * s23
    r = a1 + x
    xd = -a2 * s2 * w2 - a3 * s23 * w23
    yd = a2 * c2 * w2 + a3 * c23 * w23
    w2sq, w23sq, w1sq = w2 * w2, w23 * w23, w1 * w1
    xdd = -a2 * c2 * w2sq - a3 * c23 * w23sq
    ydd = -a2 * s2 * w2sq - a3 * s23 * w23sq
    b0 = xdd - 2.0 * ca * w1 * yd - w1sq * r
    b1 = ca * ydd + 2.0 * w1 * xd - w1sq * ca * y
    out = np.empty((*np.broadcast_shapes(np.shape(c1), np.shape(w1)), 3))  # q and qd broadcast
    out[..., 0] = c1 * b0 - s1 * b1
    out[..., 1] = s1 * b0 + c1 * b1
    out[..., 2] = sa * ydd
    return out


def _closed_ik(
    params: tuple, sign_alpha: float | np.ndarray, p: np.ndarray, branch: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form IK (eqs. 5-7, corrected) of leg-frame targets p (..., 3) of the paper's leg.

    Returns:
        ``(q, bad, dist)``: joint angles (..., 3) rad (meaningless where ``bad``), the targets
        out of reach (...,) and their distances from the femur joint (...,) m.
    """
    a1, a2, a3, _, _ = params
    theta1 = np.arctan2(p[..., 1], p[..., 0])
    x = np.hypot(p[..., 0], p[..., 1]) - a1
    y = p[..., 2] * sign_alpha
    dist = np.hypot(x, y)
    cos3 = (dist**2 - a2**2 - a3**2) / (2.0 * a2 * a3)
    bad = np.abs(cos3) > 1.0 + 1e-12
    knee = 1.0 if branch == "knee_up" else -1.0
    theta3 = -knee * sign_alpha * np.arccos(np.clip(cos3, -1.0, 1.0))
    theta2 = np.arctan2(y, x) - np.arctan2(a3 * np.sin(theta3), a2 + a3 * np.cos(theta3))
    return np.stack([theta1, _wrap(theta2), theta3], axis=-1), bad, dist


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def _is_dh_placement(placement: pin.SE3) -> tuple[float, float, float] | None:
    """``(a, alpha, d)`` when ``placement = Tz(d) Tx(a) Rx(alpha)``, else None."""
    t = placement.translation
    r = placement.rotation
    if abs(t[1]) > _TOL:
        return None
    alpha = float(np.arctan2(r[2, 1], r[1, 1]))
    if not np.allclose(r, _dh_static(0.0, alpha, 0.0)[:3, :3], atol=_TOL):
        return None
    return float(t[0]), alpha, float(t[2])


def dh_leg(robot: Robot, leg: Leg) -> DHLeg | None:
    """A leg's DH parameters read from its Pinocchio model, or None.

    None unless the leg is a 3R leg of the paper's closed-form pattern (other legs get a
    :class:`~hexdyn.kinematics.numeric.NumericLeg`).
    """
    model = robot.model
    if leg.n_joints != 3:
        return None
    if any(model.joints[j].shortname() != "JointModelRZ" for j in leg.joint_ids):
        return None
    params = []
    for j in leg.joint_ids[1:]:
        found = _is_dh_placement(model.jointPlacements[j])
        if found is None:
            return None
        params.append(found)
    foot = model.frames[leg.foot_frame_id]
    if foot.parentJoint != leg.joint_ids[-1]:
        return None
    found = _is_dh_placement(foot.placement)
    if found is None:
        return None
    params.append(found)
    a, alpha, d = (np.array(x) for x in zip(*params, strict=True))
    if not _is_closed_pattern(a, alpha, d):
        return None
    return DHLeg(
        leg=leg,
        a_m=a,
        alpha_rad=alpha,
        d_m=d,
        lower_rad=np.array([model.lowerPositionLimit[i] for i in leg.idx_q]),
        upper_rad=np.array([model.upperPositionLimit[i] for i in leg.idx_q]),
        hip_position_body=leg.hip_position_body,
        hip_rotation_body=leg.hip_rotation_body,
    )


#: The kinematics of one leg: closed-form DH or numeric.
LegKinematics = DHLeg | NumericLeg


def per_robot(robot: Robot, key: str, make: Callable[[], _T]) -> _T:
    """``make()``, computed once per robot and key: :meth:`hexdyn.model.Robot.derived`."""
    return robot.derived(key, make)


def leg_kinematics(robot: Robot) -> tuple[LegKinematics, ...]:
    """The kinematics of every leg of a robot, in leg order.

    Read from the model once per robot and kept with it (:meth:`hexdyn.model.Robot.derived`:
    the model is treated as immutable).

    Returns:
        Per leg, a :class:`DHLeg` where the leg is a 3R chain of the paper's closed-form DH
        pattern; else a :class:`~hexdyn.kinematics.pair.ParallelPairLeg` (closed-form IK) where
        it is a 3R chain whose last two joint axes are parallel (coxa-femur-tibia legs with offsets,
        mammal-like sagittal legs); else a :class:`~hexdyn.kinematics.numeric.NumericLeg`.

    Raises:
        ModelError: a leg's joint is neither revolute nor prismatic.
    """
    require_robot(robot, "leg_kinematics")
    return robot.derived("leg_kinematics", lambda: _read_leg_kinematics(robot))


def _read_leg_kinematics(robot: Robot) -> tuple[LegKinematics, ...]:

    out: list[LegKinematics] = []
    for leg in robot.legs:
        kin: LegKinematics | None = dh_leg(robot, leg)
        if kin is None and leg.n_joints == 3:
            kin = parallel_pair_leg(robot, leg)
        out.append(kin if kin is not None else numeric_leg(robot, leg))
    return tuple(out)


#: A foot Jacobian whose 2-norm condition number exceeds this counts as singular.
SINGULAR_CONDITION = 1e8


def _raise_singular(
    kin: LegKinematics, q: np.ndarray, cond: np.ndarray, bad: np.ndarray, t: np.ndarray | None
) -> None:
    i = int(np.flatnonzero(bad)[0])
    when = f" at t = {t[i]:.4f} s" if t is not None else ""
    raise TrajectoryError(
        f"leg {kin.leg.number}: the foot Jacobian is singular{when} (condition number "
        f"{cond[i]:.3g}, q = {np.degrees(q[i]).round(3).tolist()} deg); the leg is stretched "
        "or folded: move the footholds inwards or change the body height"
    )


def inverse_jacobians(kin: LegKinematics, q: np.ndarray, t: np.ndarray | None) -> np.ndarray:
    """Inverses of the foot Jacobians ``J(q)^-1``, (N, 3, 3), leg frame, rad/m.

    A Jacobian whose 2-norm condition number is above :data:`SINGULAR_CONDITION` counts as
    singular, checked without a singular value decomposition of every
    sample: the Frobenius condition number ``||J|| ||J^-1||`` bounds the 2-norm one from above,
    so only samples above the limit by that bound are decomposed.

    Args:
        kin: the leg's kinematics.
        q: (N, 3) joint angles, rad.
        t: (N,) sample times named in the error, s, or None.

    Raises:
        TrajectoryError: a Jacobian is singular (names the leg, the time and the angles).
    """
    return _checked_inverse(
        kin.jacobian(q), lambda cond, bad: _raise_singular(kin, q, cond, bad, t)
    )


def _checked_inverse(
    jac: np.ndarray, on_singular: Callable[[np.ndarray, np.ndarray], None]
) -> np.ndarray:
    """Inverses (M, 3, 3) of foot Jacobians (M, 3, 3), with the rule of :func:`inverse_jacobians`.

    Args:
        jac: (M, 3, 3) the Jacobians.
        on_singular: called with the condition numbers (M,) and the singular rows (M,) bool
            where some Jacobian is singular; it raises.
    """
    inverse = _inverse_3x3(jac)
    with np.errstate(invalid="ignore", over="ignore"):
        bound = np.sqrt(np.sum(jac * jac, axis=(-2, -1)) * np.sum(inverse * inverse, axis=(-2, -1)))
    suspect = ~(bound <= SINGULAR_CONDITION)
    if np.any(suspect):
        cond = np.ones(bound.shape)
        cond[suspect] = np.linalg.cond(jac[suspect])
        bad = ~np.isfinite(cond) | (cond > SINGULAR_CONDITION)
        if np.any(bad):
            on_singular(cond, bad)
        inverse[suspect] = np.linalg.inv(jac[suspect])
    return inverse


def _inverse_3x3(m: np.ndarray) -> np.ndarray:
    """Inverses (N, 3, 3) of 3x3 matrices by their adjugates.

    A singular matrix gives inf or NaN entries (no exception).
    """
    a, b, c = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    d, e, f = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    g, h, i = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    cof_a, cof_b, cof_c = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * cof_a + b * cof_b + c * cof_c
    adj = np.empty_like(m)
    adj[..., 0, 0], adj[..., 1, 0], adj[..., 2, 0] = cof_a, cof_b, cof_c
    adj[..., 0, 1] = c * h - b * i
    adj[..., 0, 2] = b * f - c * e
    adj[..., 1, 1] = a * i - c * g
    adj[..., 1, 2] = c * d - a * f
    adj[..., 2, 1] = b * g - a * h
    adj[..., 2, 2] = a * e - b * d
    with np.errstate(divide="ignore", invalid="ignore"):
        return adj / det[..., None, None]


def apply_rows(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``matrices @ vectors`` row by row: (M, 3, 3) and (M, 3) to (M, 3)."""
    return (
        matrices[:, :, 0] * vectors[:, 0, None]
        + matrices[:, :, 1] * vectors[:, 1, None]
        + matrices[:, :, 2] * vectors[:, 2, None]
    )


def _rows_times(vectors: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    """``vectors @ matrices`` row by row: (M, 3) and (M, 3, 3) to (M, 3)."""
    return (
        vectors[:, 0, None] * matrices[:, 0]
        + vectors[:, 1, None] * matrices[:, 1]
        + vectors[:, 2, None] * matrices[:, 2]
    )


# --------------------------------------------------------------------------- all legs at once
class LegSet:
    """Every leg of a robot, evaluated on points of several legs in one call.

    Points of all legs are stacked along one axis (M,) with the leg of each point in ``leg``
    (indices into ``kins``), so the legs may have different numbers of points; results come in
    the points' order. Where every leg is a closed-form :class:`DHLeg` the parameters of each
    point's leg are gathered and the formulas evaluated once for all points; otherwise each
    leg is called on its own points, in their order. Errors (a target out of reach, a joint
    limit) are raised by the first failing leg (in leg order) on its own points, with its
    message, so an error names the same point as the leg's own call. :meth:`at` keeps what
    the forward kinematics, the Jacobians and ``J' qd`` share at the same angles.

    Per-leg arrays are gathered with ``np.take(..., axis=0)``, several times faster than
    indexing for these (M, 3) and (M, 3, 3) gathers.

    Attributes:
        kins: the legs, in leg order.
        closed_form: whether every leg is a closed-form :class:`DHLeg`.
        rotation: (n_legs, 3, 3) leg-frame orientations in the body frame.
        hip: (n_legs, 3) leg-frame origins in the body frame, m.
    """

    def __init__(self, kins: tuple[LegKinematics, ...]) -> None:
        self.kins = tuple(kins)
        self.closed_form = bool(kins) and all(isinstance(k, DHLeg) for k in kins)
        self.rotation = np.array([np.asarray(k.hip_rotation_body, dtype=float) for k in kins])
        self.hip = np.array([np.asarray(k.hip_position_body, dtype=float) for k in kins])
        # leg frames parallel to the body (the paper's hexapod): rotating is the identity
        self._parallel = bool(np.all(self.rotation == np.eye(3)))
        if self.closed_form:
            dh = [k for k in kins if isinstance(k, DHLeg)]
            table = np.array([k._params for k in dh], dtype=float)
            # per parameter: a float where every leg has the same value (nothing to gather)
            self._table = tuple(
                float(column[0]) if np.all(column == column[0]) else column.copy()
                for column in table.T
            )
            self._sign = np.array([k._sign for k in dh])
            # the joint limits widened by the tolerance of each leg's own check, rad
            self._lower = np.array([k.lower_rad for k in kins]) - 1e-12
            self._upper = np.array([k.upper_rad for k in kins]) + 1e-12

    def _params(self, leg: np.ndarray) -> tuple:
        """The closed forms' ``(a1, a2, a3, ca, sa)`` of points of legs ``leg`` (M,)."""
        return tuple(p if isinstance(p, float) else p[leg] for p in self._table)

    def _each_leg(self, leg: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """``(i, rows)`` of every leg with points, rows in their order."""
        order = np.argsort(leg, kind="stable")
        cuts = np.cumsum(np.bincount(leg, minlength=len(self.kins)))
        rows = np.split(order, cuts[:-1])
        return [(i, r) for i, r in enumerate(rows) if r.size]

    def _per_leg(
        self, method: str, leg: np.ndarray, *arrays: np.ndarray, shape: tuple[int, ...] = (3,)
    ) -> np.ndarray:
        """Each leg's own ``method`` on its rows of ``arrays``, gathered in the points' order."""
        out = np.empty((len(leg), *shape))
        for i, rows in self._each_leg(leg):
            out[rows] = getattr(self.kins[i], method)(*(x[rows] for x in arrays))
        return out

    def at(self, q: np.ndarray, leg: np.ndarray) -> LegPoses:
        """The legs at joint angles q (M, 3) rad, point m of leg ``leg[m]``."""
        return LegPoses(self, q, leg)

    def body_to_leg(self, p_body: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """Body-frame points (M, 3) to their legs' frames, m."""
        return self.rotate_to_leg(p_body - np.take(self.hip, leg, axis=0), leg)

    def rotate_to_leg(self, v_body: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """Body-frame vectors (M, 3) in their legs' axes (``v @ R``)."""
        if self._parallel:
            return np.array(v_body, dtype=float)
        return _rows_times(v_body, np.take(self.rotation, leg, axis=0))

    def fk(self, q: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """Foot positions (M, 3), each in its leg's frame, m, of joint angles q (M, 3) rad."""
        return self.at(q, leg).fk()

    def fk_body(self, q: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """Foot positions (M, 3) in the body frame, m."""
        return self.at(q, leg).fk_body()

    def jacobian(self, q: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """Foot Jacobians (M, 3, 3), leg frames, m/rad."""
        return self.at(q, leg).jacobian()

    def jacobian_body(self, q: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """Foot Jacobians (M, 3, 3) in the body frame (``R_leg @ J``), m/rad."""
        return self.at(q, leg).jacobian_body()

    def jdot_qdot(self, q: np.ndarray, qd: np.ndarray, leg: np.ndarray) -> np.ndarray:
        """``J'(q, qd) qd`` (M, 3), leg frames, m/s^2."""
        return self.at(q, leg).jdot_qdot(qd)

    def inverse_jacobians(
        self, q: np.ndarray, leg: np.ndarray, time_s: np.ndarray
    ) -> np.ndarray:
        """Inverse foot Jacobians (M, 3, 3), leg frames, rad/m: see :class:`LegPoses`."""
        return self.at(q, leg).inverse_jacobians(time_s)

    def ik(
        self,
        p_leg: np.ndarray,
        leg: np.ndarray,
        branch: str = "knee_up",
        *,
        time_s: np.ndarray | None = None,
    ) -> np.ndarray:
        """Inverse kinematics of targets (M, 3), each in its leg's frame, joint limits checked.

        As each leg's own ``ik``; the first leg (in leg order) with a target out of reach or a
        solution outside its limits raises its own error.

        Args:
            p_leg: (M, 3) foot targets, leg frames, m.
            leg: (M,) leg index of each target.
            branch: ``"knee_up"`` or ``"knee_down"``.
            time_s: (M,) sample times named in an error, s, or None.
        """
        if branch not in BRANCHES:
            raise InputError(f"unknown IK branch {branch!r}; valid: {', '.join(BRANCHES)}")
        p = _as_points(p_leg, "p_leg")
        times = np.zeros(len(p)) if time_s is None else np.asarray(time_s, dtype=float)
        if not self.closed_form:
            out = np.empty((len(p), 3))
            for i, rows in self._each_leg(leg):
                out[rows] = self.kins[i].ik(
                    p[rows], branch, time_s=None if time_s is None else times[rows]
                )
            return out
        q, bad, _ = _closed_ik(self._params(leg), self._sign[leg], p, branch)
        if not np.any(bad):  # within reach: then the joint limits
            outside = (q < np.take(self._lower, leg, axis=0)) | (
                q > np.take(self._upper, leg, axis=0)
            )
            if np.any(outside):
                bad = np.any(outside, -1)
        if np.any(bad):  # the first failing leg raises its own error on its own points
            first = int(np.min(leg[bad]))
            mine = leg == first
            self.kins[first].ik(p[mine], branch, time_s=None if time_s is None else times[mine])
        return q


class LegPoses:
    """Points of several legs at joint angles, for what is evaluated at those angles.

    Where every leg is a closed-form :class:`DHLeg`, the points' leg parameters and the
    cosines and sines of their angles are computed once, and shared by the forward
    kinematics, the Jacobians and ``J' qd`` (and by the poses of a slice of the points,
    :meth:`rows`); otherwise each leg is called on its own points.

    Attributes:
        legs: the legs.
        q: (M, 3) joint angles, rad.
        leg: (M,) leg index of each point.
    """

    def __init__(
        self,
        legs: LegSet,
        q: np.ndarray,
        leg: np.ndarray,
        shared: tuple[tuple, _Trig] | None = None,
    ) -> None:
        self.legs, self.q, self.leg = legs, q, leg
        if shared is None and legs.closed_form:
            shared = (legs._params(leg), _closed_trig(q))
        # the closed forms' parameters and trig of the points (None: legs without them)
        self._shared = shared

    def rows(self, rows: slice) -> LegPoses:
        """The poses of the points ``rows``, sharing what was computed for all of them."""
        shared = None
        if self._shared is not None:
            params, (cos, sin) = self._shared
            shared = (
                tuple(p if isinstance(p, float) else p[rows] for p in params),
                (cos[:, rows], sin[:, rows]),
            )
        return LegPoses(self.legs, self.q[rows], self.leg[rows], shared)

    def fk(self) -> np.ndarray:
        """Foot positions (M, 3), each in its leg's frame, m."""
        if self._shared is None:
            return self.legs._per_leg("fk", self.leg, self.q)
        return _closed_fk(*self._shared)

    def fk_body(self) -> np.ndarray:
        """Foot positions (M, 3) in the body frame, m."""
        legs = self.legs
        if self._shared is None:
            return legs._per_leg("fk_body", self.leg, self.q)
        p = self.fk()
        hip = np.take(legs.hip, self.leg, axis=0)
        if legs._parallel:
            return hip + p
        return hip + np.einsum("mij,mj->mi", np.take(legs.rotation, self.leg, axis=0), p)

    def jacobian(self) -> np.ndarray:
        """Foot Jacobians (M, 3, 3), leg frames, m/rad."""
        if self._shared is None:
            return self.legs._per_leg("jacobian", self.leg, self.q, shape=(3, 3))
        return _closed_jacobian(*self._shared)

    def jacobian_body(self) -> np.ndarray:
        """Foot Jacobians (M, 3, 3) in the body frame (``R_leg @ J``), m/rad."""
        jac = self.jacobian()
        if self.legs._parallel:
            return jac
        return np.take(self.legs.rotation, self.leg, axis=0) @ jac

    def jdot_qdot(self, qd: np.ndarray) -> np.ndarray:
        """``J'(q, qd) qd`` (M, 3), leg frames, m/s^2, of joint velocities qd (M, 3) rad/s."""
        if self._shared is None:
            return self.legs._per_leg("jdot_qdot", self.leg, self.q, qd)
        return _closed_jdot_qdot(*self._shared, qd)

    def inverse_jacobians(self, time_s: np.ndarray) -> np.ndarray:
        """Inverse foot Jacobians (M, 3, 3), leg frames, rad/m, as :func:`inverse_jacobians`.

        Args:
            time_s: (M,) sample times named in an error, s.

        Raises:
            TrajectoryError: a Jacobian is singular (the first such leg, in leg order, names
                its first singular point).
        """
        leg, q = self.leg, self.q

        def singular(cond: np.ndarray, bad: np.ndarray) -> None:
            first = int(np.min(leg[bad]))
            mine = leg == first
            kin = self.legs.kins[first]
            _raise_singular(kin, q[mine], cond[mine], bad[mine], time_s[mine])

        return _checked_inverse(self.jacobian(), singular)


def leg_set(robot: Robot) -> LegSet:
    """The robot's legs as one :class:`LegSet`, kept with the robot like :func:`leg_kinematics`."""
    return robot.derived("leg_set", lambda: LegSet(leg_kinematics(robot)))


def pinocchio_foot_jacobian_body(robot: Robot, q: np.ndarray, leg: Leg) -> np.ndarray:
    """The foot Jacobian of a leg from Pinocchio, trunk frame axes, (3, n_leg_joints).

    Args:
        robot: the robot.
        q: full configuration (nq,); with a floating base the trunk pose is taken into account.
        leg: the leg.
    """
    model = robot.model
    data = pinocchio_data(model)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    jac = pin.getFrameJacobian(model, data, leg.foot_frame_id, pin.LOCAL_WORLD_ALIGNED)
    trunk = data.oMf[model.getFrameId(robot.trunk_frame)]
    return trunk.rotation.T @ jac[:3, list(leg.idx_v)]


__all__ = [
    "BRANCHES",
    "DHLeg",
    "LegKinematics",
    "LegPoses",
    "LegSet",
    "NumericLeg",
    "inverse_jacobians",
    "leg_kinematics",
    "leg_set",
    "numeric_leg",
    "pinocchio_foot_jacobian_body",
]
