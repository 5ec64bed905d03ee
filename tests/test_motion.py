"""The whole-robot motion: feet where the plan says, fixed in support, smooth at the joins."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from hexdyn import (
    GaitPlan,
    InputError,
    JointLimitError,
    ParameterError,
    TrajectoryError,
    UnreachableTarget,
    load_robot,
    plan_motion,
)
from hexdyn.gait import GaitError
from hexdyn.kinematics import leg_kinematics, leg_set
from hexdyn.stance import default_plan, nominal_feet_body
from hexdyn.trajectory import SwingParams
from references import pinocchio_feet

GAITS = ["tripod", "tetrapod", "ripple", "wave"]


@pytest.fixture(scope="module")
def tripod(robot):
    return plan_motion(robot, "tripod", rate_hz=200.0)


@pytest.fixture()
def compiled_runs(monkeypatch):
    """One entry per call of the compiled legs: True where they kept the plan, False where a
    point was flagged and the NumPy planner redid it."""
    import hexdyn.motion as motion_module

    runs: list[bool] = []
    compiled = motion_module._exact_legs_compiled

    def spy(*args):
        plans = compiled(*args)
        runs.append(plans is not None)
        return plans

    monkeypatch.setattr(motion_module, "_exact_legs_compiled", spy)
    return runs


def assert_same_outcome(fast, reference):
    """Two plan outcomes (a Motion or the exception raised) agree: the same error, or the
    same arrays to 1e-9 (1e-12 relative near a singularity, where the joint rates are large)."""
    if isinstance(reference, Exception):
        assert type(fast) is type(reference), fast
        assert str(fast) == str(reference)
        return
    assert not isinstance(fast, Exception), fast
    for field in ("q", "v", "a", "foot_targets_world"):
        np.testing.assert_allclose(
            getattr(fast, field), getattr(reference, field), rtol=1e-12, atol=1e-9, err_msg=field
        )
    for key, value in fast.continuity.items():
        np.testing.assert_allclose(
            value, reference.continuity[key], rtol=1e-12, atol=1e-9, err_msg=key
        )


def outcome(robot, plan, method):
    try:
        return plan_motion(robot, "tripod", rate_hz=50.0, plan=plan, method=method)
    except (TrajectoryError, UnreachableTarget, JointLimitError) as error:
        return error


@pytest.mark.parametrize("gait", GAITS)
def test_planned_angles_put_the_feet_where_the_plan_says(robot, gait):
    motion = plan_motion(robot, gait, rate_hz=50.0)
    feet = pinocchio_feet(robot, motion.q)
    np.testing.assert_allclose(feet, motion.foot_targets_world, atol=1e-9)


@pytest.mark.parametrize("gait", GAITS)
def test_support_feet_stay_fixed_in_the_world_and_on_the_ground(robot, gait):
    motion = plan_motion(robot, gait, rate_hz=50.0)
    feet = pinocchio_feet(robot, motion.q)
    for i in range(robot.n_legs):
        down = motion.contact[:, i]
        # consecutive support samples of one stance share their foothold
        same_stance = down[1:] & down[:-1]
        step = np.linalg.norm(feet[1:, i] - feet[:-1, i], axis=1)[same_stance]
        assert step.max() < 1e-9
        np.testing.assert_allclose(feet[down, i, 2], 0.0, atol=1e-9)


def test_tripod_first_half_cycle_is_the_papers(robot, tripod):
    # legs 1, 4, 5 support during [0, 3) s; their feet move from +0.07 to -0.07 m in the leg frame
    first = tripod.t < 3.0
    np.testing.assert_array_equal(tripod.contact[first][:, [0, 3, 4]], True)
    np.testing.assert_array_equal(tripod.contact[first][:, [1, 2, 5]], False)
    q0 = np.degrees(tripod.q[0, 7:10])
    # IK of (+0.07, 0.193, -0.14) m
    np.testing.assert_allclose(q0, [70.065, -20.792, -61.859], atol=5e-4)
    # the body covers the stroke per half cycle
    x = tripod.body.position_world[:, 0]
    assert x[tripod.t == 3.0][0] - x[0] == pytest.approx(0.14, abs=1e-12)


@pytest.mark.parametrize("gait", GAITS)
def test_velocities_and_accelerations_are_derivatives_of_the_plan(robot, gait):
    motion = plan_motion(robot, gait, rate_hz=2000.0)
    dt = motion.t[1] - motion.t[0]
    joints_q = motion.q[:, 7:]
    joints_v = motion.v[:, 6:]
    joints_a = motion.a[:, 6:]
    fd_v = (joints_q[2:] - joints_q[:-2]) / (2 * dt)
    fd_a = (joints_v[2:] - joints_v[:-2]) / (2 * dt)
    # central differences are exact to O(dt^2) where the pieces are smooth; skip the samples
    # next to a trapezoid corner or a lift-off/touchdown, where the acceleration jumps by design
    acc_x = motion.body.acceleration_world[:, 0]
    smooth = np.ones(len(motion.t), dtype=bool)
    switches = np.any(motion.contact[1:] != motion.contact[:-1], axis=1)
    corners = np.flatnonzero((np.abs(np.diff(acc_x)) > 1e-9) | switches)
    for c in corners:
        smooth[max(c - 2, 0) : c + 3] = False
    inner = smooth[1:-1]
    np.testing.assert_allclose(fd_v[inner], joints_v[1:-1][inner], atol=2e-5)
    np.testing.assert_allclose(fd_a[inner], joints_a[1:-1][inner], atol=2e-3)
    # base velocity of the free flyer
    fd_base = (motion.q[2:, 0] - motion.q[:-2, 0]) / (2 * dt)
    np.testing.assert_allclose(fd_base[inner], motion.v[1:-1, 0][inner], atol=1e-6)


def sampled_jumps(motion):
    """The joints' largest jumps between the samples on either side of a lift-off or touchdown:
    of q beyond the trapezoid rule's ``(v_k + v_k+1) dt / 2`` (rad), and of v (rad/s); and the
    largest ``|a| dt`` (rad/s), the most a continuous v can change in one sample."""
    dt = motion.t[1] - motion.t[0]
    q, v, a = motion.q[:, 7:], motion.v[:, 6:], motion.a[:, 6:]
    k = np.flatnonzero(np.any(motion.contact[1:] != motion.contact[:-1], axis=1))
    assert k.size
    q_jump = np.abs(q[k + 1] - q[k] - 0.5 * (v[k] + v[k + 1]) * dt).max()
    return q_jump, np.abs(v[k + 1] - v[k]).max(), np.abs(a).max() * dt


@pytest.mark.parametrize("gait", GAITS)
def test_exact_mode_is_continuous_at_every_lift_off_and_touchdown(robot, gait):
    motion = plan_motion(robot, gait, rate_hz=20.0)
    assert motion.continuity["q_jump_rad"].max() < 1e-12
    assert motion.continuity["v_jump_rad_s"].max() < 1e-12
    # seen in the samples across the switches, too
    q_jump, v_jump, v_step = sampled_jumps(plan_motion(robot, gait, rate_hz=2000.0))
    assert q_jump < 1e-8
    assert v_jump < 1.5 * v_step


def test_paper_mode_reports_its_jumps(robot):
    motion = plan_motion(robot, "tripod", rate_hz=20.0, plan=GaitPlan(support_mode="paper"))
    # the degree-6 fit's ends miss the swing's boundary conditions: measured, not hidden
    assert motion.continuity["q_jump_rad"].max() > 1e-5
    assert motion.continuity["v_jump_rad_s"].max() > 1e-3
    # the jumps the samples show across the switches are the ones reported
    dense = plan_motion(robot, "tripod", rate_hz=2000.0, plan=GaitPlan(support_mode="paper"))
    q_jump, v_jump, v_step = sampled_jumps(dense)
    assert v_jump > 10 * v_step
    assert q_jump == pytest.approx(dense.continuity["q_jump_rad"].max(), rel=0.03)
    assert v_jump == pytest.approx(dense.continuity["v_jump_rad_s"].max(), rel=0.03)
    assert np.all(motion.support_fit_residual_rad > 0)
    assert np.all(np.isfinite(motion.q))


def test_constant_and_smooth_bodies(robot):
    for profile in ("constant", "smooth"):
        plan = GaitPlan(body_profile=profile, peak_speed_mps=None)
        motion = plan_motion(robot, "wave", rate_hz=20.0, plan=plan)
        assert np.all(np.isfinite(motion.v))
        assert motion.continuity["v_jump_rad_s"].max() < 1e-9


def test_bad_input(robot):
    with pytest.raises(GaitError, match=r"unknown gait 'gallop'.*tripod"):
        plan_motion(robot, "gallop")
    with pytest.raises(ParameterError, match=r"rate"):
        plan_motion(robot, "tripod", rate_hz=0.0)
    with pytest.raises(ParameterError, match=r"cycles must be a whole number >= 1"):
        plan_motion(robot, "tripod", cycles=0)
    with pytest.raises(ParameterError, match=r"stroke_m must be a finite number > 0"):
        GaitPlan(stroke_m=-0.1)
    with pytest.raises(ParameterError, match=r"cycle_time_s must be a finite number > 0"):
        GaitPlan(cycle_time_s="six")
    with pytest.raises(UnreachableTarget, match=r"leg 1 \(front_left\).* at t = "):
        plan_motion(robot, "tripod", plan=GaitPlan(body_height_m=0.30))
    with pytest.raises(InputError, match=r"floating-base"):
        from hexdyn import load_robot

        plan_motion(load_robot(floating_base=False), "tripod")


@pytest.mark.parametrize(
    ("plan", "leg_and_time"),
    [
        # a 0.4 m stroke puts the touchdown 0.2 m ahead of the hip: beyond reach at t = 0
        ("stroke", r"leg 1 \(front_left\) target \(0\.2000, 0\.1930, -0\.1400\) m .* t = 0\.0"),
        # a 0.3 m step lifts the middle point above the hip, out of reach, mid-swing (4.5 s)
        ("step", r"leg 1 \(front_left\) target .* at t = 4\.5000 s"),
    ],
)
def test_stroke_or_step_out_of_reach_names_leg_time_and_target(robot, plan, leg_and_time):
    from hexdyn.trajectory import SwingParams

    options = {
        "stroke": GaitPlan(stroke_m=0.4, peak_speed_mps=None),
        "step": GaitPlan(swing=SwingParams(step_height_m=0.3)),
    }[plan]
    with pytest.raises(UnreachableTarget, match=leg_and_time):
        plan_motion(robot, "tripod", plan=options)


def test_default_gait_follows_the_number_of_legs(robot):
    assert plan_motion(robot, None, rate_hz=10.0).gait.name == "tripod"


@pytest.mark.parametrize(
    ("rate_hz", "match"),
    [(1e-9, r"fewer than 4 samples; use at least 1\.33 Hz"), (1e9, r"more than 5,000,000")],
)
def test_rates_too_low_or_too_high_are_refused(robot, rate_hz, match):
    with pytest.raises(ParameterError, match=match):
        plan_motion(robot, "tripod", rate_hz=rate_hz)


@pytest.mark.parametrize(
    ("space", "apex_m", "apex_time_s"),
    [
        # the joint-space quintic through the middle point overshoots it a little, late
        ("joint", 0.0271, 1.77),
        # a foot quintic through the middle point with a horizontal middle velocity peaks there
        ("cartesian", 0.025, 1.5),
    ],
)
def test_swing_space_shapes_the_foot_path(robot, space, apex_m, apex_time_s):
    motion = plan_motion(robot, "tripod", rate_hz=1000.0, plan=GaitPlan(swing_space=space))
    feet = pinocchio_feet(robot, motion.q[:3000:10])  # leg 2 swings during [0, 3) s
    z = feet[:, 1, 2]
    assert z.max() == pytest.approx(apex_m, abs=2e-4)
    assert motion.t[:3000:10][np.argmax(z)] == pytest.approx(apex_time_s, abs=0.02)
    assert motion.continuity["q_jump_rad"].max() < 1e-12
    assert motion.continuity["v_jump_rad_s"].max() < 1e-12


def test_unknown_swing_space():
    with pytest.raises(InputError, match=r"unknown swing space 'polar'; valid: joint, cartesian"):
        GaitPlan(swing_space="polar")


@pytest.mark.parametrize("gait", ["tripod", "wave"])
@pytest.mark.parametrize("middle_velocity", ["paper", "cartesian"])
def test_compiled_legs_equal_the_numpy_legs(
    robot, gait, middle_velocity, compiled_runs, monkeypatch
):
    """The compiled loops for closed-form legs give the NumPy planner's motion."""
    import hexdyn.motion as motion_module

    plan = GaitPlan(swing=SwingParams(middle_velocity=middle_velocity))
    compiled = plan_motion(robot, gait, rate_hz=50.0, cycles=2, plan=plan)
    assert compiled_runs == [True]  # the compiled loops kept the plan: no point was flagged
    monkeypatch.setattr(motion_module, "_exact_legs_compiled", lambda *args: None)
    numpy_only = plan_motion(robot, gait, rate_hz=50.0, cycles=2, plan=plan)
    for field in ("q", "v", "a", "foot_targets_world"):
        np.testing.assert_allclose(
            getattr(compiled, field), getattr(numpy_only, field), rtol=0, atol=1e-12
        )
    for key, value in compiled.continuity.items():
        np.testing.assert_allclose(value, numpy_only.continuity[key], rtol=0, atol=1e-12)


