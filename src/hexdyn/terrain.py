"""The ground: a plane through the world origin, level or sloped.

A slope of ``theta`` rising towards the world direction ``psi`` (from world x, about world z)
is the level ground rotated by ``-theta`` about the horizontal axis ``a = (-sin psi, cos psi,
0)``: the uphill direction ``u = (cos psi, sin psi, 0)`` becomes ``u cos theta + z sin theta``
and the normal ``z`` becomes ``n = z cos theta - u sin theta``. The planner works in the
*plane frame* (the level ground's frame, z along ``n``) and maps every position, velocity and
orientation to the world with :attr:`GroundPlane.rotation_world`; gravity stays the robot's,
in the world frame, so on the plane it has the tangential part ``g sin theta`` downhill.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexdyn._checks import finite_float
from hexdyn.errors import ParameterError
from hexdyn.rotations import axis_angle_matrices


@dataclass(frozen=True)
class GroundPlane:
    """A ground plane through the world origin.

    Args:
        slope_deg: the angle between the plane and the horizontal, degrees, in [0, 90).
        heading_deg: the world direction the plane rises towards, degrees from world x.

    Raises:
        ParameterError: a value is NaN or inf, or the slope is outside [0, 90).
    """

    slope_deg: float = 0.0
    heading_deg: float = 0.0

    def __post_init__(self) -> None:
        slope = finite_float("ground_slope_deg", self.slope_deg, " deg")
        if not 0.0 <= slope < 90.0:
            raise ParameterError(
                "ground_slope_deg",
                self.slope_deg,
                f"ground_slope_deg must be in [0, 90) degrees, got {self.slope_deg!r}",
            )
        object.__setattr__(self, "slope_deg", slope)
        object.__setattr__(
            self, "heading_deg", finite_float("ground_heading_deg", self.heading_deg, " deg")
        )

    @property
    def level(self) -> bool:
        """Whether the plane is horizontal."""
        return self.slope_deg == 0.0

    @property
    def uphill_world(self) -> np.ndarray:
        """(3,) the horizontal unit direction the plane rises towards, world frame."""
        psi = math.radians(self.heading_deg)
        return np.array([math.cos(psi), math.sin(psi), 0.0])

    @property
    def rotation_world(self) -> np.ndarray:
        """(3, 3) the plane frame's axes in the world: plane-frame vectors to world vectors."""
        if self.level:
            return np.eye(3)
        u = self.uphill_world
        axis = np.array([-u[1], u[0], 0.0])
        return axis_angle_matrices(axis, -math.radians(self.slope_deg))

    @property
    def normal_world(self) -> np.ndarray:
        """(3,) the plane's unit normal, world frame (away from the ground)."""
        return np.asarray(self.rotation_world[:, 2], dtype=float)

    def height_m(self, xy_world: np.ndarray) -> np.ndarray:
        """The plane's height z at world points ``xy_world`` (..., 2), m, (...)."""
        xy = np.asarray(xy_world, dtype=float)
        n = self.normal_world
        return -(xy[..., 0] * n[0] + xy[..., 1] * n[1]) / n[2]


__all__ = ["GroundPlane"]
