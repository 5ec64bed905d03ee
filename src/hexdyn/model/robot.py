"""The robot: a Pinocchio model and its legs, loaded from a URDF."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError
from hexdyn.model.legmap import LegMap, StanceSpec
from hexdyn.model.scratch import pinocchio_data
from hexdyn.resources import default_urdf_path

_T = TypeVar("_T")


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
        foot_frame: name of the foot frame (the contact point is its origin): a frame of the
            URDF, or an operational frame hexdyn added at the point the last link's geometry
            or the leg map's ``foot_offset`` gives (:mod:`hexdyn.model.foot_inference`).
        foot_frame_id: Pinocchio frame index of the foot.
        hip_position_body: position of the first joint in the body (trunk) frame, m, (3,).
        hip_rotation_body: orientation of the first joint's frame in the body frame, (3, 3).
        nominal_joints_rad: the leg map's nominal stance, rad, (n_joints,); None if not given.
        nominal_foot_body: the leg map's nominal foot position, body frame, m, (3,); None if
            not given (the stance then comes from the neutral pose, :mod:`hexdyn.stance`).
        foot_source: where the foot point came from, e.g. ``"frame 'FL_foot'"`` or ``"centre
            of the collision sphere (radius 0.020 m) of link 'FL_shank'"``.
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
    nominal_joints_rad: np.ndarray | None = field(default=None, repr=False)
    nominal_foot_body: np.ndarray | None = field(default=None, repr=False)
    foot_source: str = ""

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
        stance: walking defaults from the leg map (all None without one).
        leg_map_path: the leg map file used, if any.
        discovery_notes: the leaf links not taken as feet and why, one line each.
        left_out: the chains that are not legs (heads, arms, tails, sensors) and why, one line
            each.
        inertia_warnings: the implausible mass properties accepted with
            ``allow_implausible_inertia=True``, one line each (empty otherwise); every report
            of the robot carries them (:attr:`report_notes`).

    What is derived from the model and the legs (the legs' kinematics, the default walk, the
    planner's and the dynamics' layouts) is computed once and kept on the robot
    (:meth:`derived`): the model is treated as immutable, so a robot whose Pinocchio model is
    changed in place after loading must be loaded again (``load_robot``, or
    ``dataclasses.replace``, which starts with nothing kept) for the change to be seen.
    """

    model: pin.Model
    urdf_path: Path
    legs: tuple[Leg, ...]
    floating_base: bool
    trunk_frame: str
    gravity_world: np.ndarray = field(repr=False)
    stance: StanceSpec = field(default_factory=StanceSpec)
    leg_map_path: Path | None = None
    discovery_notes: tuple[str, ...] = field(default=(), repr=False)
    left_out: tuple[str, ...] = field(default=(), repr=False)
    inertia_warnings: tuple[str, ...] = field(default=(), repr=False)
    _derived: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def derived(self, key: str, make: Callable[[], _T]) -> _T:
        """``make()``, computed on the first call with ``key`` and kept with the robot.

        Args:
            key: what is kept, e.g. ``"leg_kinematics"``; one name per kind of value.
            make: computes it from the robot.
        """
        try:
            return self._derived[key]
        except KeyError:
            value = self._derived[key] = make()
            return value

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

    @cached_property
    def total_mass_kg(self) -> float:
        """Total mass of the robot, kg."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    @property
    def report_notes(self) -> tuple[str, ...]:
        """What every report of this robot must say about its model, one line each."""
        if not self.inertia_warnings:
            return ()
        return (
            "IMPLAUSIBLE MASS PROPERTIES accepted (allow_implausible_inertia): forces and "
            "torques follow from these values",
            *self.inertia_warnings,
        )

    @cached_property
    def hips_body_m(self) -> np.ndarray:
        """The hips (first joints), body frame, m, (n_legs, 3)."""
        return np.array([leg.hip_position_body for leg in self.legs], dtype=float).reshape(-1, 3)

    @cached_property
    def hip_centre_body_m(self) -> np.ndarray:
        """The centroid of the hips, body frame, m, (3,).

        The trunk's centre wherever the root link's origin is: heights are measured from the
        hips, not from the root's origin (which may sit on the ground).
        """
        return self.hips_body_m.mean(axis=0)

    @cached_property
    def neutral_feet_body_m(self) -> np.ndarray:
        """The feet at the neutral configuration, body frame, m, (n_legs, 3)."""
        data = pinocchio_data(self.model)
        pin.framesForwardKinematics(self.model, data, pin.neutral(self.model))
        trunk = data.oMf[self.model.getFrameId(self.trunk_frame)]
        return np.array(
            [trunk.actInv(data.oMf[leg.foot_frame_id]).translation for leg in self.legs],
            dtype=float,
        ).reshape(-1, 3)

    @cached_property
    def com_neutral_body_m(self) -> np.ndarray:
        """The whole robot's centre of mass at the neutral configuration, body frame, m, (3,)."""
        data = pinocchio_data(self.model)
        q = pin.neutral(self.model)
        pin.framesForwardKinematics(self.model, data, q)
        com = pin.centerOfMass(self.model, data, q)
        trunk = data.oMf[self.model.getFrameId(self.trunk_frame)]
        return np.asarray(trunk.actInv(com), dtype=float)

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
        ]
        if self.leg_map_path is not None:
            lines.append(f"  leg map {self.leg_map_path}")
        lines.extend(f"  {note}" for note in self.report_notes)
        lines.append(f"  {self.n_legs} legs:")
        for leg in self.legs:
            hip = ", ".join(f"{x:+.4f}" for x in leg.hip_position_body)
            lines.append(
                f"    {leg.number} {leg.name:<14} {leg.side:<6} hip ({hip}) m, "
                f"foot {leg.foot_frame!r}, joints {', '.join(leg.joint_names)}"
            )
            if leg.foot_source:
                lines.append(f"      foot from {leg.foot_source}")
        if self.left_out:
            lines.append("  chains left out (not legs):")
            lines.extend(f"    {note}" for note in self.left_out)
        if self.discovery_notes:
            lines.append("  leaf links not taken as feet:")
            lines.extend(f"    {note}" for note in self.discovery_notes)
        return "\n".join(lines)


