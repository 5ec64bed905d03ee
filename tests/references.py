"""Independent reference computations the tests compare hexdyn against."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def full_configuration(robot, leg, q_leg, base=None):
    """Pinocchio's neutral q with one leg's joints set (and the base pose, xyz + quaternion)."""
    q = pin.neutral(robot.model)
    if base is not None:
        q[:7] = base
    q[list(leg.idx_q)] = q_leg
    return q


def pinocchio_feet(robot, q):
    """Foot positions from Pinocchio's own FK, world frame, (N, n_legs, 3)."""
    model, data = robot.model, robot.model.createData()
    out = np.zeros((len(q), robot.n_legs, 3))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        for i, leg in enumerate(robot.legs):
            out[k, i] = data.oMf[leg.foot_frame_id].translation
    return out


def central_difference_jacobian(f, x, eps=1e-6):
    """d f / d x by central differences; f maps (n,) to (m,), result (m, n)."""
    x = np.asarray(x, dtype=float)
    return np.stack([(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(x.size)], -1)
