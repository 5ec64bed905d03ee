"""The planned torques driving the paper's hexapod in MuJoCo: does the plan walk?

Acceptance: tripod, 3 cycles, feed-forward on: no fall, body tracking RMS < 2.5 mm and max
< 5 mm, support slip < 1.5 mm. Feed-forward off with the same gains: at least 3x the error
(or a fall). A feed-forward 20 % short must already miss 2.5 mm, so the check discriminates.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("mujoco")

import hexdyn
from hexdyn.errors import ParameterError
from test_mujoco_engine import camera_urdf

RMS_MAX_M = 2.5e-3
PEAK_MAX_M = 5e-3
SLIP_MAX_M = 1.5e-3


@pytest.fixture(scope="module")
def tripod():
    return hexdyn.analyze(None, "tripod", force_model="qp", cycles=3)


@pytest.fixture(scope="module")
def with_feedforward(tripod):
    return hexdyn.simulate(tripod)


def test_feedforward_tracks_the_plan(with_feedforward):
    summary = with_feedforward.summary()
    assert not summary["fell"]
    assert summary["duration_s"] == pytest.approx(18.0, abs=0.02)  # 3 cycles of 6 s
    assert summary["body_error_rms_m"] < RMS_MAX_M
    assert summary["body_error_max_m"] < PEAK_MAX_M
    assert summary["support_slip_max_m"] < SLIP_MAX_M


def test_without_feedforward_the_error_is_three_times_larger(tripod, with_feedforward):
    without = hexdyn.simulate(tripod, feedforward=False)
    np.testing.assert_array_equal(without.kp, with_feedforward.kp)  # the same gains
    np.testing.assert_array_equal(without.kd, with_feedforward.kd)
    on, off = with_feedforward.summary(), without.summary()
    assert off["fell"] or off["body_error_rms_m"] >= 3.0 * on["body_error_rms_m"]


def test_a_feedforward_twenty_percent_short_misses_the_target(tripod):
    short = hexdyn.simulate(tripod, feedforward=0.8, cycles=1).summary()
    assert short["fell"] or short["body_error_rms_m"] >= RMS_MAX_M


def test_configuration_layout_recomputes_the_feet_with_pinocchio(with_feedforward, tripod):
    sim = with_feedforward
    np.testing.assert_array_equal(sim.q[:, :3], sim.base_position)
    np.testing.assert_array_equal(sim.q[:, 3:7], sim.base_orientation)
    np.testing.assert_allclose(np.linalg.norm(sim.base_orientation, axis=1), 1.0, atol=1e-9)
    robot = tripod.robot
    data = robot.model.createData()
    for k in (0, len(sim.t) // 3, len(sim.t) - 1):
        pin.framesForwardKinematics(robot.model, data, sim.q[k])
        for i, leg in enumerate(robot.legs):
            np.testing.assert_allclose(
                data.oMf[leg.foot_frame_id].translation, sim.foot_positions[k, i], atol=1e-9
            )
    # the start is the plan's first state
    np.testing.assert_allclose(sim.q[0], tripod.q[0], atol=1e-12)


def test_contact_forces_carry_the_robot(with_feedforward, tripod):
    """Over the walk the floor carries the weight: mean total normal force = m g, feet push
    up, and only supporting feet (planned or within a sample of it) carry load."""
    sim = with_feedforward
    weight_N = tripod.robot.total_mass_kg * 9.81
    total = sim.contact_forces[..., 2].sum(axis=1)
    assert total.mean() == pytest.approx(weight_N, rel=0.02)
    assert (sim.contact_forces[..., 2] >= -1e-9).all()
    near_support = sim.planned_contact | np.roll(sim.planned_contact, 1, axis=0)
    near_support |= np.roll(sim.planned_contact, -1, axis=0)
    loaded = sim.contact_forces[..., 2] > 0.05 * weight_N
    assert not (loaded & ~near_support).any()


def test_normal_forces_follow_the_plan_in_mid_support(with_feedforward):
    _, relative = with_feedforward.normal_force_error()
    assert np.nanmax(relative) < 0.10


def test_without_gains_or_torques_the_robot_falls(tripod):
    sim = hexdyn.simulate(tripod, feedforward=False, kp=0.0, kd=0.0, cycles=1)
    assert sim.fell.any()
    assert sim.summary()["first_fall_s"] is not None


@pytest.mark.parametrize(
    ("option", "value"),
    [("timestep", 0.0), ("timestep", 0.02), ("mu", -1.0), ("cycles", 4), ("kp", -1.0)],
)
def test_bad_options_are_named(tripod, option, value):
    with pytest.raises(ParameterError, match=option):
        hexdyn.simulate(tripod, **{option: value})


@pytest.mark.parametrize(
    ("option", "value", "valid"),
    [
        ("kp", [1.0, 2.0], "one number or 18 numbers (one per joint"),
        ("kd", np.ones(17), "one number or 18 numbers (one per joint"),
        ("kp", "stiff", "one number or 18 numbers"),
        ("feedforward", "yes", "True, False or a finite number"),
        ("feedforward", None, "True, False or a finite number"),
    ],
)
def test_bad_gains_and_feedforward_name_the_option_and_what_is_valid(
    tripod, option, value, valid
):
    assert len(tripod.robot.joint_names) == 18
    with pytest.raises(ParameterError, match=option) as caught:
        hexdyn.simulate(tripod, cycles=1, **{option: value})
    assert caught.value.name == option and valid in str(caught.value)


@pytest.mark.parametrize("timestep", [3e-3, 7e-4, 1.5e-3])
def test_a_timestep_that_does_not_divide_the_plan_period_is_refused(tripod, timestep):
    # 100 Hz: 0.01 s per sample is 3.33, 14.29 or 6.67 steps; MuJoCo would hold each sample
    # for 3, 14 or 7 steps and run the plan 10 %, 2 % or 5 % off in time
    assert tripod.rate_hz == 100.0
    with pytest.raises(ParameterError, match=r"timestep .*100 Hz") as caught:
        hexdyn.simulate(tripod, timestep=timestep, cycles=1)
    assert caught.value.name == "timestep"


def test_a_timestep_that_divides_the_plan_period_is_a_whole_number_of_steps():
    from hexdyn.simulation import steps_per_sample

    assert steps_per_sample(2.5e-3, 100.0) == 4 and steps_per_sample(0.01, 100.0) == 1
    assert steps_per_sample(1 / 30 / 40, 30.0) == 40  # rounding of 1/1200 is no refusal
    with pytest.raises(ParameterError, match="30 Hz"):
        steps_per_sample(1e-3, 30.0)  # 33.3 steps


def test_cli_prints_both_runs_and_writes_only_into_out(tmp_path, monkeypatch, capsys):
    from hexdyn.cli import main

    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    out = tmp_path / "out"
    assert main(["simulate", "--cycles", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "feed-forward: no fall" in printed and "no feed-forward:" in printed
    names = ["manifest.json", "simulation.json", "simulation_tracking.png"]
    assert sorted(p.name for p in out.iterdir()) == names
    assert list(work.iterdir()) == []
    import json

    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["command"] == "simulate" and sorted(manifest["files"]) == names[1:]

    runs = json.loads((out / "simulation.json").read_text(encoding="utf-8"))
    assert set(runs) == {"feed-forward", "no feed-forward"}
    assert runs["feed-forward"]["body_error_rms_m"] < runs["no feed-forward"]["body_error_rms_m"]
    assert (out / "simulation_tracking.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_balance_runs_are_printed_beside_the_plain_ones(tmp_path, capsys):
    import json

    from hexdyn.cli import main

    out = tmp_path / "out"
    argv = ["simulate", "--cycles", "1", "--no-feedforward", "--balance-hz", "2", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "no feed-forward:" in printed and "no feed-forward + balance:" in printed
    runs = json.loads((out / "simulation.json").read_text(encoding="utf-8"))
    assert runs["no feed-forward + balance"]["balance_hz"] == 2.0
    assert runs["no feed-forward"]["balance_hz"] is None


def test_cli_floor_friction_is_the_mu_given(tmp_path):
    # the paper's force model has no friction coefficient of its own: only --mu can set the
    # floor's, which would otherwise be the 0.5 default
    import json

    from hexdyn.cli import main

    out = tmp_path / "out"
    argv = ["simulate", "--force-model", "paper", "--mu", "0.9", "--cycles", "1"]
    assert main([*argv, "--no-feedforward", "--out", str(out)]) == 0
    runs = json.loads((out / "simulation.json").read_text(encoding="utf-8"))
    assert runs["no feed-forward"]["mu"] == 0.9


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--cycles", "0"], "--cycles"),
        (["--gait", "gallop"], "gallop"),
        (["--timestep", "0.5"], "timestep"),
        (["--balance-hz", "0"], "balance_hz"),
    ],
)
def test_cli_bad_input_is_one_line(tmp_path, capsys, argv, named):
    from hexdyn.cli import main

    assert main(["simulate", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) <= 2 and named in err[-1] and "Traceback" not in err[-1]


def test_cli_refuses_an_analysis_folder_and_fails_without_half_output(
    tmp_path, monkeypatch, capsys
):
    import hexdyn.simulation_output as output
    from hexdyn.cli import main

    shared = tmp_path / "shared"
    assert main(["analyze", "--rate", "20", "--no-figures", "--out", str(shared)]) == 0
    before = sorted(p.name for p in shared.iterdir())
    argv = ["simulate", "--cycles", "1", "--no-feedforward"]
    assert main([*argv, "--out", str(shared)]) == 2
    assert "holds the output of `hexdyn analyze`" in capsys.readouterr().err
    assert sorted(p.name for p in shared.iterdir()) == before

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(output, "write_tracking_figure", broken)
    assert main([*argv, "--out", str(tmp_path / "sim")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shared"]


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--timestep", "0.003"], "timestep"),  # does not divide 1/100 s
        (["--timestep", "0.002", "--rate", "30"], "timestep"),
        (["--balance-hz", "-1"], "balance_hz"),
        (["--balance-hz", "nan"], "balance_hz"),
    ],
)
def test_cli_checks_the_step_and_the_balance_before_any_analysis(
    tmp_path, capsys, monkeypatch, argv, named
):
    import hexdyn.analysis
    from hexdyn.cli import main

    def no_analysis(*args, **kwargs):
        raise AssertionError("analysed before checking the options")

    monkeypatch.setattr(hexdyn.analysis, "analyze", no_analysis)
    assert main(["simulate", "--out", str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert named in err and "\n" not in err
    assert list(tmp_path.iterdir()) == []


def test_cli_names_a_link_mujoco_refuses(tmp_path, capsys):
    from hexdyn.cli import main

    urdf = camera_urdf(tmp_path)
    argv = ["simulate", "--urdf", str(urdf), "--cycles", "1", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "link 'camera'" in capsys.readouterr().err


# ------------------------------------------------------------------ fall, errors, metrics
def _quat_about_x(angle_rad):
    return np.array([np.sin(angle_rad / 2), 0.0, 0.0, np.cos(angle_rad / 2)])


def test_fell_is_half_the_planned_height_or_a_thirty_degree_tilt():
    from hexdyn.simulation import fall_mask

    planned = np.zeros((4, 7))
    planned[:, 2] = 0.2
    planned[:, 6] = 1.0
    q = planned.copy()
    q[1, 2] = 0.099  # just below half the planned height
    q[2, 3:7] = _quat_about_x(np.radians(31.0))
    q[3, 2] = 0.101
    q[3, 3:7] = _quat_about_x(np.radians(29.0))
    np.testing.assert_array_equal(fall_mask(q, planned), [False, True, True, False])
    # a root 0.3 m below the hips, planned 0.05 m below the ground: the hips' 0.25 m count
    planned[:, 2] = -0.05
    q = planned.copy()
    q[1, 2] = -0.05 - 0.126  # the hips at 0.124 m, just below half of 0.25 m
    q[2, 2] = -0.05 - 0.124  # at 0.126 m
    q[3, 2] = -0.02  # higher than planned: a root below the ground is no fall
    np.testing.assert_array_equal(fall_mask(q, planned, 0.3), [False, True, False, False])


def test_orientation_error_is_pinocchios_log_of_the_relative_rotation():
    rng = np.random.default_rng(3)
    planned = rng.normal(size=(20, 4))
    planned /= np.linalg.norm(planned, axis=1, keepdims=True)
    sim_quat = rng.normal(size=(20, 4))
    sim_quat /= np.linalg.norm(sim_quat, axis=1, keepdims=True)
    sim = _synthetic(np.arange(20) * 0.01, planned_quat=planned, quat=sim_quat)
    error = sim.orientation_error_rad()
    for k in range(20):
        r_plan = pin.Quaternion(planned[k, 3], *planned[k, :3]).toRotationMatrix()
        r_sim = pin.Quaternion(sim_quat[k, 3], *sim_quat[k, :3]).toRotationMatrix()
        np.testing.assert_allclose(error[k], pin.log3(r_plan @ r_sim.T), atol=1e-9)


def _synthetic(t, *, planned_quat=None, quat=None, feet=None, forces=None, contact=None,
               cycle_time_s=None):
    n = len(t)
    n_legs = 2 if feet is None else feet.shape[1]
    q = np.zeros((n, 7))
    q[:, 6] = 1.0
    planned_q = q.copy()
    if quat is not None:
        q[:, 3:7] = quat
    if planned_quat is not None:
        planned_q[:, 3:7] = planned_quat
    zeros = np.zeros((n, n_legs, 3))
    return hexdyn.simulation.Simulation(
        t=np.asarray(t, dtype=float), base_position=q[:, :3],
        planned_base_position=planned_q[:, :3], base_orientation=q[:, 3:7], q=q,
        planned_q=planned_q,
        foot_positions=zeros if feet is None else feet,
        contact_forces=zeros if forces is None else forces,
        planned_foot_forces=zeros, planned_contact=(
            np.ones((n, n_legs), bool) if contact is None else contact
        ),
        applied_tau=np.zeros((n, 1)), saturated=np.zeros((n, 1), bool), fell=np.zeros(n, bool),
        feedforward=1.0, kp=np.zeros(1), kd=np.zeros(1), effort_limit=np.full(1, np.inf),
        timestep_s=1e-3, mu=0.5, cycle_time_s=cycle_time_s,
    )


def test_a_foot_in_the_air_during_planned_support_is_airborne_not_slipping():
    # two feet in planned support for 10 samples; foot 0 is carried throughout and creeps
    # 1 mm; foot 1 is carried only from sample 4 on, and moves 8 mm in the air before that
    t = np.arange(10) * 0.01
    feet = np.zeros((10, 2, 3))
    feet[:, 0, 0] = np.linspace(0.0, 1e-3, 10)
    feet[:4, 1, 1] = np.linspace(-8e-3, -2e-3, 4)
    feet[4:, 1, 1] = 0.0
    forces = np.zeros((10, 2, 3))
    forces[:, 0, 2] = 10.0
    forces[4:, 1, 2] = 10.0
    sim = _synthetic(t, feet=feet, forces=forces)
    np.testing.assert_allclose(sim.support_slip_m(), [1e-3, 8e-3])
    np.testing.assert_allclose(sim.loaded_slip_m(), [1e-3, 0.0])
    np.testing.assert_allclose(sim.airborne_in_support(), [0.0, 0.4])


def test_the_tilt_about_the_support_diagonal_and_its_growth_per_cycle():
    # two support feet on the world x axis; the trunk rolls about x by 0.01, 0.02, 0.04 rad in
    # three cycles (doubling) and pitches about y, which is not about the diagonal
    t = np.arange(30) * 0.1
    roll = np.repeat([0.01, 0.02, 0.04], 10)
    quat = np.array([
        pin.Quaternion(pin.exp3(np.array([r, 0.05, 0.0]))).coeffs() for r in roll
    ])  # x y z w
    feet = np.zeros((30, 2, 3))
    feet[:, 1, 0] = 0.3
    sim = _synthetic(t, quat=quat, feet=feet, cycle_time_s=1.0)
    tilt = sim.support_diagonal_tilt_rad()
    # the simulated trunk is rotated by +roll: the error log(R_plan R_simᵀ) is -roll about x
    np.testing.assert_allclose(tilt, -roll, rtol=2e-3)
    np.testing.assert_allclose(sim.per_cycle_max(tilt), [0.01, 0.02, 0.04], rtol=2e-3)
    summary = sim.summary()
    assert summary["diagonal_tilt_growth_per_cycle"] == pytest.approx(2.0, rel=5e-3)
    # with three feet in support there is no diagonal
    contact = np.ones((30, 3), bool)
    three = _synthetic(t, quat=quat, feet=np.zeros((30, 3, 3)), contact=contact)
    assert np.isnan(three.support_diagonal_tilt_rad()).all()


def test_balance_feedback_makes_its_wrench_with_the_support_feet_only(tripod):
    """The corrective torques, mapped back through each support leg's own Jacobian, are foot
    forces whose sum and moment about the trunk are the wrench of the trunk's error."""
    import mujoco

    from hexdyn.mujoco_model import build_mujoco_robot, to_mujoco_state
    from hexdyn.simulation import BaseBalance

    robot = tripod.robot
    mj = build_mujoco_robot(robot)
    model = mj.model
    data = mujoco.MjData(model)
    k = 150  # mid-stride: three feet in support, the base moving
    qpos, qvel, _ = to_mujoco_state(mj, robot, tripod.q[k], tripod.v[k])
    data.qpos[:], data.qvel[:] = qpos, qvel
    balance = BaseBalance(mj, tripod, 2.0, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)  # at the planned state BaseBalance was made at
    offset = np.array([0.004, -0.003, 0.002])
    turn = pin.exp3(np.array([0.01, -0.02, 0.015]))
    data.qpos[:3] += offset
    rotation_plan = pin.Quaternion(tripod.q[k, 6], *tripod.q[k, 3:6]).toRotationMatrix()
    rotation = turn @ rotation_plan
    quat = pin.Quaternion(rotation)
    data.qpos[3:7] = [quat.w, quat.x, quat.y, quat.z]
    # the plan's velocities in world axes: no velocity error
    data.qvel[:3] = rotation_plan @ tripod.v[k, :3]
    data.qvel[3:6] = rotation.T @ rotation_plan @ tripod.v[k, 3:6]
    mujoco.mj_forward(model, data)
    force, moment = balance.wrench(data, k)
    omega = 2 * np.pi * 2.0
    np.testing.assert_allclose(force, robot.total_mass_kg * omega**2 * -offset, atol=1e-9)
    inertia_world = rotation @ full[3:6, 3:6] @ rotation.T
    np.testing.assert_allclose(moment, inertia_world @ (omega**2 * pin.log3(turn.T)), atol=1e-9)

    tau = balance.torques(data, k)
    legs = tripod.joint_leg_index
    origin = data.xpos[mj.trunk_body]
    total_force = np.zeros(3)
    total_moment = np.zeros(3)
    jacp = np.zeros((3, model.nv))
    for leg in range(robot.n_legs):
        columns = np.flatnonzero(legs == leg)
        if not tripod.contact[k, leg]:
            np.testing.assert_array_equal(tau[columns], 0.0)  # swing legs do nothing
            continue
        point = data.xpos[mj.foot_bodies[leg]]
        mujoco.mj_jac(model, data, jacp, None, point, int(mj.foot_bodies[leg]))
        block = jacp[:, mj.dof_joints[columns]]
        foot_force = np.linalg.solve(block.T, -tau[columns])
        total_force += foot_force
        total_moment += np.cross(point - origin, foot_force)
    np.testing.assert_allclose(total_force, force, atol=1e-8)
    np.testing.assert_allclose(total_moment, moment, atol=1e-8)


