"""The compiled dynamics kernel against Pinocchio on trees the hexapod does not exercise.

A quadruped whose legs have 1 to 4 revolute joints about x, y and z, joint placements and
inertias with rotations, foot frames offset from their joints; with a floating and a fixed
base, and gravity off the vertical. Every term is compared with Pinocchio's own algorithms
(rnea, crba, computeGeneralizedGravity, centerOfMass, getFrameJacobian).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from hexdyn import dynamics
from hexdyn.dynamics import LOOP_MAX_SAMPLES, compute_dynamics_terms
from hexdyn.model import load_robot
from references import assert_terms_equal_pinocchio
from robot_factory import TELESCOPIC, quadruped, write

ATOL = 1e-9
N_STATES = LOOP_MAX_SAMPLES + 24

#: per leg: hip origin (xyz, rpy) in the trunk, then per joint its axis and the origin
#: (xyz, rpy) of the next joint, or of the foot, in its frame
LEGS = {
    "FL": (
        ((0.2, 0.1, 0.0), (0.0, 0.0, 0.4)),
        [("1 0 0", (0.0, 0.05, -0.02), (0.1, 0.0, 0.0)), ("0 1 0", (0.03, 0.0, -0.15), (0, 0, 0))],
    ),
    "FR": (
        ((0.2, -0.1, 0.0), (0.0, 0.0, -0.4)),
        [
            ("0 0 1", (0.05, -0.02, 0.0), (0.0, 0.3, 0.0)),
            ("0 1 0", (0.0, 0.0, -0.12), (0.0, 0.0, 0.2)),
            ("1 0 0", (0.02, 0.01, -0.12), (0.2, -0.1, 0.0)),
        ],
    ),
    "HL": (
        ((-0.2, 0.1, 0.0), (0.2, 0.0, 0.0)),
        [
            ("0 0 1", (0.0, 0.04, 0.0), (0.0, 0.0, 0.0)),
            ("1 0 0", (0.0, 0.0, -0.1), (0.0, -0.2, 0.1)),
            ("0 1 0", (0.0, 0.0, -0.1), (0.0, 0.0, 0.0)),
            ("0 1 0", (0.04, 0.0, -0.04), (0.3, 0.0, 0.0)),
        ],
    ),
    "HR": (((-0.2, -0.1, 0.0), (0.0, 0.0, 3.0)), [("0 1 0", (0.0, -0.03, -0.2), (0, 0, 0))]),
}


def _inertial(mass: float, com: tuple, moments: tuple, products: tuple) -> str:
    (ixx, iyy, izz), (ixy, ixz, iyz) = moments, products
    return (
        f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0.1 0.2 0.3"/>'
        f'<mass value="{mass}"/><inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" '
        f'ixz="{ixz}" iyz="{iyz}"/></inertial>'
    )


def _origin(xyz: tuple, rpy: tuple) -> str:
    return f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'


def mixed_urdf() -> str:
    """URDF text of the quadruped of :data:`LEGS`: legs of different depths and axes."""
    trunk = _inertial(3.0, (0.01, -0.02, 0.03), (0.05, 0.07, 0.09), (0.001, -0.002, 0.003))
    parts = ['<robot name="mixed">', f'<link name="base">{trunk}</link>']
    for leg, ((xyz, rpy), joints) in LEGS.items():
        parent = "base"
        for i, (axis, next_xyz, next_rpy) in enumerate(joints):
            link = f"{leg}_link{i}"
            parts.append(
                f'<joint name="{leg}_j{i}" type="revolute"><parent link="{parent}"/>'
                f'<child link="{link}"/>{_origin(xyz, rpy)}<axis xyz="{axis}"/>'
                '<limit lower="-1.5" upper="1.5" effort="10" velocity="10"/></joint>'
            )
            body = _inertial(
                0.2 + 0.05 * i, (0.01, 0.02, -0.05), (2e-4, 3e-4, 4e-4), (1e-5, 0, -2e-5)
            )
            parts.append(f'<link name="{link}">{body}</link>')
            parent, xyz, rpy = link, next_xyz, next_rpy
        parts.append(
            f'<joint name="{leg}_foot_fixed" type="fixed"><parent link="{parent}"/>'
            f'<child link="{leg}_foot"/>{_origin(xyz, rpy)}</joint><link name="{leg}_foot"/>'
        )
    parts.append("</robot>")
    return "\n".join(parts)


@pytest.fixture(scope="module")
def urdf_path(tmp_path_factory) -> Path:
    return write(tmp_path_factory.mktemp("kernel"), mixed_urdf(), "mixed.urdf")


def random_states(robot, n: int, rng: np.random.Generator):
    """n random states: base near the origin, any orientation, joints within their limits."""
    model = robot.model
    q = rng.uniform(-1.2, 1.2, (n, model.nq))
    if robot.floating_base:
        q[:, :3] = rng.uniform(-0.5, 0.5, (n, 3))
        quat = rng.normal(size=(n, 4))
        q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    return q, rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv))


@pytest.mark.parametrize("floating_base", [True, False])
def test_mixed_tree_equals_pinocchio(urdf_path, floating_base):
    """Legs of 1-4 joints about x, y and z, rotated placements and inertias, offset feet."""
    robot = load_robot(urdf_path, floating_base=floating_base)
    codes = dynamics._kinematic_tree(robot.model)
    assert codes is not None and {0, 1, 2} <= set(codes)
    assert dynamics._rnea_tree(robot.model) is not None
    assert sorted(len(leg.joint_ids) for leg in robot.legs) == [1, 2, 3, 4]
    q, v, a = random_states(robot, N_STATES, np.random.default_rng(3))
    terms = compute_dynamics_terms(robot, q, v, a, n_threads=None)
    assert terms.foot_jacobian_blocks is not None
    assert_terms_equal_pinocchio(robot, terms, q, v, a)


def test_blocks_pad_short_chains_with_zero_columns(urdf_path):
    """The blocks' layout: (N, n_legs, 3, 4) chain columns, -1 and zeros past a short chain."""
    robot = load_robot(urdf_path)
    q, v, a = random_states(robot, N_STATES, np.random.default_rng(4))
    blocks = compute_dynamics_terms(robot, q, v, a, n_threads=None).foot_jacobian_blocks
    assert blocks is not None
    assert blocks.joints.shape == (N_STATES, robot.n_legs, 3, 4)
    assert blocks.base.shape == (N_STATES, robot.n_legs, 3, 6)
    for i, leg in enumerate(robot.legs):
        depth = len(leg.joint_ids)
        np.testing.assert_array_equal(blocks.joint_columns[i, :depth], leg.idx_v)
        np.testing.assert_array_equal(blocks.joint_columns[i, depth:], -1)
        np.testing.assert_array_equal(blocks.joints[:, i, :, depth:], 0.0)
        np.testing.assert_array_equal(blocks.base_columns[i], np.arange(6))


