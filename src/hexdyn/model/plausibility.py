"""Mass properties a real robot can have, judged against the robot's own size and mass.

:func:`hexdyn.model.inertias.check_inertias` refuses what is physically impossible for each
moving body (no mass, a tensor that is not positive semi-definite or breaks the triangle
inequality). Placeholder inertials pass those checks: every link at 1e-5 kg with a 1 kg m^2
inertia is a valid rigid body, with a radius of gyration of 316 m; the analysis of such a robot
prints a total mass of 0.000 kg and zero foot forces. :func:`implausible_mass_properties`
lists, per link, what no robot of this size has:

* a total mass below :data:`MIN_TOTAL_MASS_KG`;
* a moving body whose rotational inertia is not positive definite (a zero eigenvalue with the
  others not zero) or breaks the triangle inequality (a point mass, all moments zero up to
  :data:`POINT_MASS_GYRATION`, is accepted);
* a moving body, or a link of one that is not negligible (at least
  :data:`MIN_BODY_MASS_FRACTION` of the total mass, or of the total mass times the size
  squared), whose largest radius of gyration, ``sqrt(I_max / m)``, exceeds the robot's size (the
  diagonal of the box around all its frames at the neutral pose): no part of the robot spins
  as if its mass were farther out than the robot reaches;
* a moving body (a joint's child link with the links fixed to it) lighter than
  :data:`MIN_BODY_MASS_FRACTION` of the total mass.

Links without an ``<inertial>`` or with zero mass (frames, sensors) are not judged here; a
moving body without mass is refused by :func:`~hexdyn.model.inertias.check_inertias`.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from hexdyn.model.inertias import body_links
from hexdyn.model.scratch import pinocchio_data
from hexdyn.model.urdf_tree import UrdfTree

#: The smallest total mass of a robot, kg.
MIN_TOTAL_MASS_KG = 1e-3
#: The smallest mass of a moving body as a fraction of the robot's total mass.
MIN_BODY_MASS_FRACTION = 1e-4
#: An inertia whose largest radius of gyration is below this fraction of the robot's size is a
#: point mass (iCub's files write point masses as tensors of 1e-18 kg m^2 rounding noise).
POINT_MASS_GYRATION = 1e-9
#: Relative tolerance of the positive-definite and triangle-inequality tests.
_REL_TOL = 1e-6


def robot_size_m(model: pin.Model) -> float:
    """The diagonal of the axis-aligned box around every frame at the neutral pose, m."""
    data = pinocchio_data(model)
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    points = np.array([placement.translation for placement in data.oMf], dtype=float)
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def _link_problems(label: str, mass: float, tensor: np.ndarray, size_m: float) -> list[str]:
    """What is implausible about one inertia (``label`` names it; empty if nothing)."""
    moments = np.linalg.eigvalsh(0.5 * (tensor + tensor.T))
    largest = float(moments[-1])
    if largest <= POINT_MASS_GYRATION * mass * size_m**2:  # a point mass, up to rounding
        return []
    shown = ", ".join(f"{m:.3g}" for m in moments)
    out = []
    if moments[0] <= _REL_TOL * largest:
        out.append(
            f"{label}: rotational inertia not positive definite (principal moments "
            f"{shown} kg m^2; only a point mass may have a zero moment)"
        )
    elif moments[2] > (moments[0] + moments[1]) * (1.0 + _REL_TOL):
        out.append(
            f"{label}: principal moments {shown} kg m^2 break the triangle inequality "
            "(the largest must be at most the sum of the other two)"
        )
    gyration = math.sqrt(largest / mass)
    if gyration > size_m:
        out.append(
            f"{label}: mass {mass:.3g} kg with a largest moment of {largest:.3g} kg m^2 "
            f"is a radius of gyration of {gyration:.3g} m, more than the whole robot's size "
            f"{size_m:.3g} m"
        )
    return out


def _negligible(mass: float, tensor: np.ndarray, total: float, size_m: float) -> bool:
    """Whether a link is too light and too small to matter to the dynamics."""
    largest = float(np.max(np.abs(tensor), initial=0.0))
    scale = total * size_m**2
    return mass < MIN_BODY_MASS_FRACTION * total and largest < MIN_BODY_MASS_FRACTION * scale


def implausible_mass_properties(model: pin.Model, tree: UrdfTree) -> list[str]:
    """The implausible mass properties of a robot, one line each (see the module docstring).

    Args:
        model: the Pinocchio model built from the tree's URDF (inertias already checked by
            :func:`hexdyn.model.inertias.check_inertias`).
        tree: the URDF's tree, with each link's ``<inertial>`` as the file states it.

    Returns:
        The problems, naming the link and the numbers; empty when every value is plausible.
    """
    total = float(sum(inertia.mass for inertia in model.inertias))
    size = robot_size_m(model)
    problems = []
    if total < MIN_TOTAL_MASS_KG:
        problems.append(
            f"total mass {total:.3g} kg is below {MIN_TOTAL_MASS_KG:g} kg: no robot weighs "
            "about nothing"
        )
    bodies = body_links(model)
    first = 2 if model.njoints > 1 and model.names[1] == "root_joint" else 1
    moving: dict[str, int] = {}
    for joint in range(1, model.njoints):
        if bodies.get(joint):
            moving[bodies[joint][0][0]] = joint
    # each moving body as the dynamics sees it: its links merged
    for link, joint in moving.items():
        inertia = model.inertias[joint]
        mass = float(inertia.mass)
        tensor = np.asarray(inertia.inertia, dtype=float)
        mover = "the floating base" if joint < first else f"joint {model.names[joint]!r}"
        merged = len(bodies.get(joint, [])) > 1
        label = f"link {link!r}{' with the links fixed to it' if merged else ''}"
        if joint >= first and total > 0.0 and mass < MIN_BODY_MASS_FRACTION * total:
            problems.append(
                f"link {link!r} (moved by {mover}): mass {mass:.3g} kg is {mass / total:.2g} "
                f"of the robot's {total:.3g} kg, below {MIN_BODY_MASS_FRACTION:g}"
            )
        if mass > 0.0:
            problems += _link_problems(label, mass, tensor, size)
    alone: dict[str, bool] = {}
    for joint in range(1, model.njoints):
        massive = []
        for name, _ in bodies.get(joint, []):
            part = tree.inertials.get(name)
            if part is not None and part.mass_kg > 0.0:
                massive.append(name)
        for name in massive:
            alone[name] = len(massive) == 1
    # each link's own inertial, where it is not negligible (a light link fixed to another can
    # carry a placeholder the merged body hides)
    for link in tree.links:
        stated = tree.inertials.get(link)
        if stated is None or stated.mass_kg <= 0.0:
            continue
        tensor = np.asarray(stated.inertia_link_kg_m2, dtype=float)
        mass = float(stated.mass_kg)
        if alone.get(link, False):
            continue  # the only massive link of its body: judged above as that body
        if _negligible(mass, tensor, total, size):
            continue
        problems += [
            p for p in _link_problems(f"link {link!r}", mass, tensor, size) if "gyration" in p
        ]
    return problems


__all__ = [
    "MIN_BODY_MASS_FRACTION",
    "MIN_TOTAL_MASS_KG",
    "POINT_MASS_GYRATION",
    "implausible_mass_properties",
]