def load_robot(
    urdf: str | Path | None = None,
    *,
    legs: str | Path | LegMap | None = None,
    floating_base: bool = True,
    gravity_world: tuple[float, float, float] = (0.0, 0.0, -9.81),
    allow_implausible_inertia: bool = False,
    mesh_dirs: tuple[str | Path, ...] = (),
) -> Robot:
    """Load a legged robot from a URDF and find its legs.

    Any URDF whose legs are serial chains of one-DoF joints (revolute, continuous, prismatic)
    from the trunk (the root link) to a foot works; see :mod:`hexdyn.model.discovery` for how
    the feet are found and :mod:`hexdyn.model.legmap` for the leg map that settles ambiguous
    cases. A continuous joint is loaded as a revolute joint without effective limits, so every
    leg joint has one entry in q.

    Args:
        urdf: path of the URDF; the paper's hexapod (``urdf/hexapod.urdf``) by default.
        legs: a leg map (TOML file or :class:`~hexdyn.model.legmap.LegMap`) naming the feet,
            ordering the legs and setting the nominal stance; None to find the legs from the
            URDF tree.
        floating_base: give the model a free-flyer root joint (q = [x y z qx qy qz qw joints],
            v = [linear, angular (base frame), joints]); else the trunk is fixed to the world.
        gravity_world: gravity, m/s^2, world frame (the paper: g = 9.81 m/s^2 down).
        allow_implausible_inertia: load a robot whose mass properties are implausible
            (:mod:`hexdyn.model.plausibility`: placeholder inertials, a radius of gyration
            larger than the robot, a link of a ten-thousandth of the mass, a total mass of
            about zero) instead of refusing it; the problems are then in
            :attr:`Robot.inertia_warnings` and every report of the robot.
        mesh_dirs: more folders to look for meshes in (``package://NAME/...`` as
            ``DIR/NAME/...``) where a foot is inferred from a mesh.

    Returns:
        The :class:`Robot`.

    Raises:
        ModelError: the file is missing, unreadable, not XML or not a URDF Pinocchio can read;
            a number of an ``<inertial>`` or a joint does not parse, is not finite or is out of
            its bound (:mod:`hexdyn.model.urdf_values`); the model Pinocchio built does not
            hold the inertias the file states; the URDF is not a tree (a link with two parents:
            a closed kinematic chain); a moving link has no mass or an impossible inertia; no
            legs are found (the message lists the chains found and why each was not taken);
            the leg map is invalid or names a frame that does not exist; a leg has no foot
            frame and its geometry gives no foot point (the message names the leg and the leg
            map's ``foot_offset``); a link's mass properties are implausible and
            ``allow_implausible_inertia`` is not set.
        InputTypeError: ``urdf`` or ``legs`` is not a path (or ``legs`` a LegMap), or
            ``floating_base`` is not a bool.
        InputError: ``gravity_world`` is not three finite numbers.
    """
    from hexdyn._checks import optional_path
    from hexdyn.errors import InputError, InputTypeError, item_list
    from hexdyn.model.discovery import discover_legs
    from hexdyn.model.inertias import check_inertias
    from hexdyn.model.legmap import as_leg_map
    from hexdyn.model.plausibility import implausible_mass_properties
    from hexdyn.model.urdf_tree import read_urdf_tree, urdf_text_for_pinocchio

    given = optional_path(urdf, "urdf", "load_robot")
    for flag, value in (
        ("floating_base", floating_base),
        ("allow_implausible_inertia", allow_implausible_inertia),
    ):
        if not isinstance(value, (bool, np.bool_)):
            raise InputTypeError(f"load_robot: {flag} must be True or False, got {value!r}")
    if isinstance(mesh_dirs, (str, Path)):
        mesh_dirs = (mesh_dirs,)
    folders = tuple(Path(d) for d in mesh_dirs)
    gravity = np.asarray(gravity_world, dtype=float) if _numeric(gravity_world) else None
    if gravity is None or gravity.shape != (3,) or not np.all(np.isfinite(gravity)):
        raise InputError(
            "load_robot: gravity_world must be three finite numbers, m/s^2, world frame "
            f"(e.g. (0, 0, -9.81)), got {gravity_world!r}"
        )
    path = given if given is not None else default_urdf_path()
    if not path.is_file():
        raise ModelError(f"URDF file {path} does not exist")
    leg_map = as_leg_map(legs)
    tree = read_urdf_tree(path)
    text = urdf_text_for_pinocchio(tree)
    try:
        if floating_base:
            model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
        else:
            model = pin.buildModelFromXML(text)
    except Exception as exc:
        raise ModelError(f"Pinocchio cannot load {path} as a URDF: {exc}") from exc
    check_inertias(model, tree)
    model.gravity = pin.Motion(gravity, np.zeros(3))
    found, notes, left_out = discover_legs(model, tree, leg_map, mesh_dirs=folders)
    problems = implausible_mass_properties(model, tree)
    if problems and not allow_implausible_inertia:
        raise ModelError(
            item_list(
                f"{path.name}: implausible mass properties (placeholder inertials?); fix the "
                "<inertial> of each link named, or load with allow_implausible_inertia=True "
                "(--allow-implausible-inertia) to analyse it anyway, every report marked",
                problems,
            )
        )
    return Robot(
        model=model,
        urdf_path=path.resolve(),
        legs=found,
        floating_base=bool(floating_base),
        trunk_frame=tree.root,
        gravity_world=gravity,
        stance=leg_map.stance if leg_map is not None else StanceSpec(),
        leg_map_path=(
            leg_map.source.resolve() if leg_map is not None and leg_map.source else None
        ),
        discovery_notes=notes,
        left_out=left_out,
        inertia_warnings=tuple(problems),
    )


def _numeric(value: object) -> bool:
    """Whether ``value`` converts to a float array (no strings or objects)."""
    try:
        return np.asarray(value).dtype.kind in "biuf"
    except (TypeError, ValueError):
        return False
