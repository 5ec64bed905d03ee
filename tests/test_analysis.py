"""The analysis pipeline against independent checks: balances, cones, RNEA, mirror, the paper."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import hexdyn
from hexdyn import ForceOptions, InputError, ParameterError, SolverError, analyze, joint_torques

G = 9.81
MASS = 4.016


@pytest.fixture(scope="module")
def paper(robot):
    return analyze(robot, force_model="paper", rate_hz=100.0)


@pytest.fixture(scope="module")
def qp(robot):
    return analyze(robot, force_model="qp", mu=0.5, rate_hz=100.0)


@pytest.fixture(scope="module")
def whole_body(robot):
    return analyze(robot, force_model="whole-body", mu=0.5, rate_hz=100.0)


def test_shapes_and_names(robot, qp):
    n = 600
    assert qp.t.shape == (n,)
    assert qp.q.shape == (n, robot.model.nq) and qp.v.shape == (n, robot.model.nv)
    assert qp.foot_forces.shape == (n, 6, 3) and qp.contact.shape == (n, 6)
    assert qp.tau.shape == (n, 18) and set(qp.tau_terms) == {"M", "H", "G", "F"}
    assert qp.joint_names == robot.joint_names
    total = sum(qp.tau_terms[k] for k in ("M", "H", "G", "F"))
    np.testing.assert_allclose(total, qp.tau, atol=1e-12)
    assert np.all(np.isfinite(qp.tau))


def test_paper_model_reproduces_the_papers_peak_forces(paper):
    fz = paper.foot_forces[..., 2]
    middle = fz[:, [2, 3]].max()
    corner = fz[:, [0, 1, 4, 5]].max()
    assert middle == pytest.approx(19.7, rel=0.01)
    assert corner == pytest.approx(15.9, rel=0.01)
    # the vertical forces of the support legs add up to the weight (the paper's remark)
    np.testing.assert_allclose(fz.sum(axis=1), MASS * G, rtol=1e-9)


def test_swing_feet_carry_nothing(qp, whole_body, paper):
    for result in (qp, whole_body, paper):
        assert np.all(result.foot_forces[~result.contact] == 0.0)


def test_paper_forces_balance_the_body_wrench(paper):
    body = paper.q[:, :3]
    acc = paper.a[:, :3]
    required = MASS * (acc - np.array([0.0, 0.0, -G]))
    np.testing.assert_allclose(paper.foot_forces.sum(axis=1), required, atol=1e-9)
    moments = np.cross(paper.foot_positions - body[:, None, :], paper.foot_forces).sum(axis=1)
    np.testing.assert_allclose(moments, 0.0, atol=1e-9)


def test_whole_body_forces_balance_newtons_law_of_the_whole_robot(whole_body):
    # the base rows of RNEA are zeroed by the forces ...
    assert np.abs(whole_body.base_residual).max() < 1e-3
    # ... and independently: sum f = m_total (c'' - g), c'' from finite differences of the CoM
    dt = whole_body.t[1] - whole_body.t[0]
    com = whole_body.com
    acc = (com[2:] - 2 * com[1:-1] + com[:-2]) / dt**2
    required = MASS * (acc - np.array([0.0, 0.0, -G]))
    total = whole_body.foot_forces.sum(axis=1)[1:-1]
    # skip samples next to the body's acceleration corners and the phase switches
    jumps = np.flatnonzero(np.abs(np.diff(whole_body.a[:, 0])) > 1e-9)
    ok = np.ones(len(total), dtype=bool)
    for j in jumps:
        ok[max(j - 2, 0) : j + 2] = False
    np.testing.assert_allclose(total[ok], required[ok], atol=5e-3)


def test_qp_forces_lie_in_their_cones(qp):
    f = qp.foot_forces[qp.contact]
    assert np.all(f[:, 2] >= -1e-9)
    tangential = np.linalg.norm(f[:, :2], axis=1)
    assert np.all(tangential <= 0.5 * f[:, 2] + 1e-9)


def test_qp_forces_respect_binding_cones_and_bounds(robot):
    # mu = 0.03 is below the 0.034 the body's ramps need, and 6 N <= f_z <= 17 N squeezes the
    # corner legs (3.8 N at the least) and the middle leg (19.7 N): constraints must bind
    mu, f_min, f_max = 0.03, 6.0, 17.0
    options = ForceOptions(model="qp", mu=mu, f_min_N=f_min, f_max_N=f_max)
    result = analyze(robot, forces=options)
    f = result.foot_forces[result.contact]
    tangential = np.linalg.norm(f[:, :2], axis=1)
    # the inner 4-facet pyramid lies inside the circular cone of the same mu
    assert np.all(tangential <= mu * f[:, 2] + 1e-7)
    assert np.all(f[:, 2] >= f_min - 1e-7) and np.all(f[:, 2] <= f_max + 1e-7)
    assert np.isclose(f[:, 2], f_max, atol=1e-6).any()
    assert np.isclose(f[:, 2], f_min, atol=1e-6).any()
    assert (result.force_status == "unbalanced").any()
    assert np.all(np.isfinite(result.foot_forces))


def test_rnea_equals_m_qdd_plus_h_plus_g_at_every_sample(robot, qp):
    model, data = robot.model, robot.model.createData()
    joints = robot.idx_v_joints
    for k in range(0, len(qp.t), 7):
        q, v, a = qp.q[k], qp.v[k], qp.a[k]
        mass_matrix = pin.crba(model, data, q)
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        nle = pin.nonLinearEffects(model, data, q, v)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(qp.tau_terms["M"][k], (mass_matrix @ a)[joints], atol=1e-9)
        np.testing.assert_allclose(qp.tau_terms["G"][k], gravity[joints], atol=1e-9)
        np.testing.assert_allclose(qp.tau_terms["H"][k], (nle - gravity)[joints], atol=1e-9)
        rnea = pin.rnea(model, data, q, v, a)
        jac_t_f = sum(
            pin.computeFrameJacobian(model, data, q, leg.foot_frame_id, pin.LOCAL_WORLD_ALIGNED)[
                :3
            ].T
            @ qp.foot_forces[k, i]
            for i, leg in enumerate(robot.legs)
        )
        np.testing.assert_allclose(qp.tau[k], (rnea - jac_t_f)[joints], atol=1e-9)


def test_swing_torques_are_the_free_legs_dynamics(robot, qp):
    """A swinging leg on a translating trunk is a fixed-base leg under gravity g - a_body."""
    fixed = hexdyn.load_robot(floating_base=False)
    model, data = fixed.model, fixed.model.createData()
    for k in range(0, len(qp.t), 11):
        model.gravity = pin.Motion(np.array([0.0, 0.0, -G]) - qp.a[k, :3], np.zeros(3))
        tau_fixed = pin.rnea(model, data, qp.q[k, 7:], qp.v[k, 6:], qp.a[k, 6:])
        for i in range(robot.n_legs):
            if qp.contact[k, i]:
                continue
            cols = [3 * i, 3 * i + 1, 3 * i + 2]
            np.testing.assert_allclose(qp.tau[k, cols], tau_fixed[cols], atol=1e-10)


def test_torque_query_api_equals_the_pipeline(robot, qp):
    tau, terms = joint_torques(robot, qp.q, qp.v, qp.a, qp.foot_forces)
    np.testing.assert_allclose(tau, qp.tau, atol=1e-9)
    for key in ("M", "H", "G", "F"):
        np.testing.assert_allclose(terms[key], qp.tau_terms[key], atol=1e-9)
    one, _ = joint_torques(robot, qp.q[123], qp.v[123], qp.a[123], qp.foot_forces[123])
    np.testing.assert_allclose(one, qp.tau[123], atol=1e-9)


def test_left_and_right_legs_mirror(qp):
    # tripod B = mirror of tripod A half a cycle later: leg 2 at t + 3 s mirrors leg 1 at t
    half = 300
    for left, right in ((0, 1), (2, 3), (4, 5)):
        tau_l = qp.tau[:half, 3 * left : 3 * left + 3]
        tau_r = qp.tau[half:, 3 * right : 3 * right + 3]
        np.testing.assert_allclose(tau_r, -tau_l, atol=1e-6)
        f_l = qp.foot_forces[:half, left]
        f_r = qp.foot_forces[half:, right]
        np.testing.assert_allclose(f_r, f_l * [1, -1, 1], atol=1e-6)


def test_large_friction_qp_equals_least_squares(robot, paper):
    loose = analyze(robot, force_model="qp", mu=100.0)
    np.testing.assert_allclose(loose.foot_forces, paper.foot_forces, atol=1e-4)
    assert np.all(loose.force_status == "optimal")


def test_tiny_friction_is_reported_not_hidden(robot):
    # the body's 0.45 N inertial force during the ramps needs mu >= 0.45 / 39.4 = 0.0114
    messages = []
    result = analyze(robot, force_model="qp", mu=1e-3, progress=messages.append)
    unbalanced = result.force_status == "unbalanced"
    ramps = np.abs(result.a[:, 0]) > 1e-9
    np.testing.assert_array_equal(unbalanced, ramps)
    assert np.all(result.wrench_residual[unbalanced] > 0.1)
    assert np.all(np.isfinite(result.foot_forces))
    assert any("could not be balanced" in m for m in messages)
    assert result.summary()["force_status_counts"]["unbalanced"] == int(ramps.sum())


def test_force_status_is_as_wide_as_its_longest_name(robot, qp):
    # as NumPy makes an array of the names: the width of the longest name present
    assert qp.force_status.dtype == np.dtype("<U7")  # every sample optimal
    result = hexdyn.analyze(robot, "tripod", mu=0.01, rate_hz=20)
    names = [str(name) for name in result.force_status]
    assert len(set(names)) > 1  # some samples are not optimal at this friction
    assert result.force_status.dtype == np.array(names).dtype


def test_stability_margin_is_positive_for_the_papers_tripod(robot, qp):
    from hexdyn.stability import stability_margin

    assert qp.stability_margin.min() > 0.03
    # against Pinocchio's centre of mass and foot placements and one hull per sample
    model, data = robot.model, robot.model.createData()
    for k in range(0, len(qp.t), 13):
        com = pin.centerOfMass(model, data, qp.q[k])
        pin.updateFramePlacements(model, data)
        feet = np.array([data.oMf[leg.foot_frame_id].translation for leg in robot.legs])
        expected = stability_margin(com[:2], feet[qp.contact[k], :2])
        assert qp.stability_margin[k] == pytest.approx(expected, abs=1e-9)


def test_summary_and_exports(tmp_path, qp):
    from hexdyn.report import write_csv, write_json, write_npz

    summary = qp.summary()
    assert len(summary["joints"]) == 18 and len(summary["legs"]) == 6
    write_csv(qp, tmp_path / "a.csv")
    write_json(qp, tmp_path / "a.json")
    write_npz(qp, tmp_path / "a.npz")
    table = np.genfromtxt(tmp_path / "a.csv", delimiter=",", names=True, dtype=None, encoding=None)
    np.testing.assert_allclose(table["front_left_femur_joint_tau_Nm"], qp.tau[:, 1], rtol=1e-9)
    loaded = np.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(loaded["tau"], qp.tau)


def test_bad_options_fail_before_any_work(robot):
    with pytest.raises(InputError, match=r"unknown force model 'magic'; valid: paper, qp"):
        analyze(robot, force_model="magic")
    with pytest.raises(ParameterError, match=r"mu must be finite and > 0"):
        analyze(robot, force_model="qp", mu=0.0)
    with pytest.raises(SolverError, match=r"unknown QP solver 'nosuch'"):
        ForceOptions(solver="nosuch")
    with pytest.raises(SolverError, match=r"not installed: pip install"):
        ForceOptions(solver="gurobi")
    with pytest.raises(hexdyn.GaitError, match=r"valid"):
        analyze(robot, gait="gallop")


def test_an_unstable_motion_is_reported_with_its_times(robot):
    # a 0.25 m stroke: at touchdown tripod A's feet are 0.125 m ahead of their hips and the
    # body centre lies behind the edge from the middle-right to the rear-left foot
    messages = []
    plan = hexdyn.GaitPlan(stroke_m=0.25, peak_speed_mps=None)
    result = analyze(robot, force_model="paper", plan=plan, progress=messages.append)
    half = 0.125
    middle_right = np.array([0.0 + half, -0.06 - 0.193])
    rear_left = np.array([-0.2328 + half, 0.06 + 0.193])
    edge = rear_left - middle_right
    # distance of the body centre (origin) from that edge's line
    distance = abs(edge[0] * (0 - middle_right[1]) - edge[1] * (0 - middle_right[0]))
    distance /= np.linalg.norm(edge)
    # the legs' masses move the CoM off the body centre by about a millimetre
    assert result.stability_margin[0] == pytest.approx(-distance, abs=1.5e-3)
    summary = result.summary()
    assert summary["min_stability_margin_m"] < 0.0
    assert summary["unstable_times_s"][0] == 0.0
    assert any("statically unstable" in m and "t = 0.000" in m for m in messages)


def test_sizing_numbers_per_joint(qp):
    from hexdyn.model import default_parameters

    effort = default_parameters()["femur_effort"]  # the xacro's actuator limit, N m
    stats = {row["joint"]: row for row in qp.torque_stats()}
    femur = stats["middle_left_femur_joint"]
    column = qp.joint_names.index("middle_left_femur_joint")
    assert femur["effort_limit"] == effort
    assert femur["peak_over_effort_limit"] == pytest.approx(femur["peak_abs"] / effort)
    v_index = qp.robot.leg(3).idx_v[1]
    power = qp.tau[:, column] * qp.v[:, v_index]
    assert femur["peak_power"] == pytest.approx(np.abs(power).max())
    assert femur["peak_speed"] == pytest.approx(np.abs(qp.v[:, v_index]).max())


def test_json_writes_non_finite_numbers_as_null(tmp_path, qp):
    import dataclasses
    import json

    from hexdyn.report import write_json

    flight = dataclasses.replace(qp, stability_margin=np.full(len(qp.t), -np.inf))
    path = write_json(flight, tmp_path / "s.json")
    assert json.loads(path.read_text())["min_stability_margin_m"] is None


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"n_facets": 2}, r"n_facets must be an integer >= 3"),
        ({"pyramid": "round"}, r"pyramid.*inner.*outer"),
        ({"f_min_N": -1.0}, r"f_min_N must be finite and >= 0"),
        ({"f_min_N": 5.0, "f_max_N": 1.0}, r"f_max_N must be >= f_min_N"),
        ({"regularization": 0.0}, r"regularization must be finite and > 0"),
        ({"mu": None}, r"needs a friction coefficient mu > 0"),
    ],
)
def test_force_options_are_checked_before_any_work(options, match):
    with pytest.raises(hexdyn.HexdynError, match=match):
        ForceOptions(model="qp", **options)


def _motion_and_terms(robot):
    motion = hexdyn.motion.plan_motion(robot, "tripod", rate_hz=50.0)
    terms = hexdyn.dynamics.compute_dynamics_terms(robot, motion.q, motion.v, motion.a)
    return motion, terms


def _public_solves_per_sample(robot, motion, terms, options, step=7):
    """distribute_over_motion against one public distribute_forces per sample (every step-th).

    Returns:
        The forces of distribute_over_motion, (N, n_legs, 3) N.
    """
    from hexdyn.analysis import distribute_over_motion

    n = len(motion.t)
    forces, status, residual = distribute_over_motion(robot, motion, terms, slice(0, n), options)
    mass = sum(inertia.mass for inertia in robot.model.inertias)
    jac = terms.foot_jacobians
    for i in range(0, n, step):
        legs = np.flatnonzero(motion.contact[i])
        body = motion.body.position_world[i]
        if options.model == "whole-body":
            A = np.concatenate([jac[i, leg, :, :6].T for leg in legs], axis=1)
            w = terms.rnea[i, :6]
        else:
            A = hexdyn.contact.contact_map(terms.foot_positions_world[i, legs], body)
            w = hexdyn.contact.paper_body_wrench(
                mass, body, motion.body.acceleration_world[i], body
            )
        one = hexdyn.contact.distribute_forces(A, w, options)
        np.testing.assert_allclose(forces[i, legs], one.forces_world[0], rtol=0, atol=1e-8)
        swing = np.setdiff1d(np.arange(robot.n_legs), legs)
        assert np.all(forces[i, swing] == 0.0)
        assert status[i] == one.status[0]
        np.testing.assert_allclose(residual[i], one.residual_norm[0], rtol=0, atol=1e-9)
    return forces


@pytest.mark.parametrize(
    "model, mu", [("paper", 0.5), ("qp", 0.5), ("qp", 0.02), ("whole-body", 0.5)]
)
def test_forces_over_a_motion_equal_one_public_solve_per_sample(robot, model, mu):
    motion, terms = _motion_and_terms(robot)
    forces = _public_solves_per_sample(robot, motion, terms, ForceOptions(model=model, mu=mu))
    if mu == 0.02:  # the cones bind somewhere: a facet of the 4-sided pyramid is reached
        mu_eff = mu * np.cos(np.pi / 4)
        slack = mu_eff * forces[..., 2] - np.max(np.abs(forces[..., :2]), axis=-1)
        support = motion.contact
        assert np.all(slack[support] >= -1e-9)
        assert np.min(slack[support]) < 1e-9


@pytest.mark.parametrize("pyramid", ["inner", "outer"])
@pytest.mark.parametrize("n_facets", [3, 4, 8])
@pytest.mark.parametrize(("f_min_N", "f_max_N"), [(0.0, np.inf), (9.0, 16.0)])
def test_cone_options_over_a_motion_equal_the_public_solves(
    robot, pyramid, n_facets, f_min_N, f_max_N
):
    """Every cone option reaches the solves of a motion as it reaches distribute_forces."""
    motion, terms = _motion_and_terms(robot)
    mu = 0.015
    options = ForceOptions(
        model="qp", mu=mu, n_facets=n_facets, pyramid=pyramid, f_min_N=f_min_N, f_max_N=f_max_N
    )
    forces = _public_solves_per_sample(robot, motion, terms, options, step=5)
    support = motion.contact
    normal = forces[..., 2][support]
    mu_eff = mu * (np.cos(np.pi / n_facets) if pyramid == "inner" else 1.0)
    angles = 2.0 * np.pi * np.arange(n_facets) / n_facets
    facets = forces[..., 0, None] * np.cos(angles) + forces[..., 1, None] * np.sin(angles)
    slack = (mu_eff * forces[..., 2] - facets.max(axis=-1))[support]
    assert np.all(slack >= -1e-7)
    if np.isfinite(f_max_N):  # both bounds bind somewhere
        assert normal.min() == pytest.approx(f_min_N, abs=1e-6)
        assert normal.max() == pytest.approx(f_max_N, abs=1e-6)
    else:  # a facet of this pyramid binds somewhere
        assert np.min(slack) < 1e-7


def test_forces_over_a_motion_name_a_non_finite_body_acceleration(robot):
    from dataclasses import replace

    from hexdyn.analysis import distribute_over_motion

    motion, terms = _motion_and_terms(robot)
    acceleration = motion.body.acceleration_world.copy()
    acceleration[4, 2] = np.nan
    bad = replace(motion, body=motion.body._replace(acceleration_world=acceleration))
    for model in ("paper", "qp"):
        with pytest.raises(
            InputError, match=r"motion.body.acceleration_world contains NaN or inf \(sample 4"
        ):
            distribute_over_motion(
                robot, bad, terms, slice(0, len(motion.t)), ForceOptions(model=model)
            )


def test_forces_over_a_motion_reject_non_finite_kinematics(robot):
    from dataclasses import replace

    from hexdyn.analysis import distribute_over_motion

    motion, terms = _motion_and_terms(robot)
    feet = terms.foot_positions_world.copy()
    sample = 3
    feet[sample, np.flatnonzero(motion.contact[sample])[0], 0] = np.nan
    bad = replace(terms, foot_positions_world=feet)
    with pytest.raises(InputError, match="NaN or inf"):
        distribute_over_motion(robot, motion, bad, slice(0, len(motion.t)), ForceOptions())


def test_the_first_analysis_of_a_process_has_nothing_to_compile():
    import subprocess
    import sys

    script = (
        "import hexdyn\n"
        "first = []\n"
        "hexdyn.analyze(rate_hz=20.0, progress=first.append)\n"
        "print(first[0]); print(any('kernel' in m or 'compil' in m for m in first))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=300
    ).stdout.splitlines()
    assert out[0].startswith("planned ")  # the first thing said: no kernels to load
    assert out[1] == "False"
