"""The whole robot's motion over a gait: body, swing and support joined into q, v, a.

For every leg, every support phase has a foothold fixed in the world: the nominal foot position
plus half the stroke ahead, placed when the leg touches down. During support the foot stays
there while the body moves (exact IK, or the paper's least-squares polynomial); during swing the
joints follow the paper's quintic from the lift-off angles to the next touchdown angles, with
the joint velocities of the support at both ends, so positions and velocities are continuous.

The body translates along world x at a constant height without turning (the paper's
assumptions), so the free-flyer's orientation is the identity and its base-frame velocity is the
body's world velocity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexdyn.errors import InputError, ParameterError
from hexdyn.gait import GaitPattern, gait_by_name
from hexdyn.kinematics import DHLeg, leg_kinematics
from hexdyn.model.robot import Robot
from hexdyn.stance import nominal_feet_body
from hexdyn.trajectory import (
    BodyMotion,
    BodyTrajectory,
    SupportTrajectory,
    SwingParams,
    body_profile_for_gait,
    plan_support,
    plan_swing,
    sample_times,
)


@dataclass(frozen=True)
class GaitPlan:
    """How the robot walks: the paper's straight walk by default (SI units).

    Attributes:
        cycle_time_s: gait cycle time T, s (the paper: 6 s).
        stroke_m: distance a support foot travels backwards relative to the body, m (0.14 m).
        body_height_m: height of the body frame above the ground, m (0.13 m).
        body_profile: ``"trapezoidal"`` (the paper's), ``"smooth"`` or ``"constant"``.
        peak_speed_mps: the trapezoid's peak speed, m/s (0.056 m/s; None: the profile's default
            ramp).
        foot_reach_m: lateral distance of the nominal foot from the hip, m (0.193 m; None: the
            feet of the robot's neutral pose, lowered to the ground; see :mod:`hexdyn.stance`).
        foot_x_m: forward offset of the middle of the stroke from the hip, leg frame, m (0).
        swing: the swing's shape (step height, outward offset, middle velocity).
        support_mode: ``"exact"`` (IK at every sample) or ``"paper"`` (least-squares fit).
        support_fit_degree: degree of the paper mode's polynomial (6, as in Table 4).
        support_fit_points: IK points of the paper mode's fit (31).
        branch: IK branch, ``"knee_up"`` (the paper's) or ``"knee_down"``.
    """

    cycle_time_s: float = 6.0
    stroke_m: float = 0.14
    body_height_m: float = 0.13
    body_profile: str = "trapezoidal"
    peak_speed_mps: float | None = 0.056
    foot_reach_m: float | None = 0.193
    foot_x_m: float = 0.0
    swing: SwingParams = field(default_factory=SwingParams)
    support_mode: str = "exact"
    support_fit_degree: int = 6
    support_fit_points: int = 31
    branch: str = "knee_up"

    def __post_init__(self) -> None:
        for name in ("cycle_time_s", "stroke_m", "body_height_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ParameterError(
                    name, value, f"{name} must be a finite number > 0, got {value}"
                )


@dataclass(frozen=True, eq=False)
class Motion:
    """Planned motion of the whole robot.

    Attributes:
        t: (N,) s.
        q: (N, nq), Pinocchio layout.
        v: (N, nv), base linear velocity in the base frame, angular, joints.
        a: (N, nv), same layout.
        contact: (N, n_legs) bool.
        foot_targets_world: (N, n_legs, 3) m: the planned foot positions (the foothold in
            support, the swing's forward kinematics in swing).
        body: the body's position, velocity and acceleration (world).
        gait: the gait pattern.
        plan: the options used.
        continuity: per leg, the largest jump of q (rad) and of v (rad/s) between the last
            sample before and the first after each lift-off or touchdown, measured on the
            planned pieces at the switching instant: ``{"q_jump_rad": (n_legs,),
            "v_jump_rad_s": (n_legs,)}``.
        support_fit_residual_rad: (n_legs,) largest residual of the paper mode's fit (0 in
            exact mode).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    contact: np.ndarray
    foot_targets_world: np.ndarray
    body: BodyTrajectory
    gait: GaitPattern
    plan: GaitPlan
    continuity: dict[str, np.ndarray]
    support_fit_residual_rad: np.ndarray


def resolve_gait(gait: str | GaitPattern, n_legs: int) -> GaitPattern:
    """A gait pattern from a name (``gait_by_name``) or a pattern checked against the legs."""
    if isinstance(gait, GaitPattern):
        if gait.n_legs != n_legs:
            raise InputError(
                f"gait {gait.name!r} is for {gait.n_legs} legs; this robot has {n_legs}"
            )
        return gait
    return gait_by_name(str(gait), n_legs)


def plan_motion(
    robot: Robot,
    gait: str | GaitPattern = "tripod",
    *,
    rate_hz: float = 100.0,
    cycles: int = 1,
    plan: GaitPlan | None = None,
    kinematics: tuple[DHLeg, ...] | None = None,
) -> Motion:
    """Plan the robot's motion over whole gait cycles.

    Args:
        robot: a floating-base robot.
        gait: a gait name (``"tripod"``, ``"wave"``, ...) or a :class:`GaitPattern`.
        rate_hz: sampling rate, Hz, > 0.
        cycles: number of gait cycles, >= 1.
        plan: walking options; the paper's by default.
        kinematics: per-leg kinematics (default ``leg_kinematics(robot)``).

    Returns:
        The :class:`Motion`, sampled at ``t = k / rate_hz`` for ``k = 0 .. cycles T rate_hz - 1``
        (the end of the last cycle, which repeats its start, is left out).

    Raises:
        UnreachableTarget: a foothold or swing point is out of a leg's reach (names the leg and
            the time).
        JointLimitError, GaitError, ParameterError, InputError: bad options.
    """
    plan = plan or GaitPlan()
    if not robot.floating_base:
        raise InputError("plan_motion needs a floating-base robot: load_robot(floating_base=True)")
    if not (isinstance(cycles, (int, np.integer)) and cycles >= 1):
        raise ParameterError("cycles", cycles, f"cycles must be a whole number >= 1, got {cycles}")
    pattern = resolve_gait(gait, robot.n_legs)
    kins = kinematics or leg_kinematics(robot)
    period = plan.cycle_time_s
    t = sample_times(cycles * period, rate_hz, endpoint=False)
    profile = body_profile_for_gait(
        pattern,
        period,
        plan.stroke_m,
        kind=plan.body_profile,
        peak_speed_mps=plan.peak_speed_mps if plan.body_profile != "constant" else None,
    )
    body_motion = BodyMotion(profile, plan.body_height_m)
    body = body_motion.at(t)

    n, model = len(t), robot.model
    q = np.zeros((n, model.nq))
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))
    q[:, :3] = body.position_world
    q[:, 6] = 1.0  # identity orientation (qx, qy, qz, qw)
    v[:, :3] = body.velocity_world
    a[:, :3] = body.acceleration_world
    phase = pattern.leg_phase(t, period)
    contact = phase.in_support
    feet = np.zeros((n, robot.n_legs, 3))
    q_jump = np.zeros(robot.n_legs)
    v_jump = np.zeros(robot.n_legs)
    residual = np.zeros(robot.n_legs)
    support_time = pattern.support_duration_s(period)
    swing_time = pattern.swing_duration_s(period)
    stroke = np.array([plan.stroke_m / 2.0, 0.0, 0.0])
    nominal_body = nominal_feet_body(robot, plan)

    for i, kin in enumerate(kins):
        leg = kin.leg
        # half a stroke ahead of the nominal foot, leg frame
        touch_leg = kin.body_to_leg(nominal_body[i] + stroke)

        def foothold_world(
            touchdown_s: float, kin: DHLeg = kin, touch_leg: np.ndarray = touch_leg
        ) -> np.ndarray:
            body_at = body_motion.at(np.array([touchdown_s])).position_world[0]
            return body_at + kin.leg_to_body(touch_leg)

        def support_piece(
            times: np.ndarray | list[float], touchdown_s: float, kin: DHLeg = kin
        ) -> SupportTrajectory:
            return plan_support(
                kin,
                np.asarray(times, dtype=float),
                foothold_world(touchdown_s),
                body_motion,
                mode=plan.support_mode,
                touchdown_s=touchdown_s,
                duration_s=support_time,
                n_points=plan.support_fit_points,
                degree=plan.support_fit_degree,
                branch=plan.branch,
            )

        start = np.round(t - phase.time_in_phase_s[:, i], 9)  # start of each sample's phase
        for t0 in np.unique(start):
            rows = np.flatnonzero(start == t0)
            if contact[rows[0], i]:
                piece = support_piece(t[rows], float(t0))
                joints_q, joints_v, joints_a = piece.q, piece.qd, piece.qdd
                feet[rows, i] = foothold_world(float(t0))
                if piece.fit_residuals is not None:
                    residual[i] = max(residual[i], float(np.max(np.abs(piece.fit_residuals))))
            else:
                lift, touch = float(t0), float(t0) + swing_time
                # the support states the swing joins: the end of the previous support and the
                # start of the next one, in the plan's support mode (their jumps are measured)
                before = support_piece([lift], lift - support_time)
                after = support_piece([touch], touch)
                body_ends = body_motion.at(np.array([lift, touch]))
                v_ends_leg = -body_ends.velocity_world @ kin.hip_rotation_body
                tau = np.concatenate([t[rows] - lift, [0.0, swing_time]])
                swing = plan_swing(
                    kin,
                    before.foot_target_leg[0],
                    after.foot_target_leg[0],
                    swing_time,
                    tau,
                    plan.swing,
                    v_lift_leg=v_ends_leg[0],
                    v_touch_leg=v_ends_leg[1],
                )
                joints_q, joints_v, joints_a = swing.q[:-2], swing.qd[:-2], swing.qdd[:-2]
                feet[rows, i] = body.position_world[rows] + kin.fk_body(joints_q)
                jumps_q = np.abs(swing.q[-2:] - np.vstack([before.q, after.q]))
                jumps_v = np.abs(swing.qd[-2:] - np.vstack([before.qd, after.qd]))
                q_jump[i] = max(q_jump[i], float(jumps_q.max()))
                v_jump[i] = max(v_jump[i], float(jumps_v.max()))
            q[np.ix_(rows, leg.idx_q)] = joints_q
            v[np.ix_(rows, leg.idx_v)] = joints_v
            a[np.ix_(rows, leg.idx_v)] = joints_a

    return Motion(
        t=t,
        q=q,
        v=v,
        a=a,
        contact=contact,
        foot_targets_world=feet,
        body=body,
        gait=pattern,
        plan=plan,
        continuity={"q_jump_rad": q_jump, "v_jump_rad_s": v_jump},
        support_fit_residual_rad=residual,
    )
