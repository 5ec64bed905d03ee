"""Leg discovery: the serial chains of one-DoF joints from the trunk to a foot.

Legs are found from the URDF tree, not from names: every leaf link of the URDF is a candidate
foot; its chain of joints up to the trunk is a leg when every moving joint on it has one degree
of freedom and there is at least one. Legs are ordered front to rear (hip x descending), left
before right (hip y descending): the paper's numbering for the hexapod.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError
from hexdyn.model.robot import Leg

_ONE_DOF_TYPES = {"revolute", "continuous", "prismatic"}


def _parse(urdf_path: Path) -> ET.Element:
    try:
        return ET.parse(urdf_path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{urdf_path} is not well-formed XML: {exc}") from exc


def trunk_link_name(urdf_path: Path) -> str:
    """The root link of the URDF tree (the link that is no joint's child)."""
    root = _parse(urdf_path)
    links = [link.attrib["name"] for link in root.findall("link")]
    children = {
        joint.find("child").attrib["link"]  # type: ignore[union-attr]
        for joint in root.findall("joint")
    }
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ModelError(f"{urdf_path}: expected one root link, found {roots or 'none'}")
    return roots[0]


def leaf_links(urdf_path: Path) -> list[str]:
    """Links that are no joint's parent, in file order."""
    root = _parse(urdf_path)
    parents = {
        joint.find("parent").attrib["link"]  # type: ignore[union-attr]
        for joint in root.findall("joint")
    }
    names = [link.attrib["name"] for link in root.findall("link")]
    return [name for name in names if name not in parents]


def _common_prefix(names: list[str]) -> str:
    prefix = os.path.commonprefix(names)  # noqa: RUF071 - a character prefix is what we want
    return prefix.rstrip("_-. ")


def discover_legs(model: pin.Model, urdf_path: Path, trunk: str) -> tuple[Leg, ...]:
    """Find the legs of a model.

    Args:
        model: the Pinocchio model built from ``urdf_path``.
        urdf_path: the URDF (read for its tree's leaves).
        trunk: the trunk (root) link name.

    Returns:
        The legs, ordered front to rear, left before right, numbered from 1.

    Raises:
        ModelError: no leg found; the message lists every chain and why it was rejected.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    root_joint = 1 if model.names[1] == "root_joint" else 0
    trunk_id = model.getFrameId(trunk)
    oMtrunk = data.oMf[trunk_id]

    found: list[dict] = []
    rejected: list[str] = []
    for link in leaf_links(urdf_path):
        if not model.existFrame(link):
            rejected.append(f"{link}: not a frame of the model")
            continue
        frame_id = model.getFrameId(link)
        joint = model.frames[frame_id].parentJoint
        chain: list[int] = []
        bad = None
        while joint > root_joint:
            if model.joints[joint].nv != 1:
                bad = f"joint {model.names[joint]!r} has {model.joints[joint].nv} DoF, not 1"
            chain.append(joint)
            joint = model.parents[joint]
        chain.reverse()
        if not chain:
            rejected.append(f"{link}: rigidly attached to the trunk (no moving joint)")
            continue
        if bad is not None:
            rejected.append(f"{link}: {bad}")
            continue
        names = [model.names[j] for j in chain]
        oMhip = data.oMi[chain[0]]
        hip = oMtrunk.actInv(oMhip)
        found.append(
            {
                "foot": link,
                "frame_id": frame_id,
                "joints": chain,
                "names": names,
                "hip_position": np.array(hip.translation, dtype=float),
                "hip_rotation": np.array(hip.rotation, dtype=float),
            }
        )

    if not found:
        lines = "\n  ".join(rejected) or "(the URDF has no leaf links)"
        raise ModelError(
            f"{urdf_path}: no legs found (a leg is a chain of one-DoF joints from the trunk "
            f"{trunk!r} to a leaf link). Chains examined:\n  {lines}"
        )

    found.sort(key=lambda c: (-round(c["hip_position"][0], 6), -round(c["hip_position"][1], 6)))
    legs = []
    for number, chain in enumerate(found, start=1):
        y = chain["hip_position"][1]
        side = "left" if y > 1e-9 else "right" if y < -1e-9 else "center"
        name = _common_prefix(chain["names"]) or chain["foot"]
        legs.append(
            Leg(
                number=number,
                name=name,
                side=side,
                joint_names=tuple(chain["names"]),
                joint_ids=tuple(chain["joints"]),
                idx_q=tuple(model.idx_qs[j] for j in chain["joints"]),
                idx_v=tuple(model.idx_vs[j] for j in chain["joints"]),
                foot_frame=chain["foot"],
                foot_frame_id=chain["frame_id"],
                hip_position_body=chain["hip_position"],
                hip_rotation_body=chain["hip_rotation"],
            )
        )
    return tuple(legs)
