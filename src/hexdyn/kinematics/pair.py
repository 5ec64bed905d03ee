"""Closed-form inverse kinematics of 3R legs whose last two joints have parallel axes.

The family covers the common walking legs that are not the paper's exact DH leg:

* coxa-femur-tibia legs with offsets: a coxa joint about any axis, femur and tibia joints about
  one common axis (horizontal on a hobby hexapod), link offsets along any axis;
* mammal-like sagittal legs: abduction about x, hip and knee flexion about y (Solo-12, ANYmal,
  HyQ, the Unitree robots, ``urdf/hexapod_sagittal.urdf``).

Geometry (leg frame, all joints at zero): joint 1 turns about the unit axis ``u`` through the
leg-frame origin; joints 2 and 3 turn about ``v`` and ``s v`` (``s = +-1``) through ``o_2`` and
``o_3``; the foot is at ``p``. Rotations about ``v`` keep a point's component along ``v``, so
the foot's offset from joint 2 along ``v`` is the constant ``h = v . (p - o_2)``, and across
``v`` joints 2 and 3 form a planar 2R chain of lengths ``L_2 = |(o_3 - o_2)_perp|`` and
``L_3 = |(p - o_3)_perp|``. For a target ``t``:

1. joint 1 puts the target on the plane of the 2R chain: with ``R_1 = Rot(u, theta_1)``,
   ``(R_1 v) . t = h + v . o_2``, which is ``a cos theta_1 + b sin theta_1 = c`` (two roots);
2. the knee: ``|d_perp|^2 = L_2^2 + L_3^2 + 2 L_2 L_3 cos(phi + s theta_3)`` with
   ``d = R_1^T t - o_2`` and ``phi`` the angle from ``(o_3 - o_2)_perp`` to ``(p - o_3)_perp``
   about ``v`` (two roots, the knee's two sides);
3. joint 2 turns the resulting 2R vector onto ``d_perp`` (one root).

Of the four solutions the one on the seed's side is taken: joint 1 nearest the seed's, the knee
bent to the seed's side; each angle is moved by whole turns to the seed's neighbourhood. Two
Newton steps on the chain's forward kinematics polish the result below 1e-12 m. Targets the
closed form cannot serve (out of reach within the joint limits on the seed's branch, or on the
coxa axis) fall back to the damped least squares of
:class:`~hexdyn.kinematics.numeric.NumericLeg`, so a :class:`ParallelPairLeg` solves and reports
exactly what the numeric leg does, only faster.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexdyn.errors import ModelError
from hexdyn.kinematics.numeric import IKSolution, LegChain, NumericLeg, _leg_joint_limits
from hexdyn.model.robot import Leg, Robot
from hexdyn.rotations import rotate_about_axis

#: Largest angle between the axes of joints 2 and 3 that counts as parallel, rad.
PARALLEL_TOLERANCE_RAD = 1e-9
#: Newton steps that polish the closed-form solution on the chain's forward kinematics.
POLISH_STEPS = 2


@dataclass(frozen=True)
class PairGeometry:
    """The constants of the closed form (see the module docstring), leg frame at zero angles.

    Attributes:
        u: (3,) joint 1's unit axis.
        v: (3,) joint 2's unit axis.
        s: +1 if joint 3's axis is ``v``, -1 if it is ``-v``.
        o2: (3,) joint 2's origin, m.
        k: ``h + v . o_2``, m: the plane of the 2R chain's foot, along ``v``.
        link_a: (3,) ``(o_3 - o_2)_perp``, m.
        link_b: (3,) ``(p - o_3)_perp``, m.
        phi: angle from ``link_a`` to ``link_b`` about ``v``, rad.
    """

    u: np.ndarray
    v: np.ndarray
    s: float
    o2: np.ndarray
    k: float
    link_a: np.ndarray
    link_b: np.ndarray
    phi: float

    @property
    def lengths_m(self) -> tuple[float, float]:
        """``(L_2, L_3)``, m."""
        return float(np.linalg.norm(self.link_a)), float(np.linalg.norm(self.link_b))


def pair_geometry(chain: LegChain) -> PairGeometry | None:
    """The closed form's constants of a chain, or None if it is not of the family.

    The family: three revolute joints, the axes of joints 2 and 3 parallel (or antiparallel),
    both planar links (joint 2 to joint 3 and joint 3 to the foot, across that axis) longer
    than 1 mm, and joint 1's axis not parallel to the others (else joint 1 could not move the
    foot across the 2R chain's plane).
    """
    if chain.n_joints != 3 or np.any(chain.prismatic):
        return None
    z, o, p = chain.frames(np.zeros(3))
    u, v, w = z[0], z[1], z[2]
    if np.linalg.norm(np.cross(v, w)) > PARALLEL_TOLERANCE_RAD:
        return None
    if np.linalg.norm(np.cross(u, v)) < 1e-6:
        return None
    s = 1.0 if float(np.dot(v, w)) > 0 else -1.0
    o2, o3 = o[1], o[2]
    a = (o3 - o2) - np.dot(o3 - o2, v) * v
    b = (p - o3) - np.dot(p - o3, v) * v
    if np.linalg.norm(a) < 1e-3 or np.linalg.norm(b) < 1e-3:
        return None
    phi = float(np.arctan2(np.dot(v, np.cross(a, b)), np.dot(a, b)))
    k = float(np.dot(v, p - o2) + np.dot(v, o2))
    return PairGeometry(u=u, v=v, s=s, o2=o2, k=k, link_a=a, link_b=b, phi=phi)


def _near(angle: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``angle`` moved by whole turns to within half a turn of ``reference``."""
    return reference + (angle - reference + np.pi) % (2.0 * np.pi) - np.pi