def test_gravity_off_the_vertical(urdf_path):
    """The model's gravity vector, whatever its direction, is the one used."""
    robot = load_robot(urdf_path, gravity_world=(1.5, -2.0, -9.0))
    q, v, a = random_states(robot, N_STATES, np.random.default_rng(5))
    terms = compute_dynamics_terms(robot, q, v, a, n_threads=None)
    assert_terms_equal_pinocchio(robot, terms, q, v, a)


def test_armature_takes_rnea_from_pinocchio_and_kinematics_from_the_kernel(urdf_path):
    """Rotor inertia is not in the kernel's RNEA: M qdd and H come from Pinocchio."""
    loaded = load_robot(urdf_path)
    model = loaded.model.copy()
    model.armature[6:] = 0.02
    robot = dataclasses.replace(loaded, model=model)
    assert dynamics._rnea_tree(model) is None
    assert dynamics._kinematic_tree(model) is not None
    q, v, a = random_states(robot, N_STATES, np.random.default_rng(6))
    for n_threads in (None, 1):
        terms = compute_dynamics_terms(robot, q, v, a, n_threads=n_threads)
        assert terms.foot_jacobian_blocks is not None
        assert_terms_equal_pinocchio(robot, terms, q, v, a)


def test_prismatic_joints_fall_back_to_pinocchio(tmp_path):
    """A joint the kernel does not take (prismatic): Pinocchio computes every term."""
    robot = load_robot(write(tmp_path, quadruped(TELESCOPIC)))
    assert dynamics._kinematic_tree(robot.model) is None
    q, v, a = random_states(robot, N_STATES, np.random.default_rng(7))
    q[:, robot.idx_q_joints] = np.clip(q[:, robot.idx_q_joints], 0.0, None)
    terms = compute_dynamics_terms(robot, q, v, a, n_threads=None)
    assert terms.foot_jacobian_blocks is None
    assert_terms_equal_pinocchio(robot, terms, q, v, a)


def test_kernel_tree_is_kept_per_model(urdf_path):
    """The flat description is built once per model and dropped with it."""
    robot = load_robot(urdf_path)
    tree = dynamics._rnea_tree(robot.model)
    assert dynamics._rnea_tree(robot.model) is tree
    other = load_robot(urdf_path)
    assert dynamics._rnea_tree(other.model) is not tree
