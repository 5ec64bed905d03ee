"""Numeric leg kinematics against Pinocchio, finite differences and forward kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import hexdyn
from hexdyn import ConvergenceError, InputError, JointLimitError, ModelError, UnreachableTarget
from hexdyn.kinematics import (
    DHLeg,
    NumericLeg,
    leg_kinematics,
    numeric_leg,
    pinocchio_foot_jacobian_body,
)
from hexdyn.kinematics.numeric import IKConvergenceError
from hexdyn.model import design_paths, example_robot_urdf
from references import central_difference_jacobian, full_configuration
from robot_factory import FOUR_DOF, TELESCOPIC, TWO_DOF, quadruped, write


@pytest.fixture(scope="module")
def sagittal():
    return hexdyn.load_robot(design_paths("hexapod_sagittal")[1])


@pytest.fixture(scope="module")
def solo():
    return hexdyn.load_robot(example_robot_urdf("solo12"))


@pytest.fixture(scope="module")
def sagittal_kins(sagittal):
    return leg_kinematics(sagittal)


@pytest.fixture(scope="module")
def solo_kins(solo):
    return leg_kinematics(solo)


def near_seed(kin, rng, n, spread=0.4):
    q = kin.seed_rad + rng.uniform(-spread, spread, size=(n, kin.n_joints))
    return np.clip(q, kin.lower_rad, kin.upper_rad)


def robots_and_legs():
    return [("sagittal", i) for i in range(6)] + [("solo", i) for i in range(4)]


@pytest.fixture()
def kins_of(sagittal, solo, sagittal_kins, solo_kins):
    table = {"sagittal": (sagittal, sagittal_kins), "solo": (solo, solo_kins)}
    return lambda key: table[key]


def test_leg_kinematics_picks_closed_form_or_numeric(robot, sagittal_kins, solo_kins):
    assert all(isinstance(k, DHLeg) and k.closed_form for k in leg_kinematics(robot))
    assert all(isinstance(k, NumericLeg) for k in sagittal_kins + solo_kins)


@pytest.mark.parametrize(("which", "i"), robots_and_legs())
def test_fk_equals_pinocchio(kins_of, rng, which, i):
    robot, kins = kins_of(which)
    kin, leg = kins[i], robot.legs[i]
    data = robot.model.createData()
    for q_leg in near_seed(kin, rng, 20, spread=1.0):
        pin.framesForwardKinematics(robot.model, data, full_configuration(robot, leg, q_leg))
        np.testing.assert_allclose(
            kin.fk_body(q_leg), data.oMf[leg.foot_frame_id].translation, atol=1e-12
        )


@pytest.mark.parametrize(("which", "i"), robots_and_legs())
def test_jacobian_equals_pinocchio_and_finite_differences(kins_of, rng, which, i):
    robot, kins = kins_of(which)
    kin, leg = kins[i], robot.legs[i]
    for q_leg in near_seed(kin, rng, 5, spread=1.0):
        analytic = kin.jacobian_body(q_leg)
        reference = pinocchio_foot_jacobian_body(robot, full_configuration(robot, leg, q_leg), leg)
        np.testing.assert_allclose(analytic, reference, atol=1e-12)
        fd = central_difference_jacobian(kin.fk_body, q_leg)
        np.testing.assert_allclose(analytic, fd, atol=1e-8)


@pytest.mark.parametrize(("which", "i"), [("sagittal", 0), ("sagittal", 5), ("solo", 2)])
def test_jdot_qdot_equals_pinocchio_classical_acceleration(kins_of, rng, which, i):
    robot, kins = kins_of(which)
    kin, leg = kins[i], robot.legs[i]
    model, data = robot.model, robot.model.createData()
    for q_leg, qd_leg in zip(near_seed(kin, rng, 5), rng.normal(size=(5, 3)), strict=True):
        v = np.zeros(model.nv)
        v[list(leg.idx_v)] = qd_leg
        pin.forwardKinematics(model, data, full_configuration(robot, leg, q_leg), v, 0 * v)
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(
            model, data, leg.foot_frame_id, pin.LOCAL_WORLD_ALIGNED
        ).linear
        body = kin.hip_rotation_body @ kin.jdot_qdot(q_leg, qd_leg)
        np.testing.assert_allclose(body, acc, atol=1e-10)


@pytest.mark.parametrize(("which", "i"), robots_and_legs())
def test_ik_then_fk_returns_the_target(kins_of, rng, which, i):
    _, kins = kins_of(which)
    kin = kins[i]
    targets = kin.fk(near_seed(kin, rng, 300))
    q = kin.ik(targets)
    np.testing.assert_allclose(kin.fk(q), targets, atol=1e-11)
    assert np.all(q >= kin.lower_rad - 1e-12) and np.all(q <= kin.upper_rad + 1e-12)


def test_ik_vectorises_and_keeps_the_nominal_branch(sagittal_kins):
    kin = sagittal_kins[0]
    nominal = kin.fk(kin.seed_rad)
    targets = nominal + np.zeros((4, 5, 3)) + [0.0, 0.0, 0.05]
    q = kin.ik(targets)
    assert q.shape == (4, 5, 3)
    np.testing.assert_allclose(q[2, 3], kin.ik(targets[2, 3]), atol=1e-12)
    assert np.all(q[..., 2] < 0.0)  # the knee bends backwards, as its limits want


def test_solo_seed_bends_the_knees_towards_the_trunk_centre(solo_kins):
    # Solo's neutral pose is a straight leg (singular): the seed bends every knee inwards, the
    # X stance of its SRDF ("standing": front knees -1.6 rad, hind knees +1.6 rad)
    front, hind = solo_kins[0], solo_kins[2]
    assert front.seed_rad[2] < -0.5 and hind.seed_rad[2] > 0.5
    for kin in solo_kins:
        knee_x = kin.joint_origins_body(kin.seed_rad)[2, 0]
        assert abs(knee_x) < abs(kin.hip_position_body[0])


def test_knee_down_is_the_other_branch(solo_kins, rng):
    kin = solo_kins[0]
    targets = kin.fk(near_seed(kin, rng, 50, spread=0.2))
    up = kin.ik(targets, "knee_up")
    down = kin.ik(targets, "knee_down")
    np.testing.assert_allclose(kin.fk(down), targets, atol=1e-11)
    assert np.all(up[:, 2] < 0.0) and np.all(down[:, 2] > 0.0)


def test_knee_down_outside_the_limits_is_a_joint_limit_error(sagittal_kins):
    kin = sagittal_kins[0]
    target = kin.fk(kin.seed_rad) + np.array([0.0, 0.0, 0.05])
    with pytest.raises(JointLimitError, match=r"joint 'front_left_kfe' would be at \d"):
        kin.ik(target, "knee_down")
    q = kin.ik(target, "knee_down", check_limits=False)
    np.testing.assert_allclose(kin.fk(q), target, atol=1e-11)
    assert q[2] > 0.0


def test_warm_start_from_a_seed(sagittal_kins):
    kin = sagittal_kins[1]
    q_true = kin.seed_rad + np.array([0.1, 0.3, -0.4])
    target = kin.fk(q_true)
    q = kin.ik(target, seed_rad=q_true + 0.01)
    np.testing.assert_allclose(q, q_true, atol=1e-9)


def test_targets_the_seed_cannot_reach_are_warm_started_from_the_previous_sample(sagittal):
    # with few iterations, the far end of a path is not solved from the nominal seed but is
    # from the previous sample's solution
    kin = numeric_leg(sagittal, sagittal.legs[0], max_iterations=6)
    q_end = kin.seed_rad + np.array([0.5, 1.2, -1.2])
    q_path = kin.seed_rad + np.linspace(0.0, 1.0, 40)[:, None] * (q_end - kin.seed_rad)
    path = kin.fk(q_path)
    assert not kin.solve(path).converged.all()
    q = kin.ik(path)
    np.testing.assert_allclose(kin.fk(q), path, atol=1e-11)
    np.testing.assert_allclose(q, q_path, atol=1e-9)


def test_unreachable_target_names_leg_target_and_miss(sagittal_kins):
    kin = sagittal_kins[2]
    target = np.array([0.0, 0.04, -0.5])  # 0.26 m of leg below the hip flexion joint
    with pytest.raises(
        UnreachableTarget,
        match=r"leg 3 \(middle_left\) target \(0\.0000, 0\.0400, -0\.5000\) m \(leg frame\) is "
        r"0\.\d{4} m beyond its reach",
    ) as info:
        kin.ik(target)
    assert info.value.leg == 3
    # the miss is the distance to the nearest foot position within the limits: no grid point
    # of the joint space gets closer
    grid = np.stack(
        np.meshgrid(*[np.linspace(lo, hi, 41) for lo, hi in zip(kin.lower_rad, kin.upper_rad,
                                                                   strict=True)]),
        axis=-1,
    ).reshape(-1, 3)
    nearest_on_grid = np.min(np.linalg.norm(kin.fk(grid) - target, axis=-1))
    assert nearest_on_grid - 2e-3 < info.value.miss_m <= nearest_on_grid + 1e-9


def test_unreachable_sample_of_a_trajectory_names_its_time(sagittal_kins):
    kin = sagittal_kins[0]
    nominal = kin.fk(kin.seed_rad)
    path = nominal + np.linspace(0.0, 0.4, 9)[:, None] * [0.0, 0.0, -1.0]
    with pytest.raises(UnreachableTarget, match=r"at t = 0\.\d{4} s") as info:
        kin.ik(path, time_s=np.linspace(0.0, 0.8, 9))
    assert info.value.time_s is not None and info.value.time_s > 0.0


def test_target_needing_a_joint_beyond_its_limit_is_a_joint_limit_error(sagittal_kins):
    kin = sagittal_kins[0]
    # far out sideways: needs more abduction than the 45 deg limit
    q_out = np.array([np.radians(70.0), 0.4, -0.8])
    with pytest.raises(
        JointLimitError, match=r"leg 1 \(front_left\): joint 'front_left_haa' would be at 70\.00"
    ):
        kin.ik(kin.fk(q_out))
    np.testing.assert_allclose(
        kin.fk(kin.ik(kin.fk(q_out), check_limits=False)), kin.fk(q_out), atol=1e-11
    )


def test_no_convergence_is_a_convergence_error_with_a_report(sagittal):
    leg = sagittal.legs[0]
    kin = numeric_leg(sagittal, leg, max_iterations=2)
    target = kin.fk(kin.seed_rad + np.array([0.3, 0.6, -0.8]))
    with pytest.raises(ConvergenceError, match=r"did not converge: 2 iterations") as info:
        kin.ik(target)
    assert isinstance(info.value, IKConvergenceError)
    assert info.value.report.iterations[0] == 2 and info.value.leg == 1


def test_solve_reports_without_raising(sagittal_kins):
    kin = sagittal_kins[0]
    sol = kin.solve(np.array([[0.0, 0.04, -0.2], [0.0, 0.04, -0.6]]))
    assert sol.converged.tolist() == [True, False]
    assert sol.stationary.tolist() == [False, True]
    assert sol.residual_m[1] > 0.3


def test_bad_inputs(sagittal_kins):
    kin = sagittal_kins[0]
    with pytest.raises(InputError, match=r"shape \(\.\.\., 3\), got \(2,\)"):
        kin.ik([0.1, 0.2])
    with pytest.raises(InputError, match=r"NaN or inf"):
        kin.ik([np.nan, 0.2, -0.1])
    with pytest.raises(InputError, match=r"unknown IK branch 'elbow'"):
        kin.ik([0.0, 0.04, -0.2], "elbow")
    with pytest.raises(ModelError, match=r"middle_velocity='cartesian'"):
        _ = kin.alpha_rad


@pytest.mark.parametrize(
    ("joints", "n"), [(TELESCOPIC, 3), (FOUR_DOF, 4), (TWO_DOF, 2)], ids=["prismatic", "4", "2"]
)
def test_other_chains_against_pinocchio(tmp_path, rng, joints, n):
    robot = hexdyn.load_robot(write(tmp_path, quadruped(joints)))
    for kin, leg in zip(leg_kinematics(robot), robot.legs, strict=True):
        assert isinstance(kin, NumericLeg) and kin.n_joints == n
        q_leg = near_seed(kin, rng, 1, spread=0.2)[0]
        qd_leg = rng.normal(size=n)
        q = full_configuration(robot, leg, q_leg)
        np.testing.assert_allclose(
            kin.jacobian_body(q_leg), pinocchio_foot_jacobian_body(robot, q, leg), atol=1e-12
        )
        model, data = robot.model, robot.model.createData()
        v = np.zeros(model.nv)
        v[list(leg.idx_v)] = qd_leg
        pin.forwardKinematics(model, data, q, v, 0 * v)
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(
            model, data, leg.foot_frame_id, pin.LOCAL_WORLD_ALIGNED
        ).linear
        np.testing.assert_allclose(
            kin.hip_rotation_body @ kin.jdot_qdot(q_leg, qd_leg), acc, atol=1e-10
        )
        # IK of reachable targets: exact for 3 and 4 joints (4: redundant, nearest the seed),
        # and for 2 joints on the leg's plane
        targets = kin.fk(near_seed(kin, rng, 50, spread=0.3))
        np.testing.assert_allclose(kin.fk(kin.ik(targets)), targets, atol=1e-11)


def test_two_dof_leg_misses_a_target_off_its_plane(tmp_path):
    robot = hexdyn.load_robot(write(tmp_path, quadruped(TWO_DOF)))
    kin = leg_kinematics(robot)[0]
    target = kin.fk(kin.seed_rad) + np.array([0.0, 0.02, 0.03])  # 2 cm off the leg's sagittal plane
    with pytest.raises(UnreachableTarget, match=r"is 0\.0200 m outside its workspace") as info:
        kin.ik(target)
    assert info.value.miss_m == pytest.approx(0.02, abs=1e-9)


def test_continuous_joints_are_unlimited_single_angles(tmp_path, rng):
    robot = hexdyn.load_robot(write(tmp_path, quadruped(continuous=True)))
    assert robot.model.nq == 7 + 12 and robot.model.nv == 6 + 12
    for kin in leg_kinematics(robot):
        assert np.all(np.isinf(kin.lower_rad)) and np.all(np.isinf(kin.upper_rad))
        targets = kin.fk(kin.seed_rad + rng.uniform(-0.3, 0.3, size=(20, 3)))
        np.testing.assert_allclose(kin.fk(kin.ik(targets)), targets, atol=1e-11)
