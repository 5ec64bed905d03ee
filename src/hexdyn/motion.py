"""The whole robot's motion over a gait: body, swing and support joined into q, v, a.

For every leg, every support phase has a foothold fixed in the world: the nominal foot position
plus half the stroke ahead, placed when the leg touches down. During support the foot stays
there while the body moves (exact IK, or the paper's least-squares polynomial); during swing the
joints follow the paper's quintic from the lift-off angles to the next touchdown angles, with
the joint velocities of the support at both ends, so positions and velocities are continuous.

By default the body translates along world x at a constant height without turning (the paper's
assumptions), so the free-flyer's orientation is the identity and its base-frame velocity is the
body's world velocity. A heading, a turn or a body posture (:mod:`hexdyn.trajectory.path`)
rotates the body: the support feet stay at their footholds through ``R^T (f - p)`` and its
derivatives, and the free-flyer carries the orientation, ``(R^T p', w)`` and their
derivative. The motion is planned in the walking frame on the ground plane and turned into the
world (:mod:`hexdyn.terrain`) at the end. A gait on two diagonal feet (the trot) adds a lateral sway
(``GaitPlan.sway``): during each support phase the body centre stays on the line through the two
footholds, placed as without sway, so neither gravity nor the body's inertial force has a
moment about that line and the two feet can balance the body.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from hexdyn._checks import as_times, require_robot, sample_count, sample_times
from hexdyn.errors import GaitError, HexdynError, InputError, ParameterError
from hexdyn.gait import PHASE_TOLERANCE, GaitPattern, default_gait_name, gait_by_name
from hexdyn.kinematics import LegKinematics, LegSet, apply_rows, leg_kinematics, leg_set
from hexdyn.model.robot import Robot
from hexdyn.plan import GaitPlan
from hexdyn.rotations import cross, quaternion_product, zyx_rotations
from hexdyn.stance import (
    check_hips_above_ground,
    default_plan,
    nominal_feet_body,
    trunk_centre_body,
)
from hexdyn.terrain import GroundPlane
from hexdyn.trajectory import (
    SUPPORT_MODES,
    BodyMotion,
    BodyTrajectory,
    SwingParams,
    body_profile_for_gait,
    fit_polynomial,
)
from hexdyn.trajectory._legs import across, leg_axes, mirror_sign
from hexdyn.trajectory.balance import trunk_sway
from hexdyn.trajectory.body import BodyProfile, DiagonalSway
from hexdyn.trajectory.path import BodyFrames, PosedPath, Posture, turn_reach_radius_m
from hexdyn.trajectory.polynomial import (
    PolynomialSamples,
    paired_poly_states,
    quintic_coefficients,
)
from hexdyn.trajectory.swing import (
    cartesian_middle_velocities,
    swing_middle_joint_velocities,
    swing_middle_points,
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
            "v_jump_rad_s": (n_legs,)}``; and the body's largest jump in position and velocity
            where a sway switches lines: ``"body_position_jump_m"`` and
            ``"body_velocity_jump_mps"``, each (3,) per world axis (zero without sway; with
            the constant profile the diagonal sway's lateral velocity jumps there).
        sway: the lateral sway followed (None: none).
        support_fit_residual_rad: (n_legs,) largest residual of the paper mode's fit (0 in
            exact mode).
        ground: the ground plane the feet stand on.
        walk_rotation_world: (3, 3) the walking frame's axes in the world
            (:mod:`hexdyn.trajectory.path`): the plane's, turned to the heading.
        notes: what the planner changed to keep the feet in reach (a shrunk stroke), one
            line each.
        stroke_scale: the factor the path's travel was scaled by (1: the plan's stroke).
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
    ground: GroundPlane = field(default_factory=GroundPlane)
    walk_rotation_world: np.ndarray = field(default_factory=lambda: np.eye(3))
    notes: tuple[str, ...] = ()
    stroke_scale: float = 1.0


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
    samples: slice | None = None,
    body_sway: DiagonalSway | None = None,
    times_s: np.ndarray | None = None,
) -> Motion:
    """Plan the robot's motion over whole gait cycles, or over a window of their samples.

    Every sample is planned from its own time: the body's path is closed-form, and each leg's
    phases are found from the sample times, their footholds placed and their polynomials fitted
    from the phases' ends. A window ``samples = slice(a, b)`` therefore plans only the phases
    its samples fall in, and its arrays equal rows ``a:b`` of the whole run's (to rounding of
    the batched linear algebra, 1e-12): memory is bounded by the window, not by the run. The
    continuity jumps and the fit residual are those of the phases sampled in the window (the
    whole run's are their maxima over windows); the body's jumps are the whole run's.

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
        samples: the window of sample indices to plan (a slice with step 1, clipped to the
            run like a slice of a list); None for every sample.
        body_sway: the lateral sway to follow instead of ``plan.sway``'s (e.g. the whole-body
            balanced sway of :func:`hexdyn.balance.whole_body_sway`); None for the plan's.
        times_s: (N,) the instants to plan instead of the samples of ``rate_hz``, s
            (``rate_hz`` still places a balanced sway's knots).

    Returns:
        The :class:`Motion`, sampled at ``t = k / rate_hz`` for ``k = 0 .. cycles T rate_hz - 1``
        (the end of the last cycle, which repeats its start, is left out), or for the ``k`` of
        ``samples``.

    Raises:
        UnreachableTarget: a foothold or swing point is out of a leg's reach (names the leg and
            the time).
        JointLimitError, GaitError, ParameterError, InputError: bad options (an empty window
            or one with a step other than 1 included; a ``body_height_m`` or
            ``body_height_end_m`` that puts a hip at or below the ground, naming the hip's
            height).
        TrajectoryError: a foot Jacobian is singular where a velocity must be mapped.
    """
    require_robot(robot, "plan_motion", floating_base=True)
    if plan is None:  # kept with the robot, like its leg kinematics
        plan = robot.derived("default_plan", lambda: default_plan(robot))
    if not robot.floating_base:
        raise InputError("plan_motion needs a floating-base robot: load_robot(floating_base=True)")
    if not (isinstance(cycles, (int, np.integer)) and cycles >= 1):
        raise ParameterError("cycles", cycles, f"cycles must be a whole number >= 1, got {cycles}")
    if plan.support_mode not in SUPPORT_MODES:
        raise InputError(
            f"unknown support mode {plan.support_mode!r}; valid: {', '.join(SUPPORT_MODES)}"
        )
    check_hips_above_ground(robot, plan)
    pattern = resolve_gait(gait, robot.n_legs)
    kins = kinematics or leg_kinematics(robot)
    period = plan.cycle_time_s
    _check_sample_count(rate_hz, cycles * period, pattern.swing_duration_s(period))
    t = _window_times(cycles * period, rate_hz, samples) if times_s is None else as_times(times_s)
    profile = body_profile_for_gait(
        pattern,
        period,
        plan.stroke_m,
        kind=plan.body_profile,
        peak_speed_mps=plan.peak_speed_mps if plan.body_profile != "constant" else None,
    )
    stroke = np.array([plan.stroke_m / 2.0, 0.0, 0.0])
    nominal_body = nominal_feet_body(robot, plan)
    if kinematics is None:  # the robot's own legs: kept with the robot
        legs = robot.derived("planner_legs", lambda: _PlannerLegs(leg_set(robot)))
    else:
        legs = _PlannerLegs(LegSet(tuple(kins)))
    notes: list[str] = []
    # half a stroke ahead of the nominal foot, leg frame
    touch_legs = [kin.body_to_leg(nominal_body[i] + stroke) for i, kin in enumerate(kins)]
    ground = GroundPlane(plan.ground_slope_deg, plan.ground_heading_deg)
    walk_world = _walk_rotation_world(plan, ground)
    # gravity in the walking frame, where the body's path is planned
    gravity_walk = robot.gravity_world if walk_world is None else walk_world.T @ robot.gravity_world

    def sway_of(path: BodyMotion | PosedPath) -> DiagonalSway | None:
        if body_sway is not None:
            return body_sway
        sway = _support_sway(pattern, plan, path, kins, touch_legs, nominal_body, gravity_walk)
        if sway is None and plan.sway == "auto" and isinstance(path, BodyMotion):
            # three feet or more on a straight walk: the trunk's ZMP inside its supports
            hold = np.array([kin.leg_to_body(p) for kin, p in zip(kins, touch_legs, strict=True)])
            centre = trunk_centre_body(robot, plan)
            sway = trunk_sway(
                pattern, period, path, hold, rate_hz, gravity_walk,
                0.0 if centre is None else float(centre[2]),
            )
        return sway

    path: BodyMotion | PosedPath = BodyMotion(profile, plan.body_height_m)
    if plan.posed:
        path, sway = _posed_path(plan, profile, nominal_body, pattern, legs, notes, sway_of)
    else:
        sway = sway_of(path)
    body_motion: BodyMotion | PosedPath = path
    if sway is not None:
        body_motion = (
            path.with_sway(sway)
            if isinstance(path, PosedPath)
            else BodyMotion(profile, plan.body_height_m, sway=sway)
        )
    body = body_motion.at(t)
    frames = _Frames(body_motion, t, nominal_body)

    n, model = len(t), robot.model
    q = np.zeros((n, model.nq))
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))
    q[:, :3] = body.position_world
    if isinstance(frames.samples, BodyFrames):
        fs, every = frames.samples, slice(None)
        q[:, 3:7] = fs.quaternion
        v[:, :3] = fs.to_body(body.velocity_world, every)
        v[:, 3:6] = fs.angular_velocity_body
        # the free-flyer's acceleration is the derivative of its body-frame velocity
        a[:, :3] = fs.to_body(body.acceleration_world, every) - np.cross(
            fs.angular_velocity_body, v[:, :3]
        )
        a[:, 3:6] = fs.angular_acceleration_body
    else:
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
    joints_q, joints_v, joints_a, feet, q_jump, v_jump, residual = _plan_legs(
        touch_legs, schedule, body_motion, body, plan, legs, frames
    )
    idx_q = _columns([i for kin in kins for i in kin.leg.idx_q])
    idx_v = _columns([i for kin in kins for i in kin.leg.idx_v])
    q[:, idx_q] = joints_q.reshape(n, -1)
    v[:, idx_v] = joints_v.reshape(n, -1)
    a[:, idx_v] = joints_a.reshape(n, -1)

    if walk_world is not None:  # from the walking frame to the world: positions, orientation
        q[:, :3] = q[:, :3] @ walk_world.T
        q[:, 3:7] = quaternion_product(pin.Quaternion(walk_world).coeffs(), q[:, 3:7])
        feet = feet @ walk_world.T
        body = BodyTrajectory(*(body[0], *(np.asarray(x) @ walk_world.T for x in body[1:])))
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
        ground=ground,
        walk_rotation_world=np.eye(3) if walk_world is None else walk_world,
        notes=tuple(notes),
        stroke_scale=path.stroke_scale if isinstance(path, PosedPath) else 1.0,
    )


def motion_info(motion: Motion) -> dict[str, object]:
    """The slope, heading, turn, posture and payload of a motion, for a result's ``info``.

    Empty for a straight walk on level ground without posture or payload (the keys a viewer
    reads: ``ground_normal_world``, ``walk_rotation_world``, ``payload_kg`` ...).
    """
    plan = motion.plan
    if motion.ground.level and not plan.posed and plan.payload_kg == 0.0:
        return {}
    return {
        "ground_slope_deg": plan.ground_slope_deg,
        "ground_heading_deg": plan.ground_heading_deg,
        "ground_normal_world": [float(x) for x in motion.ground.normal_world],
        "walk_rotation_world": [[float(x) for x in row] for row in motion.walk_rotation_world],
        "heading_deg": plan.heading_deg,
        "turn_radius_m": plan.turn_radius_m,
        "turn_direction": plan.turn_direction,
        "stroke_scale": motion.stroke_scale,
        "body_rpy_deg": list(plan.body_rpy_deg),
        "payload_kg": plan.payload_kg,
        "payload_com_m": list(plan.payload_com_m),
        "payload_inertia_kgm2": (
            None if plan.payload_inertia_kgm2 is None else list(plan.payload_inertia_kgm2)
        ),
        "motion_notes": list(motion.notes),
    }


def _columns(index: list[int]) -> slice | list[int]:
    """Column indices as a slice where they are consecutive and increasing, else the list.

    Assigning columns through a slice is several times faster than through a list.
    """
    if index and index == list(range(index[0], index[0] + len(index))):
        return slice(index[0], index[0] + len(index))
    return index


def _walk_rotation_world(plan: GaitPlan, ground: GroundPlane) -> np.ndarray | None:
    """The walking frame's axes in the world (the plane's, turned to the heading), or None.

    None where it is the world frame itself (level ground, walking forwards).
    """
    if ground.level and plan.heading_deg == 0.0:
        return None
    heading = math.radians(plan.heading_deg)
    turn = zyx_rotations(heading, 0.0, 0.0)
    return np.asarray(ground.rotation_world @ turn)


#: The stroke scales tried, largest first, until every support foot is within reach.
STROKE_SCALES = tuple(np.round(np.arange(1.0, 0.0, -0.05), 2))


def _posed_path(
    plan: GaitPlan,
    profile: BodyProfile,
    nominal_body: np.ndarray,
    pattern: GaitPattern,
    legs: _PlannerLegs,
    notes: list[str],
    sway_of: Callable[[PosedPath], DiagonalSway | None],
) -> tuple[PosedPath, DiagonalSway | None]:
    """The body's path for a heading, a turn or a posture, its stroke scaled to stay in reach.

    Turning scales the path so that the farthest support foot travels the stroke relative to
    the body; turning and crab walking then shrink the stroke by :data:`STROKE_SCALES` until
    every foot is within reach through every support of the first two cycles, the body's
    lateral sway (``sway_of`` the path, a trot's) included. What was scaled is appended to
    ``notes``.

    Returns:
        The path (without its sway) and the sway.

    Raises:
        GaitError: no scale keeps every support foot within reach.
    """
    sign = 1.0 if plan.turn_direction == "left" else -1.0
    heading = math.radians(plan.heading_deg)
    rho = 1.0
    if plan.turn_radius_m is not None:
        rho = turn_reach_radius_m(nominal_body, heading, plan.turn_radius_m, sign)
        notes.append(
            f"turning {plan.turn_direction} at radius {plan.turn_radius_m:g} m: the farthest "
            f"support foot is {rho:.4g} m from the turn centre and travels the stroke "
            f"{plan.stroke_m:g} m, so the body centre travels {plan.turn_radius_m / rho:.4g} "
            "of it"
        )
    rpy = np.radians(plan.body_rpy_deg)
    rpy_end = rpy if plan.body_rpy_end_deg is None else np.radians(plan.body_rpy_end_deg)
    height_end = plan.body_height_end_m
    posture = Posture(
        tuple(float(x) for x in rpy),  # type: ignore[arg-type]
        tuple(float(x) for x in rpy_end),  # type: ignore[arg-type]
        0.0 if height_end is None else height_end - plan.body_height_m,
        plan.cycle_time_s,
    )
    path = PosedPath(
        BodyMotion(profile, plan.body_height_m),
        heading_rad=heading,
        turn_radius_m=plan.turn_radius_m,
        turn_sign=sign,
        reach_radius_m=rho,
        support_travel=plan.stroke_m,
        posture=posture,
    )
    if plan.turn_radius_m is None and plan.heading_deg == 0.0:
        return path, sway_of(path)
    for scale in STROKE_SCALES:
        candidate = replace(path, stroke_scale=float(scale))
        sway = sway_of(candidate)
        swayed = candidate if sway is None else candidate.with_sway(sway)
        if _supports_reachable(swayed, pattern, plan, legs, nominal_body):
            if scale < 1.0:
                notes.append(
                    f"stroke shrunk to {scale:g} of {plan.stroke_m:g} m: with the full stroke "
                    "a support foot leaves its leg's reach"
                )
            return candidate, sway
    raise GaitError(
        f"no stroke keeps every support foot within reach for heading {plan.heading_deg:g} deg "
        f"and turn radius {plan.turn_radius_m} m (tried down to {STROKE_SCALES[-1]:g} of "
        f"{plan.stroke_m:g} m); lower the body, change foot_reach_m or the posture"
    )


def _supports_reachable(
    path: PosedPath,
    pattern: GaitPattern,
    plan: GaitPlan,
    legs: _PlannerLegs,
    nominal_body: np.ndarray,
) -> bool:
    """Whether every support foot of the first two cycles stays within reach (9 points each).

    The footholds are placed from the path without its sway, the body follows ``path``. The
    supports that end in the first cycle, begun before t = 0, count too: the first swings
    start from their lift-off.
    """
    period = plan.cycle_time_s
    support = pattern.support_duration_s(period)
    starts = pattern.support_intervals(period)[:, 0][None, :] + [[-period], [0.0], [period]]
    touchdowns = starts.ravel()
    leg = np.tile(np.arange(pattern.n_legs), 3)
    fraction = np.linspace(0.0, 1.0, 9)
    times = (touchdowns[:, None] + support * fraction).ravel()
    hold = np.repeat(path.footholds(touchdowns, nominal_body[leg]), fraction.size, axis=0)
    # each support's body on its own support line (a sway's), up to its lift-off
    at = path.at(times, line_time_s=np.repeat(touchdowns, fraction.size)).position_world
    r_body = path.frames(times).to_body(hold - at, slice(None))
    leg_of = np.repeat(leg, fraction.size)
    try:
        legs.set.ik(legs.set.body_to_leg(r_body, leg_of), leg_of, plan.branch, time_s=times)
    except HexdynError:
        return False
    return True


class _Level:
    """The body's orientation on a straight walk without posture: the walking frame's own."""

    @staticmethod
    def to_body(vectors: np.ndarray, rows: object) -> np.ndarray:
        return vectors

    @staticmethod
    def to_world(vectors: np.ndarray, rows: object) -> np.ndarray:
        return vectors

    @staticmethod
    def foot_velocity(r_b: np.ndarray, velocity: np.ndarray, rows: object) -> np.ndarray:
        return -velocity

    @staticmethod
    def foot_acceleration(
        r_b: np.ndarray, rd_b: np.ndarray, acceleration: np.ndarray, rows: object
    ) -> np.ndarray:
        return -acceleration


class _Frames:
    """The body's orientation where the planner needs it (:class:`BodyFrames` or level).

    Attributes:
        samples: the orientation at the sample times.
        nominal_body: (n_legs, 3) the nominal feet, body frame, m.
    """

    def __init__(
        self, path: BodyMotion | PosedPath, t: np.ndarray, nominal_body: np.ndarray
    ) -> None:
        self._path = path if isinstance(path, PosedPath) else None
        self.nominal_body = nominal_body
        self.samples = self.at(t)

    def at(self, t: np.ndarray) -> BodyFrames | _Level:
        """The orientation at times ``t`` (N,) s."""
        return _Level() if self._path is None else self._path.frames(t)

    def to_world(self, vectors_b: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Body-frame vectors (M, 3) at the sample indices ``rows`` in the walking frame."""
        return self.samples.to_world(vectors_b, rows)


def _window_times(duration_s: float, rate_hz: float, samples: slice | None) -> np.ndarray:
    """The sample times ``k / rate_hz`` of the run (``sample_times``), or of a window of it.

    Raises:
        ParameterError: ``samples`` is not a slice with step 1 holding at least one sample.
    """
    if samples is None:
        return sample_times(duration_s, rate_hz, endpoint=False)
    n = sample_count(duration_s, rate_hz, endpoint=False)
    if not isinstance(samples, slice) or samples.step not in (None, 1):
        raise ParameterError(
            "samples", samples, f"samples must be a slice(a, b) of sample indices, got {samples!r}"
        )
    first, stop, _ = samples.indices(n)
    if stop <= first:
        raise ParameterError(
            "samples",
            samples,
            f"samples {samples!r} holds no sample of the run's {n} (indices 0 .. {n - 1})",
        )
    return np.arange(first, stop) / float(rate_hz)


def _body_jumps(body_motion: BodyMotion | PosedPath, duration_s: float) -> dict[str, np.ndarray]:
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
    path: BodyMotion | PosedPath,
    kins: Sequence[LegKinematics],
    touch_legs: Sequence[np.ndarray],
    nominal_body: np.ndarray,
    gravity_walk: np.ndarray,
) -> DiagonalSway | None:
    """The diagonal sway of ``plan.sway`` for this gait, or None.

    Per support phase of the cycle (a constant set of support legs), the line through the two
    footholds, placed as the planners place them (from the un-swayed path), moved sideways so
    that the body centre lies in the plane of that line and gravity (``gravity_walk``, the
    walking frame's, m/s^2): on a slope the body stands ``h g_t / |g_n|`` uphill of the line
    for its weight to pass through it (its acceleration along the line adds no moment).
    ``"auto"`` gives None where a phase does not stand on two feet on opposite sides of the
    path with the path between them for the whole phase, each foot in support throughout;
    ``"diagonal"`` raises.

    Raises:
        GaitError: ``sway="diagonal"`` and some phase is not such a pair (names the times and
            the legs).
    """
    if plan.sway == "none":
        return None
    if plan.turns:
        if plan.sway == "diagonal":
            raise GaitError(
                "sway='diagonal' follows straight lines between footholds; a turning walk "
                f"(turn_radius_m = {plan.turn_radius_m:g} m) has none: use sway='none' or 'auto'"
            )
        return None
    period = plan.cycle_time_s
    support_time = pattern.support_duration_s(period)
    if plan.sway == "auto" and abs(pattern.n_legs * support_time / period - 2.0) > 1e-9:
        # on average other than two feet in support, so some phase has another number
        return None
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
        if isinstance(path, PosedPath):
            foot_a, foot_b = path.footholds(np.array(touchdowns), nominal_body[[a, b]])
        else:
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
        slope = float(foot_b[1] - foot_a[1]) / dx
        # the vertical through the body meets the plane c (g_x, g_y) away, c = h / -g_z: that
        # point on the line, y_b + c g_y = y_line(x_b + c g_x), moves the line by c (k g_x - g_y)
        height = float(path.at(np.array([middle])).position_world[0, 2])
        c = height / -float(gravity_walk[2])
        starts.append(start)
        xs.append(float(foot_a[0]))
        ys.append(float(foot_a[1]) + c * (slope * float(gravity_walk[0]) - float(gravity_walk[1])))
        slopes.append(slope)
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


