"""hexdyn: kinematic and dynamic analysis of walking robots.

What must each joint and foot of a legged robot carry while it walks a gait? hexdyn answers from
a robot description (a parametric xacro hexapod by default, any legged URDF otherwise).
"""

from __future__ import annotations

from hexdyn.errors import (
    ConvergenceError,
    GaitError,
    HexdynError,
    InfeasibleContact,
    InputError,
    JointLimitError,
    KinematicsError,
    ModelError,
    ParameterError,
    SolverError,
    TrajectoryError,
    UnreachableTarget,
    ViewerError,
)
from hexdyn.model import Leg, Robot, load_robot

__version__ = "0.1.0"

__all__ = [
    "ConvergenceError",
    "GaitError",
    "HexdynError",
    "InfeasibleContact",
    "InputError",
    "JointLimitError",
    "KinematicsError",
    "Leg",
    "ModelError",
    "ParameterError",
    "Robot",
    "SolverError",
    "TrajectoryError",
    "UnreachableTarget",
    "ViewerError",
    "__version__",
    "load_robot",
]
