"""Robot descriptions: xacro parameters and rendering, URDF loading, leg discovery."""

from hexdyn.model.params import default_parameters, render_urdf, validate_parameters, write_urdf
from hexdyn.model.robot import Leg, Robot, load_robot

__all__ = [
    "Leg",
    "Robot",
    "default_parameters",
    "load_robot",
    "render_urdf",
    "validate_parameters",
    "write_urdf",
]
