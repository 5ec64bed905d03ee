"""Small synthetic legged URDFs for the tests: quadrupeds with any joints per leg."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

#: (type, axis, offset of the next joint or the foot in this joint's frame, lower, upper);
#: a None offset y is replaced by +-0.03 by side. The default: a sagittal 3-DoF leg.
SAGITTAL = (
    ("revolute", "1 0 0", (0.0, None, 0.0), -0.6, 0.6),
    ("revolute", "0 1 0", (0.0, 0.0, -0.15), -1.5, 2.5),
    ("revolute", "0 1 0", (0.0, 0.0, -0.15), -2.6, -0.1),
)
TELESCOPIC = (
    ("revolute", "1 0 0", (0.0, None, 0.0), -0.6, 0.6),
    ("revolute", "0 1 0", (0.0, 0.0, -0.2), -1.5, 1.5),
    ("prismatic", "0 0 -1", (0.0, 0.0, -0.05), 0.0, 0.15),
)
FOUR_DOF = (
    ("revolute", "1 0 0", (0.0, None, 0.0), -0.6, 0.6),
    ("revolute", "0 1 0", (0.0, 0.0, -0.12), -1.5, 2.5),
    ("revolute", "0 1 0", (0.0, 0.0, -0.12), -2.6, -0.1),
    ("revolute", "0 1 0", (0.04, 0.0, -0.04), -1.5, 1.5),
)
TWO_DOF = SAGITTAL[1:]
HIPS = {"FL": (0.2, 0.1), "FR": (0.2, -0.1), "HL": (-0.2, 0.1), "HR": (-0.2, -0.1)}


def inertial(mass: float = 0.2, moment: float = 2e-4) -> str:
    return (
        f'<inertial><origin xyz="0 0 -0.05"/><mass value="{mass}"/>'
        f'<inertia ixx="{moment}" iyy="{moment}" izz="{moment}" ixy="0" ixz="0" iyz="0"/>'
        "</inertial>"
    )


def quadruped(
    joints: Sequence[tuple] = SAGITTAL,
    *,
    name: str = "quad",
    extra: str = "",
    link_inertial: dict[str, str] | None = None,
    continuous: bool = False,
) -> str:
    """URDF text of a 4-legged robot: trunk box, legs FL, FR, HL, HR of the given joints.

    Links are named ``{leg}_link{i}`` and the feet ``{leg}_foot``; joints ``{leg}_j{i}``.
    ``link_inertial`` replaces the <inertial> of some links (an empty string removes it);
    ``continuous`` makes the revolute joints continuous (no limits).
    """
    special = link_inertial or {}
    parts = [
        f'<robot name="{name}">',
        '<link name="base">' + special.get("base", inertial(3.0, 0.05)) + "</link>",
    ]
    for leg, (x, y) in HIPS.items():
        side = 1.0 if y > 0 else -1.0
        parent, origin = "base", (x, y, 0.0)
        for i, (kind, axis, offset, lower, upper) in enumerate(joints):
            link = f"{leg}_link{i}"
            kind_here = "continuous" if continuous and kind == "revolute" else kind
            limit = (
                '<limit effort="10" velocity="10"/>'
                if kind_here == "continuous"
                else f'<limit lower="{lower}" upper="{upper}" effort="10" velocity="10"/>'
            )
            parts.append(
                f'<joint name="{leg}_j{i}" type="{kind_here}"><parent link="{parent}"/>'
                f'<child link="{link}"/><origin xyz="{origin[0]} {origin[1]} {origin[2]}"/>'
                f'<axis xyz="{axis}"/>{limit}</joint>'
            )
            parts.append(f'<link name="{link}">' + special.get(link, inertial()) + "</link>")
            ox, oy, oz = offset
            origin = (ox, side * 0.03 if oy is None else oy, oz)
            parent = link
        parts.append(
            f'<joint name="{leg}_foot_fixed" type="fixed"><parent link="{parent}"/>'
            f'<child link="{leg}_foot"/><origin xyz="{origin[0]} {origin[1]} {origin[2]}"/>'
            "</joint>"
        )
        parts.append(f'<link name="{leg}_foot"/>')
    parts.append(extra)
    parts.append("</robot>")
    return "\n".join(parts)


def write(tmp_path: Path, text: str, name: str = "robot.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path