# every leg's joints q, v, a, each (N, n_legs, 3); foot targets (N, n_legs, 3); per leg the
# largest q and v jumps and fit residual, (n_legs,) each
_LegPlans = tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
]


# --------------------------------------------------------------------------- the legs
@dataclass(frozen=True, eq=False)
class _StackedPhases:
    """Every leg's phases in the sampled window, the legs end to end.

    Samples, swings and support phases are each ordered by leg, then by time, so the entries
    of one leg are in time order.

    Attributes:
        sup_leg: (n_sup,) leg index of each support sample.
        sup_sample: (n_sup,) sample index of each support sample.
        sup_phase: (n_sup,) index into ``touchdowns`` of each support sample's phase.
        swg_leg: (n_swg,) leg index of each swing sample.
        swg_sample: (n_swg,) sample index of each swing sample.
        swing_of: (n_swg,) index into ``lifts`` of each swing sample's swing.
        lifts: (S,) lift-off instants of the sampled swings, s.
        lift_leg: (S,) leg index of each swing.
        touchdowns: (P + 2 S,) touchdowns of every support phase needed, s: the P sampled
            ones, then the one ending at each lift-off (S), then the one starting at each
            swing's touchdown (S).
        touchdown_leg: (P + 2 S,) leg index of each of those support phases.
        n_sampled: P.
        sup_cells: (3 n_sup,) flat indices of the support samples' entries in an
            (N, n_legs, 3) array (:func:`_put_rows`).
        swg_cells: (3 n_swg,) the same of the swing samples.
    """

    sup_leg: np.ndarray
    sup_sample: np.ndarray
    sup_phase: np.ndarray
    swg_leg: np.ndarray
    swg_sample: np.ndarray
    swing_of: np.ndarray
    lifts: np.ndarray
    lift_leg: np.ndarray
    touchdowns: np.ndarray
    touchdown_leg: np.ndarray
    n_sampled: int
    sup_cells: np.ndarray
    swg_cells: np.ndarray

    @property
    def n_swings(self) -> int:
        """S, the number of sampled swings of all legs."""
        return int(self.lifts.shape[0])


