"""Foot positions and foot Jacobians of closed-form legs, over a batch of states at once.

For a leg of the paper's 3R DH pattern (:class:`~hexdyn.kinematics.DHLeg`) the foot in the
body frame and its 3x3 Jacobian come from the leg's closed forms
(:meth:`hexdyn.kinematics.LegSet.fk_body`, :meth:`~hexdyn.kinematics.LegSet.jacobian_body`),
evaluated for every sample and leg in one call. With ``R`` the base rotation (world from
body), ``p`` the foot in the body frame and ``J_leg`` the leg's body-frame Jacobian, the foot
in the world is ``base + R p`` and its velocity, world axes, is

    R (v_lin + omega x p + J_leg qd_leg),

v_lin and omega the base velocity in the base frame (Pinocchio's free-flyer convention): the
foot Jacobian's base-translation columns are ``R``, its base-rotation columns ``-R [p]x``
(m/rad) and its leg columns ``R J_leg`` (m/rad), every other column zero. With a fixed base the
body frame is the world frame (R = I, no base columns). This is the linear part of Pinocchio's
``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)``, equal to it to rounding (tests/test_dynamics.py).

A leg takes this path when it is a :class:`~hexdyn.kinematics.DHLeg` whose hip joint hangs
from the root (the free-flyer joint, or the world with a fixed base) at the leg's hip
placement, and the trunk frame is the root joint's frame; every other leg (numeric legs, legs
behind intermediate joints) keeps Pinocchio's ``getFrameJacobian`` in the per-sample loop of
:func:`hexdyn.dynamics.dynamics_pass`, and so does every leg in a batch of fewer than
:data:`CLOSED_FORM_MIN_SAMPLES` samples (one state's query), where the closed forms' fixed
cost of NumPy calls is more than Pinocchio's calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hexdyn.kinematics import DHLeg, LegSet, leg_kinematics
from hexdyn.model.robot import Robot
from hexdyn.rotations import quaternion_matrices

_PLACEMENT_TOL = 1e-12

CLOSED_FORM_MIN_SAMPLES = 12
"""Fewest samples whose closed-form feet are computed at once: below, Pinocchio places them.

The closed forms cost a fixed ~50 NumPy operations per batch, whatever its size, against
about 8 us per sample and leg-set for Pinocchio's ``computeJointJacobians`` and the feet's
``getFrameJacobian``; the two are even at about 12 samples (benchmarks/README.md).
"""


@dataclass(frozen=True, eq=False)
class FootPlan:
    """Which feet of a robot come from the closed forms and where their values go.

    Attributes:
        numeric: (leg index, foot frame id) of every foot left to Pinocchio, in leg order.
        every_foot: (leg index, foot frame id) of every foot, for batches too small for the
            closed forms (:data:`CLOSED_FORM_MIN_SAMPLES`).
        closed_legs: (L,) leg indices (into ``robot.legs``) of the closed-form feet.
        closed: the closed-form legs as one :class:`~hexdyn.kinematics.LegSet`, or None.
        joint_q: (L, 3) configuration indices of each closed-form leg's joints.
        floating: whether the base is a free flyer (q[:7] its pose, v[:6] its velocity).
        scatter: flat indices, into one sample's (n_legs, 3, nv) foot Jacobians, of the
            columns the closed forms fill: (L, 3, 9) (base translation, base rotation, leg
            joints) with a floating base, (L, 3, 3) (leg joints) with a fixed one.
        scatter_rows_first: ``scatter`` in (row, leg, column) order, flat.
    """

    numeric: tuple[tuple[int, int], ...]
    every_foot: tuple[tuple[int, int], ...]
    closed_legs: np.ndarray
    closed: LegSet | None
    joint_q: np.ndarray
    floating: bool
    scatter: np.ndarray
    scatter_rows_first: np.ndarray


def _is_identity(placement: pin.SE3) -> bool:
    return bool(
        np.allclose(placement.rotation, np.eye(3), rtol=0, atol=_PLACEMENT_TOL)
        and np.allclose(placement.translation, 0.0, rtol=0, atol=_PLACEMENT_TOL)
    )


def _root_joint(robot: Robot) -> int | None:
    """The joint the trunk frame is the frame of (1: the free flyer, 0: the world), or None."""
    model = robot.model
    if not model.existFrame(robot.trunk_frame):
        return None
    trunk = model.frames[model.getFrameId(robot.trunk_frame)]
    root = 1 if robot.floating_base else 0
    if robot.floating_base and (
        model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer"
    ):
        return None
    if trunk.parentJoint != root or not _is_identity(trunk.placement):
        return None
    return root


def _hangs_from_root(robot: Robot, kin: DHLeg, root: int) -> bool:
    """Whether the leg's hip joint is a child of the root joint at the leg's hip placement."""
    model = robot.model
    hip = kin.leg.joint_ids[0]
    placement = model.jointPlacements[hip]
    return bool(
        model.parents[hip] == root
        and np.allclose(placement.translation, kin.hip_position_body, rtol=0, atol=1e-12)
        and np.allclose(placement.rotation, kin.hip_rotation_body, rtol=0, atol=1e-12)
    )


def foot_plan(robot: Robot) -> FootPlan:
    """The robot's :class:`FootPlan`, read once and kept with the robot."""
    return robot.derived("foot_plan", lambda: _read_foot_plan(robot))


