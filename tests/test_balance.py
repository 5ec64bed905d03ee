"""Plans the whole robot can carry: the balanced sway and the dynamic (ZMP) margin."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import hexdyn
from hexdyn import analyze, plan_motion
from hexdyn.analysis import RunNotes
from hexdyn.balance import whole_body_sway
from hexdyn.model import example_robot_urdf
from hexdyn.motion import resolve_gait
from hexdyn.stance import default_plan
from hexdyn.trajectory import TrapezoidalProfile
from hexdyn.trajectory.balance import (
    MAX_KNOTS,
    BalancedSway,
    acceleration_breaks,
    solve_sway_correction,
    sway_knots,
    zmp_shift_needed,
)
from hexdyn.zmp import dynamic_margins
from robot_factory import HIPS, quadruped, write

QUADRUPEDS = ["solo12", "anymal", "anymal_c", "a1", "go1", "go2", "b1", "laikago", "hyq"]
RATE_HZ = 50.0


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    cache: dict[str, hexdyn.Robot] = {}

    def get(key: str) -> hexdyn.Robot:
        if key not in cache:
            if key == "com_offset":
                cache[key] = hexdyn.load_robot(offset_trunk(tmp_path_factory.mktemp("offset")))
            elif key == "heavy_legs":
                cache[key] = hexdyn.load_robot(heavy_legs(tmp_path_factory.mktemp("heavy")))
            else:
                cache[key] = hexdyn.load_robot(example_robot_urdf(key))
        return cache[key]

    return get


def offset_trunk(folder):
    """The factory's quadruped with its trunk's centre of mass 15 mm off the trunk origin."""
    trunk = (
        '<inertial><origin xyz="0.012 -0.009 0"/><mass value="3.0"/>'
        '<inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>'
    )
    return write(folder, quadruped(name="offset", link_inertial={"base": trunk}))


def heavy_legs(folder):
    """The factory's quadruped with legs of 4.2 kg against its trunk's 3 kg (58 % of the mass).

    Each link a slender rod along its segment (inertia m L^2 / 12 about its middle).
    """

    def rod(mass, length):
        moment = mass * length**2 / 12.0
        return (
            f'<inertial><origin xyz="0 0 {-length / 2}"/><mass value="{mass}"/>'
            f'<inertia ixx="{moment}" iyy="{moment}" izz="{mass * 1e-4}" ixy="0" ixz="0"'
            ' iyz="0"/></inertial>'
        )

    links = {}
    for leg in HIPS:
        links |= {f"{leg}_link0": rod(0.2, 0.03), f"{leg}_link1": rod(0.6, 0.15)}
        links[f"{leg}_link2"] = rod(0.25, 0.15)
    return write(folder, quadruped(name="heavy", link_inertial=links))


def centroidal_residual(robot, result):
    """Per sample, Newton and Euler for the whole robot over the weight: ||sum f - m (c'' - g)||
    and ||sum (p - c) x f - dL/dt|| (about the centre of mass), stacked.

    From Pinocchio's centre of mass, its acceleration and the centroidal momentum's rate, with
    the feet where Pinocchio's forward kinematics puts them: no RNEA, no hexdyn term.
    """
    model, data = robot.model, robot.model.createData()
    mass, gravity = robot.total_mass_kg, robot.gravity_world
    out = np.empty(len(result.t))
    for k in range(len(result.t)):
        q, v, a = result.q[k], result.v[k], result.a[k]
        pin.centerOfMass(model, data, q, v, a)
        com, acom = data.com[0].copy(), data.acom[0].copy()
        rate = pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a).angular.copy()
        pin.framesForwardKinematics(model, data, q)
        forces = result.foot_forces[k]
        feet = np.array([data.oMf[leg.foot_frame_id].translation for leg in robot.legs])
        newton = forces.sum(axis=0) - mass * (acom - gravity)
        euler = np.cross(feet - com, forces).sum(axis=0) - rate
        out[k] = np.linalg.norm(np.concatenate([newton, euler])) / (mass * 9.81)
    return out


def whole_robot_residual(robot, result):
    """Per sample, ||base rows of Pinocchio's RNEA - sum J_base^T f|| over the weight.

    Computed from the result's q, v, a and foot forces alone, with Pinocchio's own RNEA and
    foot-frame Jacobians (not hexdyn's terms).
    """
    model, data = robot.model, robot.model.createData()
    weight = robot.total_mass_kg * np.linalg.norm(robot.gravity_world)
    out = np.empty(len(result.t))
    for k in range(len(result.t)):
        q = result.q[k]
        rows = pin.rnea(model, data, q, result.v[k], result.a[k])[:6].copy()
        for i, leg in enumerate(robot.legs):
            frame = leg.foot_frame_id
            jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
            rows -= jac[:3, :6].T @ result.foot_forces[k, i]
        out[k] = np.linalg.norm(rows) / weight
    return out


# ------------------------------------------------------------------ every quadruped
@pytest.mark.parametrize("gait", ["trot", "crawl"])
@pytest.mark.parametrize("key", [*QUADRUPEDS, "com_offset"])
def test_whole_body_trot_and_crawl_carry_the_whole_robot(robots, key, gait):
    robot = robots(key)
    plan = default_plan(robot)
    result = analyze(robot, gait, force_model="whole-body", rate_hz=RATE_HZ, plan=plan)
    residual = whole_robot_residual(robot, result)
    np.testing.assert_allclose(
        residual * robot.total_mass_kg * 9.81, result.wrench_residual, rtol=1e-6, atol=1e-9
    )
    assert residual.max() < 1e-3  # the bound is 1e-2; 1e-6 is typical
    assert centroidal_residual(robot, result).max() < 1e-3  # the same, by Newton and Euler
    # the ZMP of the whole robot on the support: on the diagonal (two feet), inside (three)
    assert np.all(result.dynamic_margin > -1e-4)
    if gait == "crawl":
        assert np.all(result.dynamic_margin[result.contact.sum(axis=1) >= 3] > 0.0)


def test_heavy_legs_trot_balanced_by_the_whole_body_sway(robots):
    """58 % of the mass in the legs: the trunk on the diagonal leaves 1.7 % of the weight."""
    robot = robots("heavy_legs")
    plan = default_plan(robot)
    for sway, low, high in (("diagonal", 1e-2, np.inf), ("auto", 0.0, 1e-3)):
        result = analyze(
            robot, "trot", force_model="whole-body", rate_hz=RATE_HZ, plan=replace(plan, sway=sway)
        )
        assert low < centroidal_residual(robot, result).max() < high
        assert low < whole_robot_residual(robot, result).max() < high


@pytest.mark.xfail(
    strict=True,
    reason="friction-limited: at each lift-off the sway's jump of lateral acceleration "
    "(5.7 m/s^2) with the swing leg's asks |F_xy| / F_z = 0.40 of three feet at mu = 0.5",
)
def test_heavy_legs_crawl_within_the_friction_cones(robots):
    robot = robots("heavy_legs")
    result = analyze(robot, "crawl", force_model="whole-body", rate_hz=RATE_HZ,
                     plan=default_plan(robot))
    assert centroidal_residual(robot, result).max() < 1e-2


def test_heavy_legs_crawl_sway_balances_with_more_friction(robots):
    """The crawl's sway puts the whole robot's ZMP inside its triangles; with mu = 0.7 the
    feet carry it, with no sway at all they do not."""
    robot = robots("heavy_legs")
    plan = default_plan(robot)
    for sway, low, high in (("none", 1e-2, np.inf), ("auto", 0.0, 1e-3)):
        result = analyze(
            robot, "crawl", force_model="whole-body", rate_hz=RATE_HZ, mu=0.7,
            plan=replace(plan, sway=sway),
        )
        assert low < centroidal_residual(robot, result).max() < high
    assert np.all(result.dynamic_margin > 0.0)


@pytest.mark.parametrize("gait", ["trot", "crawl"])
def test_the_trunk_only_sway_leaves_a_heavy_legged_robot_unbalanced(robots, gait):
    """HyQ: the trunk on the diagonal (trot) or no sway (crawl), as planned before."""
    robot = robots("hyq")
    old = "diagonal" if gait == "trot" else "none"
    plan = replace(default_plan(robot), sway=old)
    result = analyze(robot, gait, force_model="whole-body", rate_hz=RATE_HZ, plan=plan)
    # more than 2 % of the weight (docs/robots.md: 3.4 % and 9.2 % at 100 Hz)
    assert whole_robot_residual(robot, result).max() > 0.02


def test_the_sway_moves_the_whole_robots_zmp_not_its_centre_of_mass(robots):
    """The CoM-offset robot: the trunk origin sways off the diagonal by about the offset."""
    robot = robots("com_offset")
    plan = default_plan(robot)
    trunk = plan_motion(robot, "trot", rate_hz=RATE_HZ, plan=plan)
    sway, how = whole_body_sway(robot, resolve_gait("trot", 4), plan, RATE_HZ)
    assert isinstance(sway, BalancedSway) and how.iterations >= 1
    assert how.shift_m[0] > 5e-3 and how.shift_m[-1] <= 2e-5
    whole = plan_motion(robot, "trot", rate_hz=RATE_HZ, plan=plan, body_sway=sway)
    moved = whole.q[:, 1] - trunk.q[:, 1]
    assert 5e-3 < np.abs(moved).max() < 0.05
    np.testing.assert_array_equal(whole.q[:, [0, 2]], trunk.q[:, [0, 2]])
    # the footholds are those of the straight walk either way
    down = whole.contact
    np.testing.assert_allclose(
        whole.foot_targets_world[down], trunk.foot_targets_world[down], atol=1e-12
    )
    # continuous: the sway's correction is C1 across the switches of support
    assert whole.continuity["q_jump_rad"].max() < 1e-9
    assert whole.continuity["v_jump_rad_s"].max() < 1e-9


def test_the_crawl_sways_its_trunk_into_the_support_triangles(robots):
    """paper and qp models: the trunk's ZMP in the middle half of each triangle's chord."""
    robot = robots("solo12")
    plan = default_plan(robot)
    swayed = analyze(robot, "crawl", force_model="qp", rate_hz=RATE_HZ, plan=plan)
    straight = analyze(
        robot, "crawl", force_model="qp", rate_hz=RATE_HZ, plan=replace(plan, sway="none")
    )
    assert np.any(straight.force_status != "optimal")  # the straight crawl is not balanced
    assert np.all(swayed.force_status == "optimal")
    assert isinstance(plan_motion(robot, "crawl", rate_hz=RATE_HZ, plan=plan).sway, BalancedSway)
    # the trunk's ZMP, by hand: body - h a / g on the ground; inside the band of each chord
    body = swayed.q[:, :3]
    zmp = body[:, :2] - (body[:, 2:3] / 9.81) * swayed.a[:, :2]
    n = len(zmp)
    shift = zmp_shift_needed(zmp, swayed.foot_positions, swayed.contact, np.zeros(n), np.ones(n))
    assert np.abs(shift).max() < 1e-9


def test_the_hexapod_is_not_swayed(robot):
    plan = hexdyn.GaitPlan()
    sway, how = whole_body_sway(robot, resolve_gait("tripod", 6), plan, 20.0)
    assert sway is None and how.iterations == 0


# ------------------------------------------------------------------ the pendulum's solution
def test_the_sway_solves_the_pendulum_against_its_closed_form():
    """rho = +A on [0, T/2), -A on [T/2, T): d = A (1 - cosh((t - T/4) / s) / cosh(T / (4 s)))
    on the first half with s = sqrt(tau) (and minus that on the second)."""
    period, tau, amplitude = 1.2, 0.03, 0.02
    knots = sway_knots(np.array([0.0, 0.6]), period, 200.0)
    t = knots.sample_s
    rho = np.where(np.mod(t, period) < 0.6 - 1e-9, amplitude, -amplitude)
    correction = solve_sway_correction(knots, np.full(len(t), tau), rho)
    d, _, dd = correction.evaluate(t)
    np.testing.assert_allclose(d - tau * dd, rho, atol=1e-12)  # collocated exactly
    s = np.sqrt(tau)
    u = np.mod(t, 0.6)
    exact = amplitude * (1 - np.cosh((u - 0.3) / s) / np.cosh(0.3 / s))
    exact = np.where(np.mod(t, period) < 0.6 - 1e-9, exact, -exact)
    # the spline's d'' is linear between knots: 5 ms knots leave 0.1 % of the amplitude
    np.testing.assert_allclose(d, exact, atol=1e-3 * amplitude)
    # continuous in position and velocity at the switches, periodic
    for at in (0.6, 1.2):
        gap = 1e-6  # the phase before: 1 us back, carried forward by its Taylor series
        before = correction.evaluate(np.array([at - gap]))
        after = correction.evaluate(np.array([at]))
        np.testing.assert_allclose(before[0] + gap * before[1], after[0], atol=1e-11)
        np.testing.assert_allclose(before[1] + gap * before[2], after[1], atol=1e-8)
        # the acceleration jumps by the collocation's 2 A / tau (d - tau d'' = rho, d continuous)
        assert abs(before[2][0] - after[2][0]) == pytest.approx(2 * amplitude / tau, rel=1e-4)


# ------------------------------------------------------------------ the dynamic margin
def test_the_dynamic_margin_against_a_hand_computation(robots):
    """A rigid robot accelerating sideways on two feet: ZMP = c - (c_z - z_g) a / g, by hand."""
    robot = robots("solo12")
    model, data = robot.model, robot.model.createData()
    q = pin.neutral(model)
    q[2] = 0.3
    v = np.zeros(model.nv)
    a = np.zeros(model.nv)
    a[:2] = (0.4, -0.7)  # the base only: every link translates with it
    com = pin.centerOfMass(model, data, q)
    rows = pin.rnea(model, data, q, v, a)[:6][None]
    feet = np.array([[[0.2, 0.15, 0.01], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [-0.2, -0.15, 0.01]]])
    contact = np.array([[True, False, False, True]])
    ground = 0.01
    zmp = com[:2] - (com[2] - ground) / 9.81 * a[:2]
    segment = feet[0, 3, :2] - feet[0, 0, :2]
    rel = zmp - feet[0, 0, :2]
    # the segment's line passes through the origin, the ZMP projects inside the segment
    distance = abs(segment[0] * rel[1] - segment[1] * rel[0]) / np.linalg.norm(segment)
    margin = dynamic_margins(q[None], rows, feet, contact)
    assert margin[0] == pytest.approx(-distance, abs=1e-12)
    # three feet: positive inside, the distance to the nearest edge
    contact3 = np.array([[True, False, True, True]])
    feet3 = feet.copy()
    feet3[0, 2] = (-0.2, 0.15, 0.01)
    edges = [(feet3[0, 0, :2], feet3[0, 2, :2]), (feet3[0, 2, :2], feet3[0, 3, :2]),
             (feet3[0, 3, :2], feet3[0, 0, :2])]
    inside = min(
        abs((b - p)[0] * (zmp - p)[1] - (b - p)[1] * (zmp - p)[0]) / np.linalg.norm(b - p)
        for p, b in edges
    )
    assert dynamic_margins(q[None], rows, feet3, contact3)[0] == pytest.approx(inside, abs=1e-12)


def test_the_summary_says_which_balance_it_means(robots):
    """qp trot of the CoM-offset robot: its model is balanced (the trunk on the diagonal), the
    real centre of mass is not over the segment and the whole robot's ZMP is off it."""
    robot = robots("com_offset")
    notes = RunNotes()
    result = analyze(robot, "trot", force_model="qp", rate_hz=RATE_HZ, plan=default_plan(robot))
    notes.add(result)
    lines = notes.lines()
    assert np.all(result.force_status == "optimal")
    assert np.all(result.stability_margin < 0.0)
    unstable = [line for line in lines if "statically unstable" in line]
    assert len(unstable) == 1
    assert "on two feet, where the static margin is never positive" in unstable[0]
    assert "the force status judges the qp model's wrench" in unstable[0]
    assert any(line.startswith("dynamically unbalanced at") for line in lines)
    assert result.summary()["min_dynamic_margin_m"] < -1e-3
    # the whole-body analysis balances the whole robot: dynamically balanced at every sample
    plan = default_plan(robot)
    whole = analyze(robot, "trot", force_model="whole-body", rate_hz=RATE_HZ, plan=plan)
    notes = RunNotes()
    notes.add(whole)
    assert any(line.startswith("dynamically balanced at every sample") for line in notes.lines())
    assert not any("could not be balanced" in line for line in notes.lines())


def test_a_sample_at_a_phase_switch_takes_the_acceleration_of_the_phase_it_starts():
    """Laikago's crawl switches at 1.2 s = 120 / 100 Hz, where (1.2 - 0) / 0.4 rounds to
    2.9999999999999996: the profile gave the ending phase's deceleration while the contacts had
    switched, and that sample's whole-body ZMP left its triangle by 21 mm."""
    from hexdyn.trajectory import TrapezoidalProfile

    profile = TrapezoidalProfile(stroke_m=0.1, phase_duration_s=0.4, peak_speed_mps=0.3)
    at = profile.acceleration(np.array([1.2, 1.2000000000000002, 1.2 - 1e-6]))
    assert at[0] == at[1] > 0.0 > at[2]


def test_the_trapezoids_acceleration_breaks_by_hand():
    """Phases of 0.4 s, stroke 0.1 m at 0.3 m/s: t_a = 0.4 - 0.1 / 0.3 = 1/15 s; the
    acceleration jumps at each phase's start, t_a after it and t_a before its end."""
    profile = TrapezoidalProfile(
        stroke_m=0.1, phase_duration_s=0.4, peak_speed_mps=0.3, start_time_s=0.1
    )
    ramp = 1.0 / 15.0
    expected = np.sort(np.mod([0.1 + k * 0.4 + off for k in (0, 1) for off in
                               (0.0, ramp, 0.4 - ramp)], 0.8))
    breaks = acceleration_breaks(profile, 0.8)
    np.testing.assert_allclose(breaks, expected, atol=1e-12)
    # and the profile's own acceleration jumps there and nowhere else on a 1 ms grid
    t = np.arange(0.0005, 0.8, 0.001)
    jumps = t[1:][np.abs(np.diff(profile.acceleration(t))) > 1e-9]
    np.testing.assert_allclose(np.sort(np.mod(jumps, 0.8)), expected[expected > 0.001],
                               atol=1e-3)


def test_a_dense_sampling_is_thinned_and_still_balanced(robots):
    """HyQ's 2 s trot at 500 Hz: 1000 samples, more than MAX_KNOTS; the knots are sample
    instants (all of them near a switch), and the residual at every sample stays small."""
    robot = robots("hyq")
    plan = default_plan(robot)
    pattern = resolve_gait("trot", 4)
    knots = sway_knots(np.array([0.0, 1.0]), plan.cycle_time_s, 500.0)
    inner = np.concatenate([phase[1:-1] for phase in knots.knot_s])
    np.testing.assert_allclose(inner * 500.0, np.round(inner * 500.0), atol=1e-6)
    assert MAX_KNOTS // 2 <= len(inner) < MAX_KNOTS + 20
    _, how = whole_body_sway(robot, pattern, plan, 500.0)
    assert how.shift_m[-1] <= 2e-5
    result = analyze(robot, "trot", force_model="whole-body", rate_hz=500.0, plan=plan)
    assert len(result.t) == 1000
    # 2.1e-4 (base rows) when the sway was C2 across the trapezoid's ramp ends
    assert centroidal_residual(robot, result).max() < 1e-4


def test_a_sample_at_a_ramp_end_takes_the_acceleration_of_the_segment_it_starts():
    """ANYmal's trot: phases of 0.9 s, 0.192 m at 0.256 m/s, so t_a = 0.9 - 0.75 = 0.15 s,
    which rounds to 0.15000000000000002: the sample at 0.15 s took the ramp's 1.707 m/s^2
    while the sway had switched to the cruise, and left 4.5e-4 of the weight unbalanced."""
    profile = TrapezoidalProfile(stroke_m=0.192, phase_duration_s=0.9, peak_speed_mps=0.256)
    ramp = 0.256 / 0.15
    at = profile.acceleration(np.array([0.15 - 1e-6, 0.15, 0.75 - 1e-6, 0.75, 1.05]))
    np.testing.assert_allclose(at, [ramp, 0.0, 0.0, -ramp, 0.0], atol=1e-9)


def test_anymal_trot_at_100_hz_balances_at_its_ramp_ends(robots):
    robot = robots("anymal")
    result = analyze(robot, "trot", force_model="whole-body", rate_hz=100.0,
                     plan=default_plan(robot))
    assert centroidal_residual(robot, result).max() < 1e-4
