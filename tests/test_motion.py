"""The whole-robot motion: feet where the plan says, fixed in support, smooth at the joins."""

from __future__ import annotations

import numpy as np
import pytest

from hexdyn import GaitPlan, InputError, ParameterError, UnreachableTarget, plan_motion
from hexdyn.gait import GaitError
from references import pinocchio_feet

GAITS = ["tripod", "tetrapod", "ripple", "wave"]


@pytest.fixture(scope="module")
def tripod(robot):
    return plan_motion(robot, "tripod", rate_hz=200.0)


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


@pytest.mark.parametrize("gait", GAITS)
def test_exact_mode_is_continuous_at_every_lift_off_and_touchdown(robot, gait):
    motion = plan_motion(robot, gait, rate_hz=20.0)
    assert motion.continuity["q_jump_rad"].max() < 1e-12
    assert motion.continuity["v_jump_rad_s"].max() < 1e-12


def test_paper_mode_reports_its_jumps(robot):
    motion = plan_motion(robot, "tripod", rate_hz=20.0, plan=GaitPlan(support_mode="paper"))
    # the degree-6 fit's ends miss the swing's boundary conditions: measured, not hidden
    assert motion.continuity["q_jump_rad"].max() > 1e-5
    assert motion.continuity["v_jump_rad_s"].max() > 1e-3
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
def test_compiled_legs_equal_the_numpy_legs(robot, gait, middle_velocity, monkeypatch):
    """The compiled loops for closed-form legs give the NumPy planner's motion."""
    import hexdyn.motion as motion_module
    from hexdyn.trajectory import SwingParams

    plan = GaitPlan(swing=SwingParams(middle_velocity=middle_velocity))
    compiled = plan_motion(robot, gait, rate_hz=50.0, cycles=2, plan=plan)
    monkeypatch.setattr(motion_module, "_exact_legs_compiled", lambda *args: None)
    numpy_only = plan_motion(robot, gait, rate_hz=50.0, cycles=2, plan=plan)
    for field in ("q", "v", "a", "foot_targets_world"):
        np.testing.assert_allclose(
            getattr(compiled, field), getattr(numpy_only, field), rtol=0, atol=1e-12
        )
    for key, value in compiled.continuity.items():
        np.testing.assert_allclose(value, numpy_only.continuity[key], rtol=0, atol=1e-12)


def test_compiled_legs_leave_an_unreachable_foothold_to_the_numpy_planner(robot):
    """A target out of reach raises the NumPy planner's error, naming the leg and time."""
    plan = GaitPlan(foot_reach_m=0.6)
    with pytest.raises(UnreachableTarget, match=r"leg \d .* at t = "):
        plan_motion(robot, "tripod", rate_hz=50.0, plan=plan)