def _read_foot_plan(robot: Robot) -> FootPlan:
    model = robot.model
    root = _root_joint(robot)
    closed: list[int] = []
    numeric: list[tuple[int, int]] = []
    kins = leg_kinematics(robot)
    for i, (leg, kin) in enumerate(zip(robot.legs, kins, strict=True)):
        if root is not None and isinstance(kin, DHLeg) and _hangs_from_root(robot, kin, root):
            closed.append(i)
        else:
            numeric.append((i, leg.foot_frame_id))
    legs = [robot.legs[i] for i in closed]
    base = [0, 1, 2, 3, 4, 5] if robot.floating_base else []
    columns = np.array([base + list(leg.idx_v) for leg in legs], dtype=np.intp)
    columns = columns.reshape(len(legs), len(base) + 3)
    rows = np.arange(3)
    nv = model.nv
    scatter = (np.array(closed, dtype=np.intp)[:, None, None] * 3 + rows[None, :, None]) * nv
    scatter = scatter + columns[:, None, :]
    return FootPlan(
        numeric=tuple(numeric),
        every_foot=tuple((i, leg.foot_frame_id) for i, leg in enumerate(robot.legs)),
        closed_legs=np.array(closed, dtype=np.intp),
        closed=LegSet(tuple(kins[i] for i in closed)) if closed else None,
        joint_q=np.array([leg.idx_q for leg in legs], dtype=np.intp).reshape(len(legs), 3),
        floating=robot.floating_base,
        scatter=scatter,
        scatter_rows_first=scatter.transpose(1, 0, 2).reshape(-1),
    )


def feet_from_pinocchio(plan: FootPlan, n_samples: int) -> tuple[tuple[int, int], ...]:
    """(leg index, foot frame id) of the feet Pinocchio places in a batch of ``n_samples``.

    The numeric legs' feet; every foot when the batch is smaller than
    :data:`CLOSED_FORM_MIN_SAMPLES` (a single state among them) or no leg has closed forms.
    """
    if plan.closed is None or n_samples < CLOSED_FORM_MIN_SAMPLES:
        return plan.every_foot
    return plan.numeric


def closed_form_feet(
    plan: FootPlan, q: np.ndarray, jacobians: np.ndarray, positions: np.ndarray
) -> None:
    """Fill the closed-form feet's Jacobians and positions of a batch, in place.

    Args:
        plan: the robot's :func:`foot_plan`; nothing is done without closed-form legs or for
            fewer than :data:`CLOSED_FORM_MIN_SAMPLES` samples (:func:`feet_from_pinocchio`).
        q: configurations, (N, nq), checked.
        jacobians: (N, n_legs, 3, nv) foot Jacobians, world axes, the closed-form legs' rows
            zero on entry: their columns in ``plan.scatter`` are written.
        positions: (N, n_legs, 3) foot positions, m, world frame; the closed-form legs' rows
            are overwritten.
    """
    legs = plan.closed
    if legs is None or len(q) < CLOSED_FORM_MIN_SAMPLES:
        return
    n = len(q)
    n_closed = len(plan.closed_legs)
    leg = np.tile(np.arange(n_closed), n)
    angles = q[:, plan.joint_q].reshape(n * n_closed, 3)
    poses = legs.at(angles, leg)  # the trig of every angle once, for both
    p_body = poses.fk_body().reshape(n, n_closed, 3)
    jac_body = poses.jacobian_body().reshape(n, n_closed, 3, 3)
    flat = jacobians.reshape(n, -1)
    if not plan.floating:  # the body frame is the world frame
        positions[:, plan.closed_legs] = p_body
        flat[:, plan.scatter.reshape(-1)] = jac_body.reshape(n, -1)
        return
    rotation = quaternion_matrices(q[:, 3:7])  # (N, 3, 3), world from body
    # the body-frame columns (v_lin, omega, joints) of every foot, its rows first, so that one
    # (3, 3) @ (3, n_closed * 9) product a sample turns them to world axes: (N, 3, n_closed, 9)
    body = np.zeros((n, 3, n_closed, 9))
    for row in range(3):
        body[:, row, :, row] = 1.0
    # omega x p = -[p]x omega, and -[p]x = [p]x^T: its row k is p x e_k
    px, py, pz = p_body[..., 0], p_body[..., 1], p_body[..., 2]
    body[:, 0, :, 4], body[:, 0, :, 5] = pz, -py
    body[:, 1, :, 3], body[:, 1, :, 5] = -pz, px
    body[:, 2, :, 3], body[:, 2, :, 4] = py, -px
    body[..., 6:] = jac_body.transpose(0, 2, 1, 3)
    world = rotation @ body.reshape(n, 3, n_closed * 9)
    positions[:, plan.closed_legs] = q[:, None, :3] + p_body @ rotation.transpose(0, 2, 1)
    flat[:, plan.scatter_rows_first] = world.reshape(n, -1)

__all__: list[str] = []
