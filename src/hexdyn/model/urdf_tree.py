"""The kinematic tree of a URDF, read from its XML, and the checks Pinocchio does not make.

Pinocchio's URDF reader accepts some descriptions that are not trees (a link that is the child
of two joints is silently dropped from one of them) and builds unbounded revolute joints for
``continuous`` joints (two configuration entries, cos and sin, per joint). hexdyn reads the tree
itself first, so that such a file is refused with a message naming the link and the joints, and
a continuous joint becomes a revolute joint without effective limits (one angle per joint).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError

#: Joint types a URDF may use.
JOINT_TYPES = frozenset({"revolute", "continuous", "prismatic", "fixed", "floating", "planar"})
#: The limits given to a continuous joint, rad: large enough to never bind.
CONTINUOUS_LIMIT_RAD = 1.0e10
#: Limits at least this large (rad or m) are read as "no limit".
UNBOUNDED_LIMIT = 1.0e9

_MASS_TOL_KG = 1e-12


@dataclass(frozen=True)
class UrdfJoint:
    """A joint of the URDF tree.

    Attributes:
        name: the joint's name.
        type: ``"revolute"``, ``"continuous"``, ``"prismatic"``, ``"fixed"``, ...
        parent: the parent link's name.
        child: the child link's name.
    """

    name: str
    type: str
    parent: str
    child: str


@dataclass(frozen=True)
class UrdfTree:
    """The link tree of a URDF.

    Attributes:
        path: the file it was read from.
        name: the robot's name.
        links: link names, in file order.
        joints: ``{name: UrdfJoint}``, in file order.
        root: the root link (no joint's child).
        masses_kg: ``{link: mass}`` from each link's ``<inertial>`` (None where it has none).
    """

    path: Path
    name: str
    links: tuple[str, ...]
    joints: dict[str, UrdfJoint] = field(repr=False)
    root: str
    masses_kg: dict[str, float | None] = field(repr=False)

    @property
    def leaves(self) -> tuple[str, ...]:
        """Links that are no joint's parent, in file order."""
        parents = {j.parent for j in self.joints.values()}
        return tuple(link for link in self.links if link not in parents)

    @property
    def continuous_joints(self) -> tuple[str, ...]:
        """Names of the ``continuous`` joints."""
        return tuple(j.name for j in self.joints.values() if j.type == "continuous")


def _parse(path: Path) -> ET.Element:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path} is not well-formed XML: {exc}") from exc
    if root.tag != "robot":
        raise ModelError(f"{path} is not a URDF: its root element is <{root.tag}>, not <robot>")
    return root


def _attr(element: ET.Element | None, key: str, what: str, path: Path) -> str:
    if element is None or key not in element.attrib:
        raise ModelError(f"{path}: {what} has no {key!r} attribute")
    return element.attrib[key]


def read_urdf_tree(urdf_path: Path | str) -> UrdfTree:
    """Read a URDF's tree and check that it is one.

    Args:
        urdf_path: the URDF file.

    Returns:
        The :class:`UrdfTree`.

    Raises:
        ModelError: not XML or not a URDF; a link defined twice; a joint naming a link that does
            not exist; a link with two parent joints (a closed kinematic chain); a loop; not
            exactly one root link. The message names the links and joints involved.
    """
    path = Path(urdf_path)
    root = _parse(path)
    links: list[str] = []
    masses: dict[str, float | None] = {}
    for element in root.findall("link"):
        name = _attr(element, "name", "a <link>", path)
        if name in masses:
            raise ModelError(f"{path}: link {name!r} is defined twice")
        links.append(name)
        mass_el = element.find("inertial/mass")
        try:
            masses[name] = None if mass_el is None else float(mass_el.attrib.get("value", 0.0))
        except ValueError as exc:
            raise ModelError(f"{path}: link {name!r} has a mass that is not a number") from exc
    joints: dict[str, UrdfJoint] = {}
    for element in root.findall("joint"):
        name = _attr(element, "name", "a <joint>", path)
        if name in joints:
            raise ModelError(f"{path}: joint {name!r} is defined twice")
        kind = _attr(element, "type", f"joint {name!r}", path)
        if kind not in JOINT_TYPES:
            raise ModelError(
                f"{path}: joint {name!r} has type {kind!r}; URDF joint types are "
                f"{', '.join(sorted(JOINT_TYPES))}"
            )
        parent = _attr(element.find("parent"), "link", f"joint {name!r}'s <parent>", path)
        child = _attr(element.find("child"), "link", f"joint {name!r}'s <child>", path)
        for role, link in (("parent", parent), ("child", child)):
            if link not in masses:
                raise ModelError(
                    f"{path}: joint {name!r} names {role} link {link!r}, which the URDF does "
                    "not define"
                )
        joints[name] = UrdfJoint(name, kind, parent, child)

    by_child: dict[str, list[UrdfJoint]] = {}
    for joint in joints.values():
        by_child.setdefault(joint.child, []).append(joint)
    for child, parents in by_child.items():
        if len(parents) > 1:
            which = ", ".join(f"{j.name!r} (from link {j.parent!r})" for j in parents)
            raise ModelError(
                f"{path}: link {child!r} has {len(parents)} parent joints, {which}: a closed "
                "kinematic chain. hexdyn (and URDF) needs a tree: every link but the root is "
                "the child of exactly one joint; remove all but one of these joints"
            )
    if not links:
        raise ModelError(f"{path}: the URDF defines no links")
    roots = [link for link in links if link not in by_child]
    if len(roots) != 1:
        if not roots:
            raise ModelError(
                f"{path}: every link is some joint's child, so the joints form a loop; a URDF "
                "needs one root link"
            )
        raise ModelError(
            f"{path}: expected one root link, found {len(roots)}: {', '.join(roots)} "
            "(links no joint connects to the rest of the robot)"
        )
    # every link must hang from the root (a loop elsewhere would leave some unreachable)
    reached = {roots[0]}
    frontier = [roots[0]]
    while frontier:
        link = frontier.pop()
        for joint in joints.values():
            if joint.parent == link and joint.child not in reached:
                reached.add(joint.child)
                frontier.append(joint.child)
    loose = [link for link in links if link not in reached]
    if loose:
        raise ModelError(
            f"{path}: links {', '.join(loose)} do not hang from the root link {roots[0]!r}: "
            "their joints form a closed loop"
        )
    return UrdfTree(
        path=path,
        name=root.attrib.get("name", path.stem),
        links=tuple(links),
        joints=joints,
        root=roots[0],
        masses_kg=masses,
    )


