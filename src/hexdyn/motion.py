"""The whole robot's motion over a gait: body, swing and support joined into q, v, a.

For every leg, every support phase has a foothold fixed in the world: the nominal foot position
plus half the stroke ahead, placed when the leg touches down. During support the foot stays
there while the body moves (exact IK, or the paper's least-squares polynomial); during swing the
joints follow the paper's quintic from the lift-off angles to the next touchdown angles, with
the joint velocities of the support at both ends, so positions and velocities are continuous.

The body translates along world x at a constant height without turning (the paper's
assumptions), so the free-flyer's orientation is the identity and its base-frame velocity is the
body's world velocity. A gait on two diagonal feet (the trot) adds a lateral sway
(``GaitPlan.sway``): during each support phase the body centre stays on the line through the two
footholds, placed as without sway, so neither gravity nor the body's inertial force has a
moment about that line and the two feet can balance the body.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hexdyn.errors import GaitError, InputError, ParameterError
from hexdyn.gait import PHASE_TOLERANCE, GaitPattern, default_gait_name, gait_by_name
from hexdyn.kinematics import LegKinematics, LegSet, leg_kinematics, leg_set, per_robot
from hexdyn.model.robot import Robot
from hexdyn.plan import GaitPlan
from hexdyn.stance import default_plan, nominal_feet_body
from hexdyn.trajectory import (
    SUPPORT_MODES,
    BodyMotion,
    BodyTrajectory,
    SupportTrajectory,
    body_profile_for_gait,
    fit_polynomial,
    paired_poly_states,
    plan_support,
    plan_swing,
    plan_swing_cartesian,
    quintic_through,
    sample_times,
)
from hexdyn.trajectory._legs import (
    SINGULAR_CONDITION,
    _inverse_3x3,
    inverse_jacobians,
    leg_axes,
)
from hexdyn.trajectory.body import DiagonalSway
from hexdyn.trajectory.swing import middle_joint_velocities, swing_middle_points

#: Planning methods of :func:`plan_motion`.
PLAN_METHODS = ("fast", "reference")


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
            "v_jump_rad_s": (n_legs,)}``; and the body's largest jump in position and velocity
            where a sway switches lines: ``"body_position_jump_m"`` and
            ``"body_velocity_jump_mps"``, each (3,) per world axis (zero without sway; with
            the constant profile the diagonal sway's lateral velocity jumps there).
        sway: the lateral sway followed (None: none).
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
    sway: DiagonalSway | None = None


#: The most samples one motion may have: about 3 KB each over the whole analysis (15 GB here).
MAX_SAMPLES = 5_000_000


def _check_sample_count(rate_hz: float, duration_s: float, swing_s: float) -> None:
    """Refuse rates that give a swing fewer than 4 samples, or a run too large for memory."""
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        return  # sample_times names the bad value
    if not (np.isfinite(rate) and rate > 0):
        return
    if rate * swing_s < 4.0:
        raise ParameterError(
            "rate_hz",
            rate_hz,
            f"rate_hz = {rate:g} Hz gives the {swing_s:g} s swing fewer than 4 samples; use "
            f"at least {4.0 / swing_s:.3g} Hz",
        )
    if rate * duration_s > MAX_SAMPLES:
        raise ParameterError(
            "rate_hz",
            rate_hz,
            f"rate_hz = {rate:g} Hz over {duration_s:g} s is {rate * duration_s:.3g} samples, "
            f"more than {MAX_SAMPLES:,}; lower the rate or analyze fewer cycles at a time",
        )


def resolve_gait(gait: str | GaitPattern | None, n_legs: int) -> GaitPattern:
    """A gait pattern from a name (``gait_by_name``) or a pattern checked against the legs.

    ``None`` is the default gait for the number of legs: tripod for six, trot for four.
    """
    if gait is None:
        gait = default_gait_name(n_legs)
    if isinstance(gait, GaitPattern):
        if gait.n_legs != n_legs:
            raise InputError(
                f"gait {gait.name!r} is for {gait.n_legs} legs; this robot has {n_legs}"
            )
        return gait
    return gait_by_name(str(gait), n_legs)


def plan_motion(
    robot: Robot,
    gait: str | GaitPattern | None = None,
    *,
    rate_hz: float = 100.0,
    cycles: int = 1,
    plan: GaitPlan | None = None,
    kinematics: tuple[LegKinematics, ...] | None = None,
    method: str = "fast",
) -> Motion:
    """Plan the robot's motion over whole gait cycles.

    Args:
        robot: a floating-base robot.
        gait: a gait name (``"tripod"``, ``"wave"``, ...) or a :class:`GaitPattern`; None for
            the default of the number of legs (tripod for six, trot for four).
        rate_hz: sampling rate, Hz, > 0.
        cycles: number of gait cycles, >= 1.
        plan: walking options; ``default_plan(robot)`` by default (the paper's walk for the
            paper's hexapod, a walk scaled to the legs otherwise).
        kinematics: per-leg kinematics (default ``leg_kinematics(robot)``): closed-form DH or
            numeric legs, used only through their common interface (``ik``, ``fk_body``,
            ``jacobian``, ``jdot_qdot``, ``body_to_leg``, ``leg_to_body``,
            ``hip_rotation_body``, ``leg``), vectorised over (..., 3) arrays.
        method: ``"fast"`` (every leg's supports and swings planned together, a few
            vectorised kinematics calls per leg) or ``"reference"`` (one support or swing
            phase at a time through :func:`~hexdyn.trajectory.plan_support` and
            :func:`~hexdyn.trajectory.plan_swing`); the two agree to rounding.

    Returns:
        The :class:`Motion`, sampled at ``t = k / rate_hz`` for ``k = 0 .. cycles T rate_hz - 1``
        (the end of the last cycle, which repeats its start, is left out).

    Raises:
        UnreachableTarget: a foothold or swing point is out of a leg's reach (names the leg and
            the time).
        JointLimitError, GaitError, ParameterError, InputError: bad options.
        TrajectoryError: a foot Jacobian is singular where a velocity must be mapped.
    """
    if plan is None:  # kept per robot, like its leg kinematics
        plan = per_robot(robot, "default_plan", lambda: default_plan(robot))
    if method not in PLAN_METHODS:
        raise InputError(f"unknown planning method {method!r}; valid: {', '.join(PLAN_METHODS)}")
    if not robot.floating_base:
        raise InputError("plan_motion needs a floating-base robot: load_robot(floating_base=True)")
    if not (isinstance(cycles, (int, np.integer)) and cycles >= 1):
        raise ParameterError("cycles", cycles, f"cycles must be a whole number >= 1, got {cycles}")
    if plan.support_mode not in SUPPORT_MODES:
        raise InputError(
            f"unknown support mode {plan.support_mode!r}; valid: {', '.join(SUPPORT_MODES)}"
        )
    pattern = resolve_gait(gait, robot.n_legs)
    kins = kinematics or leg_kinematics(robot)
    period = plan.cycle_time_s
    _check_sample_count(rate_hz, cycles * period, pattern.swing_duration_s(period))
    t = sample_times(cycles * period, rate_hz, endpoint=False)
    profile = body_profile_for_gait(
        pattern,
        period,
        plan.stroke_m,
        kind=plan.body_profile,
        peak_speed_mps=plan.peak_speed_mps if plan.body_profile != "constant" else None,
    )
    path = BodyMotion(profile, plan.body_height_m)
    stroke = np.array([plan.stroke_m / 2.0, 0.0, 0.0])
    nominal_body = nominal_feet_body(robot, plan)
    # half a stroke ahead of the nominal foot, leg frame
    touch_legs = [kin.body_to_leg(nominal_body[i] + stroke) for i, kin in enumerate(kins)]
    sway = _support_sway(pattern, plan, path, kins, touch_legs)
    body_motion = path if sway is None else BodyMotion(profile, plan.body_height_m, sway=sway)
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
    schedule = _Schedule(
        t=t,
        contact=phase.in_support,
        # start of each sample's phase (touchdown in support, lift-off in swing), s
        start=np.round(t[:, None] - phase.time_in_phase_s, 9),
        support_time=pattern.support_duration_s(period),
        swing_time=pattern.swing_duration_s(period),
    )
    if method == "reference" or plan.swing_space == "cartesian":
        legs, feet, q_jump, v_jump, residual = _plan_legs_reference(
            kins, touch_legs, schedule, body_motion, body, plan
        )
    else:
        legset = leg_set(robot) if kinematics is None else LegSet.of(tuple(kins))
        legs, feet, q_jump, v_jump, residual = _plan_legs_fast(
            kins, touch_legs, schedule, body_motion, body, plan, legset
        )
    for kin, (joints_q, joints_v, joints_a) in zip(kins, legs, strict=True):
        q[:, list(kin.leg.idx_q)] = joints_q
        v[:, list(kin.leg.idx_v)] = joints_v
        a[:, list(kin.leg.idx_v)] = joints_a

    return Motion(
        t=t,
        q=q,
        v=v,
        a=a,
        contact=schedule.contact,
        foot_targets_world=feet,
        body=body,
        gait=pattern,
        plan=plan,
        continuity={
            "q_jump_rad": q_jump,
            "v_jump_rad_s": v_jump,
            **_body_jumps(body_motion, cycles * period),
        },
        support_fit_residual_rad=residual,
        sway=sway,
    )


def _body_jumps(body_motion: BodyMotion, duration_s: float) -> dict[str, np.ndarray]:
    """The body's largest position and velocity jumps, (3,) each, where its sway switches."""
    jumps = {"body_position_jump_m": np.zeros(3), "body_velocity_jump_mps": np.zeros(3)}
    sway = body_motion.sway
    if not isinstance(sway, DiagonalSway):
        return jumps
    at, before = sway.switches(0.0, duration_s)
    if at.size:
        after_state = body_motion.at(at)
        before_state = body_motion.at(at, line_time_s=before)
        for key, name in (("body_position_jump_m", "position_world"),
                          ("body_velocity_jump_mps", "velocity_world")):
            diff = getattr(after_state, name) - getattr(before_state, name)
            jumps[key] = np.max(np.abs(diff), axis=0)
    return jumps


