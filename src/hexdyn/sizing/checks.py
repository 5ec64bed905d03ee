"""The sizing checks of each joint's actuator over a gait, and the energy of walking.

Per joint, over every sample k of the motion (safety factor s):

* torque–speed: ``s |τ_k| <= τ_stall (1 - |q̇_k| / ω_no-load)``, the DC-motor line at the
  datasheet's voltage;
* thermal: ``s RMS(τ) <= τ_rated`` (not checked where the datasheet gives no rated torque);
* the margin ``τ_avail(|q̇_k|) - s |τ_k|`` (N·m) at the worst sample, with its time, leg and
  phase.

Electrical power of a joint ``P = τ q̇ + (τ / k_t)² R`` (mechanical power plus copper loss);
without regeneration each joint's power is clipped at zero (a braking joint's energy is lost),
with it the joints' powers add and share energy. Energies are sums ``Σ P_k Δt`` with
``Δt = 1 / rate``; the cost of transport is ``E / (m g d)``, d the distance the body walked.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hexdyn.errors import InputError
from hexdyn.result import GaitAnalysis
from hexdyn.rotations import rotate_vectors
from hexdyn.sizing.armature import armature_torques
from hexdyn.sizing.catalog import Actuator, catalog, lookup

ActuatorChoice = str | Actuator

#: Said beside a joint whose actuator's record gives no rated torque.
THERMAL_NOT_CHECKED = "thermal not checked (no rated torque in the catalog record)"


@dataclass(frozen=True)
class JointSizing:
    """The checks of one joint's actuator.

    Attributes:
        joint: the joint's name.
        actuator: the actuator's name.
        peak_torque_Nm: largest |τ| (with the reflected rotor inertia where known), N·m.
        rms_torque_Nm: RMS of τ over the motion, N·m.
        peak_speed_rad_s: largest |q̇|, rad/s.
        peak_power_W: largest |τ q̇|, W.
        torque_speed_ok: every sample within the torque–speed line (with the safety factor).
        thermal_ok: ``s RMS <= rated``; None where the datasheet gives no rated torque.
        thermal_checked: whether the thermal check was made (False: the catalog record
            gives no rated torque, so ``ok`` rests on the torque–speed line alone).
        ok: ``torque_speed_ok`` and ``thermal_ok`` is not False.
        worst_time_s: time of the sample with the least torque–speed margin, s.
        worst_leg: that sample's leg number.
        worst_phase: ``"support"`` or ``"swing"`` at that sample.
        margin_Nm: ``τ_avail(|q̇|) - s |τ|`` at the worst sample, N·m (< 0: fails).
        thermal_margin_Nm: ``τ_rated - s RMS``, N·m; None without a rated torque.
        armature_kgm2: ``J_rotor N²`` added to the joint, kg m² (0 where unknown).
        armature_peak_torque_Nm: largest |torque| the armature adds, N·m.
        electrical_energy_J: the joint's electrical energy over the motion, J.
    """

    joint: str
    actuator: str
    peak_torque_Nm: float
    rms_torque_Nm: float
    peak_speed_rad_s: float
    peak_power_W: float
    torque_speed_ok: bool
    thermal_ok: bool | None
    thermal_checked: bool
    ok: bool
    worst_time_s: float
    worst_leg: int
    worst_phase: str
    margin_Nm: float
    thermal_margin_Nm: float | None
    armature_kgm2: float
    armature_peak_torque_Nm: float
    electrical_energy_J: float

    @property
    def thermal_note(self) -> str | None:
        """What a reader must know beside ``ok`` when the thermal check was not made."""
        return None if self.thermal_checked else THERMAL_NOT_CHECKED

    def row(self) -> dict[str, Any]:
        """The row as a JSON-ready dict (with ``thermal_note``)."""
        row = {name: getattr(self, name) for name in self.__dataclass_fields__}
        row["thermal_note"] = self.thermal_note
        return row


@dataclass(frozen=True)
class SizingReport:
    """Actuators checked against a gait analysis, and the energy of the walk.

    Attributes:
        joints: one :class:`JointSizing` per joint, in the analysis's joint order.
        actuators: ``{joint: Actuator}`` checked.
        safety_factor: the factor on torque (>= 1 for a margin).
        regenerate: whether braking joints return energy to the others.
        mechanical_energy_J: ``Σ_k Σ_j max(τ q̇, 0) Δt``, J.
        electrical_energy_J: electrical energy over the motion, J.
        energy_per_cycle_J: electrical energy per gait cycle, J.
        mean_electrical_power_W: electrical energy / duration, W.
        cost_of_transport: ``E / (m g d)``; None where the body does not travel.
        distance_m: distance the body walked, m.
        duration_s: ``N Δt``, s.
        mass_kg: the robot's mass, kg.
        passed: every joint ``ok``.
        notes: what the datasheets did not give and what was left out for it.
        tau_Nm: (N, n_joints) torques checked (with armature), N·m.
        speed_rad_s: (N, n_joints) joint speeds, rad/s.
    """

    joints: tuple[JointSizing, ...]
    actuators: Mapping[str, Actuator]
    safety_factor: float
    regenerate: bool
    mechanical_energy_J: float
    electrical_energy_J: float
    energy_per_cycle_J: float
    mean_electrical_power_W: float
    cost_of_transport: float | None
    distance_m: float
    duration_s: float
    mass_kg: float
    passed: bool
    notes: tuple[str, ...] = ()
    tau_Nm: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    speed_rad_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)

    def rows(self) -> list[dict[str, Any]]:
        """One JSON-ready dict per joint."""
        return [j.row() for j in self.joints]

    def failing(self) -> list[str]:
        """Names of the joints that fail."""
        return [j.joint for j in self.joints if not j.ok]

    def to_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict (without the sample arrays)."""
        used = {a.name: a.record() for a in self.actuators.values()}
        return {
            "passed": self.passed,
            "safety_factor": self.safety_factor,
            "regenerate": self.regenerate,
            "mechanical_energy_J": self.mechanical_energy_J,
            "electrical_energy_J": self.electrical_energy_J,
            "energy_per_cycle_J": self.energy_per_cycle_J,
            "mean_electrical_power_W": self.mean_electrical_power_W,
            "cost_of_transport": self.cost_of_transport,
            "distance_m": self.distance_m,
            "duration_s": self.duration_s,
            "mass_kg": self.mass_kg,
            "units": {"torque": "N m", "speed": "rad/s", "power": "W", "energy": "J"},
            "joints": self.rows(),
            "actuators": used,
            "notes": list(self.notes),
        }


