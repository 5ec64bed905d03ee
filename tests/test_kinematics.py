"""Leg kinematics: DH against Pinocchio, IK against FK, Jacobians three ways."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexdyn import InputError, JointLimitError, UnreachableTarget
from hexdyn.kinematics import pinocchio_foot_jacobian_body
from references import central_difference_jacobian, full_configuration

LEG_INDICES = range(6)


def random_in_limits(kin, rng, n):
    return rng.uniform(kin.lower_rad, kin.upper_rad, size=(n, 3))


@pytest.mark.parametrize("i", LEG_INDICES)
def test_dh_fk_equals_pinocchio_foot_placement(robot, kinematics, rng, i):
    kin, leg = kinematics[i], robot.legs[i]
    data = robot.model.createData()
    for q_leg in random_in_limits(kin, rng, 50):
        q = full_configuration(robot, leg, q_leg)  # base at the origin, identity orientation
        pin.framesForwardKinematics(robot.model, data, q)
        foot_world = data.oMf[leg.foot_frame_id].translation
        np.testing.assert_allclose(kin.fk_body(q_leg), foot_world, atol=1e-9)


@pytest.mark.parametrize("i", LEG_INDICES)
def test_dh_fk_with_a_moved_and_rotated_base(robot, kinematics, rng, i):
    kin, leg = kinematics[i], robot.legs[i]
    data = robot.model.createData()
    base = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.5, -0.2, 0.13]))
    base_q = pin.SE3ToXYZQUAT(base)
    q_leg = random_in_limits(kin, rng, 1)[0]
    pin.framesForwardKinematics(robot.model, data, full_configuration(robot, leg, q_leg, base_q))
    np.testing.assert_allclose(
        base.act(kin.fk_body(q_leg)), data.oMf[leg.foot_frame_id].translation, atol=1e-9
    )


def test_fk_is_the_papers_closed_form_eqs_2_to_4(kinematics, rng):
    kin = kinematics[0]  # a left leg: alpha_1 = +90 deg
    l1, l2, l3 = 0.085, 0.115, 0.100
    q = random_in_limits(kin, rng, 100)
    t1, t2, t3 = q.T
    reach = l1 + l2 * np.cos(t2) + l3 * np.cos(t2 + t3)
    expected = np.stack(
        [reach * np.cos(t1), reach * np.sin(t1), l2 * np.sin(t2) + l3 * np.sin(t2 + t3)], -1
    )
    np.testing.assert_allclose(kin.fk(q), expected, atol=1e-12)


@pytest.mark.parametrize(
    ("foot_leg_m", "expected_deg"),
    [
        ((-0.07, 0.193, -0.14), (109.935, -20.792, -61.859)),
        ((0.0, 0.230, -0.115), (90.0, -10.11, -61.36)),
    ],
)
def test_ik_gives_the_papers_angles(kinematics, foot_leg_m, expected_deg):
    q = kinematics[0].ik(foot_leg_m)
    decimals = 3 if expected_deg[0] != 90.0 else 2
    np.testing.assert_allclose(np.degrees(q), expected_deg, atol=0.5 * 10**-decimals)


@pytest.mark.parametrize("i", LEG_INDICES)
def test_right_legs_mirror_left_legs(kinematics, i):
    target = np.array([-0.07, 0.193, -0.14])
    q_left = kinematics[0].ik(target)
    kin = kinematics[i]
    side = 1 if kin.leg.side == "left" else -1
    q = kin.ik(target * [1, side, 1])
    np.testing.assert_allclose(q, side * q_left, atol=1e-12)


@pytest.mark.parametrize("branch", ["knee_up", "knee_down"])
@pytest.mark.parametrize("i", LEG_INDICES)
def test_ik_then_fk_returns_the_target(kinematics, rng, i, branch):
    kin = kinematics[i]
    # a seeded sample of the reachable workspace: FK of random joint angles
    q_true = rng.uniform([-np.pi, -np.pi / 2, -2.6], [np.pi, np.pi / 2, 2.6], size=(400, 3))
    targets = kin.fk(q_true)
    q = kin.ik(targets, branch, check_limits=False)
    np.testing.assert_allclose(kin.fk(q), targets, atol=1e-9)
    side = np.sign(np.sin(kin.alpha_rad[0]))
    knee = side * q[:, 2]
    assert np.all(knee <= 1e-12) if branch == "knee_up" else np.all(knee >= -1e-12)


def test_ik_vectorises_over_leading_dimensions(kinematics):
    targets = np.tile([-0.07, 0.193, -0.14], (4, 5, 1))
    q = kinematics[0].ik(targets)
    assert q.shape == (4, 5, 3)
    np.testing.assert_allclose(q[2, 3], kinematics[0].ik(targets[2, 3]), atol=0)


@pytest.mark.parametrize("i", LEG_INDICES)
def test_analytic_jacobian_equals_pinocchio_and_finite_differences(robot, kinematics, rng, i):
    kin, leg = kinematics[i], robot.legs[i]
    for q_leg in random_in_limits(kin, rng, 10):
        analytic = kin.jacobian_body(q_leg)
        pinocchio = pinocchio_foot_jacobian_body(robot, full_configuration(robot, leg, q_leg), leg)
        np.testing.assert_allclose(analytic, pinocchio, atol=1e-10)
        fd = central_difference_jacobian(kin.fk_body, q_leg)
        np.testing.assert_allclose(analytic, fd, atol=1e-8)


@pytest.mark.parametrize("i", [0, 3])
def test_jdot_qdot_equals_pinocchio_classical_acceleration(robot, kinematics, rng, i):
    kin, leg = kinematics[i], robot.legs[i]
    model, data = robot.model, robot.model.createData()
    for q_leg, qd_leg in zip(random_in_limits(kin, rng, 5), rng.normal(size=(5, 3)), strict=True):
        q = full_configuration(robot, leg, q_leg)
        v = np.zeros(model.nv)
        v[list(leg.idx_v)] = qd_leg
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(
            model, data, leg.foot_frame_id, pin.LOCAL_WORLD_ALIGNED
        ).linear
        np.testing.assert_allclose(kin.jdot_qdot(q_leg, qd_leg), acc, atol=1e-10)


def test_unreachable_target_names_leg_target_and_miss(kinematics):
    with pytest.raises(
        UnreachableTarget,
        match=r"leg 3 \(middle_left\) target \(0\.0000, 0\.5000, -0\.1400\) m .* is 0\.\d+ m "
        r"beyond its reach of 0\.215 m",
    ) as info:
        kinematics[2].ik([0.0, 0.5, -0.14])
    # distance from the femur joint: hypot(0.5 - 0.085, 0.14) - 0.215
    assert info.value.miss_m == pytest.approx(np.hypot(0.415, 0.14) - 0.215, abs=1e-12)
    assert info.value.leg == 3


def test_too_close_target_is_unreachable(kinematics):
    with pytest.raises(UnreachableTarget, match=r"inside its minimum reach of 0\.015 m"):
        kinematics[0].ik([0.0, 0.085, 0.0])


def test_solution_outside_limits_names_the_joint_and_limit(kinematics):
    # a foot straight ahead of a left hip needs theta_1 = 0, below the coxa limit of 30 deg
    with pytest.raises(
        JointLimitError,
        match=r"joint 'front_left_coxa_joint' would be at 0\.00 deg, outside its limits "
        r"\[30\.00, 150\.00\] deg",
    ):
        kinematics[0].ik([0.25, 0.0, -0.10])


def test_bad_inputs(kinematics):
    with pytest.raises(InputError, match=r"shape \(\.\.\., 3\), got \(2,\)"):
        kinematics[0].ik([0.1, 0.2])
    with pytest.raises(InputError, match=r"NaN or inf"):
        kinematics[0].ik([np.nan, 0.2, -0.1])
    with pytest.raises(InputError, match=r"unknown IK branch 'elbow'; valid: knee_up, knee_down"):
        kinematics[0].ik([0.0, 0.2, -0.1], "elbow")


def paper_eqs_5_to_7(p, root_sign):
    """The paper's printed IK, eqs. 5-7, for a left leg (the root of eq. 6 is chosen)."""
    l1, l2, l3 = 0.085, 0.115, 0.100
    px, py, pz = np.moveaxis(np.asarray(p), -1, 0)
    x = np.hypot(px, py) - l1
    a, b = 2 * l2 * x, 2 * pz * l2
    c = x**2 + pz**2 + l2**2 - l3**2
    theta2 = np.arctan2(c, root_sign * np.sqrt(a**2 + b**2 - c**2)) - np.arctan2(a, b)
    theta3 = np.arccos((x**2 + pz**2 - l2**2 - l3**2) / (2 * l2 * l3))
    return np.arctan2(py, px), theta2, theta3