def _leg_label(kin: LegKinematics) -> str:
    return f"{kin.leg.number} ({kin.leg.name})"


def _support_sway(
    pattern: GaitPattern,
    plan: GaitPlan,
    path: BodyMotion,
    kins: Sequence[LegKinematics],
    touch_legs: Sequence[np.ndarray],
) -> DiagonalSway | None:
    """The diagonal sway of ``plan.sway`` for this gait, or None.

    Per support phase of the cycle (a constant set of support legs), the line through the two
    footholds, placed as the planners place them (from the un-swayed path). ``"auto"`` gives
    None where a phase does not stand on two feet on opposite sides of the path with the path
    between them for the whole phase, each foot in support throughout; ``"diagonal"`` raises.

    Raises:
        GaitError: ``sway="diagonal"`` and some phase is not such a pair (names the times and
            the legs).
    """
    if plan.sway == "none":
        return None
    period = plan.cycle_time_s
    support_time = pattern.support_duration_s(period)
    phases = [(p.start_s, p.end_s, p.support_legs) for p in pattern.support_phases(period)]
    if len(phases) > 1 and phases[0][2] == phases[-1][2]:  # one phase across the cycle's start
        last = phases.pop()
        phases[0] = (last[0] - period, phases[0][1], last[2])
    tol = PHASE_TOLERANCE * period
    y_path = path.y_m
    problems: list[str] = []
    starts, xs, ys, slopes = [], [], [], []
    for start, end, legs in phases:
        when = f"[{start:.4g}, {end:.4g}) s"
        if len(legs) != 2:
            names = ", ".join(_leg_label(kins[i]) for i in legs) or "none"
            problems.append(f"{when}: {len(legs)} feet in support (legs {names})")
            continue
        a, b = legs
        pair = f"legs {_leg_label(kins[a])} and {_leg_label(kins[b])}"
        middle = 0.5 * (start + end)
        since = pattern.leg_phase(np.array([middle]), period).time_in_phase_s[0]
        touchdowns = [middle - float(since[a]), middle - float(since[b])]
        if any(td > start + tol or td + support_time < end - tol for td in touchdowns):
            problems.append(f"{when}: {pair} do not both support through the whole phase")
            continue
        held = path.at(np.array(touchdowns)).position_world
        foot_a = held[0] + kins[a].leg_to_body(touch_legs[a])
        foot_b = held[1] + kins[b].leg_to_body(touch_legs[b])
        dx = float(foot_b[0] - foot_a[0])
        if (foot_a[1] - y_path) * (foot_b[1] - y_path) >= 0.0 or abs(dx) < 1e-9:
            problems.append(
                f"{when}: {pair} stand on the same side of the body path or side by side "
                "(not a diagonal pair)"
            )
            continue
        x_body = path.at(np.array([start, end])).position_world[:, 0]
        fraction = (x_body - float(foot_a[0])) / dx
        if np.any(fraction < -1e-9) or np.any(fraction > 1.0 + 1e-9):
            problems.append(
                f"{when}: the body path leaves the stretch between the feet of {pair} "
                f"(at {fraction.min():.3g} to {fraction.max():.3g} of the way from one to the "
                "other)"
            )
            continue
        starts.append(start)
        xs.append(float(foot_a[0]))
        ys.append(float(foot_a[1]))
        slopes.append(float(foot_b[1] - foot_a[1]) / dx)
    if problems:
        if plan.sway == "diagonal":
            raise GaitError(
                f"sway='diagonal' needs two feet in support at every instant, on opposite sides "
                f"of the body path and with the path between them; gait {pattern.name!r} "
                f"(cycle {period:g} s): " + "; ".join(problems) + "; use sway='none' or 'auto'"
            )
        return None
    ends = path.at(np.array([0.0, period])).position_world[:, 0]
    return DiagonalSway(
        cycle_time_s=period,
        start_s=tuple(starts),
        x_m=tuple(xs),
        y_m=tuple(ys),
        slope=tuple(slopes),
        advance_m=float(ends[1] - ends[0]),
    )


