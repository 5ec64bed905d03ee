"""Reflected rotor inertia as Pinocchio's armature.

A motor turning N times faster than its joint adds ``J_rotor N²`` to the joint's diagonal
entry of the mass matrix. Pinocchio models this as ``model.armature``; RNEA then returns
``M(q) q̈ + h`` with that diagonal included, so the joint torques carry ``armature * q̈``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from hexdyn.errors import InputError
from hexdyn.model.robot import Robot
from hexdyn.model.scratch import pinocchio_data
from hexdyn.result import GaitAnalysis


def robot_with_armature(robot: Robot, armature_kgm2: Mapping[str, float]) -> Robot:
    """A copy of ``robot`` whose model has the given armature on the named joints.

    Args:
        robot: the robot; its own model is left unchanged.
        armature_kgm2: ``{joint name: J_rotor N²}``, kg m², each finite and >= 0.

    Returns:
        The robot with a copied model, ``model.armature[idx_v] = armature``.
    """
    model = robot.model.copy()
    armature = np.array(model.armature, dtype=float)
    index = {name: int(i) for name, i in zip(robot.joint_names, robot.idx_v_joints, strict=True)}
    for joint, value in armature_kgm2.items():
        if joint not in index:
            raise InputError(f"no leg joint {joint!r}; joints: {', '.join(robot.joint_names)}")
        if not (np.isfinite(value) and value >= 0.0):
            raise InputError(f"armature of {joint!r} must be finite and >= 0, got {value!r}")
        armature[index[joint]] = value
    model.armature = armature
    return dataclasses.replace(robot, model=model)


def armature_torques(result: GaitAnalysis, armature_kgm2: Mapping[str, float]) -> np.ndarray:
    """The joint torques the armature adds over the motion, from Pinocchio's RNEA.

    RNEA of the model with the armature minus RNEA of the model without, at every sample's
    ``q, v, a``; the foot forces do not change (the armature enters only the joints' own
    diagonal entries, not the floating base's rows that the forces balance).

    Returns:
        (N, n_joints) N·m, in ``result.joint_names`` order; zero where no armature is given.
    """
    robot = result.robot
    extra = np.zeros_like(result.tau)
    if not any(value > 0.0 for value in armature_kgm2.values()):
        return extra
    plain = robot.model
    loaded = robot_with_armature(robot, armature_kgm2).model
    data_plain, data_loaded = pinocchio_data(plain), pinocchio_data(loaded)
    idx = robot.idx_v_joints
    for k in range(result.n_samples):
        q, v, a = result.q[k], result.v[k], result.a[k]
        with_armature = pin.rnea(loaded, data_loaded, q, v, a)[idx]
        without = pin.rnea(plain, data_plain, q, v, a)[idx]
        extra[k] = with_armature - without
    return extra