def test_compiled_legs_leave_an_unreachable_foothold_to_the_numpy_planner(robot, compiled_runs):
    """A target out of reach raises the reference planner's error, naming the leg and time."""
    plan = GaitPlan(foot_reach_m=0.6)
    with pytest.raises(UnreachableTarget, match=r"leg \d .* at t = ") as fast:
        plan_motion(robot, "tripod", rate_hz=50.0, plan=plan)
    assert compiled_runs == [False]
    reference = outcome(robot, plan, "reference")
    assert isinstance(reference, UnreachableTarget)
    assert str(fast.value) == str(reference)
    assert str(reference).startswith("leg 1 (front_left) target (0.0700, 0.6000, -0.1400) m")


def test_compiled_held_feet_flag_a_point_out_of_reach_by_itself(robot):
    """The loop's reach check flags a target beyond reach even with no singularity bound.

    Through the planner a point beyond reach is flagged twice: the IK stretches (or folds)
    the leg onto the edge of its reach, where the Jacobian is singular to rounding, so the
    singularity check flags it too. With an unbounded ``||J|| ||J^-1||`` only the reach check
    is left to flag it.
    """
    from hexdyn._planner_kernel import held_feet

    legset = leg_set(robot)
    n_legs = len(legset.table)
    model = (
        legset.table,
        legset.sign,
        legset.lower,
        legset.upper,
        np.zeros((n_legs, 3)),
        np.ascontiguousarray(np.broadcast_to(np.eye(3), (n_legs, 3, 3))),
    )
    # leg 1, 60 deg about its coxa axis, 0.18 m out and 0.1 m down from the femur joint
    # (0.215 m reach): 0.206 m from it; then 0.1 m further out (0.29 m from it)
    direction = np.array([np.cos(np.radians(60.0)), np.sin(np.radians(60.0)), 0.0])
    within = (0.085 + 0.18) * direction + np.array([0.0, 0.0, -0.1])
    beyond = within + 0.1 * direction
    zeros = np.zeros((1, 3))
    for point, kept in ((within, True), (beyond, False)):
        out = (
            np.zeros((1, 3)),
            np.zeros((1, 3)),
            np.zeros((1, 3)),
            np.zeros((0, 3)),
            np.zeros((0, 3, 3)),
        )
        index = np.zeros(1, dtype=np.int64)
        assert (
            held_feet(
                point[None],
                index,
                index,
                (zeros, zeros, zeros),
                index,
                index,
                True,
                (1.0, np.inf),
                model,
                out,
            )
            is kept
        )


