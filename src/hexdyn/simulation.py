"""Does the plan walk? The planned torques driving the robot in MuJoCo.

:func:`simulate` stands the MuJoCo model of the analysis's robot (:mod:`hexdyn.mujoco_model`),
with the plan's payload on its trunk, on the plan's ground plane (level or sloped), starts it
from the plan's first state and drives every joint with hexdyn's planned torque (feed-forward)
plus PD on the planned angles and rates, optionally with a balance feedback on the trunk
(:class:`BaseBalance`), then compares the motion MuJoCo integrates with the plan.
See docs/simulation.md for what is modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hexdyn.contact.least_squares import contact_map
from hexdyn.errors import ModelError, ParameterError
from hexdyn.mujoco_model import (
    MujocoRobot,
    build_mujoco_robot,
    effort_limits,
    from_mujoco_configuration,
    to_mujoco_state,
)
from hexdyn.payload import Payload
from hexdyn.result import GaitAnalysis
from hexdyn.rotations import (
    quaternion_conjugate,
    quaternion_log,
    quaternion_matrices,
    quaternion_product,
    quaternion_yaw,
    wxyz_from_xyzw,
    z_onto_quaternions,
)

#: Radius of the contact sphere of a foot whose URDF has no sphere at the foot point, m.
DEFAULT_FOOT_RADIUS_M = 0.01
#: Default PD bandwidth of every joint, Hz (docs/simulation.md).
DEFAULT_BANDWIDTH_HZ = 3.0
#: Contact softness: MuJoCo's solref (time constant s, damping ratio) and solimp of the feet.
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
#: Friction cone: elliptic, with this ratio of frictional to normal impedance (less slip).
IMPRATIO = 10.0
#: ``fell``: base below this fraction of its planned height, or tilted beyond this angle.
FALL_HEIGHT_FRACTION = 0.5
FALL_TILT_RAD = math.radians(30.0)
#: A support foot counts as carried above this fraction of its mean share of the weight.
LOADED_FRACTION = 0.05
#: Upper bound of the trunk's balance-feedback bandwidth, Hz.
MAX_BALANCE_HZ = 20.0
#: A joint is saturated where its actuator force is within this fraction of its effort limit.
_SATURATION_FRACTION = 1.0 - 1e-9


@dataclass(frozen=True, eq=False)
class Simulation:
    """A simulated walk beside its plan; N samples at the analysis's times.

    Attributes:
        t: (N,) s.
        base_position: (N, 3) m, simulated trunk origin, world frame.
        planned_base_position: (N, 3) m, the plan's.
        base_orientation: (N, 4) simulated trunk orientation, quaternion ``x y z w``.
        q: (N, nq) simulated configuration in :attr:`GaitAnalysis.q`'s layout
            (``q[:, :3] == base_position``).
        planned_q: (N, nq) the plan's.
        foot_positions: (N, n_legs, 3) m, simulated foot points, world frame.
        contact_forces: (N, n_legs, 3) N, MuJoCo's force of the floor on each foot, world frame.
        planned_foot_forces: (N, n_legs, 3) N, the analysis's.
        planned_contact: (N, n_legs) bool, the plan's support.
        applied_tau: (N, n_joints) N·m, the actuators' torques after the effort limits.
        saturated: (N, n_joints) bool, the actuator at its effort limit.
        fell: True where the base is below half its planned height above the ground or
            tilted beyond 30° from the ground's normal (:func:`fall_mask`).
        feedforward: the scale of the planned torque (1 on, 0 off).
        kp: (n_joints,) N·m/rad; kd: (n_joints,) N·m·s/rad.
        effort_limit: (n_joints,) N·m (inf: none).
        timestep_s: MuJoCo's step, s. mu: the floor's friction coefficient.
        notes: what was changed to make MuJoCo accept the robot.
        balance_hz: bandwidth of the trunk's balance feedback, Hz; None where it was off.
        cycle_time_s: the gait's cycle time, s (the per-cycle figures of :meth:`summary`).
        ground_normal: (3,) the floor's unit normal, world frame (the plan's ground plane's;
            +z on level ground): slip is measured along the floor, normal forces along it.
        ground_offset_m: the plan's ground plane is ``ground_normal · p = ground_offset_m``.
    """

    t: np.ndarray
    base_position: np.ndarray
    planned_base_position: np.ndarray
    base_orientation: np.ndarray
    q: np.ndarray
    planned_q: np.ndarray
    foot_positions: np.ndarray
    contact_forces: np.ndarray
    planned_foot_forces: np.ndarray
    planned_contact: np.ndarray
    applied_tau: np.ndarray
    saturated: np.ndarray
    fell: np.ndarray
    feedforward: float
    kp: np.ndarray
    kd: np.ndarray
    effort_limit: np.ndarray
    timestep_s: float
    mu: float
    notes: tuple[str, ...] = field(default=())
    balance_hz: float | None = None
    cycle_time_s: float | None = None
    ground_normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    ground_offset_m: float = 0.0

    def _along_floor(self, travel: np.ndarray) -> np.ndarray:
        """(..., 3) displacements with their component along the floor's normal removed."""
        n = self.ground_normal
        return travel - (travel @ n)[..., None] * n

    def _normal(self, forces: np.ndarray) -> np.ndarray:
        """(...) the component of forces (..., 3) along the floor's normal, N."""
        return np.asarray(forces @ self.ground_normal)

    @property
    def body_error_m(self) -> np.ndarray:
        """(N,) distance of the simulated trunk origin from the planned one, m."""
        return np.linalg.norm(self.base_position - self.planned_base_position, axis=1)

    def heading_error_rad(self) -> np.ndarray:
        """(N,) simulated minus planned yaw of the trunk, rad, wrapped to (-pi, pi]."""
        yaw = quaternion_yaw(self.base_orientation)
        planned = quaternion_yaw(self.planned_q[:, 3:7])
        return np.angle(np.exp(1j * (yaw - planned)))

    def support_slip_m(self) -> np.ndarray:
        """(n_legs,) largest travel along the floor of each foot within one planned support, m.

        Along the floor: the foot's displacement less its component along
        :attr:`ground_normal` (the horizontal travel on level ground).
        """
        return self._slip(self.planned_contact)

    def _slip(self, support: np.ndarray) -> np.ndarray:
        slip = np.zeros(support.shape[1])
        for leg in range(len(slip)):
            for start, stop in _runs(support[:, leg]):
                p = self.foot_positions[start:stop, leg]
                travel = np.linalg.norm(self._along_floor(p - p[0]), axis=1)
                slip[leg] = max(slip[leg], float(travel.max()))
        return slip

    def support_contact(self) -> np.ndarray:
        """(N, n_legs) bool: planned support where MuJoCo's floor carries the foot.

        Carried is a normal force above :data:`LOADED_FRACTION` of the robot's mean weight
        share per support foot (the mean total normal force over the mean count of planned
        support feet).
        """
        normal = self._normal(self.contact_forces)
        feet = max(float(self.planned_contact.sum(axis=1).mean()), 1.0)
        threshold = LOADED_FRACTION * float(normal.sum(axis=1).mean()) / feet
        return self.planned_contact & (normal > threshold)

    def airborne_in_support(self) -> np.ndarray:
        """(n_legs,) fraction of each foot's planned support samples in which it is not carried."""
        planned = self.planned_contact.sum(axis=0)
        carried = self.support_contact().sum(axis=0)
        return np.where(planned > 0, 1.0 - carried / np.maximum(planned, 1), 0.0)

    def loaded_slip_m(self) -> np.ndarray:
        """(n_legs,) largest travel along the floor of a foot while the floor carries it, m.

        Like :meth:`support_slip_m`, over each run of :meth:`support_contact` instead of the
        planned support: a foot that lands late or lifts early travels in the air, which is
        not slip.
        """
        return self._slip(self.support_contact())

    def normal_force_error(self) -> tuple[np.ndarray, np.ndarray]:
        """Realized minus planned normal force in mid-support (the middle half of each support).

        Returns:
            ``(rms_N, relative)``, each (n_legs,): the RMS difference, N, and that over the RMS
            planned normal force.
        """
        n_legs = self.planned_contact.shape[1]
        rms = np.full(n_legs, np.nan)
        relative = np.full(n_legs, np.nan)
        for leg in range(n_legs):
            rows = [
                np.arange(start + (stop - start) // 4, stop - (stop - start) // 4)
                for start, stop in _runs(self.planned_contact[:, leg])
            ]
            if not rows:
                continue
            idx = np.concatenate(rows)
            planned = self._normal(self.planned_foot_forces[idx, leg])
            diff = self._normal(self.contact_forces[idx, leg]) - planned
            rms[leg] = float(np.sqrt(np.mean(diff**2)))
            relative[leg] = rms[leg] / max(float(np.sqrt(np.mean(planned**2))), 1e-12)
        return rms, relative

    def orientation_error_rad(self) -> np.ndarray:
        """(N, 3) the trunk's orientation error ``log(R_plan R_simᵀ)``, rad, world axes."""
        relative = quaternion_product(
            self.planned_q[:, 3:7], quaternion_conjugate(self.base_orientation)
        )
        return quaternion_log(relative)

    def support_diagonal_tilt_rad(self) -> np.ndarray:
        """(N,) the trunk's orientation error about the line through two support feet, rad.

        Where the plan has exactly two feet in support (a trot's diagonal), the component of
        :meth:`orientation_error_rad` along the horizontal unit vector from the first to the
        second simulated support foot: the rotation two point feet cannot resist. NaN where
        the plan has more or fewer feet in support.
        """
        out = np.full(len(self.t), np.nan)
        error = self.orientation_error_rad()
        pairs = self.planned_contact.sum(axis=1) == 2
        for k in np.flatnonzero(pairs):
            a, b = np.flatnonzero(self.planned_contact[k])
            axis = self.foot_positions[k, b] - self.foot_positions[k, a]
            axis[2] = 0.0
            length = float(np.linalg.norm(axis))
            if length > 1e-9:
                out[k] = float(error[k] @ axis) / length
        return out

    def per_cycle_max(self, values: np.ndarray) -> list[float]:
        """The largest |value| of each gait cycle (NaN samples skipped; empty cycles NaN)."""
        if self.cycle_time_s is None or not self.cycle_time_s > 0.0:
            return []
        elapsed = self.t - self.t[0]
        cycles = max(1, round(float(elapsed[-1]) / self.cycle_time_s))
        index = np.minimum(np.floor(elapsed / self.cycle_time_s + 1e-9).astype(int), cycles - 1)
        out = []
        for cycle in range(cycles):
            chunk = np.abs(values[index == cycle])
            chunk = chunk[np.isfinite(chunk)]
            out.append(float(chunk.max()) if chunk.size else float("nan"))
        return out

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary: tracking errors (m, rad), slip (m), forces (N), saturation."""
        error = self.body_error_m
        heading = self.heading_error_rad()
        rms_N, relative = self.normal_force_error()
        diagonal = self.support_diagonal_tilt_rad()
        return {
            "feedforward": self.feedforward,
            "duration_s": float(self.t[-1] - self.t[0]),
            "fell": bool(self.fell.any()),
            "first_fall_s": float(self.t[np.argmax(self.fell)]) if self.fell.any() else None,
            "body_error_rms_m": float(np.sqrt(np.mean(error**2))),
            "body_error_max_m": float(error.max()),
            "heading_error_max_rad": float(np.abs(heading).max()),
            "support_slip_max_m": float(self.support_slip_m().max()),
            "support_slip_m": self.support_slip_m().tolist(),
            "loaded_slip_max_m": float(self.loaded_slip_m().max()),
            "airborne_in_support": self.airborne_in_support().tolist(),
            "normal_force_rms_error_N": rms_N.tolist(),
            "normal_force_relative_rms_error": relative.tolist(),
            "saturated_samples": int(self.saturated.any(axis=1).sum()),
            "balance_hz": self.balance_hz,
            "body_error_max_per_cycle_m": self.per_cycle_max(error),
            "body_error_growth_per_cycle": _growth(self.per_cycle_max(error)),
            "diagonal_tilt_max_per_cycle_rad": self.per_cycle_max(diagonal),
            "diagonal_tilt_growth_per_cycle": _growth(self.per_cycle_max(diagonal)),
            "kp_Nm_per_rad": self.kp.tolist(),
            "kd_Nms_per_rad": self.kd.tolist(),
            "timestep_s": self.timestep_s,
            "mu": self.mu,
            "notes": list(self.notes),
        }


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` of each run of True in a 1-D bool array."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def _growth(per_cycle: list[float]) -> float | None:
    """Geometric mean ratio of successive per-cycle maxima (1: steady; > 1: growing)."""
    values = np.asarray(per_cycle, dtype=float)
    if len(values) < 2 or not np.isfinite(values).all() or (values <= 0.0).any():
        return None
    return float((values[-1] / values[0]) ** (1.0 / (len(values) - 1)))


def _tilt(quat_xyzw: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(N,) angle between the trunk's z axis and the unit ``normal``, rad."""
    z_axis = quaternion_matrices(quat_xyzw)[:, :, 2]
    return np.arccos(np.clip(z_axis @ normal, -1.0, 1.0))


def fall_mask(
    q: np.ndarray,
    planned_q: np.ndarray,
    hip_z_m: float = 0.0,
    normal: np.ndarray | None = None,
    offset_m: float = 0.0,
) -> np.ndarray:
    """Where a simulated robot has fallen: ``fell`` of :class:`Simulation`.

    Fallen is the hips below :data:`FALL_HEIGHT_FRACTION` (half) of their planned height above
    the ground plane ``n · p = offset_m`` (the trunk's origin plus ``hip_z_m``: a root on the
    ground has a planned height of about 0), or the trunk's z axis tilted more than
    :data:`FALL_TILT_RAD` (30°) from the plane's normal n (the world's vertical on level
    ground).

    Args:
        q: (N, nq) simulated configurations, ``[x y z qx qy qz qw joints]``.
        planned_q: (N, nq) the plan's.
        hip_z_m: the hips' centroid above the trunk's origin, m (``robot.hip_centre_body_m[2]``).
        normal: (3,) the ground's unit normal, world frame; None: +z.
        offset_m: the plane's offset along it, m.

    Returns:
        (N,) bool.
    """
    n = np.array([0.0, 0.0, 1.0]) if normal is None else np.asarray(normal, dtype=float)
    height = q[:, :3] @ n - offset_m + hip_z_m
    low = height < FALL_HEIGHT_FRACTION * (planned_q[:, :3] @ n - offset_m + hip_z_m)
    return np.asarray(low | (_tilt(q[:, 3:7], n) > FALL_TILT_RAD))


def check_balance_hz(value: Any) -> float:
    """``balance_hz`` as a float in (0, MAX_BALANCE_HZ] Hz; a ParameterError naming it otherwise."""
    hz = float(value)
    if not (math.isfinite(hz) and 0.0 < hz <= MAX_BALANCE_HZ):
        raise ParameterError(
            "balance_hz", value,
            f"balance_hz must be in (0, {MAX_BALANCE_HZ:g}] Hz, got {value}; None turns it off",
        )
    return hz


class BaseBalance:
    """Balance feedback on the trunk: a corrective wrench shared by the support feet.

    At each plan sample the trunk's errors against the plan (position ``e_p`` and velocity
    ``e_v`` of its origin, world frame; orientation ``e_R = log(R_plan R_simᵀ)`` and angular
    velocity ``e_ω``, world frame) give a wrench about the trunk origin,

    ``F = m (ω² e_p + 2 ω e_v)``,  ``M = I (ω² e_R + 2 ω e_ω)``,  ω = 2π·bandwidth,

    with m the robot's mass and I the trunk-frame angular block of MuJoCo's mass matrix at the
    first state (the whole robot's rotational inertia about the trunk origin, legs locked),
    turned into world axes. The smallest foot forces ``Δf`` (least squares) of the planned
    support feet with ``Σ Δf = F`` and ``Σ (p_i − p_trunk) × Δf = M`` are then made by the
    joints, ``τ = −Σ J_iᵀ Δf`` (``J_i``: the foot point's world Jacobian, joint columns), and
    held over the steps to the next sample. Two feet cannot make a moment about the line
    through them: that part of ``M`` is left out, by the least squares. Friction cones and
    effort limits are not considered by the distribution (the actuators still clip).
    """

    def __init__(self, mj: MujocoRobot, result: GaitAnalysis, bandwidth_hz: float, data: Any):
        import mujoco

        self.bandwidth_hz = bandwidth_hz
        self._mj = mj
        self._omega = 2.0 * math.pi * bandwidth_hz
        self._mass = float(result.robot.total_mass_kg)
        model = mj.model
        mujoco.mj_forward(model, data)  # the mass matrix at the state data holds
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        self._inertia_body = full[3:6, 3:6].copy()
        self._contact = result.contact
        n = result.n_samples
        self._qpos = np.zeros((n, model.nq))
        self._qvel = np.zeros((n, model.nv))
        for k in range(n):
            self._qpos[k], self._qvel[k], _ = to_mujoco_state(
                mj, result.robot, result.q[k], result.v[k]
            )
        self._jacp = np.zeros((3, model.nv))

    def wrench(self, data: Any, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(F, M)``, N and N·m, world axes, about the trunk origin, at plan sample k."""
        import mujoco
        import pinocchio as pin

        plan_pos, plan_vel = self._qpos[k], self._qvel[k]
        flat = np.zeros(9)
        mujoco.mju_quat2Mat(flat, plan_pos[3:7])
        rotation_plan = flat.reshape(3, 3)
        rotation = data.xmat[self._mj.trunk_body].reshape(3, 3)
        e_p = plan_pos[:3] - data.qpos[:3]
        e_v = plan_vel[:3] - data.qvel[:3]
        e_r = pin.log3(rotation_plan @ rotation.T)
        e_w = rotation_plan @ plan_vel[3:6] - rotation @ data.qvel[3:6]
        w = self._omega
        inertia = rotation @ self._inertia_body @ rotation.T
        force = self._mass * (w * w * e_p + 2.0 * w * e_v)
        moment = inertia @ (w * w * e_r + 2.0 * w * e_w)
        return force, moment

    def torques(self, data: Any, k: int) -> np.ndarray:
        """(n_joints,) N·m: the joint torques that make the corrective wrench at sample k."""
        import mujoco

        mj = self._mj
        legs = np.flatnonzero(self._contact[k])
        out = np.zeros(len(mj.dof_joints))
        if len(legs) == 0:
            return out
        force, moment = self.wrench(data, k)
        origin = data.xpos[mj.trunk_body]
        points = data.xpos[mj.foot_bodies[legs]]
        grasp = contact_map(points, origin)  # (6, 3k): the feet's forces to their wrench
        delta = np.linalg.lstsq(grasp, np.concatenate([force, moment]), rcond=1e-9)[0]
        for i, leg in enumerate(legs):
            body = int(mj.foot_bodies[leg])
            mujoco.mj_jac(mj.model, data, self._jacp, None, points[i], body)
            out -= self._jacp[:, mj.dof_joints].T @ delta[3 * i : 3 * i + 3]
        return out


def _foot_radius(spec: Any, feet: list[str]) -> float:
    """The smallest URDF sphere centred at a foot point, or :data:`DEFAULT_FOOT_RADIUS_M`."""
    import mujoco

    radii = []
    for name in feet:
        for geom in spec.body(name).geoms:
            at_point = np.allclose(geom.pos, 0.0, atol=1e-9)
            if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE and at_point:
                radii.append(float(geom.size[0]))
    return min(radii) if len(radii) == len(feet) else DEFAULT_FOOT_RADIUS_M


def ground_offset_m(result: GaitAnalysis, normal: np.ndarray) -> float:
    """Where the plan's ground plane lies along ``normal``, m.

    The median ``n · p`` of the planned support feet: 0 for a plane through the world origin,
    as the planner's.
    """
    feet = np.asarray(result.foot_positions)[np.asarray(result.contact, dtype=bool)]
    return float(np.median(feet @ normal)) if len(feet) else 0.0


def _floor_hook(
    mu: float,
    joints: tuple[str, ...],
    radii: list[float],
    normal: np.ndarray | None = None,
    offset_m: float = 0.0,
) -> Any:
    """The spec hook that adds the floor, the foot spheres and the joint actuators.

    The floor is the plan's ground plane ``n · p = offset_m`` (``normal`` n, world frame;
    level if None) moved one foot radius down along n. Only the foot spheres touch the floor;
    the actuators' gains and limits are set on the compiled model.
    """
    n = np.array([0.0, 0.0, 1.0]) if normal is None else np.asarray(normal, dtype=float)
    import mujoco

    def hook(spec: Any, feet: list[str]) -> None:
        for name in joints:
            actuator = spec.add_actuator()
            actuator.name = f"{name}_motor"
            actuator.target = name
            actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
            actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
            actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-1.0, 1.0]
        for geom in spec.geoms:
            geom.contype = 0
            geom.conaffinity = 0
        radius = _foot_radius(spec, feet)
        radii.append(radius)
        # the feet and the floor share one contact model
        contact = {
            "condim": 3,
            "friction": [mu, 0.005, 0.0001],
            "solref": list(CONTACT_SOLREF),
            "solimp": list(CONTACT_SOLIMP),
        }
        for name in feet:
            spec.body(name).add_geom(
                name=f"{name}_contact",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[radius, 0.0, 0.0],
                contype=1,
                conaffinity=0,
                **contact,
            )
        # the plan's foot point is the contact point: the floor lies one radius below the
        # plan's ground plane, along its normal, so that a sphere centred on a planned foot
        # point just touches it
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 1.0],
            pos=list((offset_m - radius) * n),
            quat=list(wxyz_from_xyzw(z_onto_quaternions(n / np.linalg.norm(n)))),  # z onto n
            contype=0,
            conaffinity=1,
            **contact,
        )
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.impratio = IMPRATIO

    return hook


def default_gains(
    mj: MujocoRobot, result: GaitAnalysis, bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ
) -> tuple[np.ndarray, np.ndarray]:
    """PD gains of about ``bandwidth_hz`` per joint, critically damped.

    ``K_p = I ω²`` and ``K_d = 2 I ω`` with ω = 2π·bandwidth and I the joint's inertia: the
    diagonal of MuJoCo's mass matrix at the plan's first state (the leg outboard of the joint)
    plus the joint's share of the robot's mass, ``m / n_legs``, at the distance from the
    joint's axis to its foot.

    Returns:
        ``(kp, kd)``, each (n_joints,), N·m/rad and N·m·s/rad.
    """
    import mujoco

    robot = result.robot
    model = mj.model
    data = mujoco.MjData(model)
    qpos, _, _ = to_mujoco_state(mj, robot, result.q[0], result.v[0])
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    unit = np.zeros(model.nv)
    column = np.zeros(model.nv)
    share = robot.total_mass_kg / robot.n_legs
    inertia = np.zeros(len(mj.dof_joints))
    legs = result.joint_leg_index
    for j, dof in enumerate(mj.dof_joints):
        joint = int(model.dof_jntid[dof])
        axis = data.xaxis[joint]
        arm = data.xpos[mj.foot_bodies[legs[j]]] - data.xanchor[joint]
        distance = np.linalg.norm(arm - axis * (arm @ axis))
        unit[:] = 0.0
        unit[dof] = 1.0
        mujoco.mj_mulM(model, data, column, unit)  # a column of the mass matrix
        inertia[j] = column[dof] + share * distance**2
    omega = 2.0 * math.pi * bandwidth_hz
    return inertia * omega**2, 2.0 * inertia * omega


def _gain(name: str, value: Any, n: int) -> np.ndarray:
    try:
        gain = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise ParameterError(
            name, value,
            f"{name} must be one number or {n} numbers (one per joint, in the analysis's joint "
            f"order), got {value!r}",
        ) from None
    if not (np.isfinite(gain).all() and (gain >= 0.0).all()):
        raise ParameterError(name, value, f"{name} must be finite and >= 0, got {value}")
    return gain


def steps_per_sample(timestep: Any, rate_hz: float) -> int:
    """MuJoCo steps per plan sample: ``(1 / rate_hz) / timestep``, which must be an integer.

    A step that does not divide the plan's sample period would run the plan at another time
    scale (each sample held for a whole number of steps), so it is refused.

    Raises:
        ParameterError: ``timestep`` is not a finite number in (0, 1/rate] s, or the period is
            not a whole number of steps (within 1e-9 relative).
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ParameterError("rate_hz", rate_hz, f"the plan's rate must be > 0 Hz, got {rate_hz}")
    period = 1.0 / rate_hz
    try:
        step = float(timestep)
    except (TypeError, ValueError):
        step = math.nan
    if not (math.isfinite(step) and 0.0 < step <= period):
        raise ParameterError(
            "timestep", timestep, f"timestep must be in (0, {period:g}] s, got {timestep}"
        )
    ratio = period / step
    steps = max(1, round(ratio))
    if abs(ratio - steps) > 1e-9 * ratio:
        raise ParameterError(
            "timestep", timestep,
            f"timestep {step:g} s does not divide the plan's sample period (rate {rate_hz:g} Hz, "
            f"{period:g} s: {ratio:.6g} steps); it would change the plan's time scale: choose "
            f"the period over a whole number, e.g. {period / steps:g} s",
        )
    return steps


@dataclass(frozen=True, eq=False)
class SimulationWorld:
    """The MuJoCo model :func:`simulate` drives and where its floor lies.

    Attributes:
        robot: the analysis's robot with its payload, the floor and the actuators.
        normal: (3,) the floor's unit normal, world frame (the plan's ground normal).
        offset_m: the plan's ground plane is ``normal · p = offset_m``; the floor plane lies
            one foot radius below it.
        foot_radius_m: the feet's contact spheres' radius, m.
        payload: the payload on the trunk body.
    """

    robot: MujocoRobot
    normal: np.ndarray
    offset_m: float
    foot_radius_m: float
    payload: Payload


def simulation_world(
    result: GaitAnalysis, mu: float, *, balance_inertia: bool = False
) -> SimulationWorld:
    """The analysed robot (payload included) on the plan's ground plane, in MuJoCo.

    Raises:
        ModelError: MuJoCo refuses the robot, or its total mass is not the analysed robot's.
    """
    from hexdyn.viz.frames import ground_normal

    robot = result.robot
    normal = ground_normal(result)
    offset = ground_offset_m(result, normal)
    payload = Payload.of_info(result.info)
    radii: list[float] = []
    mj = build_mujoco_robot(
        robot,
        balance_inertia=balance_inertia,
        spec_hook=_floor_hook(mu, robot.joint_names, radii, normal, offset),
        payload=payload,
    )
    mass = float(mj.model.body_mass.sum())
    if not math.isclose(mass, robot.total_mass_kg, rel_tol=1e-9, abs_tol=1e-12):
        raise ModelError(
            f"MuJoCo's robot weighs {mass:.6g} kg, the analysed one {robot.total_mass_kg:.6g} "
            f"kg (payload {payload.mass_kg:g} kg from the analysis's info): the simulation "
            "would walk another robot"
        )
    return SimulationWorld(mj, normal, offset, radii[0], payload)


def simulate(
    result: GaitAnalysis,
    *,
    feedforward: bool | float = True,
    kp: float | np.ndarray | None = None,
    kd: float | np.ndarray | None = None,
    cycles: int | None = None,
    timestep: float = 1e-3,
    mu: float | None = None,
    balance_inertia: bool = False,
    balance_hz: float | None = None,
) -> Simulation:
    """Drive the MuJoCo model of the analysis's robot with the planned torques.

    The robot carries the plan's payload (``info["payload_kg"]`` at ``info["payload_com_m"]``
    on the trunk, :func:`hexdyn.mujoco_model.add_payload`) and stands on the plan's ground
    plane (``info["ground_normal_world"]``, through the planned support feet).

    Each joint's actuator gives ``s·τ_plan + K_p (q_plan − q) + K_d (q̇_plan − q̇)``, clipped
    to the URDF's effort limit, with the plan interpolated linearly between its samples. The
    PD part is integrated implicitly (MuJoCo's ``implicitfast``), so large ``K_d`` stays stable.

    Args:
        result: the analysis whose plan and torques are simulated.
        feedforward: the scale s of the planned torque: True (1), False (0) or a number, e.g.
            0.8 for a feed-forward 20 % short.
        kp: proportional gains, N·m/rad, one or one per joint; :func:`default_gains` if None.
        kd: derivative gains, N·m·s/rad; :func:`default_gains` if None.
        cycles: gait cycles to simulate, at most the analysis's; all of them if None.
        timestep: MuJoCo's step, s, in (0, 1/rate], dividing the plan's period 1/rate.
        mu: the floor's friction coefficient; the analysis's (0.5 for the paper's model, which
            has none) if None.
        balance_inertia: let MuJoCo repair inertias it refuses (noted in ``notes``).
        balance_hz: bandwidth, Hz, of a balance feedback on the trunk (:class:`BaseBalance`):
            a corrective wrench on the trunk's position and orientation errors, distributed
            to the planned support feet and added as joint torques. None: off.

    Returns:
        The :class:`Simulation`.

    Raises:
        ParameterError: a bad gain, timestep, friction or number of cycles.
        ModelError: MuJoCo refuses the robot (naming the link and the property), or its mass
            is not the analysed robot's.
    """
    import mujoco

    robot = result.robot
    if not robot.floating_base:
        raise ModelError("simulate needs a floating-base analysis")
    try:
        if isinstance(feedforward, str):
            raise TypeError(feedforward)
        scale = float(feedforward)
    except (TypeError, ValueError):
        scale = math.nan
    if not math.isfinite(scale):
        raise ParameterError(
            "feedforward", feedforward,
            "feedforward must be True, False or a finite number (the scale of the planned "
            f"torque, e.g. 0.8), got {feedforward!r}",
        )
    friction = float(mu if mu is not None else (result.mu if result.mu is not None else 0.5))
    if not (math.isfinite(friction) and friction > 0.0):
        raise ParameterError("mu", mu, f"mu must be finite and > 0, got {mu}")
    period = 1.0 / result.rate_hz
    steps = steps_per_sample(timestep, result.rate_hz)
    n = result.n_samples
    if cycles is not None:
        available = (n - 1) * period / result.cycle_time_s
        if not (isinstance(cycles, int) and 1 <= cycles <= round(available)):
            raise ParameterError(
                "cycles", cycles,
                f"cycles must be an integer in [1, {round(available)}] (the analysis's), "
                f"got {cycles}; analyze more cycles",
            )
        n = min(n, round(cycles * result.cycle_time_s * result.rate_hz) + 1)

    world = simulation_world(result, friction, balance_inertia=balance_inertia)
    mj, normal, offset, payload = world.robot, world.normal, world.offset_m, world.payload
    radii = [world.foot_radius_m]
    model = mj.model
    n_joints = len(mj.dof_joints)
    default_kp, default_kd = default_gains(mj, result)
    kp_j = default_kp if kp is None else _gain("kp", kp, n_joints)
    kd_j = default_kd if kd is None else _gain("kd", kd, n_joints)
    limits = effort_limits(robot)
    model.opt.timestep = timestep
    model.actuator_gainprm[:, 0] = 1.0
    model.actuator_biasprm[:, :3] = np.column_stack([np.zeros(n_joints), -kp_j, -kd_j])
    model.actuator_forcerange[:] = np.column_stack([-limits, limits])
    model.actuator_forcelimited[:] = np.isfinite(limits)

    data = mujoco.MjData(model)
    qpos, qvel, _ = to_mujoco_state(mj, robot, result.q[0], result.v[0])
    data.qpos[:], data.qvel[:] = qpos, qvel
    foot_geoms = {
        int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{leg.foot_frame}_contact")): i
        for i, leg in enumerate(robot.legs)
    }

    planned_joints = result.q[:n][:, robot.idx_q_joints]
    planned_rates = result.v[:n][:, robot.idx_v_joints]
    # the actuator adds -kp q - kd q̇ itself (implicitly): ctrl holds the rest, the plan's
    # samples interpolated linearly over the steps between them, all computed at once
    ctrl_samples = scale * result.tau[:n] + kp_j * planned_joints + kd_j * planned_rates
    weights = (np.arange(steps) / steps)[None, :, None]
    ctrl_steps = (1.0 - weights) * ctrl_samples[:-1, None, :] + weights * ctrl_samples[1:, None, :]
    balance = (
        None if balance_hz is None
        else BaseBalance(mj, result, check_balance_hz(balance_hz), data)
    )
    qpos_out = np.zeros((n, model.nq))
    feet = np.zeros((n, robot.n_legs, 3))
    forces = np.zeros((n, robot.n_legs, 3))
    applied = np.zeros((n, n_joints))
    wrench = np.zeros(6)
    step, ctrl_now = mujoco.mj_step, data.ctrl
    for k in range(n):
        # mj_step leaves positions and forces of the state before its last step
        ctrl_now[:] = ctrl_samples[k]
        mujoco.mj_forward(model, data)
        correction = None
        if balance is not None:
            correction = balance.torques(data, k)
            ctrl_now += correction
            mujoco.mj_forward(model, data)  # the recorded forces include the correction
        qpos_out[k] = data.qpos
        feet[k] = data.xpos[mj.foot_bodies]
        for c in range(data.ncon):
            contact = data.contact[c]
            leg = foot_geoms.get(int(contact.geom2), foot_geoms.get(int(contact.geom1)))
            if leg is None:
                continue
            mujoco.mj_contactForce(model, data, c, wrench)
            # the contact frame's rows are its axes, the normal first, from geom1 to geom2;
            # the force acts on geom2 along the normal
            force_world = contact.frame.reshape(3, 3).T @ wrench[:3]
            forces[k, leg] += force_world if int(contact.geom2) in foot_geoms else -force_world
        applied[k] = data.actuator_force
        if k == n - 1:
            break
        rows = ctrl_steps[k] if correction is None else ctrl_steps[k] + correction
        for ctrl in rows:
            ctrl_now[:] = ctrl
            step(model, data)

    q_out = from_mujoco_configuration(mj, robot, qpos_out)
    orientation = q_out[:, 3:7]
    planned_q = result.q[:n]
    fell = fall_mask(q_out, planned_q, float(robot.hip_centre_body_m[2]), normal, offset)
    saturated = np.abs(applied) >= _SATURATION_FRACTION * limits
    if normal[2] < 1.0:
        floor = (
            f"floor: the plan's ground plane (normal {', '.join(f'{c:.6g}' for c in normal)}) "
            f"{radii[0]:g} m down along its normal"
        )
    else:
        floor = f"floor at z = {offset - radii[0]:g} m"
    notes = (*mj.notes, f"foot contact spheres of radius {radii[0]:g} m; {floor}")
    if not payload.empty:
        at = ", ".join(f"{c:g}" for c in payload.com_body_m)
        notes = (*notes, f"payload {payload.mass_kg:g} kg at ({at}) m on the trunk body")
    return Simulation(
        t=result.t[:n].copy(),
        base_position=q_out[:, :3].copy(),
        planned_base_position=planned_q[:, :3].copy(),
        base_orientation=orientation.copy(),
        q=q_out,
        planned_q=planned_q.copy(),
        foot_positions=feet,
        contact_forces=forces,
        planned_foot_forces=result.foot_forces[:n].copy(),
        planned_contact=result.contact[:n].copy(),
        applied_tau=applied,
        saturated=saturated,
        fell=fell,
        balance_hz=None if balance is None else balance.bandwidth_hz,
        cycle_time_s=float(result.cycle_time_s),
        feedforward=scale,
        kp=kp_j,
        kd=kd_j,
        effort_limit=limits,
        timestep_s=float(timestep),
        mu=friction,
        notes=notes,
        ground_normal=normal,
        ground_offset_m=offset,
    )