def resolve_actuators(
    joint_names: tuple[str, ...],
    actuators: ActuatorChoice | Mapping[str, ActuatorChoice],
    known: Mapping[str, Actuator] | None = None,
) -> dict[str, Actuator]:
    """``{joint: Actuator}`` for every joint from a name, an Actuator or a mapping.

    Raises:
        InputError: an unknown actuator name (the message lists the catalog), a mapping key
            that is not a joint, or a joint without an actuator (named).
    """
    names = known if known is not None else None

    def one(choice: ActuatorChoice) -> Actuator:
        nonlocal names
        if isinstance(choice, Actuator):
            return choice
        if isinstance(choice, str):
            if names is None:
                names = catalog()
            return lookup(choice, names)
        raise InputError(f"an actuator is a catalog name or an Actuator, got {choice!r}")

    if isinstance(actuators, (str, Actuator)):
        chosen = one(actuators)
        return {joint: chosen for joint in joint_names}
    if not isinstance(actuators, Mapping):
        raise InputError(
            "actuators must be a catalog name, an Actuator or a mapping joint name -> either, "
            f"got {type(actuators).__name__}"
        )
    unknown = [key for key in actuators if key not in joint_names]
    if unknown:
        raise InputError(f"no joint {unknown[0]!r}; the robot's joints: {', '.join(joint_names)}")
    missing = [joint for joint in joint_names if joint not in actuators]
    if missing:
        raise InputError(
            f"joint {missing[0]!r} has no actuator ({len(missing)} joint(s) without one: "
            f"{', '.join(missing)}); give one for every joint"
        )
    return {joint: one(actuators[joint]) for joint in joint_names}


