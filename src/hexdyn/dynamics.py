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

Every term comes from Pinocchio on the model's ``pinocchio.Data`` of the calling thread
(:mod:`hexdyn.model.scratch`): ``rnea``
(M qdd + H + G), the nonlinear effects (H + G) and ``computeGeneralizedGravity`` (G), hence
``M qdd = rnea - nonLinearEffects`` and ``H = nonLinearEffects - G``, and ``centerOfMass`` on
the joint placements the gravity pass leaves. A batch of
:data:`BATCH_MIN_SAMPLES` or more runs ``rnea`` and the nonlinear effects (``rnea`` at zero
acceleration) as one ``rneaInParallel`` call each, on one thread (the loop over the samples
in C++); G and the centre of mass stay per sample. The feet of the paper's 3R legs come from
their closed forms, for all samples at once (:mod:`hexdyn.foot_kinematics`); the other feet,
and every foot of a batch of fewer than
:data:`~hexdyn.foot_kinematics.CLOSED_FORM_MIN_SAMPLES` samples, from
``computeJointJacobians`` then ``getFrameJacobian`` (which also places the foot frame) in the
same loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from hexdyn.errors import InputError, ModelError
from hexdyn.foot_kinematics import (
    CLOSED_FORM_MIN_SAMPLES,
    closed_form_feet,
    feet_from_pinocchio,
    foot_plan,
)
from hexdyn.model.robot import Robot
from hexdyn.model.scratch import model_pool, pinocchio_data

QUATERNION_NORM_TOL = 1e-6
"""Largest accepted deviation of a base quaternion's norm from 1."""

