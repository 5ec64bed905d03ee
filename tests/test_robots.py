"""Other leg designs through the pipeline: the shipped hexapods, real quadrupeds, bad URDFs."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import hexdyn
from hexdyn import GaitPlan, ModelError, analyze, plan_motion
from hexdyn.contact import contact_map
from hexdyn.kinematics import NumericLeg, leg_kinematics
from hexdyn.model import (
    EXAMPLE_ROBOTS,
    default_parameters,
    design_paths,
    example_robot_data_dir,
    example_robot_urdf,
    render_urdf,
    validate_parameters,
)
from hexdyn.stance import default_plan, plan_problems
from references import body_wrench_error, pinocchio_feet
from robot_factory import SAGITTAL, TWO_DOF, inertial, quadruped, write

DOCS = Path(__file__).resolve().parents[1] / "docs"
QUADRUPEDS = ["solo12", "anymal", "anymal_c", "a1", "go1", "go2", "b1", "laikago", "hyq"]
# the shipped designs and Solo-12, with a gait each: (robot key, gait)
CASES = [("hexapod", "tripod"), ("hexapod_sagittal", "tripod"), ("hexapod_sagittal", "wave"),
         ("solo12", "trot")]


def load(key: str) -> hexdyn.Robot:
    if key in EXAMPLE_ROBOTS:
        return hexdyn.load_robot(example_robot_urdf(key))
    return hexdyn.load_robot(design_paths(key)[1])


@pytest.fixture(scope="module")
def robots():
    cache: dict[str, hexdyn.Robot] = {}

    def get(key: str) -> hexdyn.Robot:
        if key not in cache:
            cache[key] = load(key)
        return cache[key]

    return get


@pytest.fixture(scope="module")
def results(robots):
    cache: dict[tuple[str, str], hexdyn.GaitAnalysis] = {}

    def get(key: str, gait: str) -> hexdyn.GaitAnalysis:
        if (key, gait) not in cache:
            robot = robots(key)
            cache[key, gait] = analyze(robot, gait, force_model="qp", plan=default_plan(robot))
        return cache[key, gait]

    return get


# ------------------------------------------------------------------ the second hexapod design
def test_committed_sagittal_urdf_equals_a_fresh_render():
    xacro_path, urdf_path = design_paths("hexapod_sagittal")
    assert urdf_path.read_text(encoding="utf-8") == render_urdf(xacro_path=xacro_path), (
        "urdf/hexapod_sagittal.urdf is stale: run `hexdyn urdf --xacro "
        "xacro/hexapod_sagittal.urdf.xacro -o urdf/hexapod_sagittal.urdf`"
    )


def test_sagittal_hexapod_has_mammal_like_numeric_legs(robots):
    robot = robots("hexapod_sagittal")
    assert [leg.name for leg in robot.legs] == [
        "front_left", "front_right", "middle_left", "middle_right", "rear_left", "rear_right"
    ]
    kinds = {robot.model.joints[j].shortname() for leg in robot.legs for j in leg.joint_ids}
    assert kinds == {"JointModelRX", "JointModelRY"}
    for leg in robot.legs:
        axes = [robot.model.joints[j].shortname()[-1] for j in leg.joint_ids]
        assert axes == ["X", "Y", "Y"]
        assert leg.foot_frame.endswith("_foot")
    assert all(isinstance(k, NumericLeg) for k in leg_kinematics(robot))
    params = default_parameters(design_paths("hexapod_sagittal")[0])
    per_leg = sum(params[f"{link}_mass"] for link in ("hip", "thigh", "shank", "foot"))
    assert robot.total_mass_kg == pytest.approx(params["trunk_mass"] + 6 * per_leg, abs=1e-12)


def test_sagittal_inertias_are_solid_primitives(robots):
    robot = robots("hexapod_sagittal")
    params = default_parameters(design_paths("hexapod_sagittal")[0])
    thigh = robot.model.inertias[robot.legs[0].joint_ids[1]]
    m, r, length = params["thigh_mass"], params["thigh_radius"], params["thigh_length"]
    np.testing.assert_allclose(thigh.lever, [0, 0, -length / 2], atol=1e-12)
    transverse = m * (3 * r**2 + length**2) / 12
    np.testing.assert_allclose(np.diag(thigh.inertia), [transverse, transverse, m * r**2 / 2])
    for joint in range(1, robot.model.njoints):
        moments = np.linalg.eigvalsh(robot.model.inertias[joint].inertia)
        assert moments[0] > 0 and moments[2] <= moments[0] + moments[1]


def test_sagittal_variant_render(tmp_path):
    xacro_path = design_paths("hexapod_sagittal")[0]
    text = render_urdf({"shank_length": 0.16, "trunk_mass": 3.0}, xacro_path=xacro_path)
    robot = hexdyn.load_robot(write(tmp_path, text, "variant.urdf"))
    foot = robot.model.frames[robot.legs[0].foot_frame_id]
    np.testing.assert_allclose(foot.placement.translation, [0, 0, -0.16], atol=1e-12)
    assert "shank_length=0.16" in text


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"thigh_length": 0.0}, r"'thigh_length' = 0 must be > 0"),
        ({"hip_radius": -0.01}, r"'hip_radius' = -0\.01 must be > 0"),
        ({"kfe_lower": 0.5}, r"'kfe_lower' = 0\.5 rad must be < 'kfe_upper'"),
        ({"hip_middle_x": 0.3}, r"hips must be ordered front to rear"),
        ({"hip_y": -0.1}, r"'hip_y' = -0\.1 m must be >= 0"),
        ({"coxa_length": 0.1}, r"unknown parameter 'coxa_length'; valid: .*thigh_length"),
    ],
)
def test_bad_sagittal_parameters(overrides, match):
    with pytest.raises(hexdyn.ParameterError, match=match):
        validate_parameters(overrides, design_paths("hexapod_sagittal")[0])


def test_unknown_design():
    with pytest.raises(ModelError, match=r"unknown robot design 'octopod'; shipped: hexapod"):
        design_paths("octopod")


# ------------------------------------------------------------------ real robots
def test_example_robot_data_is_found_from_the_installed_package():
    folder = example_robot_data_dir()
    assert folder.name == "robots" and (folder / "solo_description").is_dir()
    assert example_robot_urdf("solo12") == folder / "solo_description/robots/solo12.urdf"
    with pytest.raises(ModelError, match=r"unknown example robot 'robby'; known: solo12, solo8"):
        example_robot_urdf("robby")


@pytest.mark.parametrize("name", QUADRUPEDS)
def test_quadrupeds_have_four_three_joint_legs(robots, name):
    robot = robots(name)
    assert robot.n_legs == 4
    joints = [j for leg in robot.legs for j in leg.joint_ids]
    assert len(joints) == len(set(joints)) == 12
    assert [leg.side for leg in robot.legs] == ["left", "right", "left", "right"]
    hips = np.array([leg.hip_position_body for leg in robot.legs])
    assert hips[0, 0] > 0 > hips[2, 0]  # front legs first
    assert all("foot" in leg.foot_frame.lower() for leg in robot.legs)


def test_go1_discovery_takes_the_feet_not_the_rotors(robots):
    # the go1 URDF has rotor and shoulder leaves on every leg; they are parts, not feet
    robot = robots("go1")
    assert [leg.foot_frame for leg in robot.legs] == ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
    assert robot.legs[0].joint_names == ("FL_hip_joint", "FL_thigh_joint", "FL_calf_joint")
    notes = "\n".join(robot.discovery_notes)
    assert "FL_calf_rotor: not a foot, it hangs from the leg to 'FL_foot'" in notes
    assert "FL_hip_rotor: rigidly attached to the trunk" in notes
    assert "leaf links not taken as feet" in robot.summary()


@pytest.mark.parametrize("name", QUADRUPEDS)
def test_quadruped_trots_through_the_pipeline(robots, name):
    robot = robots(name)
    plan = default_plan(robot)
    assert not plan_problems(robot, plan)
    result = analyze(robot, "trot", force_model="qp", plan=plan)
    assert np.all(np.isfinite(result.tau))
    assert result.info["continuity_q_jump_rad"] < 1e-9
    assert result.info["continuity_v_jump_rad_s"] < 1e-8


def test_two_dof_legs_load_but_do_not_plan():
    robot = hexdyn.load_robot(example_robot_urdf("solo8"))
    assert [leg.n_joints for leg in robot.legs] == [2, 2, 2, 2]
    kin = leg_kinematics(robot)[0]
    target = kin.fk(kin.seed_rad) + np.array([0.01, 0.0, 0.02])  # in the leg's sagittal plane
    np.testing.assert_allclose(kin.fk(kin.ik(target)), target, atol=1e-11)
    with pytest.raises(ModelError, match=r"leg 1 \(FL\) has 2 joints; the gait planner needs "
                                         r"legs of 3 joints"):
        default_plan(robot)


# ------------------------------------------------------------------ the default plan
def test_default_plan_of_the_papers_hexapod_is_the_papers(robot):
    assert default_plan(robot) == GaitPlan()


def test_default_plan_of_a_short_legged_variant_scales_the_papers_walk(tmp_path):
    robot = hexdyn.load_robot(write(tmp_path, render_urdf({"tibia_length": 0.06})))
    assert plan_problems(robot, GaitPlan())  # the paper's stance is out of its reach
    plan = default_plan(robot)
    scale = (0.115 + 0.06) / 0.215
    assert plan.foot_reach_m == pytest.approx(0.085 + 0.5 * (0.115 + 0.06))
    assert plan.swing.step_height_m == pytest.approx(0.025 * scale, abs=1e-4)
    assert plan.cycle_time_s == 6.0 and not plan_problems(robot, plan)
    result = analyze(robot, "tripod", plan=plan)
    assert np.all(result.force_status == "optimal")


def test_default_plan_of_another_robot_is_reachable_and_well_conditioned(robots):
    robot = robots("hexapod_sagittal")
    plan = default_plan(robot)
    assert plan.foot_reach_m is None and plan.swing.middle_velocity == "cartesian"
    assert 0.1 < plan.body_height_m < 0.26  # below the 0.26 m of a stretched leg
    assert plan.stroke_m > 0.05 and plan.swing.step_height_m > 0.02
    assert not plan_problems(robot, plan, min_conditioning=0.05)


def test_the_papers_plan_on_another_leg_says_why_it_fails(robots):
    robot = robots("hexapod_sagittal")
    problems = plan_problems(robot, GaitPlan())
    assert problems and problems[0].startswith("leg 1 (front_left): support point")
    with pytest.raises(ModelError, match=r"middle_velocity='cartesian'"):
        plan_motion(robot, "tripod", plan=GaitPlan(body_height_m=0.2, foot_reach_m=None))


# ------------------------------------------------------------------ full analyses
@pytest.mark.parametrize(("key", "gait"), CASES)
def test_planned_angles_put_the_feet_where_the_plan_says(robots, key, gait):
    robot = robots(key)
    plan = default_plan(robot)
    motion = plan_motion(robot, gait, rate_hz=50.0, plan=plan)
    feet = pinocchio_feet(robot, motion.q)
    np.testing.assert_allclose(feet, motion.foot_targets_world, atol=1e-9)
    down = motion.contact
    np.testing.assert_allclose(feet[down][:, 2], 0.0, atol=1e-9)
    # IK then FK per leg, at the planned angles
    for i, kin in enumerate(leg_kinematics(robot)):
        q_leg = motion.q[:, list(robot.legs[i].idx_q)]
        targets = kin.fk(q_leg)
        np.testing.assert_allclose(kin.fk(kin.ik(targets)), targets, atol=1e-9)


@pytest.mark.parametrize(("key", "gait"), CASES)
def test_the_forces_balance_the_wrench(robots, results, key, gait):
    robot, result = robots(key), results(key, gait)
    error, _ = body_wrench_error(robot, result)
    np.testing.assert_allclose(np.linalg.norm(error, axis=1), result.wrench_residual, atol=1e-6)
    # a tripod or more of feet, or a trot's two feet with the body swayed onto their diagonal:
    # statically balanced throughout
    assert np.all(result.force_status == "optimal")
    np.testing.assert_allclose(error, 0.0, atol=1e-3)
    for i in range(robot.n_legs):
        assert np.all(result.foot_forces[~result.contact[:, i], i] == 0.0)


def test_a_trot_without_sway_balances_all_but_the_moment_about_the_diagonal(robots):
    # no force on two feet has a moment about the line through them, so without the sway the
    # part of the wrench about that line is left; the forces balance all the rest (the normal
    # equations A^T (A f - w) = 0 of the least squares)
    robot = robots("solo12")
    plan = replace(default_plan(robot), sway="none")
    result = analyze(robot, "trot", force_model="qp", plan=plan)
    assert np.all(result.force_status == "unbalanced")
    error, _ = body_wrench_error(robot, result)
    assert np.all(result.contact.sum(axis=1) == 2)
    for k in range(len(result.t)):
        legs = np.flatnonzero(result.contact[k])
        a_map = contact_map(result.foot_positions[k, legs], result.q[k, :3])
        scale = np.linalg.norm(a_map) * robot.total_mass_kg * 9.81
        assert np.linalg.norm(a_map.T @ error[k]) < 1e-5 * scale


@pytest.mark.parametrize(("key", "gait"), CASES)
def test_rnea_equals_the_sum_of_the_terms(robots, results, key, gait):
    robot, result = robots(key), results(key, gait)
    total = sum(result.tau_terms[k] for k in ("M", "H", "G", "F"))
    np.testing.assert_allclose(total, result.tau, atol=1e-12)
    assert np.all(np.isfinite(result.tau))
    model, data = robot.model, robot.model.createData()
    joints = robot.idx_v_joints
    for k in range(0, len(result.t), 9):
        q, v, a = result.q[k], result.v[k], result.a[k]
        mass_matrix = pin.crba(model, data, q)
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, q)
        nle = pin.nonLinearEffects(model, data, q, v)
        np.testing.assert_allclose(result.tau_terms["M"][k], (mass_matrix @ a)[joints], atol=1e-9)
        np.testing.assert_allclose(result.tau_terms["G"][k], gravity[joints], atol=1e-9)
        np.testing.assert_allclose(result.tau_terms["H"][k], (nle - gravity)[joints], atol=1e-9)
        jac_t_f = sum(
            pin.computeFrameJacobian(model, data, q, leg.foot_frame_id, pin.LOCAL_WORLD_ALIGNED)[
                :3
            ].T
            @ result.foot_forces[k, i]
            for i, leg in enumerate(robot.legs)
        )
        rnea = pin.rnea(model, data, q, v, a)
        np.testing.assert_allclose(result.tau[k], (rnea - jac_t_f)[joints], atol=1e-9)


@pytest.mark.parametrize("force_model", ["paper", "qp", "whole-body"])
@pytest.mark.parametrize("gait", ["tripod", "tetrapod", "ripple", "wave"])
def test_sagittal_hexapod_walks_every_gait(robots, gait, force_model):
    robot = robots("hexapod_sagittal")
    result = analyze(robot, gait, force_model=force_model, plan=default_plan(robot))
    assert np.all(result.force_status == "optimal")
    assert np.all(np.isfinite(result.tau)) and result.stability_margin.min() > 0.0


# ------------------------------------------------------------------ bad URDFs
def test_urdf_without_legs_lists_the_chains_found(tmp_path):
    text = (
        '<robot name="box"><link name="base">' + inertial(1.0, 0.01) + "</link>"
        '<joint name="imu_joint" type="fixed"><parent link="base"/><child link="imu"/></joint>'
        '<link name="imu"/><joint name="cam_joint" type="fixed"><parent link="base"/>'
        '<child link="camera"/></joint><link name="camera"/></robot>'
    )
    with pytest.raises(
        ModelError,
        match=r"(?s)no legs found.*imu: rigidly attached to the trunk.*camera: rigidly attached",
    ):
        hexdyn.load_robot(write(tmp_path, text))


def test_closed_chain_names_the_link_and_its_parents(tmp_path):
    loop = (
        '<joint name="FL_loop" type="revolute"><parent link="FR_link1"/>'
        '<child link="FL_link2"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    )
    with pytest.raises(
        ModelError,
        match=r"link 'FL_link2' has 2 parent joints, 'FL_j2' \(from link 'FL_link1'\), "
        r"'FL_loop' \(from link 'FR_link1'\): a closed kinematic chain",
    ):
        hexdyn.load_robot(write(tmp_path, quadruped(extra=loop)))


@pytest.mark.parametrize(
    ("replacement", "match"),
    [
        ("", r"link 'HL_link1', moved by joint 'HL_j1', has no <inertial>: every moving link "
             r"needs a mass > 0 kg"),
        (inertial(0.0), r"link 'HL_link1', moved by joint 'HL_j1', has mass 0 kg"),
        (inertial(-1.0), r"link 'HL_link1', moved by joint 'HL_j1', has mass -1 kg"),
        ('<inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-3" ixy="0" '
         'ixz="0" iyz="0"/></inertial>', r"link 'HL_link1', moved by joint 'HL_j1', has "
                                         r"principal moments .* break the triangle inequality"),
        ('<inertial><mass value="0.2"/><inertia ixx="-1e-4" iyy="1e-4" izz="1e-4" ixy="0" '
         'ixz="0" iyz="0"/></inertial>', r"link 'HL_link1', moved by joint 'HL_j1', has an "
                                         r"inertia tensor that is not positive semi-definite"),
    ],
    ids=["missing", "zero", "negative", "triangle", "indefinite"],
)
def test_bad_inertia_of_a_moving_link_names_it(tmp_path, replacement, match):
    urdf = write(tmp_path, quadruped(link_inertial={"HL_link1": replacement}))
    with pytest.raises(ModelError, match=match):
        hexdyn.load_robot(urdf)


def test_a_massless_link_carried_by_a_fixed_child_is_fine(tmp_path):
    # the moving body is the link and everything fixed to it: a rotor with the mass will do
    rotor = (
        '<joint name="HL_rotor_fixed" type="fixed"><parent link="HL_link1"/>'
        '<child link="HL_rotor"/></joint><link name="HL_rotor">' + inertial() + "</link>"
    )
    urdf = write(tmp_path, quadruped(link_inertial={"HL_link1": ""}, extra=rotor))
    robot = hexdyn.load_robot(urdf)
    assert robot.n_legs == 4
    assert "HL_rotor: not a foot, it hangs from the leg to 'HL_foot'" in robot.discovery_notes[0]


def test_leg_map_naming_a_missing_frame(tmp_path):
    urdf = write(tmp_path, quadruped(SAGITTAL))
    legs = write(tmp_path, "[[legs]]\nfoot = 'FL_toe'\n", "legs.toml")
    with pytest.raises(ModelError, match=r"names foot 'FL_toe', which is not a link or frame"):
        hexdyn.load_robot(urdf, legs=legs)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<robot name='x'><link name='a'>", r"is not well-formed XML"),
        ("<sdf version='1.6'/>", r"is not a URDF: its root element is <sdf>"),
        ("<robot name='x'></robot>", r"the URDF defines no links"),
        ("<robot name='x'><link name='a'/><link name='a'/></robot>", r"link 'a' is defined twice"),
        ("<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>"
         "<child link='b'/></joint></robot>", r"joint 'j' names child link 'b', which the URDF "
                                              r"does not define"),
        ("<robot name='x'><link name='a'/><link name='b'/></robot>",
         r"expected one root link, found 2: a, b"),
        ("<robot name='x'><link name='a'/><joint name='j' type='ball'><parent link='a'/>"
         "<child link='a'/></joint></robot>", r"joint 'j' has type 'ball'"),
    ],
)
def test_malformed_urdfs(tmp_path, text, match):
    with pytest.raises(ModelError, match=match):
        hexdyn.load_robot(write(tmp_path, text))


def test_two_dof_synthetic_legs_are_discovered(tmp_path):
    robot = hexdyn.load_robot(write(tmp_path, quadruped(TWO_DOF)))
    assert robot.legs[0].joint_names == ("FL_j0", "FL_j1")


def test_the_robots_doc_example_runs():
    text = (DOCS / "robots.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    assert blocks
    for block in blocks:
        exec(compile(block, "docs/robots.md", "exec"), {})