def _distinct_per_leg(
    leg: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distinct values of each leg, sorted by leg then value, and each entry's index.

    Args:
        leg: (M,) leg index of each entry, non-decreasing.
        values: (M,) the entries' values (phase starts, s).

    Returns:
        ``(distinct (D,), distinct_leg (D,), index (M,))`` with
        ``distinct[index] == values``.
    """
    if values.size == 0:
        return values.copy(), leg.copy(), np.zeros(0, dtype=np.intp)
    same_leg = leg[1:] == leg[:-1]
    order = None
    if not np.all(~same_leg | (values[1:] >= values[:-1])):  # not expected: sort each leg
        order = np.lexsort((values, leg))
        leg, values = leg[order], values[order]
    first = np.empty(values.size, dtype=bool)
    first[0] = True
    first[1:] = (leg[1:] != leg[:-1]) | (values[1:] != values[:-1])
    index = np.cumsum(first) - 1
    if order is not None:
        unsorted = np.empty_like(index)
        unsorted[order] = index
        index = unsorted
    return values[first], leg[first], index


def _cells(sample_leg: np.ndarray) -> np.ndarray:
    """(3 M,) flat indices of the entries of an (N, n_legs, 3) array at (sample, leg) pairs.

    Args:
        sample_leg: (M,) the pairs' flat indices in an (N, n_legs) array.
    """
    return (sample_leg[:, None] * 3 + np.arange(3)).ravel()


def _put_rows(out: np.ndarray, cells: np.ndarray, rows: np.ndarray) -> None:
    """``out[sample, leg] = rows`` at the entries ``cells`` of :func:`_cells`, in place.

    Args:
        out: (N, n_legs, 3) C-contiguous array.
        cells: (3 M,) flat indices of its entries.
        rows: (M, 3) the values.

    A flat index is several times faster than indexing by (sample, leg) pairs.
    """
    assert out.flags.c_contiguous  # reshape(-1) is then a view, written through
    out.reshape(-1)[cells] = rows.reshape(-1)


def _stacked_phases(schedule: _Schedule) -> _StackedPhases:
    """Every leg's support and swing phases in the sampled window, legs end to end."""
    n_legs = schedule.contact.shape[1]
    down = schedule.contact.T  # (n_legs, N)
    sup_leg, sup_sample = np.nonzero(down)  # by leg, then by time
    swg_leg, swg_sample = np.nonzero(~down)
    # flat indices of the (sample, leg) pairs in the (N, n_legs) arrays
    sup_flat, swg_flat = sup_sample * n_legs + sup_leg, swg_sample * n_legs + swg_leg
    sampled, sampled_leg, sup_phase = _distinct_per_leg(
        sup_leg, np.take(schedule.start, sup_flat)
    )
    lifts, lift_leg, swing_of = _distinct_per_leg(swg_leg, np.take(schedule.start, swg_flat))
    return _StackedPhases(
        sup_leg=sup_leg,
        sup_sample=sup_sample,
        sup_phase=sup_phase,
        swg_leg=swg_leg,
        swg_sample=swg_sample,
        swing_of=swing_of,
        lifts=lifts,
        lift_leg=lift_leg,
        touchdowns=np.concatenate(
            [sampled, lifts - schedule.support_time, lifts + schedule.swing_time]
        ),
        touchdown_leg=np.concatenate([sampled_leg, lift_leg, lift_leg]),
        n_sampled=int(sampled.shape[0]),
        sup_cells=_cells(sup_flat),
        swg_cells=_cells(swg_flat),
    )


class _PlannerLegs:
    """The legs as the planner uses them: one :class:`~hexdyn.kinematics.LegSet` and the axes.

    Derived from the legs only (kept with the robot for its own leg kinematics).

    Attributes:
        set: the legs, evaluated on points of several legs in one call.
        up: (n_legs, 3) the body's up axis in each leg's frame (:func:`leg_axes`).
        outward: (n_legs, 3) each leg's outward axis in its frame (:func:`leg_axes`).
        outward_h: (n_legs, 3) its part across ``up``.
        outward_h_norm: (n_legs,) the length of that part.
    """

    def __init__(self, legs: LegSet) -> None:
        self.set = legs
        axes = [leg_axes(kin) for kin in legs.kins]
        self.up = np.array([up for up, _ in axes])
        self.outward = np.array([out for _, out in axes])
        up = self.up
        self.outward_h = across(self.outward, up)
        self.outward_h_norm = _norms(self.outward_h)
        self._mirror: np.ndarray | None = None  # the legs' mirror signs, once asked for

    def middle_joint_velocities(
        self,
        params: SwingParams,
        stroke_leg: np.ndarray,
        duration_s: float,
        leg: np.ndarray,
        foot_to_joint: Callable[[np.ndarray], np.ndarray],
    ) -> np.ndarray:
        """The swings' middle joint velocities (S, 3), rad/s, as ``swing_middle_joint_velocities``.

        The paper's rule reads each leg's :func:`mirror_sign` (a DH twist), only when used.
        """
        if params.middle_velocity == "paper" and self._mirror is None:
            self._mirror = np.array([mirror_sign(kin) for kin in self.set.kins])
        return swing_middle_joint_velocities(
            self.set.kins, leg, params, stroke_leg, duration_s, foot_to_joint, mirror=self._mirror
        )


@dataclass(frozen=True, eq=False)
class _SwingEnds:
    """The ends of every sampled swing, legs end to end, leg frames.

    Attributes:
        p0: (S, 3) foot at lift-off, m.
        p1: (S, 3) foot at touchdown, m.
        v0: (S, 3) foot velocity at lift-off (minus the body's), m/s.
        v1: (S, 3) foot velocity at touchdown, m/s.
        times: (3 S,) lift-offs, middle instants and touchdowns, s.
    """

    p0: np.ndarray
    p1: np.ndarray
    v0: np.ndarray
    v1: np.ndarray
    times: np.ndarray


def _plan_legs(
    touch_legs: Sequence[np.ndarray],
    schedule: _Schedule,
    body_motion: BodyMotion | PosedPath,
    body: BodyTrajectory,
    plan: GaitPlan,
    legs: _PlannerLegs,
    frames: _Frames,
) -> _LegPlans:
    """Every leg's supports and swings together, the legs' samples stacked end to end.

    One inverse-kinematics call (support samples, or the paper mode's fit points, and every
    swing's lift-off, middle and touchdown; two calls when the support and swing branches
    differ), one Jacobian call, in exact mode one ``jdot_qdot`` call, then the swings: the
    joint-space quintics of all legs solved and evaluated in one call each, with one
    forward-kinematics call of the swing samples; or the Cartesian quintics of the feet with
    one inverse-kinematics, Jacobian and ``jdot_qdot`` call of the swing samples. Each call is
    one for all legs where every leg is a closed-form DH leg, otherwise one per leg
    (:class:`~hexdyn.kinematics.LegSet`). The body is evaluated once for every extra instant.
    """
    t = schedule.t
    n, n_legs = schedule.contact.shape
    support_time, swing_time = schedule.support_time, schedule.swing_time
    paper = plan.support_mode == "paper"
    cartesian_swing = plan.swing_space == "cartesian"
    swing_params = plan.swing
    t_mid = swing_params.middle_fraction * swing_time
    # the paper mode's fit instants after each touchdown, s
    fit_tau = np.linspace(0.0, support_time, int(plan.support_fit_points) if paper else 0)
    ph = _stacked_phases(schedule)
    kins, calls = legs.set.kins, legs.set
    n_phases, k = len(ph.touchdowns), ph.n_swings
    lifts, touches = ph.lifts, ph.lifts + swing_time

    # the body at every extra instant: touchdowns, lift-offs and touchdowns of swings, fit
    # points; each on the line of the support phase it belongs to (a sway's)
    extra = [ph.touchdowns, lifts, touches]
    lines = [ph.touchdowns, lifts - support_time, touches]
    if paper:
        extra.append((ph.touchdowns[:, None] + fit_tau).ravel())
        lines.append(np.repeat(ph.touchdowns, len(fit_tau)))
    extra_times = np.concatenate(extra)
    body_extra = body_motion.at(extra_times, line_time_s=np.concatenate(lines))
    position_extra, velocity_extra = body_extra.position_world, body_extra.velocity_world
    fx = frames.at(extra_times)
    # the footholds are placed from the un-swayed path
    if isinstance(body_motion, PosedPath):
        foothold = body_motion.footholds(ph.touchdowns, frames.nominal_body[ph.touchdown_leg])
    else:
        if body_motion.sway is None:
            path_touchdowns = position_extra[:n_phases]
        else:
            path_touchdowns = body_motion.path().at(ph.touchdowns).position_world
        hold_body = np.array(
            [kin.leg_to_body(touch) for kin, touch in zip(kins, touch_legs, strict=True)]
        )
        foothold = path_touchdowns + hold_body[ph.touchdown_leg]  # (P + 2 S, 3), world
    held_world = np.take(foothold, ph.sup_phase, axis=0)  # (n_sup, 3) each support sample's
    p, lift_leg = ph.n_sampled, ph.lift_leg
    at_lift = slice(n_phases, n_phases + k)
    at_touch = slice(n_phases + k, n_phases + 2 * k)
    r0 = fx.to_body(foothold[p : p + k] - position_extra[at_lift], at_lift)
    r1 = fx.to_body(foothold[p + k :] - position_extra[at_touch], at_touch)
    ends = _SwingEnds(
        p0=calls.body_to_leg(r0, lift_leg),
        p1=calls.body_to_leg(r1, lift_leg),
        v0=calls.rotate_to_leg(fx.foot_velocity(r0, velocity_extra[at_lift], at_lift), lift_leg),
        v1=calls.rotate_to_leg(
            fx.foot_velocity(r1, velocity_extra[at_touch], at_touch), lift_leg
        ),
        times=np.concatenate([lifts, lifts + t_mid, touches]),
    )
    p_mid = _middle_points(ends, swing_params, legs, lift_leg)
    swing_points = np.concatenate([ends.p0, p_mid, ends.p1])
    swing_leg = np.concatenate([lift_leg, lift_leg, lift_leg])

    # the support's IK targets: every support sample and the swings' ends, or the fit points
    if paper:
        support_leg = np.repeat(ph.touchdown_leg, len(fit_tau))
        at_fit = slice(n_phases + 2 * k, None)
        support_points = calls.body_to_leg(
            fx.to_body(
                np.repeat(foothold, len(fit_tau), axis=0) - position_extra[at_fit], at_fit
            ),
            support_leg,
        )
        support_times = (ph.touchdowns[:, None] + fit_tau).ravel()
    else:
        sup_leg, sup_sample = ph.sup_leg, ph.sup_sample
        support_leg = np.concatenate([sup_leg, lift_leg, lift_leg])
        held_body = frames.samples.to_body(
            held_world - np.take(body.position_world, sup_sample, axis=0), sup_sample
        )
        support_points = np.concatenate(
            [calls.body_to_leg(held_body, sup_leg), ends.p0, ends.p1]
        )
        support_times = np.concatenate([t[sup_sample], lifts, touches])
    n_support = len(support_points)
    if plan.branch == swing_params.branch:
        joints = calls.ik(
            np.concatenate([support_points, swing_points]),
            np.concatenate([support_leg, swing_leg]),
            plan.branch,
            time_s=np.concatenate([support_times, ends.times]),
        )
        q_support, q_swing = joints[:n_support], joints[n_support:]
    else:
        q_support = calls.ik(support_points, support_leg, plan.branch, time_s=support_times)
        q_swing = calls.ik(swing_points, swing_leg, swing_params.branch, time_s=ends.times)
    q0, q_mid, q1 = q_swing[:k], q_swing[k : 2 * k], q_swing[2 * k :]

    # inverse Jacobians where a foot velocity becomes joint velocities
    middle = not cartesian_swing and swing_params.middle_velocity == "cartesian"
    at, at_leg, when = [q0, q1], [lift_leg, lift_leg], [lifts, touches]
    if middle:
        at, at_leg, when = [*at, q_mid], [*at_leg, lift_leg], [*when, lifts + t_mid]
    if not paper:
        at, at_leg, when = [q_support, *at], [support_leg, *at_leg], [support_times, *when]
    poses = calls.at(np.concatenate(at), np.concatenate(at_leg))
    inverse = poses.inverse_jacobians(np.concatenate(when))
    inv_swing = inverse[0 if paper else n_support :]
    qd0 = apply_rows(inv_swing[:k], ends.v0)
    qd1 = apply_rows(inv_swing[k : 2 * k], ends.v1)

    joints_q, joints_v, joints_a = np.zeros((3, n, n_legs, 3))
    feet = np.zeros((n, n_legs, 3))
    residual = np.zeros(n_legs)
    cells = ph.sup_cells
    _put_rows(feet, cells, held_world)
    if paper:
        support, before, after = _fitted_supports(
            ph, t, q_support, fit_tau, int(plan.support_fit_degree), support_time, residual
        )
        for joints, rows in zip((joints_q, joints_v, joints_a), support, strict=True):
            _put_rows(joints, cells, rows)
        ends_q = np.concatenate([before.position, after.position])
        ends_qd = np.concatenate([before.velocity, after.velocity])
    else:
        n_sup = len(ph.sup_leg)
        inv_sup = inverse[:n_sup]
        held_q = q_support[:n_sup]
        fs, rows = frames.samples, ph.sup_sample
        held_rd = fs.foot_velocity(held_body, np.take(body.velocity_world, rows, axis=0), rows)
        v_support = calls.rotate_to_leg(held_rd, ph.sup_leg)
        held_v = apply_rows(inv_sup, v_support)
        bias = poses.rows(slice(n_sup)).jdot_qdot(held_v)
        a_support = calls.rotate_to_leg(
            fs.foot_acceleration(
                held_body, held_rd, np.take(body.acceleration_world, rows, axis=0), rows
            ),
            ph.sup_leg,
        )
        _put_rows(joints_q, cells, held_q)
        _put_rows(joints_v, cells, held_v)
        _put_rows(joints_a, cells, apply_rows(inv_sup, a_support - bias))
        # the support states at the swings' ends: the same points as q0 and q1, mapped with
        # the support's IK branch
        ends_q = q_support[n_sup:]
        ends_qd = np.concatenate(
            [
                apply_rows(inverse[n_sup : n_sup + k], ends.v0),
                apply_rows(inverse[n_sup + k : n_sup + 2 * k], ends.v1),
            ]
        )

    out = (joints_q, joints_v, joints_a, feet)
    if cartesian_swing:
        _cartesian_swings(
            ph, t, (body, frames), legs, swing_params, (swing_time, t_mid), ends, p_mid, out
        )
        joins_q, joins_qd = np.concatenate([q0, q1]), np.concatenate([qd0, qd1])
    else:

        def mid_joint_velocity(foot_velocity: np.ndarray) -> np.ndarray:
            return apply_rows(inv_swing[2 * k :], foot_velocity)

        qd_mid = legs.middle_joint_velocities(
            swing_params, ends.p1 - ends.p0, swing_time, lift_leg, mid_joint_velocity
        )
        swings = (q0, qd0, q_mid, qd_mid, q1, qd1)
        joins_q, joins_qd = _joint_swings(
            ph, t, body, frames, calls, (swing_time, t_mid), swings, out
        )
    q_jump = np.zeros(n_legs)
    v_jump = np.zeros(n_legs)
    join_leg = np.concatenate([lift_leg, lift_leg])
    np.maximum.at(q_jump, join_leg, np.max(np.abs(joins_q - ends_q), axis=1, initial=0.0))
    np.maximum.at(v_jump, join_leg, np.max(np.abs(joins_qd - ends_qd), axis=1, initial=0.0))
    return joints_q, joints_v, joints_a, feet, q_jump, v_jump, residual


def _middle_points(
    ends: _SwingEnds, params: SwingParams, legs: _PlannerLegs, lift_leg: np.ndarray
) -> np.ndarray:
    """The swings' middle points (S, 3), leg frames (:func:`swing_middle_points`).

    A swing whose stroke runs along its leg's outward axis (crab walking, the middle legs)
    has no direction across it to shift outwards: it rises straight up between its ends.
    """
    up, outward = np.take(legs.up, lift_leg, axis=0), np.take(legs.outward, lift_leg, axis=0)
    stroke = ends.p1 - ends.p0
    stroke_h = across(stroke, up)
    out_h = np.take(legs.outward_h, lift_leg, axis=0)
    sine = _norms(cross(stroke_h, out_h))
    stroke_norm = _norms(stroke_h)
    along = sine <= 1e-6 * stroke_norm * np.take(legs.outward_h_norm, lift_leg)
    along &= stroke_norm > 1e-12
    if not along.any() or params.lateral_offset_m == 0.0:
        return swing_middle_points(
            ends.p0,
            ends.p1,
            step_height_m=params.step_height_m,
            lateral_offset_m=params.lateral_offset_m,
            up_leg=up,
            outward_leg=outward,
        )
    out = np.empty_like(ends.p0)
    for subset, offset in ((~along, params.lateral_offset_m), (along, 0.0)):
        if subset.any():
            out[subset] = swing_middle_points(
                ends.p0[subset],
                ends.p1[subset],
                step_height_m=params.step_height_m,
                lateral_offset_m=offset,
                up_leg=up[subset],
                outward_leg=outward[subset],
            )
    return out


def _norms(vectors: np.ndarray) -> np.ndarray:
    """(M,) the lengths of vectors (M, 3)."""
    x, y, z = vectors[:, 0], vectors[:, 1], vectors[:, 2]
    return np.sqrt(x * x + y * y + z * z)


def _joint_swings(
    ph: _StackedPhases,
    t: np.ndarray,
    body: BodyTrajectory,
    frames: _Frames,
    calls: LegSet,
    times: tuple[float, float],
    swings: tuple[np.ndarray, ...],
    out: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Every joint-space swing of every leg: one quintic solve, one evaluation, into ``out``.

    Args:
        ph: the legs' phases.
        t: (N,) sample times, s.
        body: the body at the samples.
        frames: the body's orientation at the samples.
        calls: the legs.
        times: ``(swing_time, t_mid)``: the swing duration and its middle instant, s.
        swings: ``(q0, qd0, q_mid, qd_mid, q1, qd1)``, (S, 3) each: the quintics' conditions
            at lift-off, middle and touchdown, rad and rad/s.
        out: joints q, v, a and foot targets, (N, n_legs, 3) each, filled at the swing samples.

    Returns:
        The quintics' angles (2 S, 3) rad and velocities (2 S, 3) rad/s at lift-off, then at
        touchdown.
    """
    swing_time, t_mid = times
    joints_q, joints_v, joints_a, feet = out
    coeffs = quintic_coefficients(0.0, t_mid, swing_time, np.stack(swings, axis=-1))
    tau = np.clip(t[ph.swg_sample] - ph.lifts[ph.swing_of], 0.0, swing_time)
    states = paired_poly_states(coeffs, tau, ph.swing_of)
    for joints, rows in zip((joints_q, joints_v, joints_a), states, strict=True):
        _put_rows(joints, ph.swg_cells, rows)
    feet_world = np.take(body.position_world, ph.swg_sample, axis=0) + frames.to_world(
        calls.fk_body(states.position, ph.swg_leg), ph.swg_sample
    )
    _put_rows(feet, ph.swg_cells, feet_world)
    # at lift-off (tau = 0) the quintic and its derivative are its first two coefficients
    touchdown = paired_poly_states(coeffs, np.full(ph.n_swings, swing_time))
    return (
        np.concatenate([coeffs[..., 0], touchdown.position]),
        np.concatenate([coeffs[..., 1], touchdown.velocity]),
    )


def _cartesian_swings(
    ph: _StackedPhases,
    t: np.ndarray,
    posed_body: tuple[BodyTrajectory, _Frames],
    legs: _PlannerLegs,
    params: SwingParams,
    times: tuple[float, float],
    ends: _SwingEnds,
    p_mid: np.ndarray,
    out: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Every Cartesian swing of every leg (as ``plan_swing(..., space="cartesian")``).

    Each foot coordinate follows a quintic through lift-off, the middle point and touchdown,
    crossing the middle horizontally along the stroke at ``1.875 * stroke / duration``; the
    joints follow by inverse kinematics at every swing sample, ``qd = J^-1 p'`` and
    ``qdd = J^-1 (p'' - J' qd)``. Written into ``out`` at the swing samples.

    Args:
        ph: the legs' phases.
        t: (N,) sample times, s.
        posed_body: the body at the samples and its orientation there.
        legs: the legs.
        params: the swing's shape (its IK branch).
        times: ``(swing_time, t_mid)``: the swing duration and its middle instant, s.
        ends: the swings' ends, leg frames.
        p_mid: (S, 3) the swings' middle points, leg frames, m.
        out: joints q, v, a and foot targets, (N, n_legs, 3) each.
    """
    swing_time, t_mid = times
    body, frames = posed_body
    joints_q, joints_v, joints_a, feet = out
    up = legs.up[ph.lift_leg]
    v_mid = cartesian_middle_velocities(ends.p1 - ends.p0, up, swing_time)
    conditions = np.stack([ends.p0, ends.v0, p_mid, v_mid, ends.p1, ends.v1], axis=-1)
    coeffs = quintic_coefficients(0.0, t_mid, swing_time, conditions)
    tau = np.clip(t[ph.swg_sample] - ph.lifts[ph.swing_of], 0.0, swing_time)
    foot = paired_poly_states(coeffs, tau, ph.swing_of)
    when, leg = t[ph.swg_sample], ph.swg_leg
    q = legs.set.ik(foot.position, leg, params.branch, time_s=when)
    poses = legs.set.at(q, leg)
    inverse = poses.inverse_jacobians(when)
    qd = apply_rows(inverse, foot.velocity)
    qdd = apply_rows(inverse, foot.acceleration - poses.jdot_qdot(qd))
    for joints, rows in zip((joints_q, joints_v, joints_a), (q, qd, qdd), strict=True):
        _put_rows(joints, ph.swg_cells, rows)
    feet_world = np.take(body.position_world, ph.swg_sample, axis=0) + frames.to_world(
        poses.fk_body(), ph.swg_sample
    )
    _put_rows(feet, ph.swg_cells, feet_world)


def _fitted_supports(
    ph: _StackedPhases,
    t: np.ndarray,
    q_fit_points: np.ndarray,
    fit_tau: np.ndarray,
    degree: int,
    support_time: float,
    residual: np.ndarray,
) -> tuple[PolynomialSamples, PolynomialSamples, PolynomialSamples]:
    """The paper mode's support states of every leg from its fitted polynomials.

    Args:
        ph: the legs' phases.
        t: (N,) sample times, s.
        q_fit_points: (P + 2 S) * F joint angles at the fit points, rad: F per support phase.
        fit_tau: (F,) the fit instants after each touchdown, s.
        degree: the polynomial's degree.
        support_time: support duration, s.
        residual: (n_legs,) set to each leg's largest fit residual over its sampled phases, rad.

    Returns:
        The states (q, qd, qdd) at the support samples, (n_sup, 3) each; those at the end of
        the support before each swing and at the start of the one after, (S, 3) each.
    """
    n_phases, n_fit = len(ph.touchdowns), len(fit_tau)
    q_fit = q_fit_points.reshape(n_phases, n_fit, 3)
    fit = fit_polynomial(fit_tau, np.moveaxis(q_fit, 1, 0), degree)
    p, k = ph.n_sampled, ph.n_swings
    if p:
        worst = np.max(np.abs(fit.residuals[:, :p]), axis=(0, 2))
        np.maximum.at(residual, ph.touchdown_leg[:p], worst)
    support = paired_poly_states(
        fit.coeffs, t[ph.sup_sample] - ph.touchdowns[ph.sup_phase], ph.sup_phase
    )
    before = paired_poly_states(
        fit.coeffs[p : p + k], ph.lifts - (ph.lifts - support_time)
    )
    after = paired_poly_states(fit.coeffs[p + k :], np.zeros(k))
    return support, before, after


__all__ = ["MAX_SAMPLES", "STROKE_SCALES", "Motion", "motion_info", "plan_motion", "resolve_gait"]
