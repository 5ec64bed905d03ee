"""The robot: a Pinocchio model and its legs, loaded from a URDF."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError
from hexdyn.resources import default_urdf_path


@dataclass(frozen=True)
class Leg:
    """One leg: a serial chain of one-DoF joints from the trunk to a foot frame.

    Attributes:
        number: 1-based position in the robot's leg order (the paper's 1..6 for the hexapod:
            front to rear, left before right).
        name: e.g. ``"front_left"``; the common prefix of the joint names where there is one.
        side: ``"left"`` (hip at +y in the body frame), ``"right"`` (-y) or ``"center"``.
        joint_names: names of the leg's joints from the trunk outwards.
        joint_ids: Pinocchio joint indices, same order.
        idx_q: indices of the leg's joints in the configuration vector q.
        idx_v: indices of the leg's joints in the velocity vector v.
        foot_frame: name of the foot frame (the contact point is its origin).
        foot_frame_id: Pinocchio frame index of the foot.
        hip_position_body: position of the first joint in the body (trunk) frame, m, (3,).
        hip_rotation_body: orientation of the first joint's frame in the body frame, (3, 3).
    """

    number: int
    name: str
    side: str
    joint_names: tuple[str, ...]
    joint_ids: tuple[int, ...]
    idx_q: tuple[int, ...]
    idx_v: tuple[int, ...]
    foot_frame: str
    foot_frame_id: int
    hip_position_body: np.ndarray = field(repr=False)
    hip_rotation_body: np.ndarray = field(repr=False)

    @property
    def n_joints(self) -> int:
        """Number of one-DoF joints of the leg."""
        return len(self.joint_names)

    @property
    def hip_placement_body(self) -> pin.SE3:
        """The hip (first joint) placement in the body frame as a ``pinocchio.SE3``."""
        return pin.SE3(self.hip_rotation_body, self.hip_position_body)


@dataclass(frozen=True)
class Robot:
    """A legged robot loaded for analysis.

    Attributes:
        model: the Pinocchio model; a free-flyer root joint when ``floating_base``.
        urdf_path: the URDF actually loaded.
        legs: the legs in order (the hexapod: the paper's 1..6).
        floating_base: whether the model has a free-flyer root joint.
        trunk_frame: name of the trunk (body) frame.
        gravity_world: gravity acceleration, m/s^2, world frame, (3,).
    """

    model: pin.Model
    urdf_path: Path
    legs: tuple[Leg, ...]
    floating_base: bool
    trunk_frame: str
    gravity_world: np.ndarray = field(repr=False)

    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.legs)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of all leg joints in leg order, the column order of torque arrays."""
        return tuple(name for leg in self.legs for name in leg.joint_names)

    @property
    def idx_v_joints(self) -> np.ndarray:
        """Indices in v of all leg joints, in leg order, (n_joints,)."""
        return np.array([i for leg in self.legs for i in leg.idx_v], dtype=int)

    @property
    def idx_q_joints(self) -> np.ndarray:
        """Indices in q of all leg joints, in leg order, (n_joints,)."""
        return np.array([i for leg in self.legs for i in leg.idx_q], dtype=int)

    @property
    def total_mass_kg(self) -> float:
        """Total mass of the robot, kg."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def leg(self, key: int | str) -> Leg:
        """A leg by its 1-based number or its name."""
        for leg in self.legs:
            if key in (leg.number, leg.name):
                return leg
        choices = ", ".join(f"{leg.number} ({leg.name})" for leg in self.legs)
        raise ModelError(f"no leg {key!r}; this robot's legs: {choices}")

    def neutral_configuration(self) -> np.ndarray:
        """Pinocchio's neutral configuration q, (nq,)."""
        return np.asarray(pin.neutral(self.model), dtype=float)

    def summary(self) -> str:
        """A short human-readable description of the robot."""
        lines = [
            f"robot {self.model.name!r} from {self.urdf_path}",
            f"  mass {self.total_mass_kg:.3f} kg, nq {self.model.nq}, nv {self.model.nv}, "
            f"{'floating' if self.floating_base else 'fixed'} base, "
            f"trunk frame {self.trunk_frame!r}",
            f"  {self.n_legs} legs:",
        ]
        for leg in self.legs:
            hip = ", ".join(f"{x:+.4f}" for x in leg.hip_position_body)
            lines.append(
                f"    {leg.number} {leg.name:<14} {leg.side:<6} hip ({hip}) m, "
                f"foot {leg.foot_frame!r}, joints {', '.join(leg.joint_names)}"
            )
        return "\n".join(lines)


def load_robot(
    urdf: str | Path | None = None,
    *,
    floating_base: bool = True,
    gravity_world: tuple[float, float, float] = (0.0, 0.0, -9.81),
) -> Robot:
    """Load a legged robot from a URDF and find its legs.

    Args:
        urdf: path of the URDF; the paper's hexapod (``urdf/hexapod.urdf``) by default.
        floating_base: give the model a free-flyer root joint (q = [x y z qx qy qz qw joints],
            v = [linear, angular (base frame), joints]); else the trunk is fixed to the world.
        gravity_world: gravity, m/s^2, world frame (the paper: g = 9.81 m/s^2 down).

    Returns:
        The :class:`Robot`.

    Raises:
        ModelError: the file is missing or not a URDF Pinocchio can read, or no legs are found
            (the message lists the chains found and why each was not taken).
    """
    from hexdyn.model.discovery import discover_legs, trunk_link_name

    path = Path(urdf) if urdf is not None else default_urdf_path()
    if not path.is_file():
        raise ModelError(f"URDF file {path} does not exist")
    try:
        if floating_base:
            model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        else:
            model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:
        raise ModelError(f"Pinocchio cannot load {path} as a URDF: {exc}") from exc
    gravity = np.asarray(gravity_world, dtype=float)
    model.gravity = pin.Motion(gravity, np.zeros(3))
    trunk = trunk_link_name(path)
    legs = discover_legs(model, path, trunk)
    return Robot(
        model=model,
        urdf_path=path.resolve(),
        legs=legs,
        floating_base=floating_base,
        trunk_frame=trunk,
        gravity_world=gravity,
    )
