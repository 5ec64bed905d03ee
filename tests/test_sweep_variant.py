"""Variants built directly in Pinocchio against the ones xacro renders and the URDF loader reads."""

from __future__ import annotations

import numpy as np
import pytest

import hexdyn
from hexdyn.errors import ParameterError
from hexdyn.sweep.variant import model_differences, rendered_robot, variant_robot


def random_overrides(rng: np.random.Generator) -> dict[str, float]:
    """A variant far from the defaults in every family of xacro argument."""
    return {
        "coxa_length": rng.uniform(0.05, 0.11),
        "femur_length": rng.uniform(0.08, 0.16),
        "tibia_length": rng.uniform(0.08, 0.16),
        "coxa_mass": rng.uniform(0.05, 0.3),
        "tibia_mass": rng.uniform(0.05, 0.3),
        "femur_com_ratio": rng.uniform(0.1, 0.9),
        "coxa_ixx": 2e-4, "coxa_iyy": 7e-4, "coxa_izz": 8e-4,
        "trunk_mass": rng.uniform(1.0, 4.0),
        "trunk_width": rng.uniform(0.08, 0.2),
        "hip_front_x": rng.uniform(0.2, 0.3),
        "hip_middle_x": rng.uniform(-0.05, 0.05),
        "hip_rear_y": rng.uniform(0.03, 0.09),
        "hip_z": rng.uniform(-0.02, 0.03),
        "left_coxa_twist": rng.uniform(1.3, 1.8),
        "right_coxa_twist": -rng.uniform(1.3, 1.8),
        "coxa_lower": rng.uniform(0.3, 0.6),
        "tibia_upper": rng.uniform(2.0, 2.7),
        "femur_effort": rng.uniform(1.0, 8.0),
        "tibia_velocity": rng.uniform(3.0, 9.0),
    }


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_direct_model_equals_the_rendered_urdfs_model(seed):
    overrides = random_overrides(np.random.default_rng(seed))
    fast, slow = variant_robot(overrides), rendered_robot(overrides)
    assert model_differences(fast.model, slow.model) == []
    assert fast.total_mass_kg == pytest.approx(slow.total_mass_kg, abs=1e-12)
    for a, b in zip(fast.legs, slow.legs, strict=True):
        assert (a.name, a.side, a.joint_names, a.foot_frame_id) == (
            b.name, b.side, b.joint_names, b.foot_frame_id
        )
        np.testing.assert_allclose(a.hip_position_body, b.hip_position_body, atol=1e-12)
        np.testing.assert_allclose(a.hip_rotation_body, b.hip_rotation_body, atol=1e-12)


def test_the_comparison_sees_a_wrong_model():
    """model_differences is not blind: a different tibia, mass or limit is reported."""
    base = variant_robot({})
    for change, word in (
        ({"tibia_length": 0.12}, "foot"),
        ({"femur_mass": 0.05}, "mass"),
        ({"coxa_upper": 2.5}, "PositionLimit"),
        ({"hip_front_y": 0.07}, "placement"),
    ):
        lines = model_differences(base.model, rendered_robot(change).model)
        assert lines and any(word in line for line in lines), (change, lines)


def test_a_variants_analysis_equals_the_rendered_variants():
    overrides = {"tibia_length": 0.12, "femur_length": 0.13, "trunk_mass": 2.6}
    fast = hexdyn.analyze(variant_robot(overrides), "tripod", rate_hz=20.0)
    slow = hexdyn.analyze(rendered_robot(overrides), "tripod", rate_hz=20.0)
    np.testing.assert_allclose(fast.tau, slow.tau, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.foot_forces, slow.foot_forces, rtol=0, atol=1e-9)
    # and the dynamics: RNEA of the direct model is M a + h - J^T f's total, as Pinocchio's
    for name in ("M", "H", "G", "F"):
        np.testing.assert_allclose(fast.tau_terms[name], slow.tau_terms[name], atol=1e-9)


def test_the_template_is_not_changed_by_a_variant():
    before = variant_robot({}).model.jointPlacements[4].translation.copy()
    variant_robot({"femur_length": 0.2})
    np.testing.assert_array_equal(variant_robot({}).model.jointPlacements[4].translation, before)


def test_bad_parameters_are_refused_before_building():
    with pytest.raises(ParameterError, match=r"valid: .*tibia_length"):
        variant_robot({"tibia": 0.1})
    with pytest.raises(ParameterError, match=r"must be > 0"):
        variant_robot({"tibia_length": -0.1})


@pytest.mark.parametrize("trunk_mass", [2.228, 4.0])
def test_a_rows_actuators_are_the_lightest_that_pass_every_check(trunk_mass):
    from hexdyn.sizing import catalog, joint_groups, size
    from hexdyn.sweep.evaluate import Settings, measure

    robot = variant_robot({"trunk_mass": trunk_mass})
    result = hexdyn.analyze(robot, "tripod", rate_hz=20.0)
    row = measure(result, Settings(rate_hz=20.0))
    # each group's actuator, found here by sizing every catalog record lightest first
    records = sorted(catalog().values(), key=lambda a: (a.mass_kg, a.name))
    passed = {a.name: {r.joint for r in size(result, a).joints if r.ok} for a in records}
    for group, joints in joint_groups(robot).items():
        lightest = next(a.name for a in records if passed[a.name].issuperset(joints))
        assert row[f"actuator_{group}"] == lightest, group


def test_a_design_no_actuator_carries_says_so_in_its_row():
    from hexdyn.sweep.evaluate import Settings, evaluate

    row = evaluate({"trunk_mass": 40.0, "gait": "tripod", "force_model": "qp"},
                   Settings(rate_hz=20.0))
    assert row["status"] == "ok"
    assert row["sizing_status"].startswith("SizingError: no catalog actuator passes the femur")
    assert row["actuator_femur"] == "" and np.isnan(row["cost_of_transport"])