def urdf_text_for_pinocchio(tree: UrdfTree) -> str:
    """The URDF text with every ``continuous`` joint turned into a ``revolute`` one.

    The revolute joint gets limits of +-:data:`CONTINUOUS_LIMIT_RAD` (it never reaches them),
    so its angle is one entry of q, like any revolute joint's, instead of Pinocchio's (cos, sin)
    pair of an unbounded joint. Effort and velocity limits are kept.

    Args:
        tree: the URDF's tree (its ``path`` is read again).

    Returns:
        The URDF as text (unchanged where there is no continuous joint).
    """
    text = tree.path.read_text(encoding="utf-8")
    if not tree.continuous_joints:
        return text
    root = ET.fromstring(text)
    for element in root.findall("joint"):
        if element.attrib.get("type") != "continuous":
            continue
        element.set("type", "revolute")
        limit = element.find("limit")
        if limit is None:
            limit = ET.SubElement(element, "limit", {"effort": "0", "velocity": "0"})
        limit.set("lower", repr(-CONTINUOUS_LIMIT_RAD))
        limit.set("upper", repr(CONTINUOUS_LIMIT_RAD))
        limit.attrib.setdefault("effort", "0")
        limit.attrib.setdefault("velocity", "0")
    return ET.tostring(root, encoding="unicode")


def _body_links(model: pin.Model, joint_id: int) -> list[str]:
    return [
        frame.name
        for frame in model.frames
        if frame.type == pin.FrameType.BODY and frame.parentJoint == joint_id
    ]


def check_inertias(model: pin.Model, tree: UrdfTree) -> None:
    """Refuse a model with a moving body that has no mass or an impossible inertia.

    A body is what one joint moves: its child link and every link fixed to it (Pinocchio
    merges them). Each needs a mass > 0 and a rotational inertia about its centre of mass that
    is positive semi-definite and satisfies the triangle inequality of a rigid body (a point
    mass, with a zero rotational inertia, is accepted).

    Args:
        model: the Pinocchio model built from the tree's URDF.
        tree: the URDF's tree (for the link names in the messages).

    Raises:
        ModelError: naming the link, the joint that moves it and the problem.
    """
    for joint_id in range(1, model.njoints):
        name = model.names[joint_id]
        urdf_joint = tree.joints.get(name)
        link = urdf_joint.child if urdf_joint is not None else tree.root
        mover = f"joint {name!r}" if urdf_joint is not None else "the floating base"
        merged = [other for other in _body_links(model, joint_id) if other != link]
        with_fixed = f" (nor the links fixed to it: {', '.join(merged)})" if merged else ""
        inertia = model.inertias[joint_id]
        mass = float(inertia.mass)
        if not np.isfinite(mass) or mass <= _MASS_TOL_KG:
            given = tree.masses_kg.get(link)
            why = "has no <inertial>" if given is None else f"has mass {given:g} kg"
            raise ModelError(
                f"{tree.path.name}: link {link!r}, moved by {mover}, {why}{with_fixed}: every "
                "moving link needs a mass > 0 kg and a valid inertia; give it an <inertial> "
                "with <mass> and <inertia>"
            )
        rotational = np.asarray(inertia.inertia, dtype=float)
        moments = np.linalg.eigvalsh(0.5 * (rotational + rotational.T))
        scale = float(np.max(np.abs(moments)))
        tol = 1e-9 * scale + 1e-15
        if not np.all(np.isfinite(moments)) or moments[0] < -tol:
            raise ModelError(
                f"{tree.path.name}: link {link!r}, moved by {mover}, has an inertia tensor that "
                f"is not positive semi-definite (principal moments {moments.tolist()} kg m^2)"
            )
        if moments[2] > (moments[0] + moments[1]) * (1.0 + 1e-6) + tol:
            raise ModelError(
                f"{tree.path.name}: link {link!r}, moved by {mover}, has principal moments "
                f"{moments.tolist()} kg m^2 that break the triangle inequality of a rigid "
                "body (the largest must be <= the sum of the other two)"
            )


__all__ = [
    "CONTINUOUS_LIMIT_RAD",
    "UNBOUNDED_LIMIT",
    "UrdfJoint",
    "UrdfTree",
    "check_inertias",
    "read_urdf_tree",
    "urdf_text_for_pinocchio",
]
