"""The numbers of a URDF, read strictly: every one parses, is finite and within its bound.

Pinocchio's URDF reader (urdfdom) is lenient where a typo should stop the load: an inertia
component such as ``ixx="0.003x"`` or ``"nan"`` makes it drop the link's whole inertia tensor,
print one line to stderr and carry on with a point mass. hexdyn reads every number the
dynamics depend on itself, before Pinocchio does, and refuses the file with a message naming
the element, the attribute and its text:

* ``<inertial>``: ``<mass value>``, the six ``<inertia>`` components and ``<origin xyz rpy>``;
* ``<joint>``: ``<origin xyz rpy>``, ``<axis xyz>``, ``<limit lower upper effort velocity>``
  and ``<dynamics damping friction>``.

A number is a plain decimal, ``[+-]digits[.digits][e[+-]digits]`` (ASCII digits, surrounding
whitespace allowed): no ``nan``, ``inf``, hexadecimal, digit separators or decimal commas. A
vector is three such numbers separated by whitespace. Finite values that no robot has and whose
products overflow in the dynamics (``mass="1e300"``) are refused too; the bounds are
:data:`MAX_MASS_KG`, :data:`MAX_INERTIA_KG_M2`, :data:`MAX_LENGTH_M` and :data:`MAX_AXIS_NORM`
(docs/security.md).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError

#: Largest mass of one link, kg (a 1,000 t link; 1e300 kg would overflow the dynamics).
MAX_MASS_KG = 1.0e6
#: Largest magnitude of one inertia-tensor component, kg m^2.
MAX_INERTIA_KG_M2 = 1.0e6
#: Largest magnitude of one coordinate of an origin (joint or inertial frame), m.
MAX_LENGTH_M = 1.0e3
#: Bounds of the norm of a joint axis (it is normalised; it must have a direction).
MIN_AXIS_NORM = 1.0e-6
MAX_AXIS_NORM = 1.0e6

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
LIMIT_KEYS = ("lower", "upper", "effort", "velocity")
DYNAMICS_KEYS = ("damping", "friction")
#: Joint types whose motion the axis defines (a fixed joint's axis is never used).
AXIS_JOINT_TYPES = frozenset({"revolute", "continuous", "prismatic", "planar"})

_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_FORM = "a decimal number such as 0.25, -1.5 or 2.5e-3"


@dataclass(frozen=True)
class LinkInertial:
    """A link's ``<inertial>`` as the file states it.

    Attributes:
        mass_kg: the mass, kg, of magnitude at most :data:`MAX_MASS_KG`.
        com_link_m: the centre of mass in the link frame, m, (3,).
        rotation_link: orientation of the inertial frame in the link frame, (3, 3).
        inertia_kg_m2: the rotational inertia about the centre of mass, in the inertial
            frame's axes (as written in the file), kg m^2, (3, 3) symmetric.
    """

    mass_kg: float
    com_link_m: np.ndarray
    rotation_link: np.ndarray
    inertia_kg_m2: np.ndarray

    @cached_property
    def inertia_link_kg_m2(self) -> np.ndarray:
        """The rotational inertia about the centre of mass in the link frame's axes, (3, 3)."""
        rotated = self.rotation_link @ self.inertia_kg_m2 @ self.rotation_link.T
        return 0.5 * (rotated + rotated.T)


@dataclass(frozen=True)
class Place:
    """Where an attribute's element is, for the messages: the file, its owner, the element.

    Attributes:
        path: the file.
        owner: the link or joint (``"link 'thigh'"``).
        element: the element's path in its owner (``"inertial/mass"``).
    """

    path: Path
    owner: str
    element: str

    def of(self, key: str, text: str) -> str:
        """``"file: owner <element key='text'>"``, the start of a message about an attribute."""
        return f"{self.path.name}: {self.owner} <{self.element} {key}={text!r}>"


def _number(part: str, text: str, place: Place, key: str, bound: float | None) -> float:
    """``part`` (of the attribute ``key``'s ``text``) as a checked float."""
    value = float(part) if _NUMBER.fullmatch(part) else math.nan
    if math.isnan(value):
        raise ModelError(
            f"{place.of(key, text)} is not a number; URDF numbers are written as {_FORM}"
        )
    if not math.isfinite(value):
        raise ModelError(f"{place.of(key, text)} overflows to infinity; give a finite number")
    if bound is not None and abs(value) > bound:
        raise ModelError(
            f"{place.of(key, text)} is beyond {bound:g}, the largest magnitude hexdyn accepts "
            "there (its products would overflow the dynamics); check the units"
        )
    return value


def read_number(element: ET.Element, key: str, place: Place, bound: float | None = None) -> float:
    """One number attribute of an element, finite and of magnitude at most ``bound``.

    The attribute is rewritten without surrounding whitespace, so that the text Pinocchio
    reads is the number hexdyn read (urdfdom refuses ``" 0.2"`` in an ``<inertial>``).

    Args:
        element: the element, e.g. a ``<mass>``.
        key: the attribute, e.g. ``"value"``.
        place: where the element is, for the messages.
        bound: the largest magnitude allowed; None for any finite number.

    Returns:
        The number.

    Raises:
        ModelError: naming the owner, element, attribute and text, and the valid form.
    """
    text = element.attrib[key]
    value = _number(text.strip(), text, place, key, bound)
    element.set(key, text.strip())
    return value