def test_balance_feedback_on_the_hexapod_tracks_closer_the_higher_its_bandwidth(tripod):
    plain = hexdyn.simulate(tripod, cycles=1).summary()  # the same cycle without it
    runs = [hexdyn.simulate(tripod, balance_hz=hz, cycles=1).summary() for hz in (1.0, 2.0, 4.0)]
    assert plain["balance_hz"] is None and [r["balance_hz"] for r in runs] == [1.0, 2.0, 4.0]
    assert not any(r["fell"] for r in runs)
    for key in ("body_error_rms_m", "body_error_max_m"):
        errors = [plain[key], *(r[key] for r in runs)]
        assert all(a > b for a, b in itertools.pairwise(errors)), (key, errors)
        # a 4 Hz loop around a 6 s gait cycle removes most of the error: at least half of it
        assert errors[-1] < 0.5 * errors[0], (key, errors)


def test_a_bad_balance_bandwidth_is_named(tripod):
    for value in (0.0, -1.0, float("nan"), 100.0):
        with pytest.raises(ParameterError, match="balance_hz"):
            hexdyn.simulate(tripod, balance_hz=value, cycles=1)


# ------------------------------------------------------------------ Solo-12
@pytest.fixture(scope="module")
def solo12():
    from hexdyn.model import example_robot_urdf

    return hexdyn.load_robot(example_robot_urdf("solo12"))