_WORLD = pin.LOCAL_WORLD_ALIGNED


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
    if not surely_finite(forces) and not np.isfinite(forces).all():
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(forces))[0])
        raise InputError(f"foot_forces contains NaN or inf (at index {where})")
    return forces[None] if single else forces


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
    """

    inertial: np.ndarray
    nonlinear_h: np.ndarray
    gravity: np.ndarray
    rnea: np.ndarray
    foot_jacobians: np.ndarray
    foot_positions_world: np.ndarray
    com_world: np.ndarray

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

    @classmethod
    def _trusted(
        cls,
        inertial: np.ndarray,
        nonlinear_h: np.ndarray,
        gravity: np.ndarray,
        rnea: np.ndarray,
        foot_jacobians: np.ndarray,
        foot_positions_world: np.ndarray,
        com_world: np.ndarray,
    ) -> DynamicsTerms:
        """The terms of :func:`dynamics_pass`, whose shapes agree by construction, unchecked."""
        terms = object.__new__(cls)
        fields = terms.__dict__
        fields["inertial"], fields["nonlinear_h"], fields["gravity"] = (
            inertial,
            nonlinear_h,
            gravity,
        )
        fields["rnea"], fields["foot_jacobians"] = rnea, foot_jacobians
        fields["foot_positions_world"], fields["com_world"] = foot_positions_world, com_world
        return terms

    def __repr__(self) -> str:
        return f"DynamicsTerms(n_samples={self.n_samples}, nv={self.nv}, n_legs={self.n_legs})"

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
        return transpose_times(self.foot_jacobians, forces)

    def foot_jacobian_columns(self, start: int, stop: int) -> np.ndarray:
        """The columns ``start:stop`` of every foot Jacobian, (N, n_legs, 3, stop - start)."""
        return self.foot_jacobians[..., start:stop]


def transpose_times(foot_jacobians: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """``sum over legs of J_leg^T f_leg`` of every sample, (N, nv).

    Args:
        foot_jacobians: (N, n_legs, 3, nv).
        forces: checked foot forces, (N, n_legs, 3), N, world frame.
    """
    n, n_legs, _, nv = foot_jacobians.shape
    stacked = foot_jacobians.reshape(n, 3 * n_legs, nv)
    return np.matmul(forces.reshape(n, 1, 3 * n_legs), stacked)[:, 0]


# --------------------------------------------------------------------------- input checks
_DOT_MAX = 4096  # larger arrays: an elementwise test (a BLAS dot may start threads)
_ONES = np.ones(_DOT_MAX)
_ONES_OF_SIZE: dict[int, np.ndarray] = {}  # views of _ONES, by length, made on first use


def surely_finite(values: np.ndarray) -> bool:
    """True when every value of a contiguous float array is finite (and so is their sum).

    For the small arrays of a single state, one dot product with ones (NaN and inf propagate
    into it), much cheaper than an elementwise test and a reduction. False asks for the exact
    test: a value is not finite, or finite values sum beyond 1.8e308.
    """
    flat = values.ravel()
    size = flat.size
    if size > _DOT_MAX:
        return bool(np.isfinite(flat).all())
    ones = _ONES_OF_SIZE.get(size)
    if ones is None:
        ones = _ONES_OF_SIZE[size] = _ONES[:size]
    return math.isfinite(flat.dot(ones))


def surely_finite_pair(x: np.ndarray, y: np.ndarray) -> bool:
    """True when every value of two float arrays of one size is finite (v and a of a batch).

    For a single state's arrays, one dot product of the two, ``np.vdot`` (which, unlike
    ``dot``, raises no floating-point warning): a NaN or an inf in either makes it NaN or inf
    (an inf times zero is NaN). False asks for the exact test: a value is not finite, or
    finite products sum beyond 1.8e308.
    """
    if x.size > _DOT_MAX:
        return surely_finite(x) and surely_finite(y)
    return math.isfinite(np.vdot(x, y))


def _as_batch(x: object, name: str, width: int, what: str) -> np.ndarray:
    """``x`` as a C-contiguous float (N, width) array; one state (width,) becomes N = 1."""
    try:
        arr = np.asarray(x, dtype=float, order="C")
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array of shape (N, {width}): {exc}") from exc
    shape = arr.shape
    if shape == (width,):
        return arr[None]
    if len(shape) != 2 or shape[1] != width or shape[0] == 0:
        raise InputError(
            f"{name} must have shape (N, {width}) or ({width},) ({what} = {width}), got {shape}"
        )
    return arr


def _check_finite_states(*named: tuple[str, np.ndarray]) -> None:
    """InputError naming the first (name, (N, width) array) that holds NaN or inf."""
    for name, arr in named:
        if not np.isfinite(arr).all():
            sample, index = (int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            raise InputError(
                f"{name} contains NaN or inf (sample {sample}, index {index}: "
                f"{arr[sample, index]})"
            )


_ONES_4 = np.ones(4)
# the squared norms of the accepted quaternions: |norm - 1| <= QUATERNION_NORM_TOL
_NORM_SQUARED = ((1.0 - QUATERNION_NORM_TOL) ** 2, (1.0 + QUATERNION_NORM_TOL) ** 2)
# a single state's squared norm summed in Python floats may differ from the array test's in
# its last bits: only one this far inside the bounds is accepted without the array test
_NORM_SQUARED_INSIDE = (_NORM_SQUARED[0] + 1e-12, _NORM_SQUARED[1] - 1e-12)


@dataclass(frozen=True)
class _StateLayout:
    """What the state checks read of a robot's model, read once per robot.

    Attributes:
        nq: dimension of the configuration.
        nv: dimension of the velocity.
        quaternions: (joint name, first q index) of every unit-quaternion block of q.
    """

    nq: int
    nv: int
    quaternions: tuple[tuple[str, int], ...]


def _state_layout(robot: Robot) -> _StateLayout:
    """The robot's :class:`_StateLayout`, kept with the robot."""
    layout: _StateLayout = robot.derived("state_layout", lambda: _read_state_layout(robot.model))
    return layout


def _read_state_layout(model: pin.Model) -> _StateLayout:
    return _StateLayout(model.nq, model.nv, tuple(_find_quaternion_starts(model)))


def _find_quaternion_starts(model: pin.Model) -> list[tuple[str, int]]:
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
    layout = _state_layout(robot)
    nv = layout.nv
    q_arr = _as_batch(q, "q", layout.nq, "nq")
    v_arr = _as_batch(v, "v", nv, "nv")
    a_arr = _as_batch(a, "a", nv, "nv")
    n = q_arr.shape[0]
    if v_arr.shape[0] != n or a_arr.shape[0] != n:
        name, arr = ("v", v_arr) if v_arr.shape[0] != n else ("a", a_arr)
        raise InputError(
            f"{name} has {arr.shape[0]} samples but q has {n}: {name} must have shape "
            f"({n}, {nv}), got {arr.shape}"
        )
    if not (surely_finite(q_arr) and surely_finite_pair(v_arr, a_arr)):
        _check_finite_states(("q", q_arr), ("v", v_arr), ("a", a_arr))
    for joint, start in layout.quaternions:
        if n == 1:  # one state: its quaternion's squared norm in Python floats, no array test
            x, y, z, w = q_arr[0, start : start + 4].tolist()
            if _NORM_SQUARED_INSIDE[0] < x * x + y * y + z * z + w * w < _NORM_SQUARED_INSIDE[1]:
                continue
        squared = np.square(q_arr[:, start : start + 4]) @ _ONES_4  # squared norms, (N,)
        if np.count_nonzero((squared < _NORM_SQUARED[0]) | (squared > _NORM_SQUARED[1])):
            norms = np.sqrt(squared)
            sample = int(np.argmax(np.abs(norms - 1.0) > QUATERNION_NORM_TOL))
            raise InputError(
                f"q[{sample}, {start}:{start + 4}] (quaternion of joint {joint!r}) has norm "
                f"{norms[sample]:.9f}, expected 1 within {QUATERNION_NORM_TOL:g}; normalise it "
                "(pinocchio.normalize)"
            )
    return q_arr, v_arr, a_arr


