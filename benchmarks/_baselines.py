"""What hexdyn is measured against: the code a user would write with Pinocchio and qpsolvers.

Not collected by pytest (no ``bench_`` prefix). Every function takes the same states as hexdyn
(those of ``hexdyn.plan_motion(robot, "tripod", rate_hz=100)``) and returns what it computed, so
the suite can check that the baselines and hexdyn agree before it times them.

* :func:`straightforward_analysis`: a Python loop over the samples, calling Pinocchio (``crba``,
  ``nonLinearEffects``, ``computeGeneralizedGravity``, ``computeJointJacobians``,
  ``getFrameJacobian`` of the support feet), building the friction-cone QP of the support feet
  the obvious way (NumPy arrays, handed to OSQP as SciPy sparse matrices) and solving it with
  qpsolvers and OSQP (its default settings), then the joint torques and their four parts.
* :func:`bare_pinocchio_loop`: the floor of any per-sample Pinocchio code: for every sample
  ``computeJointJacobians``, the support feet's ``getFrameJacobian`` and ``rnea``, nothing else.
* :func:`raw_torque_query`: the Pinocchio calls one torque query needs, without any checks:
  ``rnea``, ``nonLinearEffects``, ``computeGeneralizedGravity``, ``computeJointJacobians``, every
  foot's ``getFrameJacobian`` and ``J^T f``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import qpsolvers
from scipy import sparse

WORLD = pin.LOCAL_WORLD_ALIGNED


def straightforward_analysis(
    robot, q, v, a, contact, *, mu: float = 0.5, solver: str = "osqp", reg: float = 1e-6
) -> dict[str, np.ndarray]:
    """Foot forces (friction-cone QP per sample) and joint torques, sample by sample.

    The force model is hexdyn's ``"qp"``: the support feet carry the body's weight and inertial
    force (the total mass at the body's centre, legs massless), ``min ||A f - w||^2 + reg
    ||f||^2`` subject to a four-facet pyramid inscribed in each cone and ``f_z >= 0``.

    Returns:
        ``{"tau", "M", "H", "G", "F"}`` (N, n_joints) N·m and ``"forces"`` (N, n_legs, 3) N.
    """
    with warnings.catch_warnings():
        # osqp warns of a coming change of a default at every call (a script shows it once)
        warnings.simplefilter("ignore", PendingDeprecationWarning)
        return _straightforward_loop(robot, q, v, a, contact, mu, solver, reg)


def _straightforward_loop(robot, q, v, a, contact, mu, solver, reg) -> dict[str, np.ndarray]:
    model = robot.model
    data = model.createData()
    joints = robot.idx_v_joints
    feet = [leg.foot_frame_id for leg in robot.legs]
    mass = robot.total_mass_kg
    gravity = np.asarray(robot.gravity_world, dtype=float)
    mu_facet = mu * np.cos(np.pi / 4)  # inscribed pyramid
    n = len(q)
    out = {key: np.zeros((n, len(joints))) for key in ("tau", "M", "H", "G", "F")}
    out["forces"] = np.zeros((n, robot.n_legs, 3))
    for k in range(n):
        mass_matrix = pin.crba(model, data, q[k])
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        nle = pin.nonLinearEffects(model, data, q[k], v[k])
        g = pin.computeGeneralizedGravity(model, data, q[k])
        pin.computeJointJacobians(model, data, q[k])
        pin.updateFramePlacements(model, data)
        support = np.flatnonzero(contact[k])
        jacobians = [pin.getFrameJacobian(model, data, feet[i], WORLD)[:3] for i in support]
        # the body wrench and the contact map about the body's centre
        body = q[k, :3]
        f_required = mass * (a[k, :3] - gravity)
        wrench = np.concatenate([f_required, np.zeros(3)])
        blocks = []
        for i in support:
            r = data.oMf[feet[i]].translation - body
            skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
            blocks.append(np.vstack([np.eye(3), skew]))
        contact_map = np.hstack(blocks)
        m = 3 * len(support)
        cost = contact_map.T @ contact_map + reg * np.eye(m)
        linear = -contact_map.T @ wrench
        rows = []
        for c in range(len(support)):
            for direction in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                row = np.zeros(m)
                row[3 * c : 3 * c + 2] = direction
                row[3 * c + 2] = -mu_facet
                rows.append(row)
        cone = np.array(rows)
        # OSQP takes sparse matrices (qpsolvers converts dense ones, and warns)
        x = qpsolvers.solve_qp(
            sparse.csc_matrix(cost),
            linear,
            sparse.csc_matrix(cone),
            np.zeros(len(rows)),
            solver=solver,
        )
        forces = x.reshape(-1, 3)
        contact_torque = sum(jac.T @ f for jac, f in zip(jacobians, forces, strict=True))
        inertial = mass_matrix @ a[k]
        out["M"][k] = inertial[joints]
        out["H"][k] = (nle - g)[joints]
        out["G"][k] = g[joints]
        out["F"][k] = -contact_torque[joints]
        out["tau"][k] = out["M"][k] + out["H"][k] + out["G"][k] + out["F"][k]
        out["forces"][k, support] = forces
    return out


def bare_pinocchio_loop(robot, q, v, a, contact) -> np.ndarray:
    """Joint Jacobians, the support feet's frame Jacobians and RNEA for every sample.

    Returns:
        The RNEA torques, (N, nv).
    """
    model = robot.model
    data = model.createData()
    feet = [leg.foot_frame_id for leg in robot.legs]
    support = [np.flatnonzero(row) for row in contact]
    out = np.empty((len(q), model.nv))
    for k in range(len(q)):
        pin.computeJointJacobians(model, data, q[k])
        for i in support[k]:
            pin.getFrameJacobian(model, data, feet[i], WORLD)
        out[k] = pin.rnea(model, data, q[k], v[k], a[k])
    return out


def raw_torque_query(model, data, feet, joints, q, v, a, forces) -> dict[str, np.ndarray]:
    """The joint torques of one state and their parts from the bare Pinocchio calls.

    Returns:
        ``{"tau", "M", "H", "G", "F"}``, each (n_joints,) N·m.
    """
    rnea = pin.rnea(model, data, q, v, a)
    nle = pin.nonLinearEffects(model, data, q, v)
    g = pin.computeGeneralizedGravity(model, data, q)
    pin.computeJointJacobians(model, data, q)
    contact_torque = np.zeros(model.nv)
    for frame, force in zip(feet, forces, strict=True):
        contact_torque += pin.getFrameJacobian(model, data, frame, WORLD)[:3].T @ force
    return {
        "tau": (rnea - contact_torque)[joints],
        "M": (rnea - nle)[joints],
        "H": (nle - g)[joints],
        "G": g[joints],
        "F": -contact_torque[joints],
    }


def raw_torque_batch(model, data, feet, joints, q, v, a, forces) -> np.ndarray:
    """:func:`raw_torque_query` for every row: the joint torques, (N, n_joints)."""
    return np.array(
        [
            raw_torque_query(model, data, feet, joints, q[k], v[k], a[k], forces[k])["tau"]
            for k in range(len(q))
        ]
    )
