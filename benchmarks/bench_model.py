"""Loading the robot: the committed URDF through Pinocchio, leg discovery."""

from __future__ import annotations

import hexdyn


def test_load_robot(measure):
    robot = measure(
        "load-robot",
        "load_robot() (URDF -> Pinocchio, legs)",
        hexdyn.load_robot,
        rounds=10,
        group="model",
    )
    assert robot.n_legs == 6
