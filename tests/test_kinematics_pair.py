"""Closed-form IK of 3R legs whose last two joint axes are parallel (hexdyn.kinematics.pair).

Checked against the leg's own forward kinematics (IK then FK), against the damped least squares
of the same chain (NumericLeg), and the closed form alone (no Newton polish) against FK.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import hexdyn
from hexdyn.errors import UnreachableTarget
from hexdyn.kinematics import DHLeg, leg_kinematics
from hexdyn.kinematics.numeric import NumericLeg, numeric_leg
from hexdyn.kinematics.pair import ParallelPairLeg, closed_form_ik, pair_geometry
from hexdyn.model.examples import example_robot_urdf
from hexdyn.model.params import design_paths
from hexdyn.stance import deepest_reach, stance_feet_body
from hobby_hexapod import write_hobby_hexapod
from references import full_configuration
from robot_factory import FOUR_DOF, TELESCOPIC, quadruped, write

# a coxa about z, femur about y, tibia about -y (antiparallel), offsets along every axis
SKEWED = (
    ("revolute", "0 0 1", (0.05, 0.011, -0.013), -1.2, 1.2),
    ("revolute", "0 1 0", (0.11, 0.004, 0.021), -1.5, 1.5),
    ("revolute", "0 -1 0", (0.13, -0.006, -0.008), -2.5, 2.5),
)
# an abduction axis tilted out of x (a splayed hip), sagittal femur and knee
TILTED = (
    ("revolute", "1 0 0.3", (0.01, None, -0.02), -0.6, 0.6),
    ("revolute", "0 1 0", (0.0, 0.0, -0.15), -1.5, 2.5),
    ("revolute", "0 1 0", (0.0, 0.0, -0.15), -2.6, -0.1),
)


@pytest.fixture(scope="module")
def hobby(tmp_path_factory):
    return hexdyn.load_robot(write_hobby_hexapod(tmp_path_factory.mktemp("hobby")))


@pytest.fixture(scope="module")
def sagittal():
    return hexdyn.load_robot(design_paths("hexapod_sagittal")[1])


def _robot(tmp_path, joints, name):
    return hexdyn.load_robot(write(tmp_path, quadruped(joints, name=name), f"{name}.urdf"))


def _random_q(kin, rng, n=200):
    """Joint angles within the limits, around the nominal stance (its branch)."""
    lo = np.maximum(kin.lower_rad, kin.nominal_rad - 0.6)
    hi = np.minimum(kin.upper_rad, kin.nominal_rad + 0.6)
    q = lo + (hi - lo) * rng.random((4 * n, 3))
    straight = kin.knee_straight_rad
    side = np.sin(q[:, 2] - straight) * np.sign(np.sin(kin.nominal_rad[2] - straight))
    return q[side > 0.05][:n]  # the knee bent to the nominal side


def test_the_family_is_recognised(hobby, sagittal, robot, tmp_path):
    assert all(isinstance(k, ParallelPairLeg) and k.closed_form for k in leg_kinematics(hobby))
    assert all(isinstance(k, ParallelPairLeg) for k in leg_kinematics(sagittal))
    assert all(isinstance(k, DHLeg) for k in leg_kinematics(robot))  # the paper's stays DH
    for joints in (TELESCOPIC, FOUR_DOF):  # a prismatic knee, a 4-DoF leg: numeric
        kins = leg_kinematics(_robot(tmp_path, joints, f"q{len(joints)}{joints[2][0][0]}"))
        assert not any(isinstance(k, ParallelPairLeg) for k in kins)
        assert all(isinstance(k, NumericLeg) for k in kins)


@pytest.mark.parametrize("case", ["hobby", "sagittal", "skewed", "tilted"])
def test_ik_then_fk_and_the_numeric_ik_agree(case, hobby, sagittal, tmp_path, rng):
    robot = {"hobby": hobby, "sagittal": sagittal}.get(case) or _robot(
        tmp_path, SKEWED if case == "skewed" else TILTED, case
    )
    for kin in leg_kinematics(robot):
        assert isinstance(kin, ParallelPairLeg)
        q = _random_q(kin, rng)
        targets = kin.fk(q)
        solved = kin.ik(targets)
        np.testing.assert_allclose(kin.fk(solved), targets, atol=1e-12)
        # the same angles as the damped least squares of the same chain from the same seed
        numeric = numeric_leg(robot, kin.leg, seed_rad=kin.nominal_rad)
        assert type(numeric) is NumericLeg
        np.testing.assert_allclose(solved, numeric.ik(targets), atol=1e-9)
        # and, away from the seed's branch, the angles the targets came from
        np.testing.assert_allclose(solved, q, atol=1e-8)


def _pinocchio_foot_body(robot, leg, q_leg):
    """The foot in the root link's frame, from Pinocchio's FK (the base at the identity)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, full_configuration(robot, leg, q_leg))
    return data.oMf[leg.foot_frame_id].translation.copy()