@pytest.mark.parametrize(("leg", "side"), [(0, "lower"), (3, "upper")])
def test_compiled_legs_leave_a_joint_limit_to_the_numpy_planner(robot, leg, side, compiled_runs):
    """A support angle past a joint limit raises the reference's JointLimitError, naming the
    leg and the joint; a limit at the support's extreme angle is kept."""
    plan = default_plan(robot)  # (a robot with other limits gets another default walk)
    base = plan_motion(robot, "tripod", rate_hz=50.0, plan=plan)
    assert compiled_runs == [True]
    femur = robot.legs[leg].idx_q[1]
    sign = -1.0 if side == "lower" else 1.0
    # the femur's extreme support angle (the swings stay within it)
    extreme = sign * np.max(sign * base.q[base.contact[:, leg], femur])
    assert extreme == sign * np.max(sign * base.q[:, femur])

    def narrowed(limit_rad):
        fresh = load_robot()  # its legs read their limits from the model on first use
        limits = (
            fresh.model.lowerPositionLimit if side == "lower" else fresh.model.upperPositionLimit
        )
        limits[femur] = limit_rad
        return fresh

    # at the extreme angle, and just outside the reached range: no error, the same plan
    for limit_rad in (extreme, extreme + sign * 1e-9):
        motion = plan_motion(narrowed(limit_rad), "tripod", rate_hz=50.0, plan=plan)
        np.testing.assert_array_equal(motion.q, base.q)
    assert compiled_runs == [True, True, True]

    name = robot.legs[leg].name
    joint = f"{name}_femur_joint"
    for limit_rad in (extreme - sign * 1e-9, extreme - sign * 0.01):
        narrow = narrowed(limit_rad)
        with pytest.raises(JointLimitError) as fast:
            plan_motion(narrow, "tripod", rate_hz=50.0, plan=plan)
        assert fast.value.joint == joint
        assert str(fast.value).startswith(f"leg {leg + 1} ({name}): joint '{joint}' would be at")
        assert sign * (fast.value.value_rad - limit_rad) > 0.0
        assert_same_outcome(fast.value, outcome(narrow, plan, "reference"))
    assert compiled_runs == [True, True, True, False, False]


