"""The nominal stance: where each foot stands, in the body frame, at the middle of its stroke.

For the paper's hexapod the stance is the paper's: each foot 0.193 m out from its hip (leg
frame y) on the ground, below the hip. For a robot with ``GaitPlan.foot_reach_m = None`` the
stance comes from the robot's neutral pose: the feet where Pinocchio's neutral configuration
puts them, lowered onto the ground plane ``z = -body_height_m`` of the body frame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from hexdyn.model.robot import Robot

if TYPE_CHECKING:  # pragma: no cover
    from hexdyn.motion import GaitPlan


def neutral_feet_body(robot: Robot) -> np.ndarray:
    """Foot positions at the neutral configuration, body frame, m, (n_legs, 3)."""
    model = robot.model
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    trunk = data.oMf[model.getFrameId(robot.trunk_frame)]
    return np.array([trunk.actInv(data.oMf[leg.foot_frame_id]).translation for leg in robot.legs])


def nominal_feet_body(robot: Robot, plan: GaitPlan) -> np.ndarray:
    """The middle of each foot's stroke, body frame, on the ground, m, (n_legs, 3).

    Args:
        robot: the robot.
        plan: the walking options (``foot_reach_m``, ``foot_x_m``, ``body_height_m``).
    """
    feet = np.empty((robot.n_legs, 3))
    if plan.foot_reach_m is not None:
        for i, leg in enumerate(robot.legs):
            side = -1.0 if leg.side == "right" else 1.0
            feet[i, 0] = leg.hip_position_body[0] + plan.foot_x_m
            feet[i, 1] = leg.hip_position_body[1] + side * plan.foot_reach_m
    else:
        neutral = neutral_feet_body(robot)
        feet[:, :2] = neutral[:, :2]
        feet[:, 0] += plan.foot_x_m
    feet[:, 2] = -plan.body_height_m
    return feet
