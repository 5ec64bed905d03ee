"""Robot descriptions: xacro parameters and rendering, URDF loading, leg discovery, leg maps."""

from hexdyn.model.examples import EXAMPLE_ROBOTS, example_robot_data_dir, example_robot_urdf
from hexdyn.model.legmap import LegMap, LegSpec, StanceSpec, read_leg_map
from hexdyn.model.params import (
    DESIGNS,
    default_parameters,
    design_paths,
    render_urdf,
    validate_parameters,
    write_urdf,
)
from hexdyn.model.robot import Leg, Robot, load_robot

__all__ = [
    "DESIGNS",
    "EXAMPLE_ROBOTS",
    "Leg",
    "LegMap",
    "LegSpec",
    "Robot",
    "StanceSpec",
    "default_parameters",
    "design_paths",
    "example_robot_data_dir",
    "example_robot_urdf",
    "load_robot",
    "read_leg_map",
    "render_urdf",
    "validate_parameters",
    "write_urdf",
]