def _check_safety(safety_factor: float) -> float:
    try:
        value = float(safety_factor)
    except (TypeError, ValueError) as exc:
        raise InputError(f"safety_factor must be a number >= 1, got {safety_factor!r}") from exc
    if not (np.isfinite(value) and value >= 1.0):
        raise InputError(f"safety_factor must be a finite number >= 1, got {safety_factor!r}")
    return value


def sample_step_s(result: GaitAnalysis) -> float:
    """The sampling step Δt = 1 / rate, s."""
    return 1.0 / float(result.rate_hz)


def distance_walked_m(result: GaitAnalysis) -> float:
    """Distance the body walked: ``|Σ (R v)_xy Δt|``, the horizontal displacement, m.

    The base's linear velocity ``v[:, :3]`` is in base axes (Pinocchio's free flyer), so it is
    turned into world axes by the base orientation ``q[:, 3:7]`` (x, y, z, w) first; summing the
    vector before taking its length leaves out sideways sway, which costs energy but carries
    the body nowhere. 0 for a fixed base.
    """
    if not result.robot.floating_base:
        return 0.0
    velocity_world = rotate_vectors(result.q[:, 3:7], result.v[:, :3])
    displacement = np.sum(velocity_world[:, :2], axis=0) * sample_step_s(result)
    return float(np.linalg.norm(displacement))


def electrical_power_W(
    tau_Nm: np.ndarray, speed_rad_s: np.ndarray, actuators: list[Actuator]
) -> np.ndarray:
    """(N, n_joints) electrical power ``τ q̇ + (τ / k_t)² R`` of each joint, W (signed).

    Joints whose actuator has no torque constant get the mechanical power alone.
    """
    power = tau_Nm * speed_rad_s
    for j, actuator in enumerate(actuators):
        k_t = actuator.torque_constant_Nm_per_A
        resistance = actuator.terminal_resistance_ohm
        if k_t is not None and resistance is not None:
            power[:, j] += (tau_Nm[:, j] / k_t) ** 2 * resistance
    return power


def _joint_sizing(
    result: GaitAnalysis,
    j: int,
    actuator: Actuator,
    tau: np.ndarray,
    armature_kgm2: float,
    armature_extra: np.ndarray,
    energy_J: float,
    safety: float,
) -> JointSizing:
    speed = np.abs(result.joint_velocities[:, j])
    torque = np.abs(tau)
    margin = actuator.available_torque_Nm(speed) - safety * torque
    worst = int(np.argmin(margin))
    rms = float(np.sqrt(np.mean(tau**2)))
    torque_speed_ok = bool(np.all(margin >= 0.0))
    if actuator.rated_torque_Nm is None:
        thermal_ok, thermal_margin = None, None
    else:
        thermal_margin = actuator.rated_torque_Nm - safety * rms
        thermal_ok = bool(thermal_margin >= 0.0)
    leg = int(result.joint_leg_index[j])
    return JointSizing(
        joint=result.joint_names[j],
        actuator=actuator.name,
        peak_torque_Nm=float(torque.max()),
        rms_torque_Nm=rms,
        peak_speed_rad_s=float(speed.max()),
        peak_power_W=float(np.max(np.abs(tau * result.joint_velocities[:, j]))),
        torque_speed_ok=torque_speed_ok,
        thermal_ok=thermal_ok,
        thermal_checked=thermal_ok is not None,
        ok=torque_speed_ok and thermal_ok is not False,
        worst_time_s=float(result.t[worst]),
        worst_leg=result.robot.legs[leg].number,
        worst_phase="support" if bool(result.contact[worst, leg]) else "swing",
        margin_Nm=float(margin[worst]),
        thermal_margin_Nm=thermal_margin,
        armature_kgm2=armature_kgm2,
        armature_peak_torque_Nm=float(np.max(np.abs(armature_extra), initial=0.0)),
        electrical_energy_J=energy_J,
    )