@dataclass(frozen=True, eq=False)
class _Schedule:
    """When each leg supports and swings, sample by sample.

    Attributes:
        t: (N,) sample times, s.
        contact: (N, n_legs) bool, True in support.
        start: (N, n_legs) start of the phase each sample is in, s (rounded to 1e-9 s).
        support_time: support duration, s.
        swing_time: swing duration, s.
    """

    t: np.ndarray
    contact: np.ndarray
    start: np.ndarray
    support_time: float
    swing_time: float


# (q, v, a) of one leg's joints, each (N, 3); foot targets (N, n_legs, 3); jumps and residuals
_LegPlans = tuple[
    list[tuple[np.ndarray, np.ndarray, np.ndarray]], np.ndarray, np.ndarray, np.ndarray, np.ndarray
]


# --------------------------------------------------------------------------- reference planner
def _plan_legs_reference(
    kins: Sequence[LegKinematics],
    touch_legs: Sequence[np.ndarray],
    schedule: _Schedule,
    body_motion: BodyMotion,
    body: BodyTrajectory,
    plan: GaitPlan,
) -> _LegPlans:
    """Every leg, one support or swing phase at a time (the straightforward planner)."""
    t, contact = schedule.t, schedule.contact
    n, n_legs = contact.shape
    support_time, swing_time = schedule.support_time, schedule.swing_time
    feet = np.zeros((n, n_legs, 3))
    q_jump = np.zeros(n_legs)
    v_jump = np.zeros(n_legs)
    residual = np.zeros(n_legs)
    legs = []
    for i, kin in enumerate(kins):
        touch_leg = touch_legs[i]
        leg_q, leg_v, leg_a = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))

        def foothold_world(
            touchdown_s: float, kin: LegKinematics = kin, touch_leg: np.ndarray = touch_leg
        ) -> np.ndarray:
            # placed from the un-swayed path
            body_at = body_motion.path().at(np.array([touchdown_s])).position_world[0]
            return body_at + kin.leg_to_body(touch_leg)

        def support_piece(
            times: np.ndarray | list[float], touchdown_s: float, kin: LegKinematics = kin
        ) -> SupportTrajectory:
            return plan_support(
                kin,
                np.asarray(times, dtype=float),
                foothold_world(touchdown_s),
                body_motion.holding_line(touchdown_s),  # the body of this support phase
                mode=plan.support_mode,
                touchdown_s=touchdown_s,
                duration_s=support_time,
                n_points=plan.support_fit_points,
                degree=plan.support_fit_degree,
                branch=plan.branch,
            )

        start = schedule.start[:, i]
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
                # the body of the support that ends at lift-off, and of the one that starts
                body_ends = body_motion.at(
                    np.array([lift, touch]), line_time_s=np.array([lift - support_time, touch])
                )
                v_ends_leg = -body_ends.velocity_world @ kin.hip_rotation_body
                tau = np.concatenate([t[rows] - lift, [0.0, swing_time]])
                swing_planner = (
                    plan_swing_cartesian if plan.swing_space == "cartesian" else plan_swing
                )
                swing = swing_planner(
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
            leg_q[rows], leg_v[rows], leg_a[rows] = joints_q, joints_v, joints_a
        legs.append((leg_q, leg_v, leg_a))
    return legs, feet, q_jump, v_jump, residual


# --------------------------------------------------------------------------- fast planner
@dataclass(eq=False)
class _LegPhases:
    """One leg's phases in the sampled window and the support states its swings join.

    Attributes:
        sup: (n_sup,) indices of the support samples.
        swg: (n_swg,) indices of the swing samples.
        sup_phase: (n_sup,) index into ``touchdowns`` of each support sample's phase.
        lifts: (n_swings,) lift-off instants of the sampled swings, s.
        swing_of: (n_swg,) index into ``lifts`` of each swing sample's swing.
        touchdowns: (m,) touchdowns of every support phase needed, s: the sampled ones, then
            the one ending at each lift-off, then the one starting at each swing's touchdown.
    """

    sup: np.ndarray
    swg: np.ndarray
    sup_phase: np.ndarray
    lifts: np.ndarray
    swing_of: np.ndarray
    touchdowns: np.ndarray

    @property
    def n_swings(self) -> int:
        return int(self.lifts.shape[0])


def _distinct_sorted(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(values, return_inverse=True)``, without sorting when already sorted."""
    if values.size == 0:
        return values.copy(), np.zeros(0, dtype=np.intp)
    step = values[1:] != values[:-1]
    if np.all(values[1:] >= values[:-1]):  # a leg's phase starts only grow with time
        first = np.concatenate([[True], step])
        return values[first], np.cumsum(first) - 1
    distinct, inverse = np.unique(values, return_inverse=True)
    return distinct, inverse.ravel()


def _all_leg_phases(schedule: _Schedule) -> list[_LegPhases]:
    """:func:`_leg_phases` of every leg, the legs' samples together.

    Each leg's phase starts grow with time, so a phase begins where its leg's start changes;
    otherwise (not expected) each leg is sorted on its own.
    """
    start, down = schedule.start.T, schedule.contact.T  # (n_legs, N)
    n_legs = start.shape[0]
    parts = []
    for mask in (down, ~down):
        leg, sample = np.nonzero(mask)  # by leg, then by time
        values = start[leg, sample]
        same_leg = leg[1:] == leg[:-1]
        if not np.all(~same_leg | (values[1:] >= values[:-1])):
            return [_leg_phases(schedule, i) for i in range(n_legs)]
        first = np.ones(values.size, dtype=bool)
        first[1:] = ~same_leg | (values[1:] != values[:-1])
        distinct_leg = leg[first]
        counts = np.bincount(leg, minlength=n_legs)
        distinct_counts = np.bincount(distinct_leg, minlength=n_legs)
        offsets = np.concatenate([[0], np.cumsum(distinct_counts)[:-1]])
        local = np.cumsum(first) - 1 - offsets[leg]
        cuts, distinct_cuts = np.cumsum(counts)[:-1], np.cumsum(distinct_counts)[:-1]
        parts.append(
            (
                np.split(sample, cuts),
                np.split(local, cuts),
                np.split(values[first], distinct_cuts),
            )
        )
    (sups, sup_phases, sampled), (swgs, swing_ofs, lifts) = parts
    return [
        _LegPhases(
            sups[i],
            swgs[i],
            sup_phases[i],
            lifts[i],
            swing_ofs[i],
            np.concatenate(
                [sampled[i], lifts[i] - schedule.support_time, lifts[i] + schedule.swing_time]
            ),
        )
        for i in range(n_legs)
    ]


def _leg_phases(schedule: _Schedule, i: int) -> _LegPhases:
    start, down = schedule.start[:, i], schedule.contact[:, i]
    sup, swg = np.flatnonzero(down), np.flatnonzero(~down)
    sampled, sup_phase = _distinct_sorted(start[sup])
    lifts, swing_of = _distinct_sorted(start[swg])
    touchdowns = np.concatenate(
        [sampled, lifts - schedule.support_time, lifts + schedule.swing_time]
    )
    return _LegPhases(sup, swg, sup_phase, lifts, swing_of, touchdowns)


class _LegCalls:
    """The fast planner's kinematics calls for every leg at once.

    Each method takes and returns per-leg lists of arrays. With a
    :class:`~hexdyn.kinematics.LegSet` the legs' arrays are stacked and evaluated in one call;
    otherwise (numeric legs) each leg is called on its own.
    """

    def __init__(self, kins: Sequence[LegKinematics], legset: LegSet | None) -> None:
        self.kins, self.legset = kins, legset

    def _stack(self, arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sizes = [len(x) for x in arrays]
        leg = np.repeat(np.arange(len(arrays)), sizes)
        return np.concatenate(arrays), leg, np.cumsum(sizes)[:-1]

    def ik(self, points: list[np.ndarray], branch: str, times: list[np.ndarray]) -> list:
        if self.legset is None:
            return [
                kin.ik(p, branch, time_s=t)
                for kin, p, t in zip(self.kins, points, times, strict=True)
            ]
        stacked, leg, cuts = self._stack(points)
        q = self.legset.ik(stacked, leg, branch, time_s=np.concatenate(times))
        return np.split(q, cuts)

    def inverse(self, q: list[np.ndarray], times: list[np.ndarray]) -> list:
        """Inverse foot Jacobians, as :func:`~hexdyn.trajectory._legs.inverse_jacobians`."""
        if self.legset is not None:
            stacked, leg, cuts = self._stack(q)
            jac = self.legset.jacobian(stacked, leg)
            inverse = _inverse_3x3(jac)
            with np.errstate(invalid="ignore", over="ignore"):
                bound = np.sqrt(
                    np.sum(jac * jac, axis=(-2, -1)) * np.sum(inverse * inverse, axis=(-2, -1))
                )
            if np.all(bound <= SINGULAR_CONDITION):
                return np.split(inverse, cuts)
        # a numeric leg, or a Jacobian to look at closely: leg by leg (raises as they do)
        return [
            inverse_jacobians(kin, x, t) for kin, x, t in zip(self.kins, q, times, strict=True)
        ]

    def jdot(self, q: list[np.ndarray], qd: list[np.ndarray]) -> list:
        if self.legset is None:
            return [kin.jdot_qdot(x, y) for kin, x, y in zip(self.kins, q, qd, strict=True)]
        stacked, leg, cuts = self._stack(q)
        return np.split(self.legset.jdot_qdot(stacked, np.concatenate(qd), leg), cuts)

    def fk_body(self, q: list[np.ndarray]) -> list:
        if self.legset is None:
            return [kin.fk_body(x) for kin, x in zip(self.kins, q, strict=True)]
        stacked, leg, cuts = self._stack(q)
        return np.split(self.legset.fk_body(stacked, leg), cuts)


def _apply(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``matrices @ vectors`` row by row: (N, 3, 3) and (N, 3) to (N, 3)."""
    return np.einsum("nij,nj->ni", matrices, vectors)


def _plan_legs_fast(
    kins: Sequence[LegKinematics],
    touch_legs: Sequence[np.ndarray],
    schedule: _Schedule,
    body_motion: BodyMotion,
    body: BodyTrajectory,
    plan: GaitPlan,
    legset: LegSet | None = None,
) -> _LegPlans:
    """Every leg's supports and swings together: a few vectorised kinematics calls per leg.

    Per leg: one inverse-kinematics call (support samples, or the paper mode's fit points,
    and every swing's lift-off, middle and touchdown), one Jacobian call, and in exact mode one
    ``jdot_qdot`` call; with a :class:`~hexdyn.kinematics.LegSet` (every leg a closed-form DH
    leg) each of these is one call for all legs. The body is evaluated once for every extra
    instant of every leg, and the swing quintics of all legs are solved and evaluated in one
    call each.
    """
    t, contact = schedule.t, schedule.contact
    n, n_legs = contact.shape
    support_time, swing_time = schedule.support_time, schedule.swing_time
    paper = plan.support_mode == "paper"
    swing_params = plan.swing
    t_mid = swing_params.middle_fraction * swing_time
    # the paper mode's fit instants after each touchdown, s
    fit_tau = np.linspace(0.0, support_time, int(plan.support_fit_points) if paper else 0)
    phases = _all_leg_phases(schedule)

    # the body at every extra instant: touchdowns, lift-offs and touchdowns of swings, fit
    # points; each on the line of the support phase it belongs to (a sway's)
    extra, lines = [], []
    for ph in phases:
        extra += [ph.touchdowns, ph.lifts, ph.lifts + swing_time]
        lines += [ph.touchdowns, ph.lifts - support_time, ph.lifts + swing_time]
        if paper:
            extra.append((ph.touchdowns[:, None] + fit_tau).ravel())
            lines.append(np.repeat(ph.touchdowns, len(fit_tau)))
    sizes = [len(x) for x in extra]
    extra_times = np.concatenate(extra)
    body_extra = body_motion.at(extra_times, line_time_s=np.concatenate(lines))
    # the footholds are placed from the un-swayed path
    path_extra = body_extra if body_motion.sway is None else body_motion.path().at(extra_times)
    offsets = np.cumsum([0, *sizes])
    per_leg = 4 if paper else 3

    def body_slice(k: int, field: str, of: BodyTrajectory = body_extra) -> np.ndarray:
        return getattr(of, field)[offsets[k] : offsets[k + 1]]

    feet = np.zeros((n, n_legs, 3))
    q_jump = np.zeros(n_legs)
    v_jump = np.zeros(n_legs)
    residual = np.zeros(n_legs)
    support_states: list[list[np.ndarray | None]] = []  # per leg: joints q, v, a in support
    ends = []  # per leg: the support states the swings join (q, qd at lift-off and touchdown)
    boundary = []  # per leg: the swing quintic's conditions
    calls = _LegCalls(kins, legset)
    # pass 1, per leg: the IK targets
    prep = []
    for i, (kin, ph) in enumerate(zip(kins, phases, strict=True)):
        rotation = np.asarray(kin.hip_rotation_body, dtype=float)
        foothold = body_slice(per_leg * i, "position_world", path_extra) + kin.leg_to_body(
            touch_legs[i]
        )
        n_sampled = len(ph.touchdowns) - 2 * ph.n_swings
        hold_before = foothold[n_sampled : n_sampled + ph.n_swings]
        hold_after = foothold[n_sampled + ph.n_swings :]
        at_lift = body_slice(per_leg * i + 1, "position_world")
        at_touch = body_slice(per_leg * i + 2, "position_world")
        v_lift = -body_slice(per_leg * i + 1, "velocity_world") @ rotation
        v_touch = -body_slice(per_leg * i + 2, "velocity_world") @ rotation
        p0 = kin.body_to_leg(hold_before - at_lift)
        p1 = kin.body_to_leg(hold_after - at_touch)
        t_sup = t[ph.sup]
        lifts, touches = ph.lifts, ph.lifts + swing_time
        swing_times = np.concatenate([lifts, lifts + t_mid, touches])
        if paper:
            # the paper mode's fit points of every support phase, then the swings' points
            fit_body = body_slice(per_leg * i + 3, "position_world")
            support_points = kin.body_to_leg(np.repeat(foothold, len(fit_tau), axis=0) - fit_body)
            support_times = (ph.touchdowns[:, None] + fit_tau).ravel()
        else:
            support_points = kin.body_to_leg(foothold[ph.sup_phase] - body.position_world[ph.sup])
            support_points = np.concatenate([support_points, p0, p1])
            support_times = np.concatenate([t_sup, lifts, touches])
        prep.append(
            [rotation, foothold, n_sampled, v_lift, v_touch, p0, p1, t_sup, lifts, touches,
             None, swing_times, support_points, support_times]
        )
    # the middle points of every swing of every leg, in one call
    axes = [leg_axes(kin) for kin in kins]
    counts = [ph.n_swings for ph in phases]
    p_mids = np.split(
        swing_middle_points(
            np.concatenate([x[5] for x in prep]),
            np.concatenate([x[6] for x in prep]),
            step_height_m=swing_params.step_height_m,
            lateral_offset_m=swing_params.lateral_offset_m,
            up_leg=np.repeat([up for up, _ in axes], counts, axis=0),
            outward_leg=np.repeat([outward for _, outward in axes], counts, axis=0),
        ),
        np.cumsum(counts)[:-1],
    )
    for x, p_mid in zip(prep, p_mids, strict=True):
        x[10] = np.concatenate([x[5], p_mid, x[6]])  # the swings' IK targets
    if plan.branch == swing_params.branch:
        joints_all = calls.ik(
            [np.concatenate([x[12], x[10]]) for x in prep],
            plan.branch,
            [np.concatenate([x[13], x[11]]) for x in prep],
        )
        q_supports = [q[: len(x[12])] for q, x in zip(joints_all, prep, strict=True)]
        q_swings = [q[len(x[12]) :] for q, x in zip(joints_all, prep, strict=True)]
    else:
        q_supports = calls.ik([x[12] for x in prep], plan.branch, [x[13] for x in prep])
        q_swings = calls.ik([x[10] for x in prep], swing_params.branch, [x[11] for x in prep])

    # pass 2: inverse Jacobians where a foot velocity becomes joint velocities
    cartesian = swing_params.middle_velocity == "cartesian"
    ats, whens = [], []
    for ph, x, q_support, q_swing in zip(phases, prep, q_supports, q_swings, strict=True):
        k = ph.n_swings
        q0, q_mid, q1 = q_swing[:k], q_swing[k : 2 * k], q_swing[2 * k :]
        lifts, touches = x[8], x[9]
        at = [q0, q1, q_mid] if cartesian else [q0, q1]
        when = [lifts, touches, lifts + t_mid] if cartesian else [lifts, touches]
        if not paper:
            at = [q_support, *at]
            when = [x[13], *when]
        ats.append(np.concatenate(at))
        whens.append(np.concatenate(when))
    inverses = calls.inverse(ats, whens)

    # pass 3: joint velocities, the support's accelerations need J' qd
    # per leg, without the paper's fit: support joints q, qd, inverse Jacobians, body rotation
    jdot_at: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None] = []
    for i, (kin, ph) in enumerate(zip(kins, phases, strict=True)):
        (rotation, foothold, n_sampled, v_lift, v_touch, p0, p1, t_sup, lifts, touches,
         *_) = prep[i]
        q_support, q_swing, inverse = q_supports[i], q_swings[i], inverses[i]
        n_support = len(q_support)
        k = ph.n_swings
        q0, q_mid, q1 = q_swing[:k], q_swing[k : 2 * k], q_swing[2 * k :]
        inv_support = inverse[: 0 if paper else n_support]
        inv_swing = inverse[0 if paper else n_support :]
        qd0 = _apply(inv_swing[:k], v_lift)
        qd1 = _apply(inv_swing[k : 2 * k], v_touch)
        inv_mid = inv_swing[2 * k :]

        def mid_joint_velocity(foot_velocity: np.ndarray, inv: np.ndarray = inv_mid) -> np.ndarray:
            return _apply(inv, foot_velocity)

        qd_mid = middle_joint_velocities(kin, swing_params, p1 - p0, swing_time, mid_joint_velocity)
        boundary.append((q0, qd0, q_mid, qd_mid, q1, qd1))

        if paper:
            m = len(ph.touchdowns)
            q_fit = q_support.reshape(m, len(fit_tau), 3)
            fit = fit_polynomial(fit_tau, np.moveaxis(q_fit, 1, 0), int(plan.support_fit_degree))
            if n_sampled:
                residual[i] = float(np.max(np.abs(fit.residuals[:, :n_sampled])))
            support = paired_poly_states(
                fit.coeffs[ph.sup_phase], t_sup - ph.touchdowns[ph.sup_phase]
            )
            joints_q, joints_v, joints_a = support
            before = paired_poly_states(
                fit.coeffs[n_sampled : n_sampled + k], lifts - (lifts - support_time)
            )
            after = paired_poly_states(fit.coeffs[n_sampled + k :], np.zeros(k))
            ends.append((before.position, before.velocity, after.position, after.velocity))
            jdot_at.append(None)
        else:
            n_sup = len(ph.sup)
            joints_q = q_support[:n_sup]
            v_support = -body.velocity_world[ph.sup] @ rotation
            joints_v = _apply(inv_support[:n_sup], v_support)
            joints_a = None
            # the support states at the swings' ends: the same points as q0 and q1, mapped
            # with the support's IK branch
            q_before = q_support[n_sup : n_sup + k]
            q_after = q_support[n_sup + k :]
            qd_before = _apply(inv_support[n_sup : n_sup + k], v_lift)
            qd_after = _apply(inv_support[n_sup + k :], v_touch)
            ends.append((q_before, qd_before, q_after, qd_after))
            jdot_at.append((joints_q, joints_v, inv_support[:n_sup], rotation))
        support_states.append([joints_q, joints_v, joints_a])
        feet[ph.sup, i] = foothold[ph.sup_phase]
    if not paper:
        at = [x for x in jdot_at if x is not None]  # every leg's, without the fit
        bias = calls.jdot([x[0] for x in at], [x[1] for x in at])
        for i, ph in enumerate(phases):
            _, _, inv, rotation = at[i]
            a_support = -body.acceleration_world[ph.sup] @ rotation
            support_states[i][2] = _apply(inv, a_support - bias[i])
    legs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for i, ph in enumerate(phases):
        held_q, held_v, held_a = support_states[i]
        leg_q, leg_v, leg_a = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        leg_q[ph.sup], leg_v[ph.sup], leg_a[ph.sup] = held_q, held_v, held_a
        legs.append((leg_q, leg_v, leg_a))

    # every swing of every leg: one quintic solve, one evaluation
    swings = [np.concatenate(parts) for parts in zip(*boundary, strict=True)]
    q0, qd0, q_mid, qd_mid, q1, qd1 = swings
    if len(q0):
        coeffs = quintic_through(0.0, q0, qd0, t_mid, q_mid, qd_mid, swing_time, q1, qd1)
    else:  # no sample in swing
        coeffs = np.zeros((0, 3, 6))
    first = np.cumsum([0] + [ph.n_swings for ph in phases])
    which = np.concatenate([first[i] + ph.swing_of for i, ph in enumerate(phases)])
    tau = np.concatenate([t[ph.swg] - ph.lifts[ph.swing_of] for ph in phases])
    states = paired_poly_states(coeffs[which], np.clip(tau, 0.0, swing_time))
    n_all = len(coeffs)
    joins = paired_poly_states(
        np.concatenate([coeffs, coeffs]),
        np.concatenate([np.zeros(n_all), np.full(n_all, swing_time)]),
    )
    bounds = np.cumsum([0] + [len(ph.swg) for ph in phases])
    swing_feet = calls.fk_body(
        [states.position[bounds[i] : bounds[i + 1]] for i in range(len(phases))]
    )
    for i, ph in enumerate(phases):
        rows = slice(bounds[i], bounds[i + 1])
        leg_q, leg_v, leg_a = legs[i]
        leg_q[ph.swg], leg_v[ph.swg], leg_a[ph.swg] = (
            states.position[rows],
            states.velocity[rows],
            states.acceleration[rows],
        )
        feet[ph.swg, i] = body.position_world[ph.swg] + swing_feet[i]
        if ph.n_swings:
            mine = np.r_[first[i] : first[i + 1], n_all + first[i] : n_all + first[i + 1]]
            q_before, qd_before, q_after, qd_after = ends[i]
            jumps_q = np.abs(joins.position[mine] - np.concatenate([q_before, q_after]))
            jumps_v = np.abs(joins.velocity[mine] - np.concatenate([qd_before, qd_after]))
            q_jump[i] = float(jumps_q.max())
            v_jump[i] = float(jumps_v.max())
    return legs, feet, q_jump, v_jump, residual