# --------------------------------------------------------------------------- Pinocchio pass
BATCH_MIN_SAMPLES = CLOSED_FORM_MIN_SAMPLES
"""Fewest samples whose RNEA and nonlinear effects run as one ``rneaInParallel`` call each.

Smaller batches (a single state's query) call ``rnea`` and ``nonLinearEffects`` once per
sample, which costs less than the batch call's setup.
"""


def rnea_rows(model: pin.Model, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Pinocchio's ``rnea`` (M qdd + H + G) of every sample, (N, nv).

    One ``rneaInParallel`` call for :data:`BATCH_MIN_SAMPLES` or more samples, else ``rnea``
    per sample; the states are taken as given (a caller's own, already checked motion).

    Args:
        model: the Pinocchio model.
        q: configurations, (N, nq).
        v: velocities, (N, nv).
        a: accelerations, (N, nv).
    """
    q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
    out = np.empty((len(q), model.nv))
    if len(q) >= BATCH_MIN_SAMPLES:
        pin.rneaInParallel(1, model_pool(model), q.T, v.T, a.T, out.T)
    else:
        data = pinocchio_data(model)
        for k in range(len(q)):
            out[k] = pin.rnea(model, data, q[k], v[k], a[k])
    return out


def _outputs(n: int, nv: int, n_legs: int) -> list[np.ndarray]:
    """The arrays a pass of ``n`` samples fills, (n, ...) each.

    RNEA, nonlinear effects, G, foot Jacobians (zero: the closed forms fill only their
    columns), foot positions, centre of mass.
    """
    return [
        np.empty((n, nv)),
        np.empty((n, nv)),
        np.empty((n, nv)),
        np.zeros((n, n_legs, 3, nv)),
        np.zeros((n, n_legs, 3)),
        np.zeros((n, 3)),
    ]


def dynamics_pass(
    robot: Robot,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    *,
    check_finite: bool = True,
    placements: bool = True,
) -> DynamicsTerms:
    """Every term of states checked by :func:`check_states`, from Pinocchio.

    A batch of :data:`BATCH_MIN_SAMPLES` or more runs ``rnea`` and the nonlinear effects
    (``rnea`` at zero acceleration) as one ``rneaInParallel`` call each, on one thread; a
    smaller one calls ``rnea`` and ``nonLinearEffects`` per sample. Then, per sample,
    ``computeGeneralizedGravity`` (which places the joints), ``centerOfMass`` on those
    placements, and for the feet Pinocchio places
    (:func:`~hexdyn.foot_kinematics.feet_from_pinocchio`) ``computeJointJacobians`` and
    ``getFrameJacobian``; the closed-form feet
    (:func:`~hexdyn.foot_kinematics.closed_form_feet`) are filled for the whole batch at once.

    Args:
        robot: the robot.
        q: configurations, (N, nq), C-contiguous float.
        v: velocities, (N, nv), C-contiguous float.
        a: accelerations, (N, nv), C-contiguous float.
        check_finite: check that every term is finite; False for a caller that checks what
            it makes of them (:func:`check_terms_finite` then names the culprit).
        placements: compute the foot positions and the centre of mass; False leaves them
            zero (a caller that needs the torques only).

    Raises:
        InputError: a term is not finite (the message names the input that overflows it).
        ModelError: Pinocchio fails on the robot's model.
    """
    model = robot.model
    data = pinocchio_data(model)
    n, nv = v.shape
    plan = foot_plan(robot)
    numeric = feet_from_pinocchio(plan, n)  # (leg index, frame) of the feet Pinocchio places
    outputs = _outputs(n, nv, len(robot.legs))
    rnea, nle, gravity, jacobians, positions, com = outputs
    frame_placements = data.oMf if placements else None
    batch = n >= BATCH_MIN_SAMPLES
    try:
        if batch:
            pool = model_pool(model)
            pin.rneaInParallel(1, pool, q.T, v.T, a.T, rnea.T)
            pin.rneaInParallel(1, pool, q.T, v.T, np.zeros(v.shape).T, nle.T)
        for k in range(n):
            q_k = q[k]
            if not batch:
                v_k = v[k]
                rnea[k] = pin.rnea(model, data, q_k, v_k, a[k])
                nle[k] = pin.nonLinearEffects(model, data, q_k, v_k)
            gravity[k] = pin.computeGeneralizedGravity(model, data, q_k)  # places the joints
            if numeric:
                pin.computeJointJacobians(model, data, q_k)
                jacobians_k = jacobians[k]
                for i, frame in numeric:
                    # getFrameJacobian places the frame (data.oMf) from the joints
                    jacobians_k[i] = pin.getFrameJacobian(model, data, frame, _WORLD)[:3]
            if frame_placements is not None:
                positions_k = positions[k]
                for i, frame in numeric:
                    positions_k[i] = frame_placements[frame].translation
                com[k] = pin.centerOfMass(model, data, pin.POSITION, False)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise ModelError(
            f"Pinocchio failed computing the dynamics terms of {model.name!r}: {exc}"
        ) from exc
    closed_form_feet(plan, q, jacobians, positions)
    inertial = np.subtract(rnea, nle)
    nonlinear = np.subtract(nle, gravity)
    terms = DynamicsTerms._trusted(inertial, nonlinear, gravity, rnea, jacobians, positions, com)
    # finite terms of beyond 1e308 overflow M qdd or H
    if check_finite and not all(
        surely_finite(output) for output in (*outputs, inertial, nonlinear)
    ):
        check_terms_finite(terms, q, v, a)
    return terms


def check_terms_finite(terms: DynamicsTerms, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    """InputError naming the input behind the first term of ``terms`` that is not finite.

    Args:
        terms: the terms of the states ``q``, ``v``, ``a`` (N samples).
        q: configurations, (N, nq).
        v: velocities, (N, nv).
        a: accelerations, (N, nv).
    """
    _check_finite(
        terms.rnea, terms.nonlinear_h + terms.gravity, terms.gravity, terms.foot_jacobians,
        terms.foot_positions_world, terms.com_world, q, v, a,
    )
    _check_finite(
        terms.inertial, terms.nonlinear_h, terms.gravity, terms.foot_jacobians,
        terms.foot_positions_world, terms.com_world, q, v, a,
    )


def _check_finite(
    motion: np.ndarray,
    velocity: np.ndarray,
    gravity: np.ndarray,
    jacobians: np.ndarray,
    positions: np.ndarray,
    com: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
) -> None:
    """InputError naming the input behind the first array that is not finite.

    G, the Jacobians, the feet and the centre of mass depend on ``q`` alone; the velocity
    terms (the nonlinear effects, or H) on ``q`` and ``v``; the motion terms (RNEA, or M qdd)
    on ``a`` too.
    """
    for name, array, culprit, states in (
        ("G", gravity, "q", q),
        ("the foot Jacobians", jacobians, "q", q),
        ("the foot positions", positions, "q", q),
        ("the centre of mass", com, "q", q),
        ("H", velocity, "v", v),
        ("M qdd", motion, "a", a),
    ):
        bad = ~np.isfinite(array.reshape(len(array), -1)).all(axis=1)
        if bad.any():
            sample = int(np.argmax(bad))
            largest = float(np.abs(states[sample]).max())
            raise InputError(
                f"{name} of sample {sample} is not finite: {culprit} (largest magnitude "
                f"{largest:.3g} there) overflows the dynamics; pass states of a physical size"
            )


def compute_dynamics_terms(
    robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> DynamicsTerms:
    """The dynamics terms M qdd, H, G and the foot Jacobians of a batch of states.

    Args:
        robot: the robot.
        q: configurations, (N, nq) or one (nq,): [x, y, z (m), qx, qy, qz, qw, joints (rad)].
        v: velocities, (N, nv) or (nv,): [linear (m/s), angular (rad/s), both in the base
            frame, joints (rad/s)].
        a: accelerations, (N, nv) or (nv,), the time derivative of ``v``, m/s^2 and rad/s^2.

    Returns:
        The :class:`DynamicsTerms`, N samples (N = 1 for a single state).

    Raises:
        InputError: ``q``, ``v`` or ``a`` has the wrong shape, the sample counts differ, a value
            is NaN or inf, a quaternion is not of unit norm, or a term is not finite (a
            velocity or acceleration so large that the dynamics overflow).
        ModelError: Pinocchio fails on the robot's model (its message is included).
    """
    states = check_states(robot, q, v, a)
    with np.errstate(invalid="ignore", over="ignore"):  # an overflow is an InputError
        return dynamics_pass(robot, *states)


__all__ = ["DynamicsTerms", "compute_dynamics_terms"]