def _notes(chosen: Mapping[str, Actuator]) -> tuple[str, ...]:
    notes = []
    for actuator in dict.fromkeys(chosen.values()):
        missing = []
        if actuator.rotor_inertia_kgm2 is None:
            missing.append("no rotor inertia: reflected inertia left out")
        elif actuator.gear_ratio is None:
            missing.append("no gear ratio: reflected inertia left out")
        if actuator.rated_torque_Nm is None:
            missing.append("no rated torque: thermal check not made")
        if actuator.torque_constant_Nm_per_A is None:
            missing.append("no torque constant: electrical energy without copper loss")
        elif actuator.resistance_ohm is None:
            missing.append(
                f"no winding resistance: R = V / I_stall = "
                f"{actuator.terminal_resistance_ohm:.3g} ohm of the DC-motor line"
            )
        if missing:
            notes.append(f"{actuator.name}: " + "; ".join(missing))
    return tuple(notes)


def size(
    result: GaitAnalysis,
    actuators: ActuatorChoice | Mapping[str, ActuatorChoice],
    *,
    safety_factor: float = 1.5,
    regenerate: bool = False,
    catalog_actuators: Mapping[str, Actuator] | None = None,
) -> SizingReport:
    """Check actuators against the joint torques and speeds of a gait analysis.

    Args:
        result: the :class:`~hexdyn.result.GaitAnalysis`.
        actuators: a catalog name (every joint), an :class:`Actuator`, or a mapping joint name
            -> either (every joint must be given).
        safety_factor: factor >= 1 on the torque in both checks.
        regenerate: let braking joints return energy to the others (no clipping at zero).
        catalog_actuators: the catalog names are looked up in (the shipped one by default).

    Returns:
        The :class:`SizingReport`. Where an actuator gives rotor inertia and gear ratio, the
        torques checked include ``J_rotor N² q̈`` through Pinocchio's armature.

    Raises:
        InputError: an unknown actuator (the catalog is listed), a joint without an actuator,
            a safety factor below 1.
    """
    safety = _check_safety(safety_factor)
    chosen = resolve_actuators(result.joint_names, actuators, catalog_actuators)
    order = [chosen[joint] for joint in result.joint_names]
    armature = {
        joint: actuator.reflected_inertia_kgm2 or 0.0 for joint, actuator in chosen.items()
    }
    extra = armature_torques(result, armature)
    tau = result.tau + extra
    speed = result.joint_velocities
    dt = sample_step_s(result)
    power = electrical_power_W(tau, speed, order)
    if regenerate:
        per_joint_energy = np.sum(power, axis=0) * dt
        electrical = float(np.sum(power) * dt)
    else:
        clipped = np.clip(power, 0.0, None)
        per_joint_energy = np.sum(clipped, axis=0) * dt
        electrical = float(np.sum(clipped) * dt)
    mechanical = float(np.sum(np.clip(tau * speed, 0.0, None)) * dt)
    duration = result.n_samples * dt
    distance = distance_walked_m(result)
    mass = result.robot.total_mass_kg
    g = float(np.linalg.norm(result.robot.gravity_world))
    cot = electrical / (mass * g * distance) if distance > 1e-9 and g > 0.0 else None
    joints = tuple(
        _joint_sizing(
            result, j, order[j], tau[:, j], armature[name], extra[:, j],
            float(per_joint_energy[j]), safety,
        )
        for j, name in enumerate(result.joint_names)
    )
    cycles = duration / result.cycle_time_s if result.cycle_time_s > 0 else 1.0
    return SizingReport(
        joints=joints,
        actuators=chosen,
        safety_factor=safety,
        regenerate=bool(regenerate),
        mechanical_energy_J=mechanical,
        electrical_energy_J=electrical,
        energy_per_cycle_J=electrical / cycles,
        mean_electrical_power_W=electrical / duration,
        cost_of_transport=cot,
        distance_m=distance,
        duration_s=duration,
        mass_kg=mass,
        passed=all(j.ok for j in joints),
        notes=_notes(chosen),
        tau_Nm=tau,
        speed_rad_s=np.abs(speed),
    )