@pytest.mark.parametrize("case", ["hobby", "hobby-bent", "sagittal", "skewed", "tilted"])
def test_closed_form_ik_then_pinocchio_fk(case, hobby, sagittal, tmp_path, rng):
    """Random reachable body-frame points (Pinocchio's feet at random angles within the
    limits, knee on the nominal side) solved by the closed form alone (no numeric fallback),
    within the limits, put Pinocchio's foot back on the point."""
    if case == "hobby-bent":
        robot = hexdyn.load_robot(write_hobby_hexapod(tmp_path, knee_pitch_rad=math.pi / 2))
    else:
        joints = SKEWED if case == "skewed" else TILTED
        robot = {"hobby": hobby, "sagittal": sagittal}.get(case) or _robot(tmp_path, joints, case)
    for kin in leg_kinematics(robot):
        assert isinstance(kin, ParallelPairLeg) and kin.closed_form
        q = _random_q(kin, rng, 60)
        assert len(q) >= 30
        targets = np.array([_pinocchio_foot_body(robot, kin.leg, qk) for qk in q])
        sol = kin.solve(kin.body_to_leg(targets))
        assert sol.converged.all()
        assert not sol.iterations.any()  # every target solved in closed form
        assert np.all(sol.q >= kin.lower_rad - 1e-12) and np.all(sol.q <= kin.upper_rad + 1e-12)
        placed = np.array([_pinocchio_foot_body(robot, kin.leg, qk) for qk in sol.q])
        np.testing.assert_allclose(placed, targets, atol=1e-12)


@pytest.mark.parametrize("case", ["hobby", "skewed"])
def test_the_closed_form_alone_is_exact(case, hobby, tmp_path, rng):
    robot = hobby if case == "hobby" else _robot(tmp_path, SKEWED, case)
    kin = leg_kinematics(robot)[0]
    geometry = pair_geometry(kin.chain)
    q = _random_q(kin, rng)
    angles, feasible = closed_form_ik(geometry, kin.fk(q), np.tile(kin.nominal_rad, (len(q), 1)))
    assert feasible.all()
    np.testing.assert_allclose(kin.chain.frames(angles)[2], kin.fk(q), atol=1e-13)


def test_a_target_beyond_reach_fails_as_the_numeric_leg_does(hobby):
    kin = leg_kinematics(hobby)[2]
    far = np.array([0.4, 0.0, -0.1])
    assert not kin.reachable(far[None, :])[0]
    with pytest.raises(UnreachableTarget, match=r"leg 3 \(lm\) target .* beyond its reach"):
        kin.ik(far)


def test_the_deepest_reach_equals_the_least_squares_one(sagittal):
    """The closed-form nearest point to a far target is the damped least squares' one."""
    kins = leg_kinematics(sagittal)
    stance = stance_feet_body(sagittal)
    closed = deepest_reach(sagittal, kins)
    for i, kin in enumerate(kins):
        far = stance[i].copy()
        far[2] = kin.hip_position_body[2] - 3.0 * kin.reach_m
        sol = NumericLeg.solve(kin, kin.body_to_leg(far))
        assert sol.stationary[0]
        depth = kin.hip_position_body[2] - kin.fk_body(sol.q[0])[2]
        assert closed[i] == pytest.approx(depth, abs=1e-8)


@pytest.mark.parametrize("name", ["solo12", "anymal", "hyq"])
def test_quadruped_legs_get_the_closed_form(name, rng):
    robot = hexdyn.load_robot(example_robot_urdf(name))
    for kin in leg_kinematics(robot):
        assert isinstance(kin, ParallelPairLeg) and kin.closed_form
        q = _random_q(kin, rng, 50)
        np.testing.assert_allclose(kin.fk(kin.ik(kin.fk(q))), kin.fk(q), atol=1e-12)


def test_reachable_keeps_the_targets_shape_and_agrees_with_fk(sagittal, rng):
    pair = leg_kinematics(sagittal)[0]
    numeric = numeric_leg(sagittal, sagittal.legs[0])
    assert isinstance(pair, ParallelPairLeg) and isinstance(numeric, NumericLeg)
    # reachable points (the feet of angles within the limits, on the stance's branch) and
    # the same directions three reaches away
    near = pair.fk(_random_q(pair, rng, 10)[:10])
    far = near * (3.0 * pair.reach_m / np.linalg.norm(near, axis=1))[:, None]
    targets = np.concatenate([near, far])
    expected = np.repeat([True, False], 10)
    for kin in (pair, numeric):
        flat = kin.reachable(targets)
        np.testing.assert_array_equal(flat, expected)
        np.testing.assert_array_equal(kin.reachable(targets.reshape(4, 5, 3)), flat.reshape(4, 5))