def closed_form_ik(
    geometry: PairGeometry, targets: np.ndarray, seed: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The closed-form solution on each seed's branch (see the module docstring).

    Args:
        geometry: the chain's constants.
        targets: (M, 3) foot targets, leg frame, m.
        seed: (M, 3) seeds, rad: they choose the branch.

    Returns:
        ``(q, feasible)``: (M, 3) joint angles, rad (meaningless where not feasible), and (M,)
        whether the target is within the chain's geometric reach (joint limits not checked).
    """
    g = geometry
    uv = float(np.dot(g.u, g.v))
    v_perp = g.v - uv * g.u
    u_x_v = np.cross(g.u, g.v)
    a = targets @ v_perp
    b = targets @ u_x_v
    c = g.k - uv * (targets @ g.u)
    rho = np.hypot(a, b)
    ratio = c / np.maximum(rho, 1e-300)
    feasible = (rho > 1e-9) & (np.abs(ratio) <= 1.0 + 1e-12)
    base = np.arctan2(b, a)
    spread = np.arccos(np.clip(ratio, -1.0, 1.0))
    first = _near(base + spread, seed[:, 0])
    second = _near(base - spread, seed[:, 0])
    theta1 = np.where(np.abs(first - seed[:, 0]) <= np.abs(second - seed[:, 0]), first, second)
    local = rotate_about_axis(g.u, -theta1, targets) - g.o2
    d = local - np.outer(local @ g.v, g.v)
    l2, l3 = g.lengths_m
    cos_knee = (np.sum(d * d, axis=-1) - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    feasible &= np.abs(cos_knee) <= 1.0 + 1e-12
    side = np.where(np.sin(g.s * seed[:, 2] + g.phi) < 0.0, -1.0, 1.0)
    bend = side * np.arccos(np.clip(cos_knee, -1.0, 1.0)) - g.phi  # s theta_3
    theta3 = _near(g.s * bend, seed[:, 2])
    w = g.link_a + rotate_about_axis(g.v, bend, np.broadcast_to(g.link_b, d.shape))
    theta2 = np.arctan2(np.cross(w, d) @ g.v, np.sum(w * d, axis=-1))
    theta2 = _near(theta2, seed[:, 1])
    return np.stack([theta1, theta2, theta3], axis=-1), feasible


@dataclass(frozen=True)
class ParallelPairLeg(NumericLeg):
    """A 3R leg whose last two joint axes are parallel: closed-form IK, numeric fallback.

    Everything but the IK (forward kinematics, Jacobians, ``J' qd``, frames, seeds, branches,
    error messages) is that of :class:`~hexdyn.kinematics.numeric.NumericLeg`; :meth:`solve` is the
    closed form of the module docstring with two Newton steps, and the damped least squares
    only for the targets the closed form does not solve (closed-form rows of its
    :class:`~hexdyn.kinematics.numeric.IKSolution` report 0 iterations).
    """

    geometry: PairGeometry | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.geometry is None:
            object.__setattr__(self, "geometry", pair_geometry(self.chain))
        super().__post_init__()
        self._bend_a_straight_seed()

    def _bend_a_straight_seed(self) -> None:
        """Bend a straight-out seed's knee up (see :meth:`_knee_up_seed`)."""
        seed = self._knee_up_seed()
        if seed is not None:
            object.__setattr__(self, "seed_rad", seed)

    def _knee_up_seed(self) -> np.ndarray | None:
        """The seed of a leg straight out sideways at its nominal pose, or None.

        Where the leg map gives no ``joints_rad`` and the nominal knee is within 0.35 rad of
        straight (straight, or bent 0.3 rad by the numeric leg's rule for hanging legs), the
        straight knee is bent 0.3 rad to the side that lowers the foot in the body frame: the
        knee up, above the foot (the insect leg's branch). A leg hanging down, which either
        bend raises alike, keeps its seed (its knee towards the trunk's centre).
        """
        g = self.geometry
        if g is None or self.leg.nominal_joints_rad is not None:
            return None
        seed = self.nominal_rad
        if abs(np.sin(g.phi + g.s * seed[2])) >= np.sin(0.35):
            return None
        bent = np.tile(seed, (2, 1))
        straight = float(_near(np.array([-g.s * g.phi]), seed[2:3])[0])
        bent[:, 2] = np.clip(straight + np.array([0.3, -0.3]), self.lower_rad[2], self.upper_rad[2])
        heights = self.fk_body(bent)[:, 2]
        if abs(heights[0] - heights[1]) < 0.1 * g.lengths_m[1]:
            return None
        return bent[int(np.argmin(heights))]

    @property
    def closed_form(self) -> bool:
        """True where the chain is of the family (the IK is the closed form)."""
        return self.geometry is not None

    def _closed(
        self, targets: np.ndarray, seeds: np.ndarray, check_limits: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closed form + polish of (M, 3) targets and seeds.

        Returns:
            ``(q, residual_m, solved, feasible)``, each with M rows.
        """
        geometry = self.geometry
        if geometry is None:  # pragma: no cover - callers check the family first
            raise ModelError(f"leg {self.leg.number} ({self.leg.name}) has no closed form")
        q, feasible = closed_form_ik(geometry, targets, seeds)
        q = np.where(feasible[:, None], q, seeds)
        err = targets - self.chain.frames(q)[2]
        residual = np.linalg.norm(err, axis=-1)
        for _ in range(POLISH_STEPS):
            if np.max(residual[feasible], initial=0.0) <= 0.1 * self.tolerance_m:
                break
            jac = self.jacobian(q)
            good = feasible & (np.abs(np.linalg.det(jac)) > 1e-300)
            q[good] += np.linalg.solve(jac[good], err[good][..., None])[..., 0]
            err = targets - self.chain.frames(q)[2]
            residual = np.linalg.norm(err, axis=-1)
        solved = feasible & (residual <= self.tolerance_m)
        if check_limits:
            solved &= np.all((q >= self.lower_rad - 1e-12) & (q <= self.upper_rad + 1e-12), -1)
        return q, residual, solved, feasible

    def _solve_flat(self, targets: np.ndarray, seeds: np.ndarray, check_limits: bool) -> IKSolution:
        """The closed form of (M, 3) targets, m, from (M, 3) seeds, rad; the least squares after.

        The damped least squares of :class:`~hexdyn.kinematics.numeric.NumericLeg` solves the
        rows the closed form leaves unsolved; closed-form rows report 0 iterations.
        """
        if self.geometry is None:
            return super()._solve_flat(targets, seeds, check_limits)
        q, residual, solved, _ = self._closed(targets, seeds, check_limits)
        m = len(targets)
        out = IKSolution(
            q=q,
            residual_m=residual,
            iterations=np.zeros(m, dtype=int),
            converged=solved.copy(),
            stationary=np.zeros(m, dtype=bool),
        )
        rest = np.flatnonzero(~solved)
        if rest.size:
            numeric = super()._solve_flat(targets[rest], seeds[rest], check_limits)
            for name in IKSolution._fields:
                getattr(out, name)[rest] = getattr(numeric, name)
        return out

    def nearest_q(self, p_leg: np.ndarray) -> np.ndarray | None:
        """Joint angles bringing the foot nearest an out-of-reach target, or None.

        See :func:`nearest_stretched`.
        """
        return nearest_stretched(self, p_leg)

    def reachable(self, p_leg: np.ndarray, *, check_limits: bool = True) -> np.ndarray:
        """(...,) whether each target (..., 3) is reachable on the nominal branch within the limits.

        The closed form alone: a target whose nominal-branch solution leaves a joint's limits
        counts as unreachable, without the numeric search for another branch that
        :meth:`solve` makes (a planner keeps the legs on their nominal branch).
        """
        if self.geometry is None:
            return super().reachable(p_leg, check_limits=check_limits)
        targets, seeds = self._batch(p_leg, None)
        reached = np.asarray(self._closed(targets, seeds, check_limits)[2])
        return reached.reshape(np.shape(p_leg)[:-1])


def _widest_knee(g: PairGeometry, lower: float, upper: float, seed: float) -> float:
    """The knee angle within its limits that stretches the 2R chain most, rad."""
    straight = _near(np.array([-g.s * g.phi]), np.array([seed]))[0]
    turns = (straight, straight - 2 * np.pi, straight + 2 * np.pi)
    candidates = [a for a in turns if lower <= a <= upper]
    candidates += [a for a in (lower, upper) if np.isfinite(a)]
    if not candidates:  # pragma: no cover - an unlimited knee always has its straight angle
        return float(straight)
    # the most stretched; among equals (whole turns apart) the first, nearest the seed
    spread = np.round(np.cos(g.phi + g.s * np.array(candidates)), 12)
    return float(candidates[int(np.argmax(spread))])


def nearest_stretched(
    leg: ParallelPairLeg, target: np.ndarray, *, rounds: int = 9, points: int = 41
) -> np.ndarray | None:
    """Joint angles bringing the foot nearest an out-of-reach target, or None.

    The nearest point of the leg's workspace to a target beyond its reach has the 2R chain
    stretched as far as the knee's limits allow (:func:`_widest_knee`) and turned by joint 2
    towards the target; what remains is a function of joint 1 alone, the squared distance
    ``(v . d - h)^2 + (|d_perp| - rho_max)^2`` with ``d = R_1^T t - o_2``, minimised over
    joint 1 within its limits and half a turn of its seed by nested grids (``rounds`` grids of
    ``points`` points, each 20 times finer, to about 1e-13 rad). This is the point the damped
    least squares reaches from the seed, without its hundred iterations.

    Args:
        leg: the leg (its ``geometry`` set).
        target: (3,) the target, leg frame, m.
        rounds: number of nested grids over joint 1.
        points: points of each grid.

    Returns:
        (3,) joint angles, rad; None where the target is within the stretched reach or joint
        2 would leave its limits (the numeric solve answers those).
    """
    g = leg.geometry
    if g is None:
        return None
    seed = leg.nominal_rad
    lo, hi = leg.lower_rad, leg.upper_rad
    knee = _widest_knee(g, float(lo[2]), float(hi[2]), float(seed[2]))
    bend = g.s * knee
    w = g.link_a + rotate_about_axis(g.v, np.array([bend]), g.link_b[None, :])[0]
    rho_max = float(np.linalg.norm(w))
    h = g.k - float(np.dot(g.v, g.o2))  # the foot's offset from joint 2 along v
    t = np.asarray(target, dtype=float)

    def parts(theta1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = rotate_about_axis(g.u, -theta1, np.broadcast_to(t, (theta1.size, 3))) - g.o2
        along = d @ g.v
        return along, d - np.outer(along, g.v)

    def cost(theta1: np.ndarray) -> np.ndarray:
        along, across = parts(theta1)
        return (along - h) ** 2 + (np.linalg.norm(across, axis=-1) - rho_max) ** 2

    low = max(float(lo[0]), float(seed[0]) - np.pi)
    high = min(float(hi[0]), float(seed[0]) + np.pi)
    for _ in range(rounds):
        grid = np.linspace(low, high, points)
        k = int(np.argmin(cost(grid)))
        step = grid[1] - grid[0]
        low, high = max(low, grid[k] - step), min(high, grid[k] + step)
    theta1 = np.array([0.5 * (low + high)])
    _, across = parts(theta1)
    if np.linalg.norm(across) <= rho_max:
        return None
    theta2 = np.arctan2(np.dot(np.cross(w, across[0]), g.v), np.dot(w, across[0]))
    theta2 = float(_near(np.array([theta2]), seed[1:2])[0])
    if not lo[1] <= theta2 <= hi[1]:
        return None
    return np.array([theta1[0], theta2, knee])


def parallel_pair_leg(robot: Robot, leg: Leg) -> ParallelPairLeg | None:
    """The closed-form kinematics of a leg of the family, or None (the module docstring)."""
    model = robot.model
    chain = LegChain.from_model(model, leg)
    geometry = pair_geometry(chain)
    if geometry is None:
        return None
    lower, upper = _leg_joint_limits(model, leg)
    return ParallelPairLeg(
        leg=leg,
        chain=chain,
        lower_rad=lower,
        upper_rad=upper,
        hip_position_body=np.asarray(leg.hip_position_body, dtype=float),
        hip_rotation_body=np.asarray(leg.hip_rotation_body, dtype=float),
        geometry=geometry,
    )


__all__ = [
    "POLISH_STEPS",
    "PairGeometry",
    "ParallelPairLeg",
    "closed_form_ik",
    "pair_geometry",
    "parallel_pair_leg",
]
