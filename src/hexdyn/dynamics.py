"""Rigid-body dynamics terms per sample: M(q) qdd, H(q, qd), G(q) and the foot Jacobians.

The equation of motion of the whole robot (floating base and legs) is

    tau = M(q) qdd + H(q, qd) + G(q) - J(q)^T F,

with F the force the ground exerts on the feet (world frame). This is the paper's eq. 10 with
its F taken as the force of the foot on the ground (hence the opposite sign of the contact term).
:func:`compute_dynamics_terms` evaluates the contact-free terms and the foot Jacobians over a
batch of states; :mod:`hexdyn.torques` combines them with foot forces.

Layouts (Pinocchio's): q = [x, y, z, qx, qy, qz, qw, joints] (nq,), v and a = [linear, angular,
joints] (nv,), the base velocity in the base frame (Pinocchio's free-flyer convention). A foot
Jacobian is the linear part of the foot frame's Jacobian in ``LOCAL_WORLD_ALIGNED`` axes: the
foot velocity, m/s, world axes, is ``J @ v``.

Two methods give the same numbers (to about 1e-12 relative):

* ``"reference"``: per sample, CRBA for M (symmetrised) times qdd, ``computeGeneralizedGravity``
  for G, ``nonLinearEffects - G`` for H, ``computeJointJacobians`` + ``getFrameJacobian`` for the
  feet, ``centerOfMass`` for the centre of mass.
* ``"fast"``: three inverse-dynamics passes, G = RNEA(q, 0, 0), H = RNEA(q, v, 0) - G and
  M qdd = RNEA(q, v, a) - RNEA(q, v, 0), batched over all samples with
  ``pinocchio.rneaInParallel`` where the installed Pinocchio has it (a loop otherwise), and the
  forward kinematics, foot Jacobians and centre of mass vectorised over samples in NumPy for
  trees of free-flyer and axis-aligned revolute joints (a Pinocchio loop for other joint types).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hexdyn.errors import InputError, ModelError
from hexdyn.model.robot import Robot

METHODS = ("fast", "reference")
"""The valid values of ``method``."""

QUATERNION_NORM_TOL = 1e-6
"""Largest accepted deviation of a base quaternion's norm from 1."""

DEFAULT_THREADS = 2
"""Threads of the batched inverse dynamics of the fast method."""

_PARALLEL_MIN_ROWS = 64  # smallest RNEA batch worth running on several threads


@dataclass(frozen=True, eq=False)
class DynamicsTerms:
    """The contact-free dynamics terms and the foot kinematics of a batch of N states.

    Every generalized-force array is in Pinocchio's velocity layout (nv,): the base rows are the
    force (N, base frame) and moment (N·m, base frame, about the base origin) on the base, the
    joint rows are torques (N·m).

    Attributes:
        inertial: M(q) qdd, (N, nv).
        nonlinear_h: Coriolis and centrifugal terms H(q, qd) = C(q, qd) qd, (N, nv).
        gravity: gravity terms G(q), (N, nv).
        rnea: the inverse dynamics without contact, M qdd + H + G, (N, nv).
        foot_jacobians: foot Jacobians, linear part in world-aligned axes (foot velocity in
            m/s = ``J @ v``; m/rad in the rotation columns, dimensionless in the
            base-translation ones), (N, n_legs, 3, nv), legs in ``robot.legs`` order.
        foot_positions_world: foot-frame origins, m, world frame, (N, n_legs, 3).
        com_world: centre of mass of the robot, m, world frame, (N, 3); as Pinocchio's
            ``centerOfMass``, of the moving bodies only (with a fixed base the trunk is welded
            to the world and left out).
        method: the method that computed the terms, ``"fast"`` or ``"reference"``.
    """

    inertial: np.ndarray
    nonlinear_h: np.ndarray
    gravity: np.ndarray
    rnea: np.ndarray
    foot_jacobians: np.ndarray
    foot_positions_world: np.ndarray
    com_world: np.ndarray
    method: str = "fast"

    def __post_init__(self) -> None:
        if np.ndim(self.inertial) != 2 or np.ndim(self.foot_positions_world) != 3:
            raise InputError(
                "DynamicsTerms.inertial must have shape (N, nv) and foot_positions_world "
                f"(N, n_legs, 3), got {np.shape(self.inertial)} and "
                f"{np.shape(self.foot_positions_world)}"
            )
        n, nv = np.shape(self.inertial)
        n_legs = np.shape(self.foot_positions_world)[1]
        expected = {
            "inertial": (n, nv),
            "nonlinear_h": (n, nv),
            "gravity": (n, nv),
            "rnea": (n, nv),
            "foot_jacobians": (n, n_legs, 3, nv),
            "foot_positions_world": (n, n_legs, 3),
            "com_world": (n, 3),
        }
        for name, shape in expected.items():
            given = np.shape(getattr(self, name))
            if given != shape:
                raise InputError(f"DynamicsTerms.{name} must have shape {shape}, got {given}")
        if self.method not in METHODS:
            raise InputError(f"unknown method {self.method!r}; valid: {', '.join(METHODS)}")

    @property
    def n_samples(self) -> int:
        """Number of states N."""
        return int(self.inertial.shape[0])

    @property
    def nv(self) -> int:
        """Dimension of the velocity space."""
        return int(self.inertial.shape[1])

    @property
    def n_legs(self) -> int:
        """Number of legs (feet)."""
        return int(self.foot_positions_world.shape[1])


