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
* ``"fast"``: for trees of a free-flyer root and axis-aligned revolute joints, one forward and
  one backward pass of a recursive Newton-Euler algorithm in NumPy over all samples at once
  (the joints of one depth together) give M qdd and H, and the forward kinematics, foot
  Jacobians, centre of mass and G itself (from the subtrees' masses and centres of mass:
  ``G_j = -z_j . ((c_j - o_j) m_j x g)`` for a revolute joint) are vectorised over samples the
  same way (``n_threads=None``, as :func:`hexdyn.analyze` asks). Otherwise two
  inverse-dynamics passes, RNEA(q, v, a) and RNEA(q, v, 0), are batched with
  ``pinocchio.rneaInParallel`` where the installed Pinocchio has it (a loop otherwise):
  ``M qdd = RNEA(q, v, a) - RNEA(q, v, 0)`` and ``H = RNEA(q, v, 0) - G``, with G (and the
  kinematics) from a Pinocchio loop with ``computeGeneralizedGravity`` for other joint types.
  Batches of at most :data:`LOOP_MAX_SAMPLES` states (a single torque query) skip the
  vectorisation, whose fixed cost would dominate: one Pinocchio pass per state (RNEA,
  nonlinear effects, generalized gravity, joint Jacobians).
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar, overload

import numpy as np
import pinocchio as pin

from hexdyn.errors import InputError, ModelError
from hexdyn.kinematics import per_robot
from hexdyn.model.robot import Robot

_T = TypeVar("_T")

METHODS = ("fast", "reference")
"""The valid values of ``method``."""

QUATERNION_NORM_TOL = 1e-6
"""Largest accepted deviation of a base quaternion's norm from 1."""

DEFAULT_THREADS = 2
"""Threads of the batched inverse dynamics of the fast method."""

LOOP_MAX_SAMPLES = 16
"""Largest batch the fast method computes state by state instead of vectorised."""

_PARALLEL_MIN_ROWS = 48  # smallest RNEA batch (2 rows a state) worth running on several threads


@dataclass(frozen=True, eq=False)
class FootJacobianBlocks:
    """The columns of the foot Jacobians that can be nonzero: each leg's chain, per leg.

    A foot moves only with the joints between the root and its frame: the floating base (if
    any) and the leg's own chain. Those columns, in the layout of
    :attr:`DynamicsTerms.foot_jacobians` (linear part, world-aligned axes), are kept per leg;
    every other column is zero. A column index of -1 pads a chain shorter than the others (its
    block column is zero).

    Attributes:
        joints: the columns of each leg's chain joints, m/rad, (N, n_legs, 3, n_chain).
        joint_columns: the v index of each of those columns, (n_legs, n_chain) int.
        base: the columns of the floating base of each leg's chain (base-frame velocity;
            dimensionless, then m/rad), (N, n_legs, 3, n_base), n_base = 6 or 0.
        base_columns: the v index of each base column, (n_legs, n_base) int.

    Raises:
        InputError: the shapes of the blocks and their column indices do not agree.
    """

    joints: np.ndarray
    joint_columns: np.ndarray
    base: np.ndarray
    base_columns: np.ndarray

    def __post_init__(self) -> None:
        n, n_legs = np.shape(self.joints)[:2] if np.ndim(self.joints) >= 2 else (0, 0)
        if (
            np.ndim(self.joints) != 4
            or np.ndim(self.base) != 4
            or self.joints.shape[2] != 3
            or self.joint_columns.shape != (n_legs, self.joints.shape[3])
            or self.base.shape[:3] != (n, n_legs, 3)
            or self.base_columns.shape != (n_legs, self.base.shape[3])
        ):
            raise InputError(
                "FootJacobianBlocks: joints (N, n_legs, 3, c), joint_columns (n_legs, c), base "
                "(N, n_legs, 3, b) and base_columns (n_legs, b) must agree, got "
                f"{self.joints.shape}, {self.joint_columns.shape}, {self.base.shape}, "
                f"{self.base_columns.shape}"
            )
        flat = self.joint_columns.ravel()
        # every joint column once: J^T f's joint rows are one scatter
        disjoint = bool(np.all(flat >= 0) and len(set(flat.tolist())) == flat.size)
        object.__setattr__(self, "_joints_disjoint", disjoint)
        # one floating base carries every leg: J^T f's base rows are one sum over the legs
        shared = self.base_columns.shape[1] == 0 or bool(
            np.all(self.base_columns >= 0) and np.all(self.base_columns == self.base_columns[0])
        )
        object.__setattr__(self, "_base_shared", shared)

    def _pairs(self) -> list[tuple[int, int, int, bool]]:
        """(leg, block column, v index, base?) of every real column."""
        out = []
        for base, columns in ((False, self.joint_columns), (True, self.base_columns)):
            for leg, row in enumerate(columns):
                out += [(leg, c, int(iv), base) for c, iv in enumerate(row) if iv >= 0]
        return out

    def dense(self, nv: int) -> np.ndarray:
        """The full foot Jacobians, (N, n_legs, 3, nv)."""
        out = np.zeros((self.joints.shape[0], self.joints.shape[1], 3, nv))
        for leg, c, iv, base in self._pairs():
            out[:, leg, :, iv] = (self.base if base else self.joints)[:, leg, :, c]
        return out

    def transpose_times(self, foot_forces: np.ndarray, nv: int) -> np.ndarray:
        """``sum over legs of J_leg^T f_leg``, (N, nv), of foot forces (N, n_legs, 3)."""
        n = foot_forces.shape[0]
        # samples last (the vectorised kinematics' own layout: no copy of the blocks)
        force = np.transpose(foot_forces, (1, 2, 0))[:, None]  # (n_legs, 1, 3, N)
        parts = []
        for block in (self.joints, self.base):
            block_t = np.transpose(block, (1, 3, 2, 0))  # (n_legs, c, 3, N)
            part = block_t[:, :, 0] * force[:, :, 0]
            part += block_t[:, :, 1] * force[:, :, 1]
            part += block_t[:, :, 2] * force[:, :, 2]
            parts.append(part)  # (n_legs, c, N)
        joint_part, base_part = parts
        out = np.zeros((nv, n))
        if self._joints_disjoint and self._base_shared:  # type: ignore[attr-defined]
            out[self.joint_columns.ravel()] = joint_part.reshape(-1, n)
            if self.base_columns.shape[1]:
                out[self.base_columns[0]] += base_part.sum(axis=0)
            return out.T
        for leg, c, iv, base in self._pairs():
            out[iv] += (base_part if base else joint_part)[leg, c]
        return out.T


