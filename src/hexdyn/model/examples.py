"""Real robots: the legged URDFs of the example-robot-data package.

``pip install example-robot-data`` (a hexdyn dependency) installs no Python module, only data
under its installation prefix (``.../cmeel.prefix/share/example-robot-data/robots``). The folder
is found from the installed distribution's file list, never from a fixed path, so it works in
any environment (virtualenv, conda, user site).

The URDFs reference meshes as ``package://<robot>_description/...``; hexdyn's kinematics and
dynamics do not load meshes. A viewer that does passes :func:`example_robot_package_dir` as
Pinocchio's ``package_dirs``.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

from hexdyn.errors import ModelError

DISTRIBUTION = "example-robot-data"
_ROBOTS_DIR = ("share", "example-robot-data", "robots")

#: Legged robots of example-robot-data: name -> URDF path inside its ``robots`` folder.
EXAMPLE_ROBOTS = {
    "solo12": "solo_description/robots/solo12.urdf",
    "solo8": "solo_description/robots/solo.urdf",
    "anymal": "anymal_b_simple_description/robots/anymal.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "a1": "a1_description/urdf/a1.urdf",
    "go1": "go1_description/urdf/go1.urdf",
    "go2": "go2_description/urdf/go2.urdf",
    "b1": "b1_description/urdf/b1.urdf",
    "laikago": "laikago_description/urdf/laikago.urdf",
    "hyq": "hyq_description/robots/hyq_no_sensors.urdf",
    "quadruped": "quadruped_description/urdf/quadruped.urdf",
    "bolt": "bolt_description/robots/bolt.urdf",
}


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data.

    Returns:
        The folder holding ``solo_description/``, ``go1_description/``, ...

    Raises:
        ModelError: the package is not installed, or its files list has no robots folder.
    """
    try:
        dist = metadata.distribution(DISTRIBUTION)
    except metadata.PackageNotFoundError as exc:
        raise ModelError(
            "example-robot-data is not installed: pip install example-robot-data"
        ) from exc
    n = len(_ROBOTS_DIR)
    for entry in dist.files or ():
        parts = entry.parts
        for i in range(len(parts) - n):
            if parts[i : i + n] == _ROBOTS_DIR:
                folder = Path(str(dist.locate_file(Path(*parts[: i + n]))))
                if folder.is_dir():
                    return folder
    raise ModelError(  # pragma: no cover - a broken installation
        f"example-robot-data {dist.version} is installed but lists no "
        f"{'/'.join(_ROBOTS_DIR)} folder; reinstall it"
    )


def example_robot_package_dir() -> Path:
    """The folder to give Pinocchio as ``package_dirs`` to resolve ``package://`` meshes."""
    return example_robot_data_dir()


def example_robot_urdf(name: str) -> Path:
    """The URDF of a legged robot of example-robot-data.

    Args:
        name: a key of :data:`EXAMPLE_ROBOTS` (``"solo12"``, ``"anymal"``, ``"go1"``, ...), or a
            path relative to the robots folder (``"solo_description/robots/solo12.urdf"``).

    Returns:
        The URDF's path.

    Raises:
        ModelError: an unknown name (the message lists the known ones), or a missing file.
    """
    relative = EXAMPLE_ROBOTS.get(name)
    if relative is None:
        if name.endswith(".urdf"):
            relative = name
        else:
            raise ModelError(
                f"unknown example robot {name!r}; known: {', '.join(EXAMPLE_ROBOTS)} (or a "
                "path relative to example-robot-data's robots folder)"
            )
    path = example_robot_data_dir() / relative
    if not path.is_file():
        raise ModelError(f"example-robot-data has no {relative} (looked in {path.parent})")
    return path


__all__ = [
    "EXAMPLE_ROBOTS",
    "example_robot_data_dir",
    "example_robot_package_dir",
    "example_robot_urdf",
]
