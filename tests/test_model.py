"""The parametric hexapod: xacro rendering, the committed URDF, loading and leg discovery."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hexdyn import ModelError, ParameterError
from hexdyn.model import default_parameters, load_robot, render_urdf, validate_parameters
from hexdyn.resources import default_urdf_path

# Table 5 of the paper and the reproduction notes: trunk 2.228 kg + 6 legs x 0.298 kg.
PAPER_LINK_MASSES_KG = (0.152, 0.040, 0.106)
PAPER_TRUNK_MASS_KG = 2.228


def test_committed_urdf_equals_a_fresh_xacro_render():
    committed = default_urdf_path().read_text(encoding="utf-8")
    assert committed == render_urdf(), (
        "urdf/hexapod.urdf is stale: run `hexdyn urdf -o urdf/hexapod.urdf` to re-render it "
        "from xacro/hexapod.urdf.xacro"
    )


def test_default_robot_weighs_the_papers_4016_g(robot):
    expected = PAPER_TRUNK_MASS_KG + 6 * sum(PAPER_LINK_MASSES_KG)
    assert expected == pytest.approx(4.016, abs=1e-12)
    assert robot.total_mass_kg == pytest.approx(expected, abs=1e-9)


def test_legs_in_the_papers_order(robot):
    names = [leg.name for leg in robot.legs]
    assert names == [
        "front_left", "front_right", "middle_left", "middle_right", "rear_left", "rear_right"
    ]
    assert [leg.number for leg in robot.legs] == [1, 2, 3, 4, 5, 6]
    assert [leg.side for leg in robot.legs] == ["left", "right"] * 3
    hips = np.array([leg.hip_position_body for leg in robot.legs])
    np.testing.assert_allclose(
        hips,
        [[0.2328, 0.06, 0.01], [0.2328, -0.06, 0.01], [0, 0.06, 0.01], [0, -0.06, 0.01],
         [-0.2328, 0.06, 0.01], [-0.2328, -0.06, 0.01]],
        atol=1e-12,
    )
    for leg in robot.legs:
        np.testing.assert_allclose(leg.hip_rotation_body, np.eye(3), atol=1e-12)
        assert len(leg.joint_names) == 3
        assert leg.foot_frame.endswith("_foot")


def test_q_and_v_layout_follows_leg_order(robot):
    # joints legs 1..6, joints 1..3 within a leg, after the free-flyer's 7 q / 6 v entries
    assert robot.model.nq == 7 + 18 and robot.model.nv == 6 + 18
    assert list(robot.idx_q_joints) == list(range(7, 25))
    assert list(robot.idx_v_joints) == list(range(6, 24))


def test_fixed_base_loads_the_same_legs():
    fixed = load_robot(floating_base=False)
    assert fixed.model.nq == 18 and not fixed.floating_base
    assert fixed.legs[0].name == "front_left"


def test_link_inertias_are_table_5_in_dh_axes(robot):
    model = robot.model
    leg = robot.legs[0]
    coxa = model.inertias[leg.joint_ids[0]]
    assert coxa.mass == pytest.approx(0.152)
    # coxa centre of mass at mid-link along its x axis (0.085 / 2)
    np.testing.assert_allclose(coxa.lever, [0.0425, 0, 0], atol=1e-12)
    # in the coxa joint frame the DH axes are rotated by alpha_1 = +90 deg about x:
    # DH y (8.28e-4) maps to joint z, DH z (9.09e-4) to joint y
    np.testing.assert_allclose(
        np.diag(coxa.inertia), [1.00e-4, 9.09e-4, 8.28e-4], rtol=1e-9
    )


def test_parameters_come_from_the_xacro_with_paper_defaults():
    params = default_parameters()
    assert params["coxa_length"] == 0.085
    assert params["femur_length"] == 0.115
    assert params["tibia_length"] == 0.100
    assert params["left_coxa_twist"] == pytest.approx(math.pi / 2)
    assert params["right_coxa_twist"] == pytest.approx(-math.pi / 2)


def test_variant_render_changes_the_model(tmp_path: Path):
    text = render_urdf({"tibia_length": 0.12, "trunk_mass": 3.0})
    path = tmp_path / "variant.urdf"
    path.write_text(text)
    variant = load_robot(path)
    assert variant.total_mass_kg == pytest.approx(3.0 + 6 * 0.298)
    foot = variant.model.frames[variant.legs[0].foot_frame_id]
    np.testing.assert_allclose(foot.placement.translation, [0.12, 0, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"tibia_length": -0.1}, r"'tibia_length' = -0\.1 must be > 0"),
        ({"femur_mass": 0.0}, r"'femur_mass' = 0 must be > 0"),
        ({"coxa_izz": 1e-2}, r"'coxa_izz' .* triangle inequality"),
        ({"tibia_com_ratio": 1.5}, r"'tibia_com_ratio' = 1\.5 must lie in \[0, 1\]"),
        ({"femur_lower": 2.0}, r"'femur_lower' = 2 rad must be < 'femur_upper'"),
        ({"hip_middle_x": 0.5}, r"hips must be ordered front to rear"),
        ({"hip_rear_y": -0.1}, r"'hip_rear_y' = -0\.1 m must be >= 0"),
        ({"left_coxa_twist": 0.0}, r"'left_coxa_twist' .* must not be a multiple of pi"),
        ({"shin_length": 0.1}, r"unknown parameter 'shin_length'; valid: .*tibia_length"),
        ({"trunk_mass": float("nan")}, r"'trunk_mass' must be finite"),
    ],
)
def test_bad_parameters_name_the_parameter_and_range(overrides, match):
    with pytest.raises(ParameterError, match=match):
        validate_parameters(overrides)


def test_missing_urdf_is_a_model_error(tmp_path):
    with pytest.raises(ModelError, match=r"does not exist"):
        load_robot(tmp_path / "nope.urdf")


def test_urdf_without_legs_lists_the_chains_found(tmp_path):
    urdf = tmp_path / "box.urdf"
    urdf.write_text(
        """<robot name="box">
  <link name="base"><inertial><mass value="1"/>
    <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="imu_joint" type="fixed"><parent link="base"/><child link="imu"/></joint>
  <link name="imu"/>
</robot>"""
    )
    with pytest.raises(ModelError, match=r"(?s)no legs found.*imu: rigidly attached to the trunk"):
        load_robot(urdf)


def test_not_a_urdf_is_a_model_error(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError):
        load_robot(bad)


def test_leg_lookup(robot):
    assert robot.leg(4).name == "middle_right"
    assert robot.leg("rear_left").number == 5
    with pytest.raises(ModelError, match=r"no leg 7; this robot's legs: 1 \(front_left\)"):
        robot.leg(7)
