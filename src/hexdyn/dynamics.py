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
* ``"fast"``: for trees of free-flyer children of the universe and revolute joints about a
  coordinate axis of their frame, without armature, a compiled kernel
  (:mod:`hexdyn.dynamics_kernel`, numba, one thread) loops over the samples and the joints:
  per sample the forward kinematics, one forward and one backward pass of a recursive
  Newton-Euler algorithm with three force channels (driven by qdd alone: M qdd; by the
  velocities alone: H; by gravity alone: G), the foot positions and Jacobians and the centre
  of mass (``n_threads=None``, as :func:`hexdyn.analyze` asks). The model is described once
  per model and robot in flat arrays. Otherwise two inverse-dynamics passes, RNEA(q, v, a)
  and RNEA(q, v, 0), are batched with ``pinocchio.rneaInParallel`` where the installed
  Pinocchio has it (a loop otherwise): ``M qdd = RNEA(q, v, a) - RNEA(q, v, 0)`` and ``H =
  RNEA(q, v, 0) - G``, with G and the kinematics from the same kernel on such trees (with or
  without armature) and from a Pinocchio loop (``computeGeneralizedGravity``) for other joint
  types. Batches of at most :data:`LOOP_MAX_SAMPLES` states (a single torque query) skip the
  batching, whose fixed cost would dominate: one Pinocchio pass per state (RNEA, nonlinear
  effects, generalized gravity, joint Jacobians).
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable, Iterator
from contextlib import contextmanager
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
"""Largest batch the fast method computes state by state instead of batched."""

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
        columns = np.concatenate([self.joint_columns.ravel(), self.base_columns.ravel()])
        if columns.size and not np.issubdtype(columns.dtype, np.integer):
            raise InputError(
                f"FootJacobianBlocks column indices must be integers, got {columns.dtype}"
            )
        if columns.size and int(columns.min()) < -1:
            raise InputError(
                "FootJacobianBlocks column indices must be >= -1 (-1 pads a short chain), got "
                f"{int(columns.min())}"
            )
        # the largest v index named, -1 for none: the J^T f sum and dense need nv above it
        object.__setattr__(self, "_max_column", int(columns.max()) if columns.size else -1)

    @property
    def max_column(self) -> int:
        """The largest v index of a column, -1 if there is none; ``nv`` must exceed it."""
        return int(self.__dict__["_max_column"])

    def _check_nv(self, nv: int) -> None:
        """InputError unless every column index is below ``nv``."""
        if not (isinstance(nv, (int, np.integer)) and nv > self.max_column):
            raise InputError(
                f"FootJacobianBlocks name column {self.max_column}, beyond nv = {nv}: pass "
                "the nv of the model the blocks were computed for"
            )

    def _pairs(self) -> list[tuple[int, int, int, bool]]:
        """(leg, block column, v index, base?) of every real column."""
        out = []
        for base, columns in ((False, self.joint_columns), (True, self.base_columns)):
            for leg, row in enumerate(columns):
                out += [(leg, c, int(iv), base) for c, iv in enumerate(row) if iv >= 0]
        return out

    def dense(self, nv: int) -> np.ndarray:
        """The full foot Jacobians, (N, n_legs, 3, nv).

        Raises:
            InputError: a column index is not below ``nv``.
        """
        self._check_nv(nv)
        out = np.zeros((self.joints.shape[0], self.joints.shape[1], 3, nv))
        for leg, c, iv, base in self._pairs():
            out[:, leg, :, iv] = (self.base if base else self.joints)[:, leg, :, c]
        return out

    def _sum_transpose_times(self, forces: np.ndarray, nv: int) -> np.ndarray:
        """``sum over legs of J_leg^T f_leg``, (N, nv), of checked foot forces (N, n_legs, 3), N.

        Summed sample by sample in compiled code (:mod:`hexdyn.torque_kernel`), over the real
        columns only; ``nv`` must exceed :attr:`max_column` (unchecked here).
        """
        from hexdyn.torque_kernel import add_transpose_times

        out = np.zeros((forces.shape[0], nv))
        for block, columns in ((self.joints, self.joint_columns), (self.base, self.base_columns)):
            if columns.shape[1]:
                add_transpose_times(block, columns, forces, out)
        return out


