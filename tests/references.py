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


#: The array fields of :class:`hexdyn.dynamics.DynamicsTerms`, compared field by field.
DYNAMICS_FIELDS = (
    "inertial",
    "nonlinear_h",
    "gravity",
    "rnea",
    "foot_jacobians",
    "foot_positions_world",
    "com_world",
)


def random_states(robot, n, rng, *, base="random"):
    """n random states: joints within their limits, v and a standard normal.

    ``base`` (a floating base only): ``"random"`` within 0.3 m of the origin in any
    orientation, ``"identity"`` at the origin unrotated, ``"yaw"`` rotated about z only.
    """
    model = robot.model
    q = np.empty((n, model.nq))
    joints = robot.idx_q_joints
    q[:, joints] = rng.uniform(
        model.lowerPositionLimit[joints], model.upperPositionLimit[joints], (n, joints.size)
    )
    if robot.floating_base:
        q[:, :3] = rng.uniform(-0.3, 0.3, (n, 3))
        if base == "yaw":
            yaw = rng.uniform(-np.pi, np.pi, n)
            q[:, 3:7] = np.stack([0 * yaw, 0 * yaw, np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
        else:
            quat = rng.normal(size=(n, 4))
            q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        if base == "identity":
            q[:, :7] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    v = rng.normal(size=(n, model.nv))
    a = rng.normal(size=(n, model.nv))
    return q, v, a


def assert_terms_equal_pinocchio(robot, terms, q, v, a, atol=1e-9):
    """Every field of ``terms`` against Pinocchio's algorithms, state by state."""
    model = robot.model
    data = model.createData()
    for k in range(len(q)):
        rnea = pin.rnea(model, data, q[k], v[k], a[k])
        mass_matrix = pin.crba(model, data, q[k])
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, q[k])
        nle = pin.nonLinearEffects(model, data, q[k], v[k])
        com = pin.centerOfMass(model, data, q[k], False)
        pin.computeJointJacobians(model, data, q[k])
        pin.updateFramePlacements(model, data)
        for name, got, expected in (
            ("rnea", terms.rnea[k], rnea),
            ("inertial", terms.inertial[k], mass_matrix @ a[k]),
            ("nonlinear_h", terms.nonlinear_h[k], nle - gravity),
            ("gravity", terms.gravity[k], gravity),
            ("com_world", terms.com_world[k], com),
        ):
            np.testing.assert_allclose(got, expected, rtol=0, atol=atol, err_msg=f"{name} {k}")
        for i, leg in enumerate(robot.legs):
            frame = leg.foot_frame_id
            jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(terms.foot_jacobians[k, i], jac, rtol=0, atol=atol)
            np.testing.assert_allclose(
                terms.foot_positions_world[k, i], data.oMf[frame].translation, rtol=0, atol=atol
            )


def body_wrench_error(robot, result):
    """Supplied minus required body wrench about the body centre (eq. 11), and the required.

    The required wrench of a point mass at the body centre: the force ``m (a - g)``, no moment
    about that centre. The supplied one sums the foot forces and their moments.

    Returns:
        ``(error, required)``, (N, 6) each: N then N·m.
    """
    body = result.q[:, :3]
    required = np.zeros((len(body), 6))
    required[:, :3] = robot.total_mass_kg * (result.a[:, :3] - np.asarray(robot.gravity_world))
    forces = result.foot_forces
    moments = np.cross(result.foot_positions - body[:, None, :], forces).sum(axis=1)
    return np.hstack([forces.sum(axis=1), moments]) - required, required
