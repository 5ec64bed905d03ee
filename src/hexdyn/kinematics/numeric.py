"""Numeric leg kinematics: any serial chain of one-DoF joints, IK by damped least squares.

:class:`NumericLeg` has the interface of :class:`hexdyn.kinematics.DHLeg` (``ik``, ``fk``,
``fk_body``, ``jacobian``, ``jdot_qdot``, ``body_to_leg``, ``leg_to_body``, ``leg``,
``lower_rad``, ``upper_rad``, ``hip_position_body``, ``hip_rotation_body``), so the motion planner
uses either. It serves every leg that is not a 3R leg of the paper's DH pattern: mammal-like legs
(abduction about x, flexion and knee about y), prismatic joints, legs of 2 or 4 joints.

Kinematics. The chain is read once from the Pinocchio model (:meth:`LegChain.from_model`): each
joint's placement in its parent joint's frame, its axis and kind (revolute or prismatic), and the
foot frame's placement in the last joint's frame. Forward kinematics, Jacobians and ``J' qd`` are
then evaluated in NumPy, vectorised over samples, in the *leg frame*: the first joint's frame at
zero angle, placed in the body frame at ``hip_position_body``, ``hip_rotation_body``.

Inverse kinematics. Levenberg-Marquardt damped least squares, ``dq = J^T (J J^T + lambda I)^-1 e``,
with the damping lowered after a step that reduces the foot error and raised after one that does
not, so it is a Gauss-Newton step (quadratic convergence) near a solution and a short gradient
step far from one. Joint limits are respected by projection (joints at a bound that the step
would push out are frozen for that step). All targets iterate together; a target that fails from
the seed is retried from the solution of the previous target (a trajectory's previous sample).

Branches. The seed is the leg's *nominal* joint angles (``seed_rad``): the leg map's
``joints_rad``; else the neutral pose moved inside the joint limits; where the neutral pose is a
stretched, singular leg (Solo's or ANYmal's straight legs), its knee is bent towards the trunk's
centre (the X stance of those robots). ``branch="knee_up"`` (the default, the name DHLeg uses for
the paper's branch) is the nominal branch; ``"knee_down"`` the other one, seeded with the last
joint reflected about its straight-leg angle.

Legs that are not 3-DoF. ``ik``, ``fk`` and ``jacobian`` work for any number of joints n: the
Jacobian is (3, n); a 2-DoF leg reaches only a surface (a target off it is unreachable by its
distance to it); a 4-DoF leg is redundant and takes the solution nearest its seed. The motion
planner needs a square Jacobian (3 joints).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from hexdyn.errors import (
    ConvergenceError,
    InputError,
    JointLimitError,
    ModelError,
    UnreachableTarget,
)
from hexdyn.kinematics.frame import LegFrameMixin
from hexdyn.model.robot import Leg, Robot
from hexdyn.model.urdf_tree import UNBOUNDED_LIMIT

#: IK branch names, as :data:`hexdyn.kinematics.BRANCHES`.
BRANCHES = ("knee_up", "knee_down")
#: Foot position tolerance of the IK, m.
TOLERANCE_M = 1e-12
#: Largest number of iterations of one IK solve.
MAX_ITERATIONS = 200
#: Largest joint step per iteration, rad (revolute) or m (prismatic).
MAX_STEP = 0.4
#: A Jacobian with sigma_min / sigma_max below this is treated as singular (a straight leg).
SINGULAR_RATIO = 1e-3


def _as_points(p: object, name: str, width: int = 3) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise InputError(f"{name} must have shape (..., {width}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or inf")
    return arr


def _skew(axis: np.ndarray) -> np.ndarray:
    x, y, z = axis
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class IKSolution(NamedTuple):
    """The outcome of :meth:`NumericLeg.solve` for a batch of targets, flattened to M targets.

    Attributes:
        q: (M, n) joint angles (rad) or positions (m): the solution, or the last iterate.
        residual_m: (M,) distance from the foot to its target, m.
        iterations: (M,) iterations used.
        converged: (M,) True where the residual is within the tolerance.
        stationary: (M,) True where the iterate stopped at a point no feasible step improves
            (the nearest the leg gets to an unreachable target).
    """

    q: np.ndarray
    residual_m: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    stationary: np.ndarray


class IKConvergenceError(ConvergenceError):
    """The numeric IK of a leg did not converge (neither solved nor provably out of reach).

    Attributes:
        leg: the leg's number.
        target: the target, m, leg frame, (3,).
        report: the :class:`IKSolution` of that target (one row).
    """

    def __init__(self, leg: int, target: np.ndarray, report: IKSolution, message: str) -> None:
        self.leg = leg
        self.target = np.asarray(target, dtype=float)
        self.report = report
        super().__init__(message)


@dataclass(frozen=True)
class LegChain:
    """The kinematics of a serial chain of n one-DoF joints, in its leg frame.

    Attributes:
        placements: (n, 4, 4) joint i's frame in joint i-1's frame (moved by joint i-1) at zero
            angle; the first is the identity (the leg frame is the first joint's frame).
        axes: (n, 3) unit joint axes, each in its own joint frame.
        prismatic: (n,) True for a prismatic joint, False for a revolute one.
        foot: (4, 4) the foot frame in the last joint's frame.
    """

    placements: np.ndarray
    axes: np.ndarray
    prismatic: np.ndarray
    foot: np.ndarray
    _skews: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_skews", np.array([_skew(a) for a in self.axes]))

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return int(self.axes.shape[0])

    @property
    def length_m(self) -> float:
        """Sum of the distances between consecutive joints and to the foot, m (a reach bound)."""
        steps = [np.linalg.norm(p[:3, 3]) for p in self.placements[1:]]
        return float(sum(steps) + np.linalg.norm(self.foot[:3, 3]))

    @classmethod
    def from_model(cls, model: pin.Model, leg: Leg) -> LegChain:
        """Read a leg's chain from its Pinocchio model.

        Raises:
            ModelError: a joint of the leg is not a one-DoF revolute or prismatic joint, or the
                foot frame is not on the leg's last joint.
        """
        n = leg.n_joints
        placements = np.empty((n, 4, 4))
        axes = np.empty((n, 3))
        prismatic = np.zeros(n, dtype=bool)
        q0 = pin.neutral(model)
        for i, j in enumerate(leg.joint_ids):
            placements[i] = np.eye(4) if i == 0 else model.jointPlacements[j].homogeneous
            joint = model.joints[j]
            data = joint.createData()
            joint.calc(data, q0)
            motion = np.asarray(data.S, dtype=float).reshape(6)
            linear, angular = motion[:3], motion[3:]
            if joint.nq != 1 or joint.nv != 1:
                raise ModelError(
                    f"leg {leg.number} ({leg.name}): joint {leg.joint_names[i]!r} has nq = "
                    f"{joint.nq}, nv = {joint.nv}; numeric IK needs one-DoF joints"
                )
            if np.linalg.norm(angular) > 1e-12 and np.linalg.norm(linear) < 1e-12:
                axes[i] = angular / np.linalg.norm(angular)
            elif np.linalg.norm(linear) > 1e-12 and np.linalg.norm(angular) < 1e-12:
                axes[i] = linear / np.linalg.norm(linear)
                prismatic[i] = True
            else:
                raise ModelError(
                    f"leg {leg.number} ({leg.name}): joint {leg.joint_names[i]!r} is neither "
                    "revolute nor prismatic"
                )
        frame = model.frames[leg.foot_frame_id]
        if frame.parentJoint != leg.joint_ids[-1]:
            raise ModelError(
                f"leg {leg.number} ({leg.name}): foot frame {leg.foot_frame!r} is not moved by "
                f"the leg's last joint {leg.joint_names[-1]!r}"
            )
        return cls(placements, axes, prismatic, np.asarray(frame.placement.homogeneous))

    def _motion(self, i: int, value: np.ndarray) -> np.ndarray:
        out = np.zeros((*value.shape, 4, 4))
        out[..., 3, 3] = 1.0
        if self.prismatic[i]:
            out[..., :3, :3] = np.eye(3)
            out[..., :3, 3] = value[..., None] * self.axes[i]
        else:
            k = self._skews[i]
            s, c = np.sin(value)[..., None, None], np.cos(value)[..., None, None]
            out[..., :3, :3] = np.eye(3) + s * k + (1.0 - c) * (k @ k)
        return out

    def frames(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint axes, joint origins and the foot position in the leg frame.

        Args:
            q: (..., n) joint values, rad or m.

        Returns:
            ``z`` (..., n, 3) unit axes, ``o`` (..., n, 3) origins, m, ``p`` (..., 3) foot, m.
        """
        lead = q.shape[:-1]
        n = self.n_joints
        z = np.empty((*lead, n, 3))
        o = np.empty((*lead, n, 3))
        current = np.broadcast_to(np.eye(4), (*lead, 4, 4))
        for i in range(n):
            placed = current @ self.placements[i]
            z[..., i, :] = placed[..., :3, :3] @ self.axes[i]
            o[..., i, :] = placed[..., :3, 3]
            current = placed @ self._motion(i, q[..., i])
        foot = current @ self.foot
        return z, o, foot[..., :3, 3]

    def columns(self, z: np.ndarray, o: np.ndarray, point: np.ndarray) -> np.ndarray:
        """Velocity of ``point`` per unit joint rate, (..., k, 3), for the first k joints.

        Args:
            z: (..., k, 3) joint axes, leg frame.
            o: (..., k, 3) joint origins, leg frame, m.
            point: (..., 3) the point, leg frame, m.
        """
        k = z.shape[-2]
        cols = np.cross(z, point[..., None, :] - o)
        return np.where(self.prismatic[:k, None], z, cols)


@dataclass(frozen=True)
class NumericLeg(LegFrameMixin):
    """A leg of any serial design, with numeric inverse kinematics (see the module docstring).

    Attributes:
        leg: the leg this describes (number, name, joints, foot frame).
        chain: its kinematic chain in the leg frame.
        lower_rad, upper_rad: joint limits, rad (or m for a prismatic joint), (n,); -inf/inf
            for a joint without limits (a continuous joint).
        hip_position_body: leg-frame origin in the body frame, m, (3,).
        hip_rotation_body: leg-frame orientation in the body frame, (3, 3).
        seed_rad: the nominal joint angles (the IK seed of the nominal branch), (n,).
        tolerance_m: the IK's foot position tolerance, m.
        max_iterations: the IK's iteration limit per target.
        knee_straight_rad: the last joint's angle that stretches the leg most at the nominal
            pose (the knee straight; its other branch is the mirror about it), rad; None where
            the last joint is not revolute (set from the chain).
    """

    leg: Leg
    chain: LegChain = field(repr=False)
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    hip_position_body: np.ndarray = field(repr=False)
    hip_rotation_body: np.ndarray = field(repr=False)
    seed_rad: np.ndarray | None = None
    tolerance_m: float = TOLERANCE_M
    max_iterations: int = MAX_ITERATIONS
    knee_straight_rad: float | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.chain.n_joints
        for name in ("lower_rad", "upper_rad"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (n,):
                raise InputError(f"NumericLeg.{name} must have shape ({n},), got {value.shape}")
            object.__setattr__(self, name, value)
        for joint in np.flatnonzero(self.lower_rad > self.upper_rad):
            raise ModelError(
                f"leg {self.leg.number} ({self.leg.name}): joint "
                f"{self.leg.joint_names[joint]!r} has lower limit {self.lower_rad[joint]:g} > "
                f"upper limit {self.upper_rad[joint]:g}"
            )
        if self.seed_rad is None:
            object.__setattr__(self, "seed_rad", self._nominal_seed())
        else:
            seed = np.asarray(self.seed_rad, dtype=float)
            if seed.shape != (n,) or not np.all(np.isfinite(seed)):
                raise InputError(f"NumericLeg.seed_rad must be {n} finite values, got {seed}")
            object.__setattr__(self, "seed_rad", seed)
        object.__setattr__(self, "knee_straight_rad", self._straight_knee())

    # ----------------------------------------------------------------- structure
    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return self.chain.n_joints

    @property
    def nominal_rad(self) -> np.ndarray:
        """The nominal joint angles, (n,), rad (``seed_rad``, set by the constructor)."""
        return np.asarray(self.seed_rad, dtype=float)

    @property
    def closed_form(self) -> bool:
        """False: this leg's IK is numeric."""
        return False

    @property
    def reach_m(self) -> float:
        """An upper bound of the foot's distance from the hip, m (sum of the link lengths)."""
        return self.chain.length_m

    @property
    def alpha_rad(self) -> np.ndarray:
        """Not defined for a numeric leg: it has no DH twist (raises ModelError).

        The paper's middle-of-swing joint velocities (``SwingParams(middle_velocity="paper")``)
        are those of its DH leg and read this; other legs use ``middle_velocity="cartesian"``,
        as :func:`hexdyn.stance.default_plan` does.
        """
        raise ModelError(
            f"leg {self.leg.number} ({self.leg.name}) is not a DH leg and has no twist alpha: "
            "the paper's middle-of-swing joint velocities apply to the paper's leg only; use "
            "SwingParams(middle_velocity='cartesian') (hexdyn.stance.default_plan(robot) does)"
        )

    # ----------------------------------------------------------------- forward
    def _q(self, q: object, name: str = "q") -> np.ndarray:
        return _as_points(q, name, self.n_joints)

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Foot position in the leg frame, m, (..., 3), from joint values q (..., n)."""
        return self.chain.frames(self._q(q))[2]

    def joint_origins_body(self, q: np.ndarray) -> np.ndarray:
        """Joint origins in the body frame, m, (..., n, 3)."""
        origins = self.chain.frames(self._q(q))[1]
        return self.hip_position_body + origins @ self.hip_rotation_body.T

    # ----------------------------------------------------------------- Jacobians
    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Foot Jacobian dp/dq in the leg frame, (..., 3, n) (column j = joint j)."""
        z, o, p = self.chain.frames(self._q(q))
        return np.swapaxes(self.chain.columns(z, o, p), -1, -2)

    def jacobian_body(self, q: np.ndarray) -> np.ndarray:
        """Foot Jacobian in the body frame, (..., 3, n)."""
        return self.hip_rotation_body @ self.jacobian(q)

    def jdot_qdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The foot acceleration at zero joint acceleration, ``J'(q, qd) qd``, m/s^2, (..., 3).

        Leg frame. Used for ``qdd = J^-1 (p'' - J' qd)``.
        """
        q = self._q(q)
        qd = self._q(qd, "qd")
        chain = self.chain
        z, o, p = chain.frames(q)
        revolute = ~chain.prismatic
        # angular velocity of the body carrying axis i: the revolute rates before joint i
        w = np.cumsum(np.where(revolute[:, None], qd[..., :, None] * z, 0.0), axis=-2)
        w_prev = np.concatenate([np.zeros_like(w[..., :1, :]), w[..., :-1, :]], axis=-2)
        p_dot = np.einsum("...i,...ik->...k", qd, chain.columns(z, o, p))
        out = np.zeros_like(p)
        for i in range(chain.n_joints):
            z_dot = np.cross(w_prev[..., i, :], z[..., i, :])
            if chain.prismatic[i]:
                col_dot = z_dot
            else:
                cols_o = chain.columns(z[..., :i, :], o[..., :i, :], o[..., i, :])
                o_dot = np.einsum("...k,...kj->...j", qd[..., :i], cols_o)
                col_dot = np.cross(z_dot, p - o[..., i, :]) + np.cross(
                    z[..., i, :], p_dot - o_dot
                )
            out = out + qd[..., i, None] * col_dot
        return out

    # ----------------------------------------------------------------- inverse
    def _batch(
        self, p_leg: np.ndarray, seed_rad: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The targets flattened to (M, 3) and a seed for each, (M, n) (the nominal stance's)."""
        targets = _as_points(p_leg, "p_leg").reshape(-1, 3)
        seed = self.nominal_rad if seed_rad is None else self._q(seed_rad, "seed_rad")
        n = self.n_joints
        seeds = np.array(np.broadcast_to(seed, (*np.shape(p_leg)[:-1], n)), dtype=float)
        return targets, seeds.reshape(-1, n)

    def solve(
        self,
        p_leg: np.ndarray,
        *,
        seed_rad: np.ndarray | None = None,
        check_limits: bool = True,
    ) -> IKSolution:
        """Damped least squares for a batch of targets; never raises on a miss.

        Args:
            p_leg: foot targets in the leg frame, m, (..., 3) (flattened to M targets).
            seed_rad: (n,) or (..., n) starting joint values; the nominal stance by default.
            check_limits: keep the joints within their limits (projected steps).

        Returns:
            The :class:`IKSolution` (flattened, M rows).
        """
        targets, seeds = self._batch(p_leg, seed_rad)
        return self._solve_flat(targets, seeds, check_limits)

    def _solve_flat(self, targets: np.ndarray, q: np.ndarray, check_limits: bool) -> IKSolution:
        """:meth:`solve` of (M, 3) targets, m, from (M, n) seeds ``q``: damped least squares."""
        m, n = q.shape
        unlimited = np.full(n, np.inf)
        lo = np.asarray(self.lower_rad if check_limits else -unlimited, dtype=np.float64)
        hi = np.asarray(self.upper_rad if check_limits else unlimited, dtype=np.float64)
        q = np.clip(q, lo, hi)
        scale2 = max(self.reach_m, 1e-3) ** 2
        lam = np.full(m, 1e-4 * scale2)
        err = targets - self.chain.frames(q)[2]
        res = np.linalg.norm(err, axis=-1)
        iterations = np.zeros(m, dtype=int)
        stalled = np.zeros(m, dtype=bool)
        gradient = np.zeros(m)
        eye = np.eye(3)
        for _ in range(self.max_iterations):
            active = np.flatnonzero((res > self.tolerance_m) & ~stalled)
            if active.size == 0:
                break
            qa, ea = q[active], err[active]
            jac = self.jacobian(qa)
            # freeze the joints a step would push through a bound
            trial = np.einsum("...ji,...j->...i", jac, ea)  # J^T e: the descent direction
            at_lo = (qa <= lo + 1e-12) & (trial < 0.0)
            at_hi = (qa >= hi - 1e-12) & (trial > 0.0)
            free = ~(at_lo | at_hi)
            jac = jac * free[:, None, :]
            grad = np.einsum("...ji,...j->...i", jac, ea)
            gradient[active] = np.linalg.norm(grad, axis=-1) / (
                np.linalg.norm(jac, axis=(-2, -1)) * res[active] + 1e-300
            )
            system = jac @ np.swapaxes(jac, -1, -2) + lam[active, None, None] * eye
            weights = np.linalg.solve(system, ea[..., None])[..., 0]
            step = np.einsum("...ji,...j->...i", jac, weights)
            biggest = np.max(np.abs(step), axis=-1, keepdims=True)
            step = step * np.minimum(1.0, MAX_STEP / np.maximum(biggest, 1e-300))
            q_new = np.clip(qa + step, lo, hi)
            e_new = targets[active] - self.chain.frames(q_new)[2]
            r_new = np.linalg.norm(e_new, axis=-1)
            better = r_new < res[active]
            good = active[better]
            q[good], err[good], res[good] = q_new[better], e_new[better], r_new[better]
            lam[good] = np.maximum(lam[good] * 0.1, 1e-14 * scale2)
            lam[active[~better]] *= 10.0
            stalled[active] = lam[active] > 1e8 * scale2
            iterations[active] += 1
        converged = res <= self.tolerance_m
        return IKSolution(
            q=q,
            residual_m=res,
            iterations=iterations,
            converged=converged,
            stationary=~converged & (gradient < 1e-5),
        )

    def reachable(self, p_leg: np.ndarray, *, check_limits: bool = True) -> np.ndarray:
        """(...,) whether each leg-frame target (..., 3) is reached within ``tol_m``.

        As :meth:`solve` finds it (never raising on a miss).
        """
        shape = np.shape(p_leg)[:-1]
        return np.asarray(self.solve(p_leg, check_limits=check_limits).converged).reshape(shape)

    def ik(
        self,
        p_leg: np.ndarray,
        branch: str = "knee_up",
        *,
        check_limits: bool = True,
        time_s: np.ndarray | None = None,
        seed_rad: np.ndarray | None = None,
    ) -> np.ndarray:
        """Numeric inverse kinematics, vectorised.

        Args:
            p_leg: foot targets in the leg frame, m, (..., 3).
            branch: ``"knee_up"`` (the nominal stance's branch) or ``"knee_down"`` (the other
                one, with the knee reflected).
            check_limits: keep the joints within their limits, and raise when a target needs
                a joint outside them.
            time_s: optional sample times (...,), s, named in error messages.
            seed_rad: (n,) or (..., n) starting joint values; default: the branch's seed.

        Returns:
            Joint values, rad (m for a prismatic joint), (..., n).

        Raises:
            UnreachableTarget: a target is out of reach (names the leg, the target and the miss).
            JointLimitError: the target is reachable only with a joint outside its limits.
            IKConvergenceError: (a ConvergenceError) the solver stopped without solving and
                without proving the target out of reach; carries the convergence report.
        """
        if branch not in BRANCHES:
            raise InputError(f"unknown IK branch {branch!r}; valid: {', '.join(BRANCHES)}")
        p = _as_points(p_leg, "p_leg")
        lead = p.shape[:-1]
        flat = p.reshape(-1, 3)
        seed = self.branch_seed(branch) if seed_rad is None else self._q(seed_rad, "seed_rad")
        seeds = np.broadcast_to(seed, (*lead, self.n_joints)).reshape(-1, self.n_joints)
        sol = self.solve(flat, seed_rad=seeds, check_limits=check_limits)
        q = sol.q.copy()
        ok = sol.converged.copy()
        # warm start: a target that failed from the seed, from the previous target's solution
        for k in np.flatnonzero(~ok):
            if k > 0 and ok[k - 1]:
                retry = self.solve(flat[k], seed_rad=q[k - 1], check_limits=check_limits)
                if retry.converged[0]:
                    q[k], ok[k] = retry.q[0], True
        times = None if time_s is None else np.broadcast_to(np.asarray(time_s), lead).reshape(-1)
        for k in np.flatnonzero(~ok):
            q[k] = self._diagnose(flat[k], seeds[k], check_limits, times, int(k))
        if branch == "knee_down" and check_limits:
            self._check_other_branch(q, seeds, times)
        return q.reshape(*lead, self.n_joints)

    def ik_body(self, p_body: np.ndarray, branch: str = "knee_up", **kwargs: object) -> np.ndarray:
        """Inverse kinematics of body-frame targets (..., 3); see :meth:`ik`."""
        p = self.body_to_leg(_as_points(p_body, "p_body"))
        return self.ik(p, branch, **kwargs)  # type: ignore[arg-type]

    def branch_seed(self, branch: str) -> np.ndarray:
        """The IK seed of a branch, (n,): the nominal stance, or its knee reflected."""
        seed = self.nominal_rad.copy()
        if branch == "knee_down":
            if self.knee_straight_rad is None:
                raise InputError(
                    f"leg {self.leg.number} ({self.leg.name}) has no revolute knee to reflect; "
                    "only the 'knee_up' (nominal) branch exists"
                )
            seed[-1] = 2.0 * self.knee_straight_rad - seed[-1]
        return seed

    def check_limits(self, q: np.ndarray, *, time_s: np.ndarray | None = None) -> None:
        """Raise :class:`JointLimitError` for the first value outside its joint's limits."""
        q = np.asarray(q, dtype=float)
        bad = (q < self.lower_rad - 1e-9) | (q > self.upper_rad + 1e-9)
        if not np.any(bad):
            return
        index = tuple(np.argwhere(bad)[0])
        when = None
        if time_s is not None and q.ndim > 1:
            when = float(np.asarray(time_s)[index[:-1]])
        raise self._limit_error(int(index[-1]), float(q[index]), when)

    # ----------------------------------------------------------------- helpers
    def _limit_error(self, joint: int, value: float, time: float | None) -> JointLimitError:
        name = self.leg.joint_names[joint]
        lo, hi = float(self.lower_rad[joint]), float(self.upper_rad[joint])
        when = "" if time is None else f" at t = {time:.4f} s"
        if self.chain.prismatic[joint]:
            shown = f"{value:.4f} m{when}, outside its limits [{lo:.4f}, {hi:.4f}] m"
        else:
            shown = (
                f"{np.degrees(value):.2f} deg{when}, outside its limits "
                f"[{np.degrees(lo):.2f}, {np.degrees(hi):.2f}] deg"
            )
        return JointLimitError(
            name,
            value,
            lo,
            hi,
            f"leg {self.leg.number} ({self.leg.name}): joint {name!r} would be at {shown}; "
            "move the target or widen the limit in the URDF",
        )

    def _diagnose(
        self,
        target: np.ndarray,
        seed: np.ndarray,
        check_limits: bool,
        times: np.ndarray | None,
        k: int,
    ) -> np.ndarray:
        """The solution of a target that failed, or the error that explains the failure."""
        time = None if times is None else float(times[k])
        sol = self.solve(target, seed_rad=seed, check_limits=check_limits)
        if check_limits:
            free = self.solve(target, seed_rad=seed, check_limits=False)
            if free.converged[0]:
                values = free.q[0]
                outside = (values < self.lower_rad - 1e-9) | (values > self.upper_rad + 1e-9)
                if not np.any(outside):
                    return values
                joint = int(np.flatnonzero(outside)[0])
                raise self._limit_error(joint, float(values[joint]), time)
        coords = ", ".join(f"{c:.4f}" for c in target)
        when = "" if time is None else f" at t = {time:.4f} s"
        miss = float(sol.residual_m[0])
        if sol.stationary[0]:
            nearest = self.chain.frames(sol.q[0])[2]
            radial = float(np.dot(target - nearest, nearest)) / max(
                miss * float(np.linalg.norm(nearest)), 1e-300
            )
            how = (
                "beyond its reach"
                if radial > 0.9
                else "inside its minimum reach"
                if radial < -0.9
                else "outside its workspace"
            )
            limits = " within its joint limits" if check_limits else ""
            raise UnreachableTarget(
                self.leg.number,
                target,
                miss,
                f"leg {self.leg.number} ({self.leg.name}) target ({coords}) m (leg frame){when} "
                f"is {miss:.4f} m {how}{limits} (nearest foot position "
                f"({', '.join(f'{c:.4f}' for c in nearest)}) m, "
                f"{np.linalg.norm(nearest):.4f} m from the hip)",
                time_s=time,
            )
        raise IKConvergenceError(
            self.leg.number,
            target,
            sol,
            f"leg {self.leg.number} ({self.leg.name}): numeric IK of target ({coords}) m (leg "
            f"frame){when} did not converge: {int(sol.iterations[0])} iterations, residual "
            f"{miss:.3g} m (tolerance {self.tolerance_m:.1g} m), last joints "
            f"{np.round(sol.q[0], 4).tolist()}; try another seed_rad or a leg-map stance",
        )

    def _check_other_branch(
        self, q: np.ndarray, seeds: np.ndarray, times: np.ndarray | None
    ) -> None:
        """Raise where the knee_down solve fell back onto the nominal branch (limits)."""
        straight = self.knee_straight_rad
        if straight is None:  # pragma: no cover - branch_seed raised already
            return
        nominal_side = np.sign(np.sin(float(self.nominal_rad[-1]) - straight))
        side = np.sign(np.sin(q[:, -1] - straight))
        same = np.flatnonzero(side == nominal_side)
        if same.size:
            k = int(same[0])
            time = None if times is None else float(times[k])
            raise self._limit_error(
                self.n_joints - 1, float(2.0 * straight - q[k, -1]), time
            )

    def _straight_knee(self) -> float | None:
        """The last joint's angle that stretches the leg (None if it is not revolute)."""
        if self.n_joints < 2 or self.chain.prismatic[-1]:
            return None
        angles = np.linspace(-np.pi, np.pi, 721)
        q = np.tile(self.nominal_rad, (angles.size, 1))
        q[:, -1] = angles
        _, origins, feet = self.chain.frames(q)
        distance = np.linalg.norm(feet - origins[:, -2, :], axis=-1)
        return float(angles[int(np.argmax(distance))])

    def _conditioning(self, q: np.ndarray) -> np.ndarray:
        s = np.linalg.svd(self.jacobian(q), compute_uv=False)
        return s[..., -1] / np.maximum(s[..., 0], 1e-300)

    def _nominal_seed(self) -> np.ndarray:
        """The nominal joint angles (see the module docstring)."""
        leg = self.leg
        if leg.nominal_joints_rad is not None:
            seed = np.asarray(leg.nominal_joints_rad, dtype=float)
            if seed.shape != (self.n_joints,):
                raise ModelError(
                    f"leg {leg.number} ({leg.name}): nominal_joints_rad has shape {seed.shape}, "
                    f"the leg has {self.n_joints} joints"
                )
            return seed
        span = self.upper_rad - self.lower_rad
        margin = np.where(np.isfinite(span), np.minimum(0.1, 0.05 * span), 0.0)
        seed = np.clip(np.zeros(self.n_joints), self.lower_rad + margin, self.upper_rad - margin)
        seed = self._untie(seed)
        if leg.nominal_foot_body is not None:
            target = self.body_to_leg(np.asarray(leg.nominal_foot_body, dtype=float))
            sol = self.solve(target, seed_rad=seed)
            if not sol.converged[0]:
                coords = ", ".join(f"{c:.4f}" for c in leg.nominal_foot_body)
                raise ModelError(
                    f"leg {leg.number} ({leg.name}): the leg map's nominal foot ({coords}) m "
                    f"(body frame) is out of reach by {sol.residual_m[0]:.4f} m"
                )
            seed = sol.q[0]
        return seed

    def _untie(self, seed: np.ndarray) -> np.ndarray:
        """Bend a stretched (singular) seed, knee towards the trunk's centre."""
        if self.n_joints < 2 or self._conditioning(seed) > SINGULAR_RATIO:
            return seed
        candidates = []
        for j in range(self.n_joints):
            for sign in (1.0, -1.0):
                q = seed.copy()
                q[j] = np.clip(q[j] + sign * 0.3, self.lower_rad[j], self.upper_rad[j])
                candidates.append(q)
        candidates_arr = np.array(candidates)
        quality = self._conditioning(candidates_arr)
        best = candidates_arr[quality >= 0.99 * quality.max()]
        if best.shape[0] == 1:
            return best[0]
        # pull the foot 10 % towards the joint before the knee from each and compare the knees
        _, origins, foot = self.chain.frames(seed)
        target = foot + 0.1 * (origins[-2 if self.n_joints > 1 else 0] - foot)
        scored = []
        for q in best:
            sol = self.solve(target, seed_rad=q)
            knees = self.joint_origins_body(sol.q[0])[1:, 0]
            scored.append((float(np.abs(knees).mean()), float(knees.mean()), sol.q[0]))
        scored.sort(key=lambda item: (round(item[0], 9), round(item[1], 9)))
        return np.asarray(scored[0][2])


def _leg_joint_limits(model: pin.Model, leg: Leg) -> tuple[np.ndarray, np.ndarray]:
    """A leg's joint limits from the Pinocchio model, (n,) each; +-1e9 or more is infinite."""
    lower = np.array([model.lowerPositionLimit[i] for i in leg.idx_q], dtype=float)
    upper = np.array([model.upperPositionLimit[i] for i in leg.idx_q], dtype=float)
    lower[lower <= -UNBOUNDED_LIMIT] = -np.inf
    upper[upper >= UNBOUNDED_LIMIT] = np.inf
    return lower, upper


def numeric_leg(robot: Robot, leg: Leg, **options: object) -> NumericLeg:
    """The numeric kinematics of one leg of a robot.

    Args:
        robot: the robot.
        leg: one of its legs.
        **options: ``seed_rad``, ``tolerance_m``, ``max_iterations`` for :class:`NumericLeg`.

    Returns:
        The :class:`NumericLeg`; joint limits of +-1e9 or more (continuous joints) are infinite.
    """
    model = robot.model
    lower, upper = _leg_joint_limits(model, leg)
    return NumericLeg(
        leg=leg,
        chain=LegChain.from_model(model, leg),
        lower_rad=lower,
        upper_rad=upper,
        hip_position_body=np.asarray(leg.hip_position_body, dtype=float),
        hip_rotation_body=np.asarray(leg.hip_rotation_body, dtype=float),
        **options,  # type: ignore[arg-type]
    )


__all__ = ["IKConvergenceError", "IKSolution", "NumericLeg", "numeric_leg"]