def read_vector(
    element: ET.Element, key: str, place: Place, bound: float | None = None
) -> np.ndarray:
    """Three numbers separated by whitespace, (3,) (see :func:`read_number`)."""
    text = element.attrib[key]
    parts = text.split()
    if len(parts) != 3:
        raise ModelError(
            f"{place.of(key, text)} must be three numbers separated by spaces (x y z), got "
            f"{len(parts)}"
        )
    values = np.array([_number(part, text, place, key, bound) for part in parts])
    element.set(key, " ".join(parts))
    return values


def _origin(
    parent: ET.Element, path: Path, owner: str, where: str
) -> tuple[np.ndarray, np.ndarray]:
    """``xyz`` (m) and ``rpy`` (rad) of ``parent``'s ``<origin>``; zeros where absent."""
    origin = parent.find("origin")
    xyz, rpy = np.zeros(3), np.zeros(3)
    if origin is not None:
        if "xyz" in origin.attrib:
            xyz = read_vector(origin, "xyz", Place(path, owner, where), MAX_LENGTH_M)
        if "rpy" in origin.attrib:
            rpy = read_vector(origin, "rpy", Place(path, owner, where))
    return xyz, rpy


def read_inertial(link: ET.Element, name: str, path: Path) -> LinkInertial | None:
    """The first ``<inertial>`` of a ``<link>`` element, checked; None if it has none.

    Raises:
        ModelError: ``<mass>`` or ``<inertia>`` or one of their attributes is missing, or a
            number does not parse, is not finite or is out of its bound (the sign of the mass
            is checked with the body it belongs to, :mod:`hexdyn.model.inertias`).
    """
    inertial = link.find("inertial")
    if inertial is None:
        return None
    owner = f"link {name!r}"
    xyz, rpy = _origin(inertial, path, owner, "inertial/origin")
    mass_el = inertial.find("mass")
    if mass_el is None or "value" not in mass_el.attrib:
        raise ModelError(
            f"{path.name}: {owner} has an <inertial> without <mass value=...>; give its mass in kg"
        )
    mass = read_number(mass_el, "value", Place(path, owner, "inertial/mass"), MAX_MASS_KG)
    inertia_el = inertial.find("inertia")
    missing = [k for k in INERTIA_KEYS if inertia_el is None or k not in inertia_el.attrib]
    if inertia_el is None or missing:
        raise ModelError(
            f"{path.name}: {owner} has an <inertial> whose <inertia> lacks "
            f"{', '.join(missing)}; give all six components ({', '.join(INERTIA_KEYS)}), kg m^2"
        )
    place = Place(path, owner, "inertial/inertia")
    c = {key: read_number(inertia_el, key, place, MAX_INERTIA_KG_M2) for key in INERTIA_KEYS}
    tensor = np.array(
        [
            [c["ixx"], c["ixy"], c["ixz"]],
            [c["ixy"], c["iyy"], c["iyz"]],
            [c["ixz"], c["iyz"], c["izz"]],
        ]
    )
    return LinkInertial(
        mass_kg=mass,
        com_link_m=xyz,
        rotation_link=np.asarray(pin.rpy.rpyToMatrix(rpy), dtype=float),
        inertia_kg_m2=tensor,
    )


def check_joint_numbers(joint: ET.Element, name: str, kind: str, path: Path) -> None:
    """Check every number of a ``<joint>`` element that its kinematics and dynamics read.

    ``<origin xyz rpy>``, ``<axis xyz>`` (finite; for a joint that moves along or about it,
    of norm in [:data:`MIN_AXIS_NORM`, :data:`MAX_AXIS_NORM`]), ``<limit lower upper effort
    velocity>`` (finite, lower <= upper) and ``<dynamics damping friction>`` (finite), where
    present.

    Args:
        joint: the ``<joint>`` element.
        name: its name.
        kind: its type (``"revolute"``, ``"fixed"``, ...).
        path: the file, for the messages.

    Raises:
        ModelError: naming the joint, the element, the attribute and its text.
    """
    owner = f"joint {name!r}"
    _origin(joint, path, owner, "origin")
    axis = joint.find("axis")
    if axis is not None and "xyz" in axis.attrib:
        norm = math.hypot(*read_vector(axis, "xyz", Place(path, owner, "axis")))
        if kind in AXIS_JOINT_TYPES and not MIN_AXIS_NORM <= norm <= MAX_AXIS_NORM:
            text = axis.attrib["xyz"]
            raise ModelError(
                f"{Place(path, owner, 'axis').of('xyz', text)} has length {norm:g}; a joint axis "
                f"needs a direction: length in [{MIN_AXIS_NORM:g}, {MAX_AXIS_NORM:g}], e.g. "
                "'0 0 1'"
            )
    for element, keys in (("limit", LIMIT_KEYS), ("dynamics", DYNAMICS_KEYS)):
        found = joint.find(element)
        if found is None:
            continue
        values = {
            key: read_number(found, key, Place(path, owner, element))
            for key in keys
            if key in found.attrib
        }
        if "lower" in values and "upper" in values and values["lower"] > values["upper"]:
            raise ModelError(
                f"{path.name}: {owner} <limit> has lower={found.attrib['lower']!r} above "
                f"upper={found.attrib['upper']!r}; swap them"
            )


__all__ = [
    "MAX_AXIS_NORM",
    "MAX_INERTIA_KG_M2",
    "MAX_LENGTH_M",
    "MAX_MASS_KG",
    "MIN_AXIS_NORM",
    "LinkInertial",
    "check_joint_numbers",
    "read_inertial",
]