# --------------------------------------------------------------------------- input checks
def _as_batch(x: object, name: str, width: int, what: str) -> np.ndarray:
    """``x`` as a C-contiguous float (N, width) array; one state (width,) becomes N = 1."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array of shape (N, {width}): {exc}") from exc
    given = arr.shape
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width or arr.shape[0] == 0:
        raise InputError(
            f"{name} must have shape (N, {width}) or ({width},) ({what} = {width}), got {given}"
        )
    finite = np.isfinite(arr)
    if not finite.all():
        sample, index = (int(i) for i in np.argwhere(~finite)[0])
        raise InputError(
            f"{name} contains NaN or inf (sample {sample}, index {index}: {arr[sample, index]})"
        )
    return np.ascontiguousarray(arr)


def _quaternion_slices(model: pin.Model) -> list[tuple[str, int]]:
    """(joint name, first q index) of every unit-quaternion block of the configuration."""
    out = []
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind == "JointModelFreeFlyer":
            out.append((model.names[j], model.idx_qs[j] + 3))
        elif kind == "JointModelSpherical":
            out.append((model.names[j], model.idx_qs[j]))
    return out


def check_states(
    robot: Robot, q: object, v: object, a: object
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate a batch of states and return them as float arrays.

    Args:
        robot: the robot.
        q: configurations, (N, nq) or one (nq,); base quaternions of unit norm.
        v: velocities, (N, nv) or (nv,), m/s and rad/s.
        a: accelerations, (N, nv) or (nv,), m/s^2 and rad/s^2.

    Returns:
        ``q`` (N, nq), ``v`` (N, nv) and ``a`` (N, nv), C-contiguous float arrays; a single state
        is promoted to N = 1.

    Raises:
        InputError: a shape is wrong, the sample counts differ, a value is NaN or inf, or a
            quaternion's norm is not 1 within :data:`QUATERNION_NORM_TOL`.
    """
    model = robot.model
    q_arr = _as_batch(q, "q", model.nq, "nq")
    v_arr = _as_batch(v, "v", model.nv, "nv")
    a_arr = _as_batch(a, "a", model.nv, "nv")
    n = q_arr.shape[0]
    for name, arr, width in (("v", v_arr, model.nv), ("a", a_arr, model.nv)):
        if arr.shape[0] != n:
            raise InputError(
                f"{name} has {arr.shape[0]} samples but q has {n}: {name} must have shape "
                f"({n}, {width}), got {arr.shape}"
            )
    for joint, start in _quaternion_slices(model):
        norms = np.linalg.norm(q_arr[:, start : start + 4], axis=1)
        bad = np.abs(norms - 1.0) > QUATERNION_NORM_TOL
        if bad.any():
            sample = int(np.argmax(bad))
            raise InputError(
                f"q[{sample}, {start}:{start + 4}] (quaternion of joint {joint!r}) has norm "
                f"{norms[sample]:.9f}, expected 1 within {QUATERNION_NORM_TOL:g}; normalise it "
                "(pinocchio.normalize)"
            )
    return q_arr, v_arr, a_arr