def checked_foot_forces(
    foot_forces: object, n: int, n_legs: int, *, single: bool = False
) -> np.ndarray:
    """Foot forces as a finite float (n, n_legs, 3) array, N, world frame; else InputError.

    Args:
        foot_forces: the forces, (n, n_legs, 3); with ``single``, one state's (n_legs, 3).
        n: number of samples.
        n_legs: number of legs.
        single: the forces of one state, returned as (1, n_legs, 3).
    """
    expected = (n_legs, 3) if single else (n, n_legs, 3)
    try:
        forces = np.asarray(foot_forces, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"foot_forces must be a numeric array of shape {expected}: {exc}") from exc
    if forces.shape != expected:
        what = "one state" if single else f"{n} samples"
        raise InputError(
            f"foot_forces must have shape {expected} ({what}, {n_legs} legs, xyz), "
            f"got {forces.shape}"
        )
    finite = np.isfinite(forces)
    if not finite.all():
        where = tuple(int(i) for i in np.argwhere(~finite)[0])
        raise InputError(f"foot_forces contains NaN or inf (at index {where})")
    return forces[None] if single else forces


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
            only ``foot_jacobian_blocks`` is given (the fast method's compiled kinematics),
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
            if blocks.max_column >= nv:
                raise InputError(
                    f"DynamicsTerms.foot_jacobian_blocks name column {blocks.max_column}, "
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

        Raises:
            InputError: ``foot_forces`` is not (N, n_legs, 3) or holds NaN or inf.
        """
        forces = checked_foot_forces(foot_forces, self.n_samples, self.n_legs)
        blocks = self.foot_jacobian_blocks
        if blocks is not None:  # their columns were checked against nv on construction
            return blocks._sum_transpose_times(forces, self.nv)
        return np.einsum("nlkv,nlk->nv", self.foot_jacobians, forces)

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
    rnea = np.empty((q.shape[0], model.nv))
    nle = np.empty_like(rnea)
    for k in range(q.shape[0]):
        rnea[k] = pin.rnea(model, data, q[k], v[k], a[k])
        nle[k] = pin.nonLinearEffects(model, data, q[k], v[k])
    jac, feet, com, gravity = _kinematics_loop(robot, q, gravity=True)
    assert gravity is not None
    return rnea - nle, nle - gravity, gravity, rnea, jac, feet, com


# --------------------------------------------------------------------------- compiled kernel
_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
_FREE_FLYER = -1


_KINEMATIC_TREES: dict[int, tuple[weakref.ref, Any]] = {}


def _kinematic_tree(model: pin.Model) -> tuple[int, ...] | None:
    """Per joint 1..njoints-1, its code in the compiled kernel; None if a joint has none.

    Codes: the axis index 0, 1 or 2 of a revolute joint about a coordinate axis of its frame,
    ``_FREE_FLYER`` for a free-flyer child of the universe. None too for a model without
    joints (the kernel needs at least one body). Kept per model.
    """

    def make() -> tuple[int, ...] | None:
        if model.njoints <= 1:  # no joint: nothing for the kernel to walk
            return None
        codes = []
        for j in range(1, model.njoints):
            kind = model.joints[j].shortname()
            if kind in _AXES:
                codes.append(_AXES[kind])
            elif kind == "JointModelFreeFlyer" and model.parents[j] == 0:
                codes.append(_FREE_FLYER)
            else:
                return None
        return tuple(codes)

    return _remembered(_KINEMATIC_TREES, model, make)


@dataclass(frozen=True, eq=False)
class _KernelTree:
    """A model's joints as flat arrays, the tree :mod:`hexdyn.dynamics_kernel` walks.

    Joints 1 .. njoints-1 of Pinocchio become bodies 0 .. nb-1 (nb = njoints - 1, the world
    left out), in Pinocchio's order: a parent before its children.

    Attributes:
        parent: each body's parent body, -1 for the world, (nb,) int64.
        code: the joint's code from :func:`_kinematic_tree`, (nb,) int64.
        idx_q: the joint's first configuration index, (nb,) int64.
        idx_v: the joint's first velocity index, (nb,) int64.
        placement_rotation: the joint frame's rotation in its parent's frame, (nb, 3, 3).
        placement_translation: the joint frame's origin in its parent's frame, m, (nb, 3).
        placement_identity: whether ``placement_rotation`` is exactly the identity, (nb,) bool.
        mass: the body's mass, kg, (nb,).
        lever: the body's centre of mass in its joint's frame, m, (nb, 3).
        inertia_com: the body's rotational inertia about its centre of mass, joint-frame
            axes, kg m^2, (nb, 3, 3).
    """

    parent: np.ndarray
    code: np.ndarray
    idx_q: np.ndarray
    idx_v: np.ndarray
    placement_rotation: np.ndarray
    placement_translation: np.ndarray
    placement_identity: np.ndarray
    mass: np.ndarray
    lever: np.ndarray
    inertia_com: np.ndarray


_KERNEL_TREES: dict[int, tuple[weakref.ref, Any]] = {}


def _kernel_tree(model: pin.Model, codes: tuple[int, ...]) -> _KernelTree:
    """The :class:`_KernelTree` of a model whose joints have the given codes, kept per model."""

    def make() -> _KernelTree:
        joints = range(1, model.njoints)
        placements = [model.jointPlacements[j] for j in joints]
        inertias = [model.inertias[j] for j in joints]
        rotations = np.array([placement.rotation for placement in placements], dtype=float)
        return _KernelTree(
            parent=np.array([model.parents[j] - 1 for j in joints], dtype=np.int64),
            code=np.array(codes, dtype=np.int64),
            idx_q=np.array([model.idx_qs[j] for j in joints], dtype=np.int64),
            idx_v=np.array([model.idx_vs[j] for j in joints], dtype=np.int64),
            placement_rotation=np.ascontiguousarray(rotations),
            placement_translation=np.array(
                [placement.translation for placement in placements], dtype=float
            ),
            placement_identity=np.array([np.array_equal(r, np.eye(3)) for r in rotations]),
            mass=np.array([inertia.mass for inertia in inertias], dtype=float),
            lever=np.array([inertia.lever for inertia in inertias], dtype=float),
            inertia_com=np.array([inertia.inertia for inertia in inertias], dtype=float),
        )

    return _remembered(_KERNEL_TREES, model, make)


def _rnea_tree(model: pin.Model) -> _KernelTree | None:
    """The :class:`_KernelTree` of a model the compiled RNEA takes, else None.

    Taken: the joints :func:`_kinematic_tree` accepts, and no rotor inertia (armature).
    """
    codes = _kinematic_tree(model)
    if codes is None or np.any(np.asarray(model.armature)):
        return None
    return _kernel_tree(model, codes)


@dataclass(frozen=True, eq=False)
class _KernelFeet:
    """A robot's foot frames and their chains, as :mod:`hexdyn.dynamics_kernel` reads them.

    Bodies are numbered as in :class:`_KernelTree` (Pinocchio joint id - 1).

    Attributes:
        foot_body: the body each foot frame is attached to, -1 for the world, (n_legs,) int64.
        foot_offset: the foot frame's origin in that body's joint frame, m, (n_legs, 3).
        chain_body: each leg's revolute joints from the root to the foot (the block columns of
            :class:`FootJacobianBlocks`), -1 padding, (n_legs, n_chain) int64.
        flyer_body: the free flyer carrying each leg, -1 for none, (n_legs,) int64.
        joint_columns: the v index of each chain column, -1 padding, (n_legs, n_chain).
        base_columns: the v indices of each leg's free flyer, (n_legs, n_base), n_base = 6 or 0.
    """

    foot_body: np.ndarray
    foot_offset: np.ndarray
    chain_body: np.ndarray
    flyer_body: np.ndarray
    joint_columns: np.ndarray
    base_columns: np.ndarray


def _kernel_feet(robot: Robot, codes: tuple[int, ...]) -> _KernelFeet:
    """The :class:`_KernelFeet` of a robot whose joints have the given codes."""
    model = robot.model
    code = [0, *codes]  # by joint id
    frames = [model.frames[leg.foot_frame_id] for leg in robot.legs]
    foot_joint = [int(frame.parentJoint) for frame in frames]
    chains = [list(model.supports[j])[1:] for j in foot_joint]
    flyers = [[j for j in chain if code[j] == _FREE_FLYER] for chain in chains]
    revolute = [[j for j in chain if code[j] != _FREE_FLYER] for chain in chains]
    n_legs = len(frames)
    n_chain = max(len(chain) for chain in revolute)
    chain_body = np.full((n_legs, n_chain), -1, dtype=np.int64)
    joint_columns = np.full((n_legs, n_chain), -1, dtype=np.intp)
    for leg_index, chain in enumerate(revolute):
        chain_body[leg_index, : len(chain)] = [j - 1 for j in chain]
        joint_columns[leg_index, : len(chain)] = [model.idx_vs[j] for j in chain]
    flyer_body = np.array([chain[0] - 1 if chain else -1 for chain in flyers], dtype=np.int64)
    n_base = 6 if np.any(flyer_body >= 0) else 0
    base_columns = np.full((n_legs, n_base), -1, dtype=np.intp)
    for leg_index, body in enumerate(flyer_body):
        if n_base and body >= 0:
            start = model.idx_vs[int(body) + 1]
            base_columns[leg_index] = np.arange(start, start + 6)
    return _KernelFeet(
        foot_body=np.array([j - 1 for j in foot_joint], dtype=np.int64),
        foot_offset=np.array([frame.placement.translation for frame in frames], dtype=float),
        chain_body=chain_body,
        flyer_body=flyer_body,
        joint_columns=joint_columns,
        base_columns=base_columns,
    )


def _compiled_terms(
    robot: Robot,
    codes: tuple[int, ...],
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    *,
    with_motion: bool,
) -> tuple[
    tuple[np.ndarray, np.ndarray, np.ndarray] | None,
    np.ndarray,
    FootJacobianBlocks,
    np.ndarray,
    np.ndarray,
]:
    """The terms of every sample, from the compiled :mod:`hexdyn.dynamics_kernel`.

    Args:
        robot: the robot; its model's joints have the codes ``codes``.
        codes: ``_kinematic_tree(robot.model)``.
        q: configurations (N, nq), C-contiguous.
        v: velocities (N, nv), C-contiguous.
        a: accelerations (N, nv), C-contiguous.
        with_motion: compute M qdd and H too; else only G and the kinematics (for a tree with
            armature, whose M qdd and H come from Pinocchio).

    Returns:
        (M qdd, H, M qdd + H + G), (N, nv) each, or None without ``with_motion``; G (N, nv);
        all N·m and N in Pinocchio's velocity layout. Then the foot Jacobians' nonzero columns
        (:class:`FootJacobianBlocks`), the foot positions (N, n_legs, 3), m, world, and the
        centre of mass (N, 3), m, world.
    """
    from hexdyn import dynamics_kernel

    model = robot.model
    tree = _kernel_tree(model, codes)
    layout: _KernelFeet = per_robot(
        robot, "dynamics_kernel_feet", lambda: _kernel_feet(robot, codes)
    )
    n, nv = v.shape
    n_legs, n_chain = layout.chain_body.shape
    n_base = layout.base_columns.shape[1]
    gravity = np.empty((n, nv))
    inertial, nonlinear, rnea = (
        (np.empty((n, nv)), np.empty((n, nv)), np.empty((n, nv)))
        if with_motion
        else (gravity, gravity, gravity)  # neither read nor written
    )
    feet = np.empty((n, n_legs, 3))
    com = np.empty((n, 3))
    jac_joints = np.empty((n, n_legs, 3, n_chain))
    jac_base = np.empty((n, n_legs, 3, n_base))
    dynamics_kernel.dynamics_terms(
        tree.parent,
        tree.code,
        tree.idx_q,
        tree.idx_v,
        tree.placement_rotation,
        tree.placement_translation,
        tree.placement_identity,
        tree.mass,
        tree.lever,
        tree.inertia_com,
        np.array(model.gravity.linear, dtype=float),
        layout.foot_body,
        layout.foot_offset,
        layout.chain_body,
        layout.flyer_body,
        q,
        v,
        a,
        with_motion,
        inertial,
        nonlinear,
        gravity,
        rnea,
        feet,
        com,
        jac_joints,
        jac_base,
    )
    blocks = FootJacobianBlocks(
        joints=jac_joints,
        joint_columns=layout.joint_columns,
        base=jac_base,
        base_columns=layout.base_columns,
    )
    motion = (inertial, nonlinear, rnea) if with_motion else None
    return motion, gravity, blocks, feet, com


def _kinematics_loop(
    robot: Robot, q: np.ndarray, *, gravity: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Foot Jacobians, foot positions, centre of mass (and G), one Pinocchio pass per sample."""
    model = robot.model
    data = _cached_data(model)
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
    data = _cached_data(model)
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


@contextmanager
def _pinocchio_errors(model: pin.Model, method: str) -> Iterator[None]:
    """Pinocchio's failures (RuntimeError, ValueError, TypeError) as a :class:`ModelError`."""
    try:
        yield
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ModelError(
            f"Pinocchio failed computing the dynamics terms of {model.name!r} "
            f"({method} method): {exc}"
        ) from exc


def _fast_batch(
    robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, n_threads: int | None
) -> tuple[
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray,
    np.ndarray | None,
    FootJacobianBlocks | None,
    np.ndarray,
    np.ndarray,
]:
    """The fast method on a batch of more than :data:`LOOP_MAX_SAMPLES` checked states.

    Returns:
        inertial, nonlinear_h, gravity, rnea (N, nv); the dense foot Jacobians or None, their
        blocks or None (one of the two); foot positions (N, n_legs, 3); centre of mass (N, 3).
    """
    model = robot.model
    codes = _kinematic_tree(model)
    if codes is not None and n_threads is None and _rnea_tree(model) is not None:
        motion, gravity, blocks, feet, com = _compiled_terms(
            robot, codes, q, v, a, with_motion=True
        )
        assert motion is not None
        inertial, nonlinear, rnea = motion
        return inertial, nonlinear, gravity, rnea, None, blocks, feet, com
    jac: np.ndarray | None = None
    blocks_or_none: FootJacobianBlocks | None = None
    with _pinocchio_errors(model, "fast"):
        rnea, no_acc = _inverse_dynamics_pair(
            model, q, v, a, DEFAULT_THREADS if n_threads is None else int(n_threads)
        )
        if codes is None:
            jac, feet, com, loop_gravity = _kinematics_loop(robot, q, gravity=True)
            assert loop_gravity is not None
            gravity = loop_gravity
    if codes is not None:
        _, gravity, blocks_or_none, feet, com = _compiled_terms(
            robot, codes, q, v, a, with_motion=False
        )
    return rnea - no_acc, no_acc - gravity, gravity, rnea, jac, blocks_or_none, feet, com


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
        method: ``"fast"`` (compiled or batched RNEA, compiled kinematics) or ``"reference"``
            (CRBA, generalized gravity, nonlinear effects and frame Jacobians sample by
            sample).
        n_threads: threads of Pinocchio's batched RNEA of the fast method. None computes
            every term with the compiled kernel instead (:mod:`hexdyn.dynamics_kernel`, one
            thread, all samples in one call; :func:`hexdyn.analyze` does) for trees of a
            free-flyer root and revolute joints about a coordinate axis, without armature,
            and with Pinocchio on :data:`DEFAULT_THREADS` threads for other trees. 1 runs a
            plain loop (so do batches of fewer than 24 states, and Pinocchio builds without
            ``rneaInParallel``). With an integer, G and the kinematics still come from the
            kernel where the joints allow it. Batches of at most :data:`LOOP_MAX_SAMPLES`
            states are computed state by state with Pinocchio. On cores shared with other
            busy processes, 1 can be faster than 2. The kernel is compiled on its first use
            (a few seconds, once: the machine code is cached on disk next to the module).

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
    blocks: FootJacobianBlocks | None = None  # the compiled kinematics' Jacobians
    jac: np.ndarray | None = None  # else the dense ones
    if method == "reference":
        with _pinocchio_errors(robot.model, method):
            inertial, nonlinear, gravity, rnea = _inverse_dynamics_reference(
                robot.model, q_arr, v_arr, a_arr
            )
            jac, feet, com, _ = _kinematics_loop(robot, q_arr)
    elif q_arr.shape[0] <= LOOP_MAX_SAMPLES:
        with _pinocchio_errors(robot.model, method):
            inertial, nonlinear, gravity, rnea, jac, feet, com = _terms_loop(
                robot, q_arr, v_arr, a_arr
            )
    else:
        inertial, nonlinear, gravity, rnea, jac, blocks, feet, com = _fast_batch(
            robot, q_arr, v_arr, a_arr, n_threads
        )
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
    "checked_foot_forces",
    "compute_dynamics_terms",
]