def test_compiled_legs_leave_a_near_singular_support_to_the_numpy_planner(robot, compiled_runs):
    """Feet placed ever closer to full stretch at touchdown: the compiled loops keep the plan
    while ``||J|| ||J^-1||`` is within its bound; past it the NumPy planner redoes the plan,
    with the reference's result while the 2-norm condition number is within the limit
    (1e8) and the reference's TrajectoryError past it.

    The window between the two bounds is a few ulps of the foot reach wide, so the reach is
    stepped ulp by ulp across it. Near the singularity the joint accelerations reach 1e7
    rad/s^2 and the compiled loops differ from the reference by ``cond * eps`` relative, so
    only the NumPy planner's results are compared with the reference's.
    """
    # no lateral offset: the swings' middle points stay within reach
    plan = replace(default_plan(robot), swing=SwingParams(lateral_offset_m=0.0))
    kin = leg_kinematics(robot)[0]
    a1, a2, a3 = kin.a_m
    stroke = np.array([plan.stroke_m / 2.0, 0.0, 0.0])

    def from_femur(reach):  # distance of leg 1's touchdown foot from its femur joint, m
        nominal = nominal_feet_body(robot, replace(plan, foot_reach_m=reach))[0]
        p = kin.body_to_leg(nominal + stroke)
        return np.hypot(np.hypot(p[0], p[1]) - a1, p[2])

    inside, outside = plan.foot_reach_m, 2.0 * (a1 + a2 + a3)
    while True:  # the largest reach with the foot within a2 + a3 of the femur joint
        middle = 0.5 * (inside + outside)
        if middle in (inside, outside):
            break
        if from_femur(middle) < a2 + a3:
            inside = middle
        else:
            outside = middle
    reach = inside
    for _ in range(16):
        reach = np.nextafter(reach, 0.0)
    seen = set()
    for _ in range(26):
        plan_at = replace(plan, foot_reach_m=float(reach))
        fast = outcome(robot, plan_at, "fast")
        kept = compiled_runs.pop()
        reference = outcome(robot, plan_at, "reference")
        if isinstance(reference, Exception):
            assert re.match(r"leg 1: the foot Jacobian is singular at t = ", str(reference))
        if kept:  # only where the reference plans the motion too
            assert not isinstance(reference, Exception), reference
            assert not isinstance(fast, Exception), fast
        else:
            assert_same_outcome(fast, reference)
        seen.add((kept, isinstance(reference, Exception)))
        reach = np.nextafter(reach, 1.0)
    assert seen == {(True, False), (False, False), (False, True)}
