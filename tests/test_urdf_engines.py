"""The shipped URDFs read the same in a second, independent URDF engine (yourdfpy)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from hexdyn.model import load_robot
from hexdyn.resources import urdf_dir

DESIGNS = ["hexapod.urdf", "hexapod_sagittal.urdf"]


@pytest.mark.parametrize("name", DESIGNS)
def test_yourdfpy_and_pinocchio_agree_on_mass_and_foot_positions(name, rng):
    path = urdf_dir() / name
    robot = load_robot(path)
    other = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    masses = [link.inertial.mass for link in other.robot.links if link.inertial is not None]
    assert sum(masses) == pytest.approx(robot.total_mass_kg, abs=1e-12)

    names = list(other.actuated_joint_names)
    assert sorted(names) == sorted(robot.joint_names)
    model, data = robot.model, robot.model.createData()
    lower = np.array([model.lowerPositionLimit[model.idx_qs[model.getJointId(n)]] for n in names])
    upper = np.array([model.upperPositionLimit[model.idx_qs[model.getJointId(n)]] for n in names])
    for _ in range(5):
        cfg = rng.uniform(lower, upper)
        other.update_cfg(cfg)
        q = pin.neutral(model)
        for joint, value in zip(names, cfg, strict=True):
            q[model.idx_qs[model.getJointId(joint)]] = value
        pin.framesForwardKinematics(model, data, q)
        for leg in robot.legs:
            expected = other.get_transform(leg.foot_frame, robot.trunk_frame)[:3, 3]
            np.testing.assert_allclose(
                data.oMf[leg.foot_frame_id].translation, expected, atol=1e-12
            )