# --------------------------------------------------------------------------- inverse dynamics
def _rnea_loop(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    data = model.createData()
    out = np.empty((q.shape[0], model.nv))
    for n in range(q.shape[0]):
        out[n] = pin.rnea(model, data, q[n], v[n], a[n])
    return out


def _rnea_batch(
    model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, n_threads: int
) -> np.ndarray:
    """RNEA(q_n, v_n, a_n) for every row, (N, nv); in parallel where Pinocchio can.

    Small batches run in a loop: below about 50 rows, starting the threads costs more than they
    save.
    """
    parallel = getattr(pin, "rneaInParallel", None)
    pool_type = getattr(pin, "ModelPool", None)
    small = q.shape[0] < _PARALLEL_MIN_ROWS
    if n_threads < 2 or small or parallel is None or pool_type is None:
        return _rnea_loop(model, q, v, a)
    out = np.empty((q.shape[0], model.nv))
    pool = pool_type(model, n_threads)
    # The transposes of C-contiguous (N, n) arrays are the column-major (n, N) matrices
    # Pinocchio expects, so nothing is copied and the result lands in ``out``.
    parallel(n_threads, pool, q.T, v.T, a.T, out.T)
    return out


def _inverse_dynamics_fast(
    model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, n_threads: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    n = q.shape[0]
    zeros = np.zeros_like(v)
    stacked = _rnea_batch(
        model,
        np.concatenate([q, q, q]),
        np.concatenate([v, v, zeros]),
        np.concatenate([a, zeros, zeros]),
        n_threads,
    )
    full, no_acc, gravity = stacked[:n], stacked[n : 2 * n], stacked[2 * n :]
    return full - no_acc, no_acc - gravity, gravity.copy(), full.copy()


# --------------------------------------------------------------------------- kinematics
_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
_FREE_FLYER = -1


def _kinematic_tree(model: pin.Model) -> list[int] | None:
    """Per joint 1..njoints-1, the code the vectorised kinematics uses; None if one has none.

    Codes: the axis index 0, 1 or 2 of an axis-aligned revolute joint, ``_FREE_FLYER`` for a
    free-flyer child of the universe.
    """
    codes = []
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind in _AXES:
            codes.append(_AXES[kind])
        elif kind == "JointModelFreeFlyer" and model.parents[j] == 0:
            codes.append(_FREE_FLYER)
        else:
            return None
    return codes


def _quaternion_to_rotation(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) [x, y, z, w], Eigen's formula."""
    x, y, z, w = (quat_xyzw[..., i] for i in range(4))
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    out = np.empty((*quat_xyzw.shape[:-1], 3, 3))
    out[..., 0, 0] = 1.0 - (ty * y + tz * z)
    out[..., 0, 1] = tx * y - tz * w
    out[..., 0, 2] = tx * z + ty * w
    out[..., 1, 0] = tx * y + tz * w
    out[..., 1, 1] = 1.0 - (tx * x + tz * z)
    out[..., 1, 2] = ty * z - tx * w
    out[..., 2, 0] = tx * z - ty * w
    out[..., 2, 1] = ty * z + tx * w
    out[..., 2, 2] = 1.0 - (tx * x + ty * y)
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products ``a × b`` of vectors stored along axis -2, (..., 3, N)."""
    a0, a1, a2 = a[..., 0, :], a[..., 1, :], a[..., 2, :]
    b0, b1, b2 = b[..., 0, :], b[..., 1, :], b[..., 2, :]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-2)


# Right-multiplying a rotation matrix by a rotation about coordinate axis x, y or z mixes two of
# its columns (i, k): col_i <- cos col_i + sin col_k, col_k <- cos col_k - sin col_i.
_MIXED_COLUMNS = ((1, 2), (2, 0), (0, 1))


def _kinematics_vectorised(
    robot: Robot, q: np.ndarray, codes: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foot Jacobians, foot positions and centre of mass, vectorised over the samples.

    The joints of one depth in the tree are placed together, ``oMi = oMparent * placement *
    M_joint(q)``, with the samples along the last axis of every intermediate array. A revolute
    joint's Jacobian column at the foot is ``axis × (p_foot - o_i)``, world axes; a
    free-flyer's columns are ``[R, -skew(p_foot - o_base) R]`` (its velocity is in the base
    frame).
    """
    model = robot.model
    n, nj = q.shape[0], model.njoints
    parents = np.array(model.parents)
    code = np.array([0, *codes])
    depth = np.zeros(nj, dtype=int)
    for j in range(1, nj):
        depth[j] = depth[parents[j]] + 1
    placement_rot = np.array([model.jointPlacements[j].rotation for j in range(nj)])
    placement_pos = np.array([model.jointPlacements[j].translation for j in range(nj)])
    identity = np.all(placement_rot == np.eye(3), axis=(1, 2))
    idx_q = np.array(model.idx_qs)
    q_t = q.T  # (nq, N)

    rot = np.empty((nj, 3, 3, n))  # world orientation of each joint frame, samples last
    pos = np.empty((nj, 3, n))  # world position of each joint frame, m
    rot[0] = np.eye(3)[..., None]
    pos[0] = 0.0
    for level in range(1, int(depth.max()) + 1):
        joints = np.flatnonzero(depth == level)
        rot_parent, pos_parent = rot[parents[joints]], pos[parents[joints]]
        # oR_parent @ R_placement (k, 3, 3, N) and o_parent + oR_parent @ p_placement (k, 3, N)
        pos_in = pos_parent + np.einsum("kabn,kb->kan", rot_parent, placement_pos[joints])
        rot_in = rot_parent.copy()
        turned = ~identity[joints]
        if turned.any():
            rot_in[turned] = np.einsum(
                "kabn,kbc->kacn", rot_parent[turned], placement_rot[joints[turned]], optimize=True
            )
        for axis, (i, k) in enumerate(_MIXED_COLUMNS):
            group = code[joints] == axis
            if not group.any():
                continue
            members = joints[group]
            angles = q_t[idx_q[members]][:, None, :]  # (g, 1, N)
            cos, sin = np.cos(angles), np.sin(angles)
            col_i, col_k = rot_in[group, :, i, :], rot_in[group, :, k, :]
            rot[members] = rot_in[group]
            rot[members, :, i, :] = cos * col_i + sin * col_k
            rot[members, :, k, :] = cos * col_k - sin * col_i
            pos[members] = pos_in[group]
        for inner in np.flatnonzero(code[joints] == _FREE_FLYER):
            j, iq = joints[inner], idx_q[joints[inner]]
            rot_joint = np.moveaxis(_quaternion_to_rotation(q[:, iq + 3 : iq + 7]), 0, -1)
            rot[j] = np.einsum("abn,bcn->acn", rot_in[inner], rot_joint)
            pos[j] = pos_in[inner] + np.einsum("abn,bn->an", rot_in[inner], q_t[iq : iq + 3])

    frames = [model.frames[leg.foot_frame_id] for leg in robot.legs]
    foot_parent = np.array([frame.parentJoint for frame in frames])
    foot_offset = np.array([frame.placement.translation for frame in frames])
    feet = pos[foot_parent] + np.einsum("labn,lb->lan", rot[foot_parent], foot_offset)

    jac = np.zeros((n, robot.n_legs, 3, model.nv))
    pair_legs, pair_joints = [], []
    for leg_index, parent in enumerate(foot_parent):
        for j in model.supports[int(parent)]:
            if j == 0:
                continue
            if code[j] == _FREE_FLYER:
                iv = model.idx_vs[j]
                lever = feet[leg_index] - pos[j]  # (3, N)
                jac[:, leg_index, :, iv : iv + 3] = np.moveaxis(rot[j], -1, 0)
                # column c of -skew(lever) R is R[:, c] × lever
                angular = _cross(np.moveaxis(rot[j], 1, 0), lever[None])  # (c, 3, N)
                jac[:, leg_index, :, iv + 3 : iv + 6] = np.transpose(angular, (2, 1, 0))
            else:
                pair_legs.append(leg_index)
                pair_joints.append(j)
    if pair_joints:
        legs_idx, joints_idx = np.array(pair_legs), np.array(pair_joints)
        axis_world = rot[joints_idx, :, code[joints_idx], :]  # (P, 3, N)
        columns = _cross(axis_world, feet[legs_idx] - pos[joints_idx])
        jac[:, legs_idx, :, np.array(model.idx_vs)[joints_idx]] = columns.transpose(0, 2, 1)

    masses = np.array([model.inertias[j].mass for j in range(1, nj)])
    levers = np.array([model.inertias[j].lever for j in range(1, nj)])
    com_links = pos[1:] + np.einsum("jabn,jb->jan", rot[1:], levers)  # (nj - 1, 3, N)
    com = np.einsum("j,jan->an", masses, com_links) / masses.sum()
    return jac, np.ascontiguousarray(feet.transpose(2, 0, 1)), np.ascontiguousarray(com.T)


def _kinematics_loop(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foot Jacobians, foot positions and centre of mass, one Pinocchio pass per sample."""
    model = robot.model
    data = model.createData()
    n = q.shape[0]
    jac = np.empty((n, robot.n_legs, 3, model.nv))
    feet = np.empty((n, robot.n_legs, 3))
    com = np.empty((n, 3))
    frames = [leg.foot_frame_id for leg in robot.legs]
    for k in range(n):
        pin.computeJointJacobians(model, data, q[k])
        pin.updateFramePlacements(model, data)
        for leg_index, frame in enumerate(frames):
            jac[k, leg_index] = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[
                :3
            ]
            feet[k, leg_index] = data.oMf[frame].translation
        com[k] = pin.centerOfMass(model, data, q[k], False)
    return jac, feet, com


# --------------------------------------------------------------------------- reference
def _inverse_dynamics_reference(
    model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    data = model.createData()
    n = q.shape[0]
    inertial = np.empty((n, model.nv))
    nonlinear = np.empty((n, model.nv))
    gravity = np.empty((n, model.nv))
    for k in range(n):
        mass_matrix = np.triu(pin.crba(model, data, q[k]))
        mass_matrix = mass_matrix + np.triu(mass_matrix, 1).T
        inertial[k] = mass_matrix @ a[k]
        gravity[k] = pin.computeGeneralizedGravity(model, data, q[k])
        nonlinear[k] = pin.nonLinearEffects(model, data, q[k], v[k]) - gravity[k]
    return inertial, nonlinear, gravity, inertial + nonlinear + gravity


# --------------------------------------------------------------------------- entry point
def compute_dynamics_terms(
    robot: Robot,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    *,
    method: str = "fast",
    n_threads: int = DEFAULT_THREADS,
) -> DynamicsTerms:
    """The dynamics terms M qdd, H, G and the foot Jacobians of a batch of states.

    Args:
        robot: the robot.
        q: configurations, (N, nq) or one (nq,): [x, y, z (m), qx, qy, qz, qw, joints (rad)].
        v: velocities, (N, nv) or (nv,): [linear (m/s), angular (rad/s), both in the base
            frame, joints (rad/s)].
        a: accelerations, (N, nv) or (nv,), the time derivative of ``v``, m/s^2 and rad/s^2.
        method: ``"fast"`` (batched RNEA, vectorised kinematics) or ``"reference"`` (CRBA,
            generalized gravity, nonlinear effects and frame Jacobians sample by sample).
        n_threads: threads of the batched RNEA of the fast method; 1 runs a plain loop (so
            do batches of fewer than 22 states, and Pinocchio builds without
            ``rneaInParallel``). On cores shared with other busy processes, 1 can be faster.

    Returns:
        The :class:`DynamicsTerms`, N samples (N = 1 for a single state).

    Raises:
        InputError: ``q``, ``v`` or ``a`` has the wrong shape, the sample counts differ, a value
            is NaN or inf, a quaternion is not of unit norm, ``method`` is unknown or
            ``n_threads`` is not a positive integer.
        ModelError: Pinocchio fails on the robot's model (its message is included).
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
    if isinstance(n_threads, bool) or not isinstance(n_threads, (int, np.integer)) or n_threads < 1:
        raise InputError(f"n_threads must be a positive integer, got {n_threads!r}")
    q_arr, v_arr, a_arr = check_states(robot, q, v, a)
    model = robot.model
    codes = _kinematic_tree(model) if method == "fast" else None
    try:  # the Pinocchio calls
        if method == "reference":
            inertial, nonlinear, gravity, rnea = _inverse_dynamics_reference(
                model, q_arr, v_arr, a_arr
            )
        else:
            inertial, nonlinear, gravity, rnea = _inverse_dynamics_fast(
                model, q_arr, v_arr, a_arr, int(n_threads)
            )
        if codes is None:
            jac, feet, com = _kinematics_loop(robot, q_arr)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ModelError(
            f"Pinocchio failed computing the dynamics terms of {model.name!r} "
            f"({method} method): {exc}"
        ) from exc
    if codes is not None:
        jac, feet, com = _kinematics_vectorised(robot, q_arr, codes)
    return DynamicsTerms(
        inertial=inertial,
        nonlinear_h=nonlinear,
        gravity=gravity,
        rnea=rnea,
        foot_jacobians=jac,
        foot_positions_world=feet,
        com_world=com,
        method=method,
    )


__all__ = [
    "DEFAULT_THREADS",
    "METHODS",
    "QUATERNION_NORM_TOL",
    "DynamicsTerms",
    "check_states",
    "compute_dynamics_terms",
]