@pytest.fixture(scope="module")
def solo_crawl(solo12):
    return hexdyn.analyze(solo12, "crawl", force_model="whole-body", cycles=3)


def test_solo12_crawl_tracks_within_two_centimetres_over_three_cycles(solo_crawl):
    on = hexdyn.simulate(solo_crawl).summary()
    off = hexdyn.simulate(solo_crawl, feedforward=False).summary()
    balanced = hexdyn.simulate(solo_crawl, balance_hz=1.0).summary()
    assert on["duration_s"] == pytest.approx(3 * solo_crawl.cycle_time_s, abs=0.02)
    assert not on["fell"] and not balanced["fell"]
    assert on["body_error_rms_m"] < 0.02
    # the balanced crawl is nearly as easy to track with PD alone (docs/simulation.md): the
    # feed-forward must not make it worse, and the trunk's balance feedback adds to it
    assert off["body_error_rms_m"] >= on["body_error_rms_m"]
    assert balanced["body_error_rms_m"] < 0.75 * on["body_error_rms_m"]


def test_solo12_trot_stands_three_cycles_and_reports_the_roll_about_its_diagonal(solo12):
    trot = hexdyn.analyze(solo12, "trot", force_model="whole-body", cycles=3)
    summary = hexdyn.simulate(trot).summary()
    assert not summary["fell"]
    tilt = summary["diagonal_tilt_max_per_cycle_rad"]
    assert len(tilt) == 3 and all(np.isfinite(tilt))
    assert summary["diagonal_tilt_growth_per_cycle"] is not None
    assert len(summary["body_error_max_per_cycle_m"]) == 3