def test_paper_eq_6_minus_root_with_negated_eq_7_is_the_knee_up_branch(kinematics, rng):
    kin = kinematics[0]
    q_true = rng.uniform([0.6, -1.0, -2.4], [2.5, 0.6, -0.2], size=(200, 3))
    targets = kin.fk(q_true)
    theta1, theta2, theta3 = paper_eqs_5_to_7(targets, root_sign=-1.0)
    q = kin.ik(targets, "knee_up", check_limits=False)
    np.testing.assert_allclose(q[:, 0], theta1, atol=1e-12)
    np.testing.assert_allclose(q[:, 1], (theta2 + np.pi) % (2 * np.pi) - np.pi, atol=1e-9)
    # eq. 7 as printed has the wrong sign: the tables need theta_3 = -acos(...)
    np.testing.assert_allclose(q[:, 2], -theta3, atol=1e-9)
    # the + root goes with the other branch
    _, theta2_plus, _ = paper_eqs_5_to_7(targets, root_sign=+1.0)
    q_down = kin.ik(targets, "knee_down", check_limits=False)
    np.testing.assert_allclose(
        q_down[:, 1], (theta2_plus + np.pi) % (2 * np.pi) - np.pi, atol=1e-9
    )



@settings(max_examples=300, deadline=None)
@given(
    leg=st.integers(min_value=0, max_value=5),
    theta=st.tuples(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-2.9, 2.9)),
    branch=st.sampled_from(["knee_up", "knee_down"]),
)
def test_ik_then_fk_property(kinematics, leg, theta, branch):
    kin = kinematics[leg]
    target = kin.fk(np.array(theta))
    q = kin.ik(target, branch, check_limits=False)
    np.testing.assert_allclose(kin.fk(q), target, atol=1e-9)