class _DenseJacobians:
    """:attr:`DynamicsTerms.foot_jacobians`: given, or assembled from the blocks when read."""

    _slot = "_foot_jacobians"

    @overload
    def __get__(self, obj: None, owner: type) -> None: ...

    @overload
    def __get__(self, obj: object, owner: type) -> np.ndarray: ...

    def __get__(self, obj: object | None, owner: type) -> np.ndarray | None:
        if obj is None:  # no default: the dataclass's field stays required
            raise AttributeError("foot_jacobians")
        value: np.ndarray | None = obj.__dict__.get(self._slot)
        if value is None:
            blocks = obj.foot_jacobian_blocks  # type: ignore[attr-defined]
            if blocks is None:
                raise InputError("DynamicsTerms needs foot_jacobians or foot_jacobian_blocks")
            value = blocks.dense(obj.nv)  # type: ignore[attr-defined]
            obj.__dict__[self._slot] = value
        return value

    def __set__(self, obj: object, value: np.ndarray | None) -> None:
        obj.__dict__[self._slot] = value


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
            base-translation ones), (N, n_legs, 3, nv), legs in ``robot.legs`` order. When
            only ``foot_jacobian_blocks`` is given (the fast method's vectorised kinematics),
            assembled from them when first read, then kept.
        foot_positions_world: foot-frame origins, m, world frame, (N, n_legs, 3).
        com_world: centre of mass of the robot, m, world frame, (N, 3); as Pinocchio's
            ``centerOfMass``, of the moving bodies only (with a fixed base the trunk is welded
            to the world and left out).
        method: the method that computed the terms, ``"fast"`` or ``"reference"``.
        foot_jacobian_blocks: the same Jacobians' nonzero columns per leg
            (:class:`FootJacobianBlocks`), or None.
    """

    inertial: np.ndarray
    nonlinear_h: np.ndarray
    gravity: np.ndarray
    rnea: np.ndarray
    # an array, or None with the blocks; the descriptor gives no default (the field stays
    # required), which mypy cannot see
    foot_jacobians: _DenseJacobians = _DenseJacobians()
    foot_positions_world: np.ndarray  # type: ignore[misc]
    com_world: np.ndarray  # type: ignore[misc]
    method: str = "fast"
    foot_jacobian_blocks: FootJacobianBlocks | None = None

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
            "foot_positions_world": (n, n_legs, 3),
            "com_world": (n, 3),
        }
        given_dense = self.__dict__.get(_DenseJacobians._slot)
        blocks = self.foot_jacobian_blocks
        if given_dense is not None or blocks is None:
            expected["foot_jacobians"] = (n, n_legs, 3, nv)
        for name, shape in expected.items():
            value = getattr(self, name)
            given = value.shape if isinstance(value, np.ndarray) else np.shape(value)
            if given != shape:
                raise InputError(f"DynamicsTerms.{name} must have shape {shape}, got {given}")
        if blocks is not None:
            if not isinstance(blocks, FootJacobianBlocks) or blocks.joints.shape[:2] != (
                n,
                n_legs,
            ):
                raise InputError(
                    "DynamicsTerms.foot_jacobian_blocks must be FootJacobianBlocks of "
                    f"{n} samples and {n_legs} legs"
                )
            columns = np.concatenate([blocks.joint_columns.ravel(), blocks.base_columns.ravel()])
            if columns.size and int(columns.max()) >= nv:
                raise InputError(
                    f"DynamicsTerms.foot_jacobian_blocks name column {int(columns.max())}, "
                    f"beyond nv = {nv}"
                )
        if self.method not in METHODS:
            raise InputError(f"unknown method {self.method!r}; valid: {', '.join(METHODS)}")

    def __repr__(self) -> str:
        return (
            f"DynamicsTerms(n_samples={self.n_samples}, nv={self.nv}, n_legs={self.n_legs}, "
            f"method={self.method!r})"
        )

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

    def jacobian_transpose_times(self, foot_forces: np.ndarray) -> np.ndarray:
        """The generalized force of foot forces, ``sum over legs of J_leg^T f_leg``, (N, nv).

        Args:
            foot_forces: (N, n_legs, 3), N, world frame.
        """
        blocks = self.foot_jacobian_blocks
        if blocks is not None:
            return blocks.transpose_times(foot_forces, self.nv)
        return np.einsum("nlkv,nlk->nv", self.foot_jacobians, foot_forces)

    def foot_jacobian_columns(self, start: int, stop: int) -> np.ndarray:
        """The columns ``start:stop`` of every foot Jacobian, (N, n_legs, 3, stop - start).

        Taken from the blocks when those columns are the floating base of every leg (the
        whole-body force model's ``J_base``), without assembling the full Jacobians.
        """
        blocks = self.foot_jacobian_blocks
        if (
            blocks is not None
            and blocks.base_columns.shape[1] == stop - start
            and np.all(blocks.base_columns == np.arange(start, stop))
        ):
            return blocks.base
        return self.foot_jacobians[..., start:stop]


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


_QUATERNIONS: dict[int, tuple[weakref.ref, Any]] = {}


def _remembered(
    cache: dict[int, tuple[weakref.ref, Any]], model: pin.Model, make: Callable[[], _T]
) -> _T:
    """``make()``, computed once per model and kept in ``cache`` until the model is dropped."""
    key = id(model)
    entry = cache.get(key)
    if entry is not None and entry[0]() is model:
        return entry[1]
    value = make()

    def forget(_ref: weakref.ref, key: int = key) -> None:
        cache.pop(key, None)

    cache[key] = (weakref.ref(model, forget), value)
    return value


def _quaternion_slices(model: pin.Model) -> list[tuple[str, int]]:
    """:func:`_find_quaternion_slices`, remembered per model (it walks every joint)."""
    return _remembered(_QUATERNIONS, model, lambda: _find_quaternion_slices(model))


def _find_quaternion_slices(model: pin.Model) -> list[tuple[str, int]]:
    """(joint name, first q index) of every unit-quaternion block of the configuration."""
    out: list[tuple[str, int]] = []
    if model.nq == model.nv:
        return out
    nqs, nvs = list(model.nqs), list(model.nvs)
    for j in range(1, model.njoints):
        if nqs[j] == nvs[j]:
            continue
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
        quaternion = q_arr[:, start : start + 4]
        norms = np.sqrt(np.einsum("ni,ni->n", quaternion, quaternion))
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
_DATA = threading.local()


def _cached_data(model: pin.Model) -> pin.Data:
    """A ``pinocchio.Data`` of ``model``, kept for reuse by the calling thread.

    Creating one costs as much as a dozen inverse-dynamics passes of a hexapod; the entry is
    dropped when the model is.
    """
    cache = getattr(_DATA, "by_model", None)
    if cache is None:
        cache = _DATA.by_model = {}
    return _remembered(cache, model, model.createData)


def _rnea_loop(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    data = _cached_data(model)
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


def _inverse_dynamics_pair(
    model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, n_threads: int
) -> tuple[np.ndarray, np.ndarray]:
    """RNEA(q, v, a) and RNEA(q, v, 0) of every state, each (N, nv), in one batch."""
    n = q.shape[0]
    stacked = _rnea_batch(
        model,
        np.concatenate([q, q]),
        np.concatenate([v, v]),
        np.concatenate([a, np.zeros_like(a)]),
        n_threads,
    )
    return stacked[:n], stacked[n:]


def _terms_loop(
    robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> tuple[np.ndarray, ...]:
    """Every term of a few states, one Pinocchio pass per state.

    Returns:
        inertial, nonlinear_h, gravity, rnea (N, nv), foot Jacobians (N, n_legs, 3, nv), foot
        positions (N, n_legs, 3), centre of mass (N, 3).
    """
    model = robot.model
    data = _cached_data(model)
    n, nv = q.shape[0], model.nv
    rnea = np.empty((n, nv))
    nle = np.empty((n, nv))
    gravity = np.empty((n, nv))
    jac = np.empty((n, robot.n_legs, 3, nv))
    feet = np.empty((n, robot.n_legs, 3))
    com = np.empty((n, 3))
    frames = [leg.foot_frame_id for leg in robot.legs]
    world = pin.LOCAL_WORLD_ALIGNED
    for k in range(n):
        rnea[k] = pin.rnea(model, data, q[k], v[k], a[k])
        nle[k] = pin.nonLinearEffects(model, data, q[k], v[k])
        gravity[k] = pin.computeGeneralizedGravity(model, data, q[k])
        pin.computeJointJacobians(model, data, q[k])
        for leg_index, frame in enumerate(frames):
            jac[k, leg_index] = pin.getFrameJacobian(model, data, frame, world)[:3]
            feet[k, leg_index] = data.oMf[frame].translation
        com[k] = pin.centerOfMass(model, data, pin.KinematicLevel.POSITION, False)
    return rnea - nle, nle - gravity, gravity, rnea, jac, feet, com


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


def _gather(arrays: np.ndarray, index: list[int]) -> np.ndarray:
    """``arrays[index]`` along the first axis, without a copy when the index allows."""
    if index == list(range(arrays.shape[0])):
        return arrays
    if len(set(index)) == 1:
        return arrays[index[0]][None]
    return arrays[index]


def _joint_trig(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cosines and sines of every configuration coordinate, samples last, (nq, N) each.

    Computed once for the vectorised kinematics and RNEA (which read the joint angles' rows).
    """
    q_t = q.T
    return np.cos(q_t), np.sin(q_t)


@dataclass(frozen=True, eq=False)
class _KinematicLayout:
    """What :func:`_kinematics_vectorised` reads from a robot, gathered once per robot.

    Per depth of the tree (root first): the placements, the parents' positions in the depth
    above, the revolute joints grouped by axis, the free flyers, the Jacobian columns each
    depth fills and the subtrees' masses; per leg, its foot frame and its chain's columns.
    """

    depths: list[dict[str, Any]]
    feet: list[tuple[int, int]]  # (depth, slot) of each foot's joint
    foot_offset: np.ndarray  # (n_legs, 3)
    joint_columns: np.ndarray  # (n_legs, n_chain)
    base_columns: np.ndarray  # (n_legs, n_base)
    total_mass: float


def _contiguous(rows: list[int]) -> slice | list[int]:
    """A run of consecutive indices as a slice, else the list."""
    if rows and rows == list(range(rows[0], rows[-1] + 1)):
        return slice(rows[0], rows[-1] + 1)
    return rows


def _kinematic_layout(robot: Robot, codes: list[int]) -> _KinematicLayout:
    """The :class:`_KinematicLayout` of a robot whose joints have the given codes."""
    model = robot.model
    nj = model.njoints
    parents = list(model.parents)
    idx_q, idx_v = list(model.idx_qs), list(model.idx_vs)
    code = [0, *codes]
    depth = [0] * nj
    for j in range(1, nj):
        depth[j] = depth[parents[j]] + 1
    levels = [[j for j in range(1, nj) if depth[j] == d] for d in range(1, max(depth) + 1)]
    slot = [0] * nj  # position of each joint within its depth
    for joints in levels:
        for s_, j in enumerate(joints):
            slot[j] = s_
    frames = [model.frames[leg.foot_frame_id] for leg in robot.legs]
    foot_joint = [int(frame.parentJoint) for frame in frames]
    chains = [list(model.supports[j])[1:] for j in foot_joint]
    flyer_of = [next((j for j in chain if code[j] == _FREE_FLYER), None) for chain in chains]
    joint_chains = [[j for j in chain if code[j] != _FREE_FLYER] for chain in chains]
    n_legs = len(frames)
    n_chain = max(len(chain) for chain in joint_chains)
    joint_columns = np.full((n_legs, n_chain), -1, dtype=np.intp)
    for leg_index, chain in enumerate(joint_chains):
        joint_columns[leg_index, : len(chain)] = [idx_v[j] for j in chain]
    n_base = 6 if any(j is not None for j in flyer_of) else 0
    base_columns = np.full((n_legs, n_base), -1, dtype=np.intp)
    for leg_index, flyer in enumerate(flyer_of):
        if flyer is not None:
            base_columns[leg_index] = np.arange(idx_v[flyer], idx_v[flyer] + 6)

    masses = [np.array([model.inertias[j].mass for j in joints]) for joints in levels]
    sub_mass = [m.copy() for m in masses]
    for d in range(len(levels) - 1, 0, -1):
        np.add.at(sub_mass[d - 1], [slot[parents[j]] for j in levels[d]], sub_mass[d])

    depths: list[dict[str, Any]] = []
    for d, joints in enumerate(levels):
        k = len(joints)
        placement_rot = np.array([model.jointPlacements[j].rotation for j in joints])
        up = None if d == 0 else [slot[parents[j]] for j in joints]
        axis_groups = []
        for axis, (i, c) in enumerate(_MIXED_COLUMNS):
            group = [g for g, j in enumerate(joints) if code[j] == axis]
            if group:
                rows = [idx_q[joints[g]] for g in group]
                axis_groups.append((axis, i, c, group, len(group) == k, rows))
        flyers = [(g, idx_q[j], idx_v[j]) for g, j in enumerate(joints) if code[j] == _FREE_FLYER]
        revolute = [g for g, j in enumerate(joints) if code[j] != _FREE_FLYER]
        # the Jacobian columns of this depth: the joint at this depth on each leg's path
        legs = [i for i, chain in enumerate(chains) if len(chain) > d]
        on_path = [chains[i][d] for i in legs]
        jac_flyers = []
        for j in sorted({j for j in on_path if code[j] == _FREE_FLYER}):
            carried = [g for g, jj in enumerate(on_path) if jj == j]  # the legs it carries
            jac_flyers.append((slot[j], carried, _contiguous([legs[g] for g in carried])))
        on_revolute = [g for g, j in enumerate(on_path) if code[j] != _FREE_FLYER]
        jac_axes = [code[on_path[g]] for g in on_revolute]
        at = [joint_chains[legs[g]].index(on_path[g]) for g in on_revolute]
        rows_rev = [legs[g] for g in on_revolute]
        depths.append(
            {
                "k": k,
                "placement_rot": placement_rot,
                "placement_pos": np.array([model.jointPlacements[j].translation for j in joints]),
                "identity": bool(np.all(placement_rot == np.eye(3))),
                "up": up,
                "up_all": up is not None and up == list(range(len(levels[d - 1]))),
                "axis_groups": axis_groups,
                "flyers": flyers,
                "revolute": revolute,
                "revolute_axes": [code[joints[g]] for g in revolute],
                "revolute_columns": [idx_v[joints[g]] for g in revolute],
                "legs": legs,
                "where": [slot[j] for j in on_path],
                "jac_flyers": jac_flyers,
                "on_revolute": on_revolute,
                "uniform": len(on_revolute) == len(legs) and len(set(jac_axes)) == 1,
                "jac_axes": jac_axes,
                "jac_target": (
                    (_contiguous(rows_rev), at[0])
                    if len(set(at)) == 1 and isinstance(_contiguous(rows_rev), slice)
                    else (rows_rev, at)
                ),
                "masses": masses[d],
                "levers": np.array([model.inertias[j].lever for j in joints]),
                "sub_mass": sub_mass[d],
            }
        )
    return _KinematicLayout(
        depths=depths,
        feet=[(depth[j] - 1, slot[j]) for j in foot_joint],
        foot_offset=np.array([frame.placement.translation for frame in frames]),
        joint_columns=joint_columns,
        base_columns=base_columns,
        total_mass=sum(float(m.sum()) for m in masses),
    )


def _kinematics_vectorised(
    robot: Robot,
    q: np.ndarray,
    codes: list[int],
    trig: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[FootJacobianBlocks, np.ndarray, np.ndarray, np.ndarray]:
    """Foot Jacobians, foot positions, centre of mass and G, vectorised over the samples.

    The joints of one depth in the tree are placed together, ``oMi = oMparent * placement *
    M_joint(q)``, in arrays of their own with the samples along the last axis. A path from the
    root to a foot has one joint at each depth, so every depth adds one Jacobian column per
    leg: ``axis × (p_foot - o_i)`` (world axes) for a revolute joint; ``[R, -skew(p_foot -
    o_base) R]`` for a free flyer (its velocity is in the base frame). Gravity: with ``m_j``
    and ``s_j`` the mass and first moment (``sum m c``) of the bodies a joint carries,
    ``G_j = -z_j . ((s_j - m_j o_j) × g)`` for a revolute joint; a free flyer's rows are
    ``-m_j R^T g`` and ``-R^T ((s_j - m_j o_j) × g)``. ``trig`` is ``_joint_trig(q)``
    when already computed (the vectorised RNEA reads the same cosines and sines).

    Returns:
        the foot Jacobians' nonzero columns per leg (:class:`FootJacobianBlocks`), foot
        positions (N, n_legs, 3), centre of mass (N, 3) and generalized gravity (N, nv).
    """
    model = robot.model
    layout: _KinematicLayout = per_robot(
        robot, "vectorised_kinematics", lambda: _kinematic_layout(robot, codes)
    )
    n, nv, n_legs = q.shape[0], model.nv, robot.n_legs
    q_t = q.T  # (nq, N)
    cos_q, sin_q = trig if trig is not None else _joint_trig(q)
    g_world = np.asarray(model.gravity.linear, dtype=float)

    # forward kinematics, one depth at a time: rot (k, 3, 3, N), pos (k, 3, N) per depth
    rots: list[np.ndarray] = []
    poss: list[np.ndarray] = []
    for d, level in enumerate(layout.depths):
        k = level["k"]
        placement_rot, placement_pos = level["placement_rot"], level["placement_pos"]
        if d == 0:  # children of the universe
            rot_in = np.broadcast_to(placement_rot[..., None], (k, 3, 3, n))
            pos = np.broadcast_to(placement_pos[..., None], (k, 3, n)).copy()
        else:
            up = level["up"]
            rot_parent, pos_parent = _gather(rots[d - 1], up), _gather(poss[d - 1], up)
            pos = pos_parent + np.einsum("kabn,kb->kan", rot_parent, placement_pos)
            if level["identity"]:
                rot_in = np.broadcast_to(rot_parent, (k, 3, 3, n))
            else:
                rot_in = np.einsum("kabn,kbc->kacn", rot_parent, placement_rot)
        rot = np.empty((k, 3, 3, n))
        for axis, i, c, group, every, rows in level["axis_groups"]:
            sel = slice(None) if every else group
            cos, sin = cos_q[rows][:, None, :], sin_q[rows][:, None, :]  # (g, 1, N)
            col_i, col_c = rot_in[sel, :, i, :], rot_in[sel, :, c, :]
            rot[sel, :, axis, :] = rot_in[sel, :, axis, :]
            rot[sel, :, i, :] = cos * col_i + sin * col_c
            rot[sel, :, c, :] = cos * col_c - sin * col_i
        for g, iq, _ in level["flyers"]:
            rot_joint = np.moveaxis(_quaternion_to_rotation(q[:, iq + 3 : iq + 7]), 0, -1)
            rot[g] = np.einsum("abn,bcn->acn", rot_in[g], rot_joint)
            pos[g] = pos[g] + np.einsum("abn,bn->an", rot_in[g], q_t[iq : iq + 3])
        rots.append(rot)
        poss.append(pos)

    feet = np.empty((n_legs, 3, n))
    for leg_index, (d, s_) in enumerate(layout.feet):
        feet[leg_index] = poss[d][s_] + np.einsum(
            "abn,b->an", rots[d][s_], layout.foot_offset[leg_index]
        )

    # foot Jacobians, one depth at a time: the joint of that depth on each leg's path. Per
    # leg, only its chain's columns: the revolute joints (block column = their position on
    # the chain) and the free flyer (6 columns), samples last while they are filled.
    joint_blocks = np.zeros((n_legs, layout.joint_columns.shape[1], 3, n))
    base_blocks = np.zeros((n_legs, layout.base_columns.shape[1], 3, n))
    for d, level in enumerate(layout.depths):
        legs = level["legs"]
        if not legs:
            continue
        where = level["where"]
        rot, pos = _gather(rots[d], where), _gather(poss[d], where)  # (l, 3, 3, N), (l, 3, N)
        lever = feet[_contiguous(legs)] - pos  # (l, 3, N)
        for s_, carried, sel in level["jac_flyers"]:
            rot_j = np.swapaxes(rots[d][s_], 0, 1)[None]  # columns of R along axis 1
            # columns 0-2: R[:, c]; columns 3-5: R[:, c] × lever (-skew(lever) R)
            base_blocks[sel, :3] = rot_j
            base_blocks[sel, 3:] = _cross(rot_j, lever[_contiguous(carried)][:, None])
        revolute = level["on_revolute"]
        if revolute:
            axes = level["jac_axes"]
            picked = (
                rot if rot.shape[0] == len(legs) else np.broadcast_to(rot, (len(legs), 3, 3, n))
            )
            if level["uniform"]:
                columns = _cross(picked[:, :, axes[0], :], lever)  # (l, 3, N)
            else:
                columns = _cross(picked[revolute, :, axes, :], lever[revolute])
            rows, at = level["jac_target"]
            joint_blocks[rows, at] = columns
    blocks = FootJacobianBlocks(
        joints=joint_blocks.transpose(3, 0, 2, 1),
        joint_columns=layout.joint_columns,
        base=base_blocks.transpose(3, 0, 2, 1),
        base_columns=layout.base_columns,
    )

    # centre of mass, then the subtrees' first moments (deepest depth first)
    moments = []
    for d, level in enumerate(layout.depths):
        com_links = poss[d] + np.einsum("kabn,kb->kan", rots[d], level["levers"])
        moments.append(level["masses"][:, None, None] * com_links)
    com = sum(moment.sum(axis=0) for moment in moments) / layout.total_mass
    for d in range(len(layout.depths) - 1, 0, -1):
        level = layout.depths[d]
        if level["up_all"]:
            moments[d - 1] = moments[d - 1] + moments[d]
        else:
            moments[d - 1] = moments[d - 1].copy()
            np.add.at(moments[d - 1], level["up"], moments[d])
    gravity = np.empty((n, nv))
    for d, level in enumerate(layout.depths):
        sub_mass = level["sub_mass"]
        arm = moments[d] - sub_mass[:, None, None] * poss[d]  # (k, 3, N)
        # (s_j - m_j o_j) × g
        torque = np.stack(
            [
                arm[:, 1] * g_world[2] - arm[:, 2] * g_world[1],
                arm[:, 2] * g_world[0] - arm[:, 0] * g_world[2],
                arm[:, 0] * g_world[1] - arm[:, 1] * g_world[0],
            ],
            axis=1,
        )
        for g, _, iv in level["flyers"]:
            rot_j = rots[d][g]
            gravity[:, iv : iv + 3] = -sub_mass[g] * np.einsum("abn,a->nb", rot_j, g_world)
            gravity[:, iv + 3 : iv + 6] = -np.einsum("abn,an->nb", rot_j, torque[g])
        revolute = level["revolute"]
        if revolute:
            axis_world = rots[d][revolute, :, level["revolute_axes"], :]  # (r, 3, N)
            values = -np.sum(axis_world * torque[revolute], axis=1)  # (r, N)
            gravity[:, level["revolute_columns"]] = values.T
    return (
        blocks,
        np.ascontiguousarray(feet.transpose(2, 0, 1)),
        np.ascontiguousarray(com.T),
        gravity,
    )


@dataclass(frozen=True)
class _RneaTree:
    """What :func:`_rnea_vectorised` reads from a model, by depth in the tree (root first).

    ``up``: per depth, the position of each joint's parent in the depth above (None for the
    children of the universe). ``placement``: (k, 6, 6) action matrices taking motion vectors
    from the parent's frame to the joint's frame before its own motion (``jointPlacements[j]``
    inverse); ``inertia``: (k, 6, 6) spatial inertias of the bodies in their joints' frames.
    ``revolute``: per depth ``(axis, rows, v columns, q columns)`` of the revolute joints about
    each coordinate axis; ``free_flyers``: per depth ``(row, first v index)``.
    """

    up: list[list[int] | None]
    placement: list[np.ndarray]
    placement_t: list[np.ndarray]
    inertia: list[np.ndarray]
    revolute: list[list[tuple[int, slice | list[int], list[int], list[int]]]]
    free_flyers: list[list[tuple[int, int]]]


_RNEA_TREES: dict[int, tuple[weakref.ref, Any]] = {}


def _rnea_tree(model: pin.Model) -> _RneaTree | None:
    """:class:`_RneaTree` of ``model``, kept per model; None when the tree is not supported.

    Supported: the joints :func:`_kinematic_tree` accepts, and no rotor inertia (armature).
    """

    def make() -> _RneaTree | None:
        codes = _kinematic_tree(model)
        if codes is None or np.any(np.asarray(model.armature)):
            return None
        nj, parents = model.njoints, list(model.parents)
        code = [0, *codes]
        depth = [0] * nj
        for j in range(1, nj):
            depth[j] = depth[parents[j]] + 1
        levels = [[j for j in range(1, nj) if depth[j] == d] for d in range(1, max(depth) + 1)]
        slot = [0] * nj
        for joints in levels:
            for position, j in enumerate(joints):
                slot[j] = position
        up: list[list[int] | None] = []
        placement, placement_t, inertia, revolute, free_flyers = [], [], [], [], []
        for d, joints in enumerate(levels):
            up.append(None if d == 0 else [slot[parents[j]] for j in joints])
            matrices = np.array([model.jointPlacements[j].toActionMatrixInverse() for j in joints])
            placement.append(matrices)
            placement_t.append(np.ascontiguousarray(np.swapaxes(matrices, 1, 2)))
            inertia.append(np.array([model.inertias[j].matrix() for j in joints]))
            groups: list[tuple[int, slice | list[int], list[int], list[int]]] = []
            for axis in range(3):
                rows = [g for g, j in enumerate(joints) if code[j] == axis]
                if not rows:
                    continue
                sel: slice | list[int] = slice(None) if len(rows) == len(joints) else rows
                v_cols = [model.idx_vs[joints[g]] for g in rows]
                q_cols = [model.idx_qs[joints[g]] for g in rows]
                groups.append((axis, sel, v_cols, q_cols))
            revolute.append(groups)
            free_flyers.append(
                [(g, model.idx_vs[j]) for g, j in enumerate(joints) if code[j] == _FREE_FLYER]
            )
        return _RneaTree(up, placement, placement_t, inertia, revolute, free_flyers)

    return _remembered(_RNEA_TREES, model, make)


def _parents_of(values: np.ndarray, up: list[int]) -> np.ndarray:
    """``values[up]`` (a view when every joint has the same parent or its own row)."""
    if len(set(up)) == 1:
        return values[up[0] : up[0] + 1]
    if up == list(range(values.shape[0])):
        return values
    return values[up]


def _add_to_parents(parents: np.ndarray, children: np.ndarray, up: list[int]) -> None:
    """Add each row of ``children`` to the row ``up`` of ``parents``, in place."""
    if len(set(up)) == 1:
        parents[up[0]] += children.sum(axis=0)
    elif up == list(range(parents.shape[0])):
        parents += children
    else:
        np.add.at(parents, up, children)


def _rnea_vectorised(
    model: pin.Model,
    tree: _RneaTree,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    trig: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """M(q) qdd and H(q, qd) of every sample: one forward and one backward pass of RNEA.

    Spatial vectors ``(linear, angular)`` in each joint's own frame, as Pinocchio's RNEA: the
    joints of one depth of the tree together, the samples along the last axis. The forward
    pass carries, per body, its velocity V and two accelerations, one driven by qdd (``A_a =
    X A_a,parent + S qdd``) and one by the velocities (``A_b = X A_b,parent + V × S qd``); a
    body's forces are ``I A_a`` and ``I A_b + V ×* I V``. The backward pass sums them down
    the tree and projects them on the joints: M qdd from the first, H from the second (RNEA is
    linear in what drives it; G comes from the subtrees' masses). A revolute joint about a
    coordinate axis rotates two components of each vector; a free-flyer root's v and a are
    already its body's velocity and acceleration in its own frame.

    Args:
        model: the Pinocchio model.
        tree: ``_rnea_tree(model)``.
        q: configurations (N, nq).
        v: velocities (N, nv).
        a: accelerations (N, nv).
        trig: ``_joint_trig(q)`` when already computed.

    Returns:
        M qdd and H, (N, nv) each, N·m and N in Pinocchio's velocity layout.
    """
    n, nv = v.shape
    v_t, a_t = v.T, a.T
    cos_q, sin_q = trig if trig is not None else _joint_trig(q)
    depths = len(tree.up)
    motions: list[np.ndarray] = []  # per depth (k, 6, 3, N): V, A_a, A_b
    forces: list[np.ndarray] = []  # per depth (k, 6, 2, N): I A_a, I A_b + V ×* I V
    turns: list[list[tuple[np.ndarray, np.ndarray]]] = []  # per depth and group: cos, sin
    for d in range(depths):
        placement = tree.placement[d]
        k = placement.shape[0]
        up = tree.up[d]
        if up is None:
            motion = np.zeros((k, 6, 3, n))
        else:
            source = _parents_of(motions[d - 1], up)
            motion = np.matmul(placement, source.reshape(source.shape[0], 6, 3 * n))
            motion = motion.reshape(k, 6, 3, n)
        depth_turns = []
        for axis, sel, v_cols, q_cols in tree.revolute[d]:
            i, c = _MIXED_COLUMNS[axis]
            cos, sin = cos_q[q_cols][:, None, None, :], sin_q[q_cols][:, None, None, :]
            depth_turns.append((cos, sin))
            # into the joint's frame: rotate (linear and angular) by the joint angle
            x_i, x_c = motion[sel, i::3], motion[sel, c::3]  # (r, 2, 3, N) each
            new_i = cos * x_i + sin * x_c
            motion[sel, c::3] = cos * x_c - sin * x_i
            motion[sel, i::3] = new_i
            qd, qdd = v_t[v_cols][:, None, :], a_t[v_cols][:, None, :]
            motion[sel, 3 + axis, 0] += qd[:, 0]
            motion[sel, 3 + axis, 1] += qdd[:, 0]
            # V × (e_axis qd): (v × e qd, w × e qd); (x × e)_i = x_c, (x × e)_c = -x_i
            velocity = motion[sel, :, 0]  # (r, 6, N)
            motion[sel, i::3, 2] += qd * velocity[:, c::3]
            motion[sel, c::3, 2] -= qd * velocity[:, i::3]
        turns.append(depth_turns)
        for g, iv in tree.free_flyers[d]:
            motion[g, :, 0] = v_t[iv : iv + 6]
            motion[g, :, 1] = a_t[iv : iv + 6]
            motion[g, :, 2] = 0.0
        motions.append(motion)
        products = np.matmul(tree.inertia[d], motion.reshape(k, 6, 3 * n)).reshape(k, 6, 3, n)
        # V ×* h, h = I V the momentum: (w × h_lin, v × h_lin + w × h_ang)
        lin, ang = motion[:, :3, 0], motion[:, 3:, 0]
        h_lin, h_ang = products[:, :3, 0], products[:, 3:, 0]
        bias = products[:, :, 2]
        bias[:, :3] += _cross(ang, h_lin)
        bias[:, 3:] += _cross(lin, h_lin) + _cross(ang, h_ang)
        forces.append(products[:, :, 1:])

    inertial = np.empty((n, nv))
    nonlinear = np.empty((n, nv))
    for d in range(depths - 1, -1, -1):
        force = forces[d]
        for (axis, sel, v_cols, _), (cos, sin) in zip(tree.revolute[d], turns[d], strict=True):
            inertial[:, v_cols] = force[sel, 3 + axis, 0].T
            nonlinear[:, v_cols] = force[sel, 3 + axis, 1].T
            if d > 0:  # back into the placement frame
                i, c = _MIXED_COLUMNS[axis]
                f_i, f_c = force[sel, i::3], force[sel, c::3]
                new_i = cos * f_i - sin * f_c
                force[sel, c::3] = sin * f_i + cos * f_c
                force[sel, i::3] = new_i
        for g, iv in tree.free_flyers[d]:
            inertial[:, iv : iv + 6] = force[g, :, 0].T
            nonlinear[:, iv : iv + 6] = force[g, :, 1].T
        up = tree.up[d]
        if up is not None:
            k = force.shape[0]
            moved = np.matmul(tree.placement_t[d], force.reshape(k, 6, 2 * n))
            _add_to_parents(forces[d - 1], moved.reshape(k, 6, 2, n), up)
    return inertial, nonlinear


def _kinematics_loop(
    robot: Robot, q: np.ndarray, *, gravity: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Foot Jacobians, foot positions, centre of mass (and G), one Pinocchio pass per sample."""
    model = robot.model
    data = model.createData()
    n = q.shape[0]
    jac = np.empty((n, robot.n_legs, 3, model.nv))
    feet = np.empty((n, robot.n_legs, 3))
    com = np.empty((n, 3))
    generalized_gravity = np.empty((n, model.nv)) if gravity else None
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
        if generalized_gravity is not None:
            generalized_gravity[k] = pin.computeGeneralizedGravity(model, data, q[k])
    return jac, feet, com, generalized_gravity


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
    n_threads: int | None = DEFAULT_THREADS,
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
        n_threads: threads of Pinocchio's batched RNEA of the fast method; None computes
            M qdd and H with the vectorised RNEA in NumPy instead (one thread, all samples
            at once; :func:`hexdyn.analyze` does) for trees of a free-flyer root and
            axis-aligned revolute joints without armature, and on :data:`DEFAULT_THREADS`
            threads for other trees. 1 runs a plain loop (so
            do batches of fewer than 24 states, and Pinocchio builds without
            ``rneaInParallel``). Batches of at most :data:`LOOP_MAX_SAMPLES` states are
            computed state by state. On cores shared with other busy processes, 1 can be
            faster.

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
    if n_threads is not None and (
        isinstance(n_threads, bool) or not isinstance(n_threads, (int, np.integer)) or n_threads < 1
    ):
        raise InputError(f"n_threads must be a positive integer, got {n_threads!r}")
    q_arr, v_arr, a_arr = check_states(robot, q, v, a)
    model = robot.model
    n = q_arr.shape[0]
    codes = _kinematic_tree(model) if method == "fast" and n > LOOP_MAX_SAMPLES else None
    tree = _rnea_tree(model) if codes is not None and n_threads is None else None
    jac: np.ndarray | None = None  # dense, or the vectorised kinematics' blocks
    blocks: FootJacobianBlocks | None = None
    try:  # the Pinocchio calls
        if method == "reference":
            inertial, nonlinear, gravity, rnea = _inverse_dynamics_reference(
                model, q_arr, v_arr, a_arr
            )
            jac, feet, com, _ = _kinematics_loop(robot, q_arr)
        elif n <= LOOP_MAX_SAMPLES:
            inertial, nonlinear, gravity, rnea, jac, feet, com = _terms_loop(
                robot, q_arr, v_arr, a_arr
            )
        elif tree is None:
            rnea, no_acc = _inverse_dynamics_pair(
                model, q_arr, v_arr, a_arr, DEFAULT_THREADS if n_threads is None else int(n_threads)
            )
            if codes is None:
                jac, feet, com, loop_gravity = _kinematics_loop(robot, q_arr, gravity=True)
                gravity = np.asarray(loop_gravity)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ModelError(
            f"Pinocchio failed computing the dynamics terms of {model.name!r} "
            f"({method} method): {exc}"
        ) from exc
    trig = _joint_trig(q_arr) if codes is not None else None
    if codes is not None:
        blocks, feet, com, gravity = _kinematics_vectorised(robot, q_arr, codes, trig)
    if tree is not None:
        inertial, nonlinear = _rnea_vectorised(model, tree, q_arr, v_arr, a_arr, trig)
        rnea = inertial + nonlinear + gravity
    elif method == "fast" and n > LOOP_MAX_SAMPLES:
        inertial = rnea - no_acc
        nonlinear = no_acc - gravity
    return DynamicsTerms(
        inertial=inertial,
        nonlinear_h=nonlinear,
        gravity=gravity,
        rnea=rnea,
        foot_jacobians=jac,
        foot_positions_world=feet,
        com_world=com,
        method=method,
        foot_jacobian_blocks=blocks,
    )


__all__ = [
    "DEFAULT_THREADS",
    "LOOP_MAX_SAMPLES",
    "METHODS",
    "QUATERNION_NORM_TOL",
    "DynamicsTerms",
    "FootJacobianBlocks",
    "check_states",
    "compute_dynamics_terms",
]