# -- the plan's ground and payload are the simulated ones -------------------------------------


def _plan_with(**changes):
    import dataclasses

    from hexdyn.model import load_robot
    from hexdyn.stance import default_plan

    robot = load_robot()
    plan = dataclasses.replace(default_plan(robot), **changes)
    return hexdyn.analyze(robot, "tripod", force_model="qp", cycles=1, plan=plan)


@pytest.fixture(scope="module")
def sloped():
    return _plan_with(ground_slope_deg=10.0)


@pytest.fixture(scope="module")
def carrying():
    return _plan_with(payload_kg=1.0, payload_com_m=(0.0, 0.0, 0.05))


def test_the_floor_is_the_plans_sloped_ground_through_its_feet(sloped):
    import mujoco

    from hexdyn.simulation import simulation_world

    theta = np.radians(10.0)  # rising towards +x: the normal leans back, towards -x
    by_hand = np.array([-np.sin(theta), 0.0, np.cos(theta)])
    np.testing.assert_allclose(sloped.info["ground_normal_world"], by_hand, atol=1e-15)
    world = simulation_world(sloped, 0.5)
    model = world.robot.model
    data = mujoco.MjData(model)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.geom_xmat[floor].reshape(3, 3)[:, 2], by_hand, atol=1e-12)
    # MuJoCo's gap between each foot sphere and the floor is the planned foot's height above
    # the slope (by hand: n . p, the plane through the origin): 0 in support
    from hexdyn.mujoco_model import to_mujoco_state

    swing = np.flatnonzero(~sloped.contact[:, 0])
    k = int(swing[len(swing) // 2])  # leg 0 in mid-swing
    data.qpos[:] = to_mujoco_state(world.robot, sloped.robot, sloped.q[k], sloped.v[k])[0]
    mujoco.mj_forward(model, data)
    for i, leg in enumerate(sloped.robot.legs):
        sphere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{leg.foot_frame}_contact")
        gap = mujoco.mj_geomDistance(model, data, sphere, floor, 1.0, None)
        assert gap == pytest.approx(float(sloped.foot_positions[k, i] @ by_hand), abs=1e-9)
        if sloped.contact[k, i]:
            assert abs(gap) < 1e-9, (i, gap)
    assert mujoco.mj_geomDistance(
        model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM,
                                       f"{sloped.robot.legs[0].foot_frame}_contact"),
        floor, 1.0, None,
    ) > 1e-2  # the swinging foot is well above it


def test_a_ten_degree_slope_walks_as_planned(sloped):
    sim = hexdyn.simulate(sloped)
    summary = sim.summary()
    np.testing.assert_allclose(sim.ground_normal, sloped.info["ground_normal_world"])
    assert not summary["fell"]
    assert summary["support_slip_max_m"] < SLIP_MAX_M
    assert summary["body_error_rms_m"] < RMS_MAX_M
    assert any("ground plane" in note for note in summary["notes"])


def test_slip_on_a_slope_is_measured_along_the_floor():
    n = np.array([-np.sin(0.3), 0.0, np.cos(0.3)])
    downhill = np.array([-np.cos(0.3), 0.0, -np.sin(0.3)])  # along the floor
    feet = np.zeros((3, 1, 3))
    feet[:, 0] = np.outer([0.0, 1e-3, 2e-3], downhill)
    sim = _bare_simulation(feet, n)
    # 2 mm along the floor; its horizontal part alone is 2 cos(0.3) mm
    assert sim.support_slip_m()[0] == pytest.approx(2e-3, rel=1e-12)


def _bare_simulation(feet, normal):
    from hexdyn.simulation import Simulation

    n = len(feet)
    q = np.zeros((n, 7))
    q[:, 6] = 1.0
    return Simulation(
        t=np.arange(n, dtype=float), base_position=q[:, :3], planned_base_position=q[:, :3],
        base_orientation=q[:, 3:7], q=q, planned_q=q, foot_positions=feet,
        contact_forces=np.zeros_like(feet), planned_foot_forces=np.zeros_like(feet),
        planned_contact=np.ones(feet.shape[:2], bool), applied_tau=np.zeros((n, 0)),
        saturated=np.zeros((n, 0), bool), fell=np.zeros(n, bool), feedforward=1.0,
        kp=np.zeros(0), kd=np.zeros(0), effort_limit=np.zeros(0), timestep_s=1e-3, mu=0.5,
        ground_normal=normal,
    )


def test_fell_on_a_slope_is_measured_from_the_ground_plane():
    from hexdyn.simulation import fall_mask

    theta = np.radians(15.0)
    n = np.array([-np.sin(theta), 0.0, np.cos(theta)])
    planned = np.zeros((3, 7))
    planned[:, :3] = np.array([-1.0, 0.0, -np.tan(theta)]) + 0.2 * n  # 0.2 m above, downhill
    assert planned[0, 2] < 0.0  # below the world origin: a level rule would misjudge it
    planned[:, 3:7] = _quat_about_y(-theta)  # the trunk parallel to the ground
    q = planned.copy()
    q[1, :3] -= 0.101 * n  # 0.099 m above the ground: fallen
    q[2, 3:7] = _quat_about_y(-theta - np.radians(25.0))  # 25 deg from the normal, 40 from z
    fallen = fall_mask(q, planned, normal=n, offset_m=0.0)
    np.testing.assert_array_equal(fallen, [False, True, False])
    q[2, 3:7] = _quat_about_y(-theta - np.radians(31.0))
    assert fall_mask(q, planned, normal=n, offset_m=0.0)[2]


def _quat_about_y(angle):
    return np.array([0.0, np.sin(angle / 2.0), 0.0, np.cos(angle / 2.0)])


def test_the_simulated_robot_carries_the_plans_payload(carrying):
    from hexdyn.simulation import simulation_world

    world = simulation_world(carrying, 0.5)
    bare = float(pin.computeTotalMass(hexdyn.load_robot().model))
    carried = float(pin.computeTotalMass(carrying.robot.model))
    assert carried == pytest.approx(bare + 1.0, abs=1e-12)
    assert float(world.robot.model.body_mass.sum()) == pytest.approx(carried, abs=1e-12)
    summary = hexdyn.simulate(carrying).summary()
    assert not summary["fell"]
    assert summary["body_error_rms_m"] < RMS_MAX_M
    assert summary["support_slip_max_m"] < SLIP_MAX_M
    assert any("payload 1 kg" in note for note in summary["notes"])


def test_a_payload_robot_without_its_payload_in_the_info_is_refused(carrying):
    import dataclasses

    from hexdyn.errors import ModelError

    stripped = dataclasses.replace(carrying, info={})
    with pytest.raises(ModelError, match="another robot"):
        hexdyn.simulate(stripped, cycles=1)