# --------------------------------------------------------------------------- all legs at once
def test_closed_form_kinematics_keep_leading_dimensions(kinematics, rng):
    kin = kinematics[1]
    q = rng.uniform(-1.0, 1.0, (4, 5, 3))
    assert kin.fk(q).shape == (4, 5, 3)
    assert kin.jacobian(q).shape == (4, 5, 3, 3)
    assert kin.jdot_qdot(q, q).shape == (4, 5, 3)
    np.testing.assert_allclose(kin.fk(q)[2, 3], kin.fk(q[2, 3]), rtol=0, atol=0)
    # one joint velocity for many angles, and many for one angle: broadcast like NumPy
    qd = rng.uniform(-1.0, 1.0, 3)
    rows = np.array([kin.jdot_qdot(x, qd) for x in q[0]])
    np.testing.assert_allclose(kin.jdot_qdot(q[0], qd), rows, rtol=0, atol=1e-15)
    assert kin.jdot_qdot(q[0, 0], q[1]).shape == (5, 3)


def test_all_legs_at_once_equal_each_leg(robot, kinematics, rng):
    from hexdyn.kinematics import leg_set

    legs = leg_set(robot)
    assert legs.closed_form and legs.kins == kinematics
    leg = rng.integers(0, 6, 400)
    q = np.array([rng.uniform(k.lower_rad, k.upper_rad) for k in (kinematics[i] for i in leg)])
    qd = rng.normal(size=(400, 3))
    per_leg = {
        "fk": np.array([kinematics[i].fk(q[m]) for m, i in enumerate(leg)]),
        "fk_body": np.array([kinematics[i].fk_body(q[m]) for m, i in enumerate(leg)]),
        "jacobian": np.array([kinematics[i].jacobian(q[m]) for m, i in enumerate(leg)]),
        "jdot": np.array([kinematics[i].jdot_qdot(q[m], qd[m]) for m, i in enumerate(leg)]),
    }
    np.testing.assert_allclose(legs.fk(q, leg), per_leg["fk"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(legs.fk_body(q, leg), per_leg["fk_body"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(legs.jacobian(q, leg), per_leg["jacobian"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(legs.jdot_qdot(q, qd, leg), per_leg["jdot"], rtol=0, atol=1e-13)
    targets = per_leg["fk"]
    for branch in ("knee_up", "knee_down"):
        expected = np.array(
            [kinematics[i].ik(targets[m], branch, check_limits=False) for m, i in enumerate(leg)]
        )
        inside = np.all(
            [
                (e >= kinematics[i].lower_rad) & (e <= kinematics[i].upper_rad)
                for e, i in zip(expected, leg, strict=True)
            ],
            axis=1,
        )
        got = legs.ik(targets[inside], leg[inside], branch)
        np.testing.assert_allclose(got, expected[inside], rtol=0, atol=1e-12)


def test_all_legs_at_once_raise_the_failing_legs_error(robot, kinematics):
    from hexdyn import UnreachableTarget
    from hexdyn.kinematics import leg_set

    legs = leg_set(robot)
    good = kinematics[0].fk(np.radians([0.0, -20.0, -60.0]))
    far = np.array([0.5, 0.0, 0.0])
    points = np.array([good, good, far, far])
    leg = np.array([0, 3, 2, 4])
    with pytest.raises(UnreachableTarget, match=r"leg 3 .* at t = 3\.0000 s"):
        legs.ik(points, leg, time_s=np.arange(4.0) + 1.0)


def test_leg_kinematics_are_read_once_per_robot_and_kept_with_it(robot):
    import dataclasses

    from hexdyn import load_robot
    from hexdyn.kinematics import leg_kinematics, leg_set

    assert leg_kinematics(robot) is leg_kinematics(robot)
    assert leg_set(robot) is leg_set(robot)
    other = load_robot()
    assert leg_kinematics(other) is not leg_kinematics(robot)
    # a copy with a changed model starts with nothing kept: its legs read the new limits
    model = robot.model.copy()
    model.upperPositionLimit[8] = 0.5
    changed = dataclasses.replace(robot, model=model)
    assert leg_kinematics(changed)[0].upper_rad[1] == 0.5
    assert leg_kinematics(robot)[0].upper_rad[1] != 0.5


def test_legs_without_closed_form_go_leg_by_leg_with_their_own_errors(rng):
    from hexdyn import UnreachableTarget, load_robot
    from hexdyn.kinematics import leg_set
    from hexdyn.model import example_robot_urdf

    solo = load_robot(example_robot_urdf("solo12"))
    legs = leg_set(solo)
    assert not legs.closed_form
    leg = rng.integers(0, 4, 40)
    q = np.array([legs.kins[i].nominal_rad for i in leg]) + 0.2 * rng.normal(size=(40, 3))
    per_leg = np.array([legs.kins[i].fk_body(q[m]) for m, i in enumerate(leg)])
    np.testing.assert_allclose(legs.fk_body(q, leg), per_leg, rtol=0, atol=0)
    # leg 1's nominal foot is reached; leg 2's target 5 m below the hip is not
    nominal = legs.kins[0].fk(legs.kins[0].nominal_rad)
    points = np.array([nominal, [0.0, 0.0, -5.0]])
    with pytest.raises(UnreachableTarget, match=r"leg 2 .* at t = 7\.0000 s"):
        legs.ik(points, np.array([0, 1]), time_s=np.array([6.0, 7.0]))


def test_reachable_says_where_ik_succeeds(kinematics, rng):
    from hexdyn.errors import HexdynError

    kin = kinematics[0]
    targets = kin.fk(random_in_limits(kin, rng, 40)) * rng.uniform(0.6, 1.6, (40, 1))
    expected = []
    for target in targets:
        try:
            kin.ik(target)
        except HexdynError:
            expected.append(False)
        else:
            expected.append(True)
    assert 0 < sum(expected) < len(expected)  # some in reach, some not
    np.testing.assert_array_equal(kin.reachable(targets), expected)
