"""Picking actuators from a catalog, and iterating with their masses on the robot.

``suggest`` takes, for each joint group (coxa / femur / tibia: the 1st, 2nd, 3rd joint of every
leg, or "joint k" for other leg lengths, or each joint where legs differ), the lightest catalog
actuator that passes every check on every joint of the group. Where the chosen record gives no
rated torque, its thermal check was not made: the report's notes say so and name the lightest
actuator with a rated torque that passes the group. ``require_rated=True`` chooses among the
rated ones first and falls back to an unrated one only where none passes, saying so.

An actuator's mass changes the robot. ``iterate`` adds the chosen actuators' masses to the
links that carry them (a joint's motor sits on the joint's parent link), analyses the heavier
robot again and suggests again, until the choice repeats (a fixed point) or no catalog
actuator passes or the choices cycle (no fixed point; every round's numbers are kept).
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hexdyn.errors import HexdynError, ModelError
from hexdyn.model.robot import Robot
from hexdyn.result import GaitAnalysis
from hexdyn.sizing.catalog import Actuator, catalog
from hexdyn.sizing.checks import SizingReport, size

#: Names of the joint groups of three-joint legs, from the hip outwards.
GROUP_NAMES_3 = ("coxa", "femur", "tibia")


class SizingError(HexdynError):
    """No catalog actuator passes a joint group, or the mass iteration has no fixed point."""


def joint_groups(robot: Robot) -> dict[str, list[str]]:
    """``{group: [joint names]}``: the k-th joint of every leg together.

    Three-joint legs give ``coxa``, ``femur``, ``tibia``; other equal legs ``joint 1..n``;
    legs of different lengths give one group per joint.
    """
    counts = {leg.n_joints for leg in robot.legs}
    if len(counts) != 1:
        return {name: [name] for name in robot.joint_names}
    n = counts.pop()
    labels = GROUP_NAMES_3 if n == 3 else tuple(f"joint {k + 1}" for k in range(n))
    return {labels[k]: [leg.joint_names[k] for leg in robot.legs] for k in range(n)}


def _as_catalog(choice: Mapping[str, Actuator] | str | Path | None) -> dict[str, Actuator]:
    if choice is None or isinstance(choice, (str, Path)):
        return catalog(choice)
    return dict(choice)


def suggest(
    result: GaitAnalysis,
    *,
    safety_factor: float = 1.5,
    catalog: Mapping[str, Actuator] | str | Path | None = None,
    regenerate: bool = False,
    require_rated: bool = False,
    rated_alternatives: bool = True,
) -> SizingReport:
    """The lightest catalog actuator that passes, for each joint group.

    An actuator whose record gives no rated torque passes on the torque-speed line alone (its
    thermal check is not made); a note then names the lightest rated actuator that passes.

    Args:
        result: the gait analysis.
        safety_factor: factor >= 1 on the torque.
        catalog: ``{name: Actuator}``, a catalog file, or None for the shipped catalog.
        regenerate: as in :func:`~hexdyn.sizing.size`.
        require_rated: choose among actuators with a rated torque (the thermal check made)
            first; an unrated one only where no rated one passes the group, said in a note.
        rated_alternatives: where the choice has no rated torque, name in a note the lightest
            rated actuator that passes the group (more sizings); False leaves the note out
            (a sweep's rows, which keep the choice only).

    Returns:
        The :class:`SizingReport` of the chosen actuators (it passes its own checks).

    Raises:
        SizingError: no actuator of the catalog passes a group; the message names the group,
            its peak torque and speed, and the strongest actuator tried.
    """
    candidates = sorted(_as_catalog(catalog).values(), key=lambda a: (a.mass_kg, a.name))
    rated = [a for a in candidates if a.rated_torque_Nm is not None]
    unrated = [a for a in candidates if a.rated_torque_Nm is None]
    chosen: dict[str, Actuator] = {}
    fallbacks: list[str] = []
    passes: dict[str, set[str]] = {}  # actuator name -> the joints it passes
    peak_Nm = np.max(np.abs(result.tau), axis=0, initial=0.0)  # (n_joints,) N·m
    names = list(result.joint_names)

    def passes_group(candidate: Actuator, joints: list[str]) -> bool:
        # one sizing of a candidate on every joint says which groups it passes (a joint's
        # checks depend on its own actuator only); an actuator without reflected inertia, whose
        # torques are the analysis's, stalling below safety x peak |tau| fails unsized
        plain = candidate.rotor_inertia_kgm2 is None or candidate.gear_ratio is None
        need = safety_factor * max(float(peak_Nm[names.index(j)]) for j in joints)
        if plain and candidate.stall_torque_Nm < need:
            return False
        if candidate.name not in passes:
            trial = size(result, candidate, safety_factor=safety_factor)
            passes[candidate.name] = {row.joint for row in trial.joints if row.ok}
        return all(j in passes[candidate.name] for j in joints)

    for group, joints in joint_groups(result.robot).items():
        order = rated + unrated if require_rated else candidates
        pick = next((a for a in order if passes_group(a, joints)), None)
        if pick is not None and pick.rated_torque_Nm is None:
            unchecked = (
                f"{pick.name} passes the torque-speed line but its record gives no rated "
                "torque, so the thermal check was not made"
            )
            rated_pick = (
                next((a for a in rated if passes_group(a, joints)), None)
                if rated_alternatives
                else None
            )
            if not rated_alternatives:
                fallbacks.append(f"{group} joints: {unchecked}")
            elif rated_pick is None:
                fallbacks.append(
                    f"{group} joints: no catalog actuator with a rated torque passes; {unchecked}"
                )
            else:
                fallbacks.append(
                    f"{group} joints: {unchecked}; the lightest rated actuator that passes is "
                    f"{rated_pick.name} ({1000 * rated_pick.mass_kg:.0f} g)"
                )
        if pick is None:
            j = [result.joint_names.index(name) for name in joints]
            peak = float(np.max(np.abs(result.tau[:, j])))
            speed = float(np.max(np.abs(result.joint_velocities[:, j])))
            strongest = max(candidates, key=lambda a: a.stall_torque_Nm)
            raise SizingError(
                f"no catalog actuator passes the {group} joints (peak |tau| {peak:.3f} N m, "
                f"peak speed {speed:.3f} rad/s, safety factor {safety_factor:g}); the strongest "
                f"in the catalog, {strongest.name}, stalls at {strongest.stall_torque_Nm:g} N m; "
                "add stronger actuators with --catalog FILE"
            )
        for joint in joints:
            chosen[joint] = pick
    report = size(result, chosen, safety_factor=safety_factor, regenerate=regenerate)
    return replace(report, notes=(*report.notes, *fallbacks)) if fallbacks else report


# ---------------------------------------------------------------- masses on the robot
def _parent_links(urdf: Path) -> dict[str, str]:
    """``{joint name: parent link}`` of a URDF (parsed, never evaluated)."""
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"cannot read the URDF {urdf}: {exc}") from exc
    out = {}
    for joint in root.iter("joint"):
        parent = joint.find("parent")
        if parent is not None and "name" in joint.attrib and "link" in parent.attrib:
            out[joint.attrib["name"]] = parent.attrib["link"]
    return out


def carried_mass_by_link(robot: Robot, mass_by_joint: Mapping[str, float]) -> dict[str, float]:
    """``{link: kg}``: each joint's actuator mass on the joint's parent link (it carries it)."""
    parents = _parent_links(robot.urdf_path)
    out: dict[str, float] = {}
    for joint, mass in mass_by_joint.items():
        if joint not in parents:
            raise ModelError(f"joint {joint!r} is not in {robot.urdf_path}")
        out[parents[joint]] = out.get(parents[joint], 0.0) + float(mass)
    return out


def _design_overrides(robot: Robot, by_link: Mapping[str, float]) -> tuple[Path, dict] | None:
    """The xacro and parameter overrides that add the masses, for a shipped design; else None.

    A link ``<prefix>_<part>`` maps to the parameter ``<part>_mass``, the trunk (root link) to
    ``trunk_mass``; a parameter shared by several links needs the same added mass on each.
    """
    from hexdyn.model.params import DESIGNS, default_parameters, design_paths

    for design in DESIGNS:
        xacro_path, urdf_path = design_paths(design)
        if urdf_path.resolve() == Path(robot.urdf_path).resolve():
            break
    else:
        return None
    params = default_parameters(xacro_path)
    added: dict[str, set[float]] = {}
    for link, mass in by_link.items():
        name = "trunk_mass" if link == robot.trunk_frame else f"{link.rsplit('_', 1)[-1]}_mass"
        if name not in params:
            return None
        added.setdefault(name, set()).add(round(mass, 12))
    if any(len(values) != 1 for values in added.values()):
        return None
    overrides = {name: params[name] + values.pop() for name, values in added.items()}
    return xacro_path, overrides


def _urdf_with_masses(urdf: Path, by_link: Mapping[str, float]) -> str:
    """The URDF text with ``kg`` added to each named link's inertial mass."""
    tree = ET.parse(urdf)
    links = {link.attrib.get("name"): link for link in tree.getroot().iter("link")}
    for name, extra in by_link.items():
        link = links.get(name)
        mass = None if link is None else link.find("inertial/mass")
        if mass is None or "value" not in mass.attrib:
            raise ModelError(
                f"link {name!r} of {urdf} has no <inertial><mass> to add {extra} kg to"
            )
        try:
            value = float(mass.attrib["value"])
        except ValueError as exc:
            raise ModelError(
                f"link {name!r}: mass {mass.attrib['value']!r} is not a number"
            ) from exc
        if not np.isfinite(value):
            raise ModelError(f"link {name!r}: mass {value} is not finite")
        mass.attrib["value"] = repr(value + float(extra))
    return ET.tostring(tree.getroot(), encoding="unicode")


def robot_with_masses(robot: Robot, mass_by_joint: Mapping[str, float]) -> Robot:
    """The robot with each joint's actuator mass added to the link carrying it.

    For the shipped designs the masses go to the xacro parameters (``trunk_mass``,
    ``coxa_mass``, ...) and the design is rendered again; for other URDFs to the links'
    ``<inertial><mass>`` (centre of mass and inertia about it unchanged: a point mass at the
    centre of mass). The robot is loaded again from a temporary file.
    """
    from hexdyn.model import load_robot
    from hexdyn.model.params import render_urdf

    by_link = carried_mass_by_link(robot, mass_by_joint)
    design = _design_overrides(robot, by_link)
    if design is not None:
        xacro_path, overrides = design
        text = render_urdf(overrides, xacro_path=xacro_path)
    else:
        text = _urdf_with_masses(Path(robot.urdf_path), by_link)
    with tempfile.TemporaryDirectory(prefix="hexdyn-sizing-") as folder:
        path = Path(folder) / Path(robot.urdf_path).name
        path.write_text(text, encoding="utf-8")
        return load_robot(
            path,
            legs=robot.leg_map_path,
            floating_base=robot.floating_base,
            gravity_world=tuple(float(x) for x in robot.gravity_world),  # type: ignore[arg-type]
        )


# ---------------------------------------------------------------- the iteration
@dataclass(frozen=True)
class Round:
    """One round of the mass iteration.

    Attributes:
        number: 1, 2, ...
        choice: ``{group: actuator name}`` suggested in this round (empty where none passed).
        added_mass_kg: actuator mass on the robot analysed in this round, kg.
        robot_mass_kg: that robot's total mass, kg.
        peak_torque_Nm: ``{group: peak |τ|}`` of that analysis, N·m.
        error: why no actuator passed, or "".
    """

    number: int
    choice: dict[str, str]
    added_mass_kg: float
    robot_mass_kg: float
    peak_torque_Nm: dict[str, float]
    error: str = ""

    def line(self) -> str:
        """The round in one line."""
        peaks = ", ".join(f"{g} {v:.3f}" for g, v in self.peak_torque_Nm.items())
        picks = ", ".join(f"{g} {a}" for g, a in self.choice.items()) or self.error
        return (
            f"round {self.number}: +{self.added_mass_kg:.3f} kg (robot {self.robot_mass_kg:.3f} "
            f"kg), peak |tau| {peaks} N m -> {picks}"
        )


@dataclass(frozen=True)
class Iteration:
    """The result of :func:`iterate`.

    Attributes:
        converged: the choice repeated (a fixed point).
        rounds: every round, in order.
        report: the sizing of the fixed point (None without one).
        robot: the robot with the fixed point's actuator masses (None without one).
        analysis: its gait analysis (None without one).
    """

    converged: bool
    rounds: tuple[Round, ...]
    report: SizingReport | None = None
    robot: Robot | None = field(default=None, repr=False)
    analysis: GaitAnalysis | None = field(default=None, repr=False)


def reanalyze_like(result: GaitAnalysis) -> Callable[[Robot], GaitAnalysis]:
    """A function analysing another robot with ``result``'s gait, forces, rate and cycles."""
    from hexdyn.analysis import ForceOptions, analyze

    info = result.info
    options = ForceOptions(
        model=result.force_model,
        mu=result.mu if result.mu is not None else 0.5,
        n_facets=int(info.get("n_facets", 4)),
        pyramid=str(info.get("pyramid", "inner")),
    )

    def run(robot: Robot) -> GaitAnalysis:
        return analyze(
            robot, result.gait, rate_hz=result.rate_hz, cycles=int(info.get("cycles", 1)),
            forces=options,
        )

    return run


def _group_peaks(result: GaitAnalysis) -> dict[str, float]:
    peaks = {}
    for group, joints in joint_groups(result.robot).items():
        j = [result.joint_names.index(name) for name in joints]
        peaks[group] = float(np.max(np.abs(result.tau[:, j])))
    return peaks


def _group_choice(report: SizingReport, robot: Robot) -> dict[str, str]:
    return {g: report.actuators[joints[0]].name for g, joints in joint_groups(robot).items()}


def iterate(
    result: GaitAnalysis,
    *,
    safety_factor: float = 1.5,
    catalog: Mapping[str, Actuator] | str | Path | None = None,
    reanalyze: Callable[[Robot], GaitAnalysis] | None = None,
    max_rounds: int = 8,
    regenerate: bool = False,
    require_rated: bool = False,
) -> Iteration:
    """Suggest, add the actuators' masses, analyse again, until the choice repeats.

    The masses are added to ``result.robot`` (taken as the structure without actuators) in
    every round, not accumulated.

    Args:
        result: the analysis of the robot without actuator masses.
        safety_factor: factor >= 1 on the torque.
        catalog: ``{name: Actuator}``, a catalog file, or None for the shipped catalog.
        regenerate: as in :func:`~hexdyn.sizing.size`.
        reanalyze: analyses a robot the way ``result`` was (:func:`reanalyze_like` default).
        max_rounds: rounds before giving up.
        require_rated: as in :func:`suggest`.

    Returns:
        The :class:`Iteration`; ``converged`` False when no actuator passes in some round, the
        choices cycle, or ``max_rounds`` pass (each round's numbers are in ``rounds``).
    """
    actuators = _as_catalog(catalog)
    run = reanalyze or reanalyze_like(result)
    base = result.robot
    rounds: list[Round] = []
    seen: list[dict[str, str]] = []
    current, added = result, 0.0
    for number in range(1, max_rounds + 1):
        try:
            report = suggest(
                current, safety_factor=safety_factor, catalog=actuators, regenerate=regenerate,
                require_rated=require_rated,
            )
        except SizingError as exc:
            rounds.append(
                Round(number, {}, added, current.robot.total_mass_kg, _group_peaks(current),
                      error=str(exc))
            )
            return Iteration(False, tuple(rounds))
        choice = _group_choice(report, base)
        rounds.append(
            Round(number, choice, added, current.robot.total_mass_kg, _group_peaks(current))
        )
        if seen and choice == seen[-1]:
            return Iteration(True, tuple(rounds), report, current.robot, current)
        if choice in seen:  # a cycle: the choices alternate without settling
            return Iteration(False, tuple(rounds))
        seen.append(choice)
        masses = {joint: report.actuators[joint].mass_kg for joint in base.joint_names}
        added = float(sum(masses.values()))
        current = run(robot_with_masses(base, masses))
    return Iteration(False, tuple(rounds))
