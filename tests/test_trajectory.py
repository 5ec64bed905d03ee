"""Trajectories: polynomials (eqs. 8-9, Table 3), body motion profiles, swing and support."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly
from scipy.integrate import quad

import hexdyn
from hexdyn.errors import (
    GaitError,
    InputError,
    ParameterError,
    TrajectoryError,
    UnreachableTarget,
)
from hexdyn.gait import GAITS, GaitPattern, gait_by_name
from hexdyn.trajectory import (
    PROFILE_KINDS,
    SWING_SPACES,
    BodyMotion,
    ConstantVelocityProfile,
    SmoothProfile,
    SwingParams,
    TrapezoidalProfile,
    body_profile_for_gait,
    coefficient_tables,
    fit_polynomial,
    plan_support_exact,
    plan_support_paper,
    plan_swing,
    poly_states,
    quintic_through,
    swing_middle_point,
)
from hexdyn.trajectory.polynomial import polyder, polyval

ALL_GAITS = [(n, name) for n, table in GAITS.items() for name in table]

# ----------------------------------------------------------------------------- the paper
# Table 3 as printed, with a_14 corrected from 5.296 to 5.926 (docs/paper-reproduction.md).
TABLE3_DEG = np.array(
    [
        [110.0, 0.0, -2.667, -11.259, 5.926, -0.790],
        [-20.8, 0.0, 3.004, 8.663, -6.777, 1.185],
        [-61.8, 0.0, 0.116, 0.367, -0.283, 0.0494],
    ]
)
TABLE3_A14_AS_PRINTED = 5.296
# Half a unit of the last printed digit of each entry.
TABLE3_HALF_UNIT = np.array(
    [
        [0.5, 0.5, 5e-4, 5e-4, 5e-4, 5e-4],
        [0.05, 0.5, 5e-4, 5e-4, 5e-4, 5e-4],
        [0.05, 0.5, 5e-4, 5e-4, 5e-4, 5e-5],
    ]
)
# Table 4 as printed (deg, t in s from touchdown).
PAPER_TABLE4_DEG = np.array(
    [
        [70.16, -2.66, 28.82, -20.8, 7.17, -0.95, 0.0],
        [-20.80, -0.24, 3.19, -4.79, 3.06, -0.91, 0.10],
        [-62.03, 3.50, -33.19, 39.92, -22.1, 6.19, -0.69],
    ]
)
# Boundary conditions recovered from Table 3's coefficients (docs/paper-reproduction.md):
# (angle deg, velocity deg/s) at t = 0, 1.5, 3 s for joints 1, 2, 3.
SWING_T_S = (0.0, 1.5, 3.0)
BC_START = (np.array([110.0, -20.8, -61.8]), np.zeros(3))
BC_MIDDLE = (np.array([90.0, -10.111, -61.36]), np.array([-24.0, 6.0, 0.25]))
BC_END = (np.array([70.0, -20.8, -61.8]), np.zeros(3))

PAPER_CYCLE_S = 6.0
PAPER_STROKE_M = 0.14
PAPER_PEAK_MPS = 0.056


def _paper_quintic():
    (q0, v0), (qm, vm), (q1, v1) = BC_START, BC_MIDDLE, BC_END
    t0, tm, t1 = SWING_T_S
    return quintic_through(t0, q0, v0, tm, qm, vm, t1, q1, v1)


# ----------------------------------------------------------------------------- Table 3
def test_table3_from_the_boundary_conditions_to_its_printed_digits():
    coeffs = _paper_quintic()
    assert coeffs.shape == (3, 6)
    error = np.abs(coeffs - TABLE3_DEG)
    # Joint 2's a_22 and a_23 depend strongly on its middle angle (about 1.8 per degree);
    # -10.111 deg, itself rounded, leaves them 1-2 units of the last digit off.
    loose = np.zeros_like(error, dtype=bool)
    loose[1, 2:4] = True
    assert np.all(error[~loose] <= TABLE3_HALF_UNIT[~loose])
    assert np.all(error[loose] <= 4 * TABLE3_HALF_UNIT[loose])


def test_table3_joint2_to_every_printed_digit_within_the_rounding_of_its_conditions():
    # -10.1109 deg and 5.9995 deg/s print as -10.111 deg and 6.0 deg/s.
    coeffs = quintic_through(0.0, -20.8, 0.0, 1.5, -10.1109, 5.9995, 3.0, -20.8, 0.0)
    assert np.all(np.abs(coeffs - TABLE3_DEG[1]) <= TABLE3_HALF_UNIT[1])


def test_table3_as_printed_violates_the_end_condition():
    printed = TABLE3_DEG[0].copy()
    printed[4] = TABLE3_A14_AS_PRINTED
    angle_end = npoly.polyval(3.0, printed)
    speed_end = npoly.polyval(3.0, npoly.polyder(printed))
    assert abs(angle_end - 70.0) > 45.0  # lands near 19 deg instead of 70 deg
    assert speed_end < -60.0  # still turning at about -68 deg/s at touchdown
    corrected = TABLE3_DEG[0]
    assert npoly.polyval(3.0, corrected) == pytest.approx(70.0, abs=0.1)
    assert npoly.polyval(3.0, npoly.polyder(corrected)) == pytest.approx(0.0, abs=0.1)


def test_printed_table3_meets_the_recovered_conditions():
    # independent evaluation of the printed polynomials (numpy's own polyval)
    for t, (q, v) in zip(SWING_T_S, (BC_START, BC_MIDDLE, BC_END), strict=True):
        np.testing.assert_allclose([npoly.polyval(t, c) for c in TABLE3_DEG], q, atol=0.05)
        np.testing.assert_allclose(
            [npoly.polyval(t, npoly.polyder(c)) for c in TABLE3_DEG], v, atol=0.07
        )


# ----------------------------------------------------------------------------- quintic
@pytest.mark.parametrize("t0", [0.0, 2.0, -1.5])
def test_quintic_hits_its_six_conditions(t0, rng):
    shape = (4, 3)
    q0, v0, qm, vm, q1, v1 = (rng.normal(size=shape) for _ in range(6))
    duration = rng.uniform(0.3, 4.0)
    tm = t0 + rng.uniform(0.2, 0.8) * duration
    t1 = t0 + duration
    coeffs = quintic_through(t0, q0, v0, tm, qm, vm, t1, q1, v1)
    assert coeffs.shape == (*shape, 6)
    states = poly_states(coeffs, [t0, tm, t1])
    np.testing.assert_allclose(states.position, np.stack([q0, qm, q1]), atol=1e-8)
    np.testing.assert_allclose(states.velocity, np.stack([v0, vm, v1]), atol=1e-7)
    # the same with numpy's evaluation
    flat = coeffs.reshape(-1, 6)
    np.testing.assert_allclose([npoly.polyval(tm, c) for c in flat], qm.ravel(), atol=1e-8)


def test_quintic_broadcasts_scalars_against_arrays():
    coeffs = quintic_through(0.0, [1.0, 2.0], 0.0, 1.0, 0.0, 0.0, 2.0, 1.0, 0.0)
    assert coeffs.shape == (2, 6)
    np.testing.assert_allclose(
        polyval(coeffs, [0.0, 1.0, 2.0]), [[1, 2], [0, 0], [1, 1]], atol=1e-12
    )


@pytest.mark.parametrize(("tm", "t1"), [(0.0, 3.0), (3.0, 3.0), (2.0, 1.0), (4.0, 3.0)])
def test_quintic_rejects_unordered_times(tm, t1):
    with pytest.raises(TrajectoryError, match="t0 < tm < t1"):
        quintic_through(0.0, 0.0, 0.0, tm, 1.0, 0.0, t1, 2.0, 0.0)


def test_quintic_rejects_nan_and_mismatched_shapes():
    with pytest.raises(InputError, match="qm contains NaN"):
        quintic_through(0.0, 0.0, 0.0, 1.0, np.nan, 0.0, 2.0, 2.0, 0.0)
    with pytest.raises(ParameterError, match="tm_s must be a finite number"):
        quintic_through(0.0, 0.0, 0.0, np.inf, 1.0, 0.0, 2.0, 2.0, 0.0)
    with pytest.raises(InputError, match="do not broadcast"):
        quintic_through(0.0, np.zeros(3), 0.0, 1.0, np.zeros(2), 0.0, 2.0, 0.0, 0.0)


# ----------------------------------------------------------------------------- evaluation
def test_polyval_and_polyder_against_numpy(rng):
    coeffs = rng.normal(size=(2, 3, 5))
    t = rng.uniform(-2, 2, 17)
    for derivative in range(4):
        ours = polyval(coeffs, t, derivative)
        assert ours.shape == (17, 2, 3)
        for i in range(2):
            for j in range(3):
                expected = npoly.polyval(t, npoly.polyder(coeffs[i, j], derivative))
                np.testing.assert_allclose(ours[:, i, j], expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(polyder([3.0], 2), [0.0])


def test_polyval_rejects_bad_input():
    with pytest.raises(ParameterError, match="order must be an integer >= 0"):
        polyval([1.0, 2.0], [0.0], derivative=-1)
    with pytest.raises(InputError, match="coeffs contains NaN"):
        polyval([1.0, np.nan], [0.0])
    with pytest.raises(InputError, match="finite"):
        polyval([1.0, 2.0], [np.inf])


# ----------------------------------------------------------------------------- fitting
def test_fit_recovers_a_degree_6_polynomial_from_31_samples(rng):
    t = np.linspace(0.0, 3.0, 31)
    true = rng.normal(size=(3, 7))
    q = np.stack([npoly.polyval(t, c) for c in true], axis=1)  # (31, 3)
    fit = fit_polynomial(t, q, 6)
    coeffs, residuals = fit  # unpacks as a pair
    assert coeffs.shape == (3, 7) and residuals.shape == (31, 3)
    np.testing.assert_allclose(coeffs, true, atol=1e-8)
    assert np.all(fit.max_abs < 1e-9)


@pytest.mark.parametrize("offset", [0.0, 2.0])
def test_fit_matches_numpy_least_squares(offset, rng):
    t = offset + np.sort(rng.uniform(0.0, 3.0, 40))
    q = np.stack([np.sin(t - offset), np.cos(2 * (t - offset))], axis=1)
    fit = fit_polynomial(t, q, 5)
    for j in range(2):
        ref = npoly.Polynomial.fit(t - offset, q[:, j], 5)  # scaled domain, independent
        np.testing.assert_allclose(polyval(fit.coeffs, t)[:, j], ref(t - offset), atol=1e-9)
    np.testing.assert_allclose(fit.residuals, q - polyval(fit.coeffs, t), atol=1e-12)
    np.testing.assert_allclose(fit.rms, np.sqrt(np.mean(fit.residuals**2, axis=0)))


def test_fit_errors():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(TrajectoryError, match="at least 7 distinct sample times"):
        fit_polynomial(t, np.zeros(5), 6)
    with pytest.raises(TrajectoryError, match="distinct"):
        fit_polynomial(np.zeros(8), np.zeros(8), 2)
    with pytest.raises(ParameterError, match="degree must be an integer >= 0"):
        fit_polynomial(t, np.zeros(5), -1)
    with pytest.raises(ParameterError, match="degree"):
        fit_polynomial(t, np.zeros(5), 2.0)
    with pytest.raises(
        InputError, match=r"q must have shape \(N, \.\.\.\) with N = len\(t_s\) = 5"
    ):
        fit_polynomial(t, np.zeros((4, 3)), 2)
    with pytest.raises(InputError, match="q contains NaN"):
        fit_polynomial(t, np.full(5, np.nan), 2)


# ----------------------------------------------------------------------------- body profiles
@pytest.fixture()
def paper_trapezoid():
    return TrapezoidalProfile(
        stroke_m=PAPER_STROKE_M, phase_duration_s=PAPER_CYCLE_S / 2, peak_speed_mps=PAPER_PEAK_MPS
    )


def _smooth_paper():
    return SmoothProfile(
        stroke_m=PAPER_STROKE_M, phase_duration_s=PAPER_CYCLE_S / 2, peak_speed_mps=PAPER_PEAK_MPS
    )


def _constant_paper():
    return ConstantVelocityProfile(stroke_m=PAPER_STROKE_M, phase_duration_s=PAPER_CYCLE_S / 2)


def test_paper_trapezoid_ramp(paper_trapezoid):
    # v_peak (T_half - t_a) = stroke
    t_a = PAPER_CYCLE_S / 2 - PAPER_STROKE_M / PAPER_PEAK_MPS
    assert paper_trapezoid.ramp_time_s == pytest.approx(t_a)
    assert paper_trapezoid.ramp_time_s == pytest.approx(0.5)
    assert paper_trapezoid.ramp_acceleration_mps2 == pytest.approx(0.112)
    v = paper_trapezoid.velocity([0.0, 0.25, 0.5, 1.5, 2.5, 2.75, 3.0, 3.25])
    np.testing.assert_allclose(v, [0, 0.028, 0.056, 0.056, 0.056, 0.028, 0, 0.028], atol=1e-12)


@pytest.mark.parametrize("make", [TrapezoidalProfile, SmoothProfile])
def test_rest_to_rest_profiles_integrate_to_the_stroke(make):
    profile = make(stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=0.056)
    for k in range(-1, 3):
        travel, _ = quad(
            lambda t: float(profile.velocity(t)[0]),
            3.0 * k,
            3.0 * (k + 1),
            points=[3 * k + 0.5, 3 * k + 2.5],
        )
        assert travel == pytest.approx(0.14, abs=1e-10)
    # positions agree with the integral over several cycles
    assert profile.position(9.0)[0] - profile.position(0.0)[0] == pytest.approx(0.42, abs=1e-12)
    assert profile.velocity([0.0, 3.0, 6.0, 9.0]) == pytest.approx(np.zeros(4), abs=1e-12)
    assert profile.velocity(np.linspace(0, 9, 1001)).max() == pytest.approx(0.056)


def _finite_difference_checks(profile, kinks, span=(-3.0, 9.0), h=1e-5):
    t = np.linspace(*span, 2401)
    near = np.zeros_like(t, dtype=bool)
    for k in kinks:
        near |= np.abs(t - k) < 3 * h
    t = t[~near]
    v_fd = (profile.position(t + h) - profile.position(t - h)) / (2 * h)
    a_fd = (profile.velocity(t + h) - profile.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(profile.velocity(t), v_fd, atol=1e-8)
    # 1e-5 m/s^2: a central difference is O(h) off where the jerk jumps (smooth ramp ends)
    np.testing.assert_allclose(profile.acceleration(t), a_fd, atol=1e-5)


def test_trapezoid_derivatives_are_finite_differences(paper_trapezoid):
    kinks = [3 * k + x for k in range(-2, 4) for x in (0.0, 0.5, 2.5)]
    _finite_difference_checks(paper_trapezoid, kinks)


def test_smooth_derivatives_are_finite_differences_everywhere():
    _finite_difference_checks(_smooth_paper(), kinks=[])


def test_constant_derivatives_are_finite_differences():
    _finite_difference_checks(_constant_paper(), kinks=[])
    profile = _constant_paper()
    np.testing.assert_allclose(profile.velocity([0.0, 1.0, 7.0]), 0.14 / 3.0)
    np.testing.assert_allclose(profile.acceleration([0.0, 1.0]), 0.0)


def test_smooth_profile_has_continuous_acceleration():
    profile = _smooth_paper()
    t = np.linspace(-3.0, 9.0, 120001)
    a = profile.acceleration(t)
    assert np.max(np.abs(np.diff(a))) < 1e-3  # no jumps (the trapezoid jumps by 0.112)
    assert np.max(np.abs(a)) == pytest.approx(np.pi / 2 * 0.112, rel=1e-6)
    np.testing.assert_allclose(profile.acceleration([0.0, 3.0, 0.5, 2.5]), 0.0, atol=1e-12)


def test_trapezoid_acceleration_is_the_ramp_value(paper_trapezoid):
    a = paper_trapezoid.acceleration([0.1, 1.0, 2.9, 3.1])
    np.testing.assert_allclose(a, [0.112, 0.0, -0.112, 0.112], atol=1e-12)


def test_start_time_and_position_shift_the_profile(paper_trapezoid):
    shifted = TrapezoidalProfile(
        stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=0.056, start_time_s=1.0, start_x_m=2.0
    )
    t = np.linspace(-5, 10, 31)
    np.testing.assert_allclose(shifted.position(t + 1.0), paper_trapezoid.position(t) + 2.0)


def test_world_trajectory(paper_trapezoid):
    t = np.linspace(0.0, 6.0, 13)
    body = paper_trapezoid.world_trajectory(t, 0.13, y_m=0.01)
    for array in (body.position_world, body.velocity_world, body.acceleration_world):
        assert array.shape == (13, 3)
    np.testing.assert_allclose(body.position_world[:, 2], 0.13)
    np.testing.assert_allclose(body.position_world[:, 1], 0.01)
    np.testing.assert_allclose(body.velocity_world[:, 1:], 0.0)
    np.testing.assert_allclose(body.position_world[:, 0], paper_trapezoid.position(t))
    # a root origin on the ground (or below it) is a height like any other
    np.testing.assert_allclose(
        paper_trapezoid.world_trajectory(t, -0.05).position_world[:, 2], -0.05
    )
    with pytest.raises(ParameterError, match="height_m must be a finite number"):
        paper_trapezoid.world_trajectory(t, float("nan"))


@pytest.mark.parametrize("make", [TrapezoidalProfile, SmoothProfile])
def test_peak_too_low_cannot_cover_the_stroke(make):
    with pytest.raises(
        TrajectoryError, match=r"too low .* needs a peak speed in \(0\.0466667, 0\.0933333\] m/s"
    ):
        make(stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=0.04)


@pytest.mark.parametrize("make", [TrapezoidalProfile, SmoothProfile])
def test_peak_too_high_would_overlap_the_ramps(make):
    with pytest.raises(TrajectoryError, match="too high: the ramps would overlap"):
        make(stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=0.1)


@pytest.mark.parametrize("make", [TrapezoidalProfile, SmoothProfile])
def test_triangle_is_the_limit(make):
    profile = make(stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=2 * 0.14 / 3)
    assert profile.ramp_time_s == pytest.approx(1.5)
    assert profile.position(3.0)[0] == pytest.approx(0.14)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("stroke_m", 0.0, "stroke_m must be a finite number > 0 m"),
        ("stroke_m", -0.1, "stroke_m must be a finite number > 0 m"),
        ("phase_duration_s", 0.0, "phase_duration_s must be a finite number > 0 s"),
        ("start_time_s", np.nan, r"start_time_s must be a finite number \(s\)"),
        ("start_x_m", "a", r"start_x_m must be a finite number \(m\)"),
    ],
)
@pytest.mark.parametrize("make", [TrapezoidalProfile, SmoothProfile, ConstantVelocityProfile])
def test_profile_parameters_are_checked(make, field, value, message):
    kwargs = {"stroke_m": 0.14, "phase_duration_s": 3.0}
    if make is not ConstantVelocityProfile:
        kwargs["peak_speed_mps"] = 0.056
    kwargs[field] = value
    with pytest.raises(ParameterError, match=message):
        make(**kwargs)


@pytest.mark.parametrize("peak", [-1.0, 0.0, np.inf])
@pytest.mark.parametrize("make", [TrapezoidalProfile, SmoothProfile])
def test_peak_speed_is_checked(make, peak):
    with pytest.raises(ParameterError, match="peak_speed_mps must be a finite number > 0 m/s"):
        make(stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=peak)


# ----------------------------------------------------------------------------- gait profiles
def test_paper_profile_from_the_gait():
    profile = body_profile_for_gait(
        gait_by_name("tripod"), PAPER_CYCLE_S, PAPER_STROKE_M, peak_speed_mps=PAPER_PEAK_MPS
    )
    assert isinstance(profile, TrapezoidalProfile)
    assert profile.phase_duration_s == 3.0
    assert profile.stroke_m == pytest.approx(0.14)
    assert profile.ramp_time_s == pytest.approx(0.5)
    # the default ramp fraction is the paper's 0.5 s / 3 s
    default = body_profile_for_gait(gait_by_name("tripod"), PAPER_CYCLE_S, PAPER_STROKE_M)
    assert default.peak_speed_mps == pytest.approx(PAPER_PEAK_MPS)


@pytest.mark.parametrize("kind", PROFILE_KINDS)
@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_every_support_moves_the_body_by_the_foot_stroke(n_legs, name, kind):
    gait = gait_by_name(name, n_legs)
    profile = body_profile_for_gait(gait, PAPER_CYCLE_S, PAPER_STROKE_M, kind=kind)
    assert profile.position(0.0)[0] == pytest.approx(0.0, abs=1e-12)
    for leg in range(gait.n_legs):
        down, up = gait.support_interval(leg, PAPER_CYCLE_S)
        t = np.linspace(down, up, 4001)
        travel = np.trapezoid(profile.velocity(t), t)  # numerical, not the closed form
        assert travel == pytest.approx(PAPER_STROKE_M, rel=1e-5)
    # mean speed over a cycle: S / (beta T)
    cycle_travel = profile.position(PAPER_CYCLE_S)[0] - profile.position(0.0)[0]
    assert cycle_travel == pytest.approx(PAPER_STROKE_M / gait.duty_factor)


@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_rest_to_rest_body_is_at_rest_at_every_lift_off(n_legs, name):
    gait = gait_by_name(name, n_legs)
    profile = body_profile_for_gait(gait, PAPER_CYCLE_S, PAPER_STROKE_M)
    lift = gait.swing_intervals(PAPER_CYCLE_S)[:, 0]
    np.testing.assert_allclose(profile.velocity(lift), 0.0, atol=1e-12)


def test_gait_profile_errors():
    tripod = gait_by_name("tripod")
    with pytest.raises(InputError, match="valid: trapezoidal, smooth, constant"):
        body_profile_for_gait(tripod, 6.0, 0.14, kind="sine")
    with pytest.raises(TrajectoryError, match="not both"):
        body_profile_for_gait(tripod, 6.0, 0.14, peak_speed_mps=0.056, ramp_fraction=0.2)
    with pytest.raises(TrajectoryError, match=r"ramp_fraction 0\.7 is outside \(0, 0\.5\]"):
        body_profile_for_gait(tripod, 6.0, 0.14, ramp_fraction=0.7)
    with pytest.raises(ParameterError, match="cycle_time_s must be a finite number > 0 s"):
        body_profile_for_gait(tripod, 0.0, 0.14)
    uneven = GaitPattern("uneven", 0.6, (0.4, 0.0, 0.0, 0.4, 0.4, 0.0))  # lift-offs 0, 0.4
    with pytest.raises(GaitError, match=r"not evenly spaced.*kind='constant'"):
        body_profile_for_gait(uneven, 6.0, 0.14)
    body_profile_for_gait(uneven, 6.0, 0.14, kind="constant")
    long_swing = GaitPattern(
        "tripod_0.6", 0.6, tripod.phase_offsets
    )  # touchdowns at 0.8 of a phase
    with pytest.raises(GaitError, match=r"instead of the stroke 0\.14 m"):
        body_profile_for_gait(long_swing, 6.0, 0.14)


# ----------------------------------------------------------------------------- sampling
def test_sample_times(robot):
    # a run's samples sit at k / rate and stop before its end (the next cycle's first sample)
    t = hexdyn.plan_motion(robot, "tripod", rate_hz=100.0).t
    assert t.shape == (600,) and t[0] == 0.0 and t[-1] == pytest.approx(5.99)
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=0, atol=1e-12)
    off_grid = hexdyn.plan_motion(robot, "tripod", rate_hz=33.0).t  # 198 = ceil(6 s x 33 Hz)
    assert off_grid.shape == (198,) and off_grid[-1] < 6.0
    np.testing.assert_allclose(np.diff(off_grid), 1 / 33.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("rate", [0.0, -10.0, np.nan])
def test_sample_times_rejects_bad_rates(robot, rate):
    with pytest.raises(
        ParameterError, match=r"rate_hz must be a finite number > 0 Hz \(a sampling rate"
    ):
        hexdyn.plan_motion(robot, "tripod", rate_hz=rate)


# ============================================================================= part 2: legs
# The paper's leg-frame foot positions (docs/paper-reproduction.md): support line y = 0.193 m,
# z = -0.14 m, stroke 0.14 m; middle of the swing (0, 0.230, -0.115) m.
SUPPORT_Y_M = 0.193
SUPPORT_Z_M = -0.14
PAPER_MIDDLE_LEG = np.array([0.0, 0.230, -0.115])
PAPER_MIDDLE_VELOCITY_DEG_S = np.array([-24.0, 6.0, 0.25])
BODY_HEIGHT_M = 0.13
SWING_S = 3.0
LEGS = range(6)


def _side(kin):
    return 1.0 if kin.leg.side == "left" else -1.0


def _back_front(kin):
    s = _side(kin)
    back = np.array([-0.07, s * SUPPORT_Y_M, SUPPORT_Z_M])
    front = np.array([0.07, s * SUPPORT_Y_M, SUPPORT_Z_M])
    return back, front


def _central_difference(f, tau, h=1e-5):
    return (f(tau + h) - f(tau - h)) / (2 * h)


# ----------------------------------------------------------------------------- swing
@pytest.mark.parametrize("i", LEGS)
def test_paper_swing_passes_the_papers_three_points(kinematics, i):
    kin = kinematics[i]
    back, front = _back_front(kin)
    swing = plan_swing(kin, back, front, SWING_S, [0.0, 1.5, 3.0])
    middle = PAPER_MIDDLE_LEG * [1.0, _side(kin), 1.0]
    np.testing.assert_allclose(swing.foot_leg, np.stack([back, middle, front]), atol=1e-12)
    np.testing.assert_allclose(swing.qd[[0, 2]], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        np.degrees(swing.qd[1]), _side(kin) * PAPER_MIDDLE_VELOCITY_DEG_S, atol=1e-9
    )


def test_paper_swing_is_close_to_table3(kinematics):
    # hexdyn starts from exact IK (109.935, -20.792, -61.859 deg), the paper from rounded angles
    kin = kinematics[0]
    swing = plan_swing(kin, *_back_front(kin), SWING_S, [0.0])
    coeffs_deg = np.degrees(swing.coeffs)
    np.testing.assert_allclose(coeffs_deg[:, 0], TABLE3_DEG[:, 0], atol=0.07)
    np.testing.assert_allclose(coeffs_deg, TABLE3_DEG, atol=0.25)


def test_paper_swing_apex_is_the_papers(kinematics):
    # the paper's swing: lift 0.025 m at mid-swing, peak 0.0271 m at t = 1.77 s, 3.7 cm outward
    kin = kinematics[0]
    tau = np.linspace(0.0, SWING_S, 3001)
    swing = plan_swing(kin, *_back_front(kin), SWING_S, tau)
    lift = swing.foot_leg[:, 2] - SUPPORT_Z_M
    assert lift.max() == pytest.approx(0.0271, abs=5e-5)
    assert tau[np.argmax(lift)] == pytest.approx(1.77, abs=0.01)
    assert lift[1500] == pytest.approx(0.025, abs=1e-12)


@pytest.mark.parametrize("left", [0, 2, 4])
def test_right_swing_is_the_negated_left_swing(kinematics, left):
    tau = np.linspace(0.0, SWING_S, 31)
    a = plan_swing(kinematics[left], *_back_front(kinematics[left]), SWING_S, tau)
    b = plan_swing(kinematics[left + 1], *_back_front(kinematics[left + 1]), SWING_S, tau)
    np.testing.assert_allclose(b.q, -a.q, atol=1e-12)
    np.testing.assert_allclose(b.foot_leg, a.foot_leg * [1, -1, 1], atol=1e-12)


@pytest.mark.parametrize("space", SWING_SPACES)
@pytest.mark.parametrize("i", [0, 3])
def test_swing_derivatives_are_finite_differences(kinematics, space, i):
    kin = kinematics[i]
    back, front = _back_front(kin)
    tau = np.linspace(0.01, SWING_S - 0.01, 37)

    def at(t):
        return plan_swing(kin, back, front, SWING_S, t, space=space)

    swing = at(tau)
    np.testing.assert_allclose(swing.qd, _central_difference(lambda t: at(t).q, tau), atol=1e-7)
    np.testing.assert_allclose(swing.qdd, _central_difference(lambda t: at(t).qd, tau), atol=1e-6)


@pytest.mark.parametrize("i", LEGS)
def test_cartesian_swing_follows_its_foot_path(kinematics, i):
    kin = kinematics[i]
    back, front = _back_front(kin)
    tau = np.linspace(0.0, SWING_S, 61)
    swing = plan_swing(kin, back, front, SWING_S, tau, space="cartesian")
    assert swing.space == "cartesian"
    np.testing.assert_allclose(swing.foot_leg, polyval(swing.coeffs, tau), atol=1e-12)
    # foot velocity through the Jacobian, independent of the solve
    foot_velocity = np.einsum("nij,nj->ni", kin.jacobian(swing.q), swing.qd)
    np.testing.assert_allclose(foot_velocity, polyval(swing.coeffs, tau, 1), atol=1e-12)
    # symmetric path: the apex is the middle point, reached at mid-swing
    middle = PAPER_MIDDLE_LEG * [1.0, _side(kin), 1.0]
    np.testing.assert_allclose(swing.foot_leg[30], middle, atol=1e-12)
    assert swing.foot_leg[:, 2].max() == pytest.approx(middle[2], abs=1e-12)


def test_cartesian_swing_is_minimum_jerk_along_the_stroke(kinematics):
    kin = kinematics[0]
    tau = np.linspace(0.0, SWING_S, 31)
    swing = plan_swing(kin, *_back_front(kin), SWING_S, tau, space="cartesian")
    s = tau / SWING_S
    min_jerk = -0.07 + 0.14 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    np.testing.assert_allclose(swing.foot_leg[:, 0], min_jerk, atol=1e-12)


def test_paper_middle_velocity_scales_with_the_swing_time(kinematics):
    kin = kinematics[0]
    swing = plan_swing(kin, *_back_front(kin), 1.5, [0.75])
    np.testing.assert_allclose(np.degrees(swing.qd_middle), 2 * PAPER_MIDDLE_VELOCITY_DEG_S)


def test_cartesian_middle_velocity_rule(kinematics):
    kin = kinematics[0]
    params = SwingParams(middle_velocity="cartesian")
    swing = plan_swing(kin, *_back_front(kin), SWING_S, [1.5], params)
    foot_velocity = kin.jacobian(swing.q[0]) @ swing.qd[0]
    np.testing.assert_allclose(foot_velocity, [1.875 * 0.14 / SWING_S, 0.0, 0.0], atol=1e-12)


def test_explicit_middle_velocity_and_boundary_foot_velocities(kinematics):
    kin = kinematics[0]
    params = SwingParams(middle_velocity=(0.1, -0.2, 0.3), middle_fraction=0.4)
    v_lift = np.array([-0.02, 0.0, 0.0])
    swing = plan_swing(kin, *_back_front(kin), SWING_S, [0.0, 1.2, 3.0], params, v_lift_leg=v_lift)
    np.testing.assert_allclose(swing.qd[1], [0.1, -0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(kin.jacobian(swing.q[0]) @ swing.qd[0], v_lift, atol=1e-12)
    np.testing.assert_allclose(swing.qd[2], 0.0, atol=1e-12)


def test_middle_point_defaults_give_the_papers(kinematics):
    back, front = _back_front(kinematics[0])
    p = swing_middle_point(back, front, step_height_m=0.025, lateral_offset_m=0.037)
    np.testing.assert_allclose(p, PAPER_MIDDLE_LEG, atol=1e-12)
    with pytest.raises(InputError, match="no horizontal component across the stroke"):
        swing_middle_point(
            back, front, step_height_m=0.025, lateral_offset_m=0.037, outward_leg=(1, 0, 0)
        )


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"step_height_m": -0.01}, ParameterError, "step_height_m must be >= 0 m"),
        ({"lateral_offset_m": np.nan}, ParameterError, "lateral_offset_m must be a finite"),
        ({"middle_fraction": 1.0}, ParameterError, r"middle_fraction must be in \(0, 1\)"),
        ({"middle_velocity": "fast"}, InputError, "valid: paper, cartesian"),
        ({"middle_velocity": (1.0, 2.0)}, InputError, "3 finite joint velocities"),
        ({"branch": "elbow"}, InputError, "valid: knee_up, knee_down"),
    ],
)
def test_swing_params_are_checked(kwargs, error, message):
    with pytest.raises(error, match=message):
        SwingParams(**kwargs)


def test_swing_errors(kinematics):
    kin = kinematics[0]
    back, front = _back_front(kin)
    with pytest.raises(TrajectoryError, match=r"in \[0, 3\] s after lift-off"):
        plan_swing(kin, back, front, SWING_S, [3.5])
    with pytest.raises(ParameterError, match="duration_s must be a finite number > 0 s"):
        plan_swing(kin, back, front, 0.0, [0.0])
    with pytest.raises(InputError, match=r"p_lift_leg must have shape \(3,\)"):
        plan_swing(kin, back[:2], front, SWING_S, [0.0])
    with pytest.raises(UnreachableTarget, match="beyond its reach"):
        plan_swing(kin, back, [0.0, 0.5, -0.14], SWING_S, [0.0])
    with pytest.raises(UnreachableTarget, match=r"at t = 1\.5000 s"):
        plan_swing(
            kin, back, front, SWING_S, [0.0, 1.5], SwingParams(lateral_offset_m=0.2),
            space="cartesian",
        )
    with pytest.raises(InputError, match="unknown swing space 'foot'; valid: joint, cartesian"):
        plan_swing(kin, back, front, SWING_S, [0.0], space="foot")
    with pytest.raises(InputError, match="a joint-space swing takes it from params"):
        plan_swing(kin, back, front, SWING_S, [0.0], v_middle_leg=[0.1, 0.0, 0.0])


def test_singular_jacobian_is_reported(kinematics):
    kin = kinematics[0]
    stretched = kin.fk(np.radians([90.0, 0.0, 0.0]))  # femur and tibia in line
    params = SwingParams(step_height_m=0.0, lateral_offset_m=0.0, middle_velocity="cartesian")
    with pytest.raises(TrajectoryError, match="Jacobian is singular"):
        plan_swing(kin, stretched, stretched, SWING_S, [0.0], params)


# ----------------------------------------------------------------------------- support
@pytest.fixture()
def paper_body():
    profile = TrapezoidalProfile(stroke_m=0.14, phase_duration_s=3.0, peak_speed_mps=0.056)
    return BodyMotion(profile, BODY_HEIGHT_M)


def _foothold(kin, body):
    """World foothold with the foot at x = +0.07 in the leg frame at t = 0."""
    front = _back_front(kin)[1]
    return body.at(0.0).position_world[0] + kin.leg_to_body(front)


@pytest.mark.parametrize("i", LEGS)
def test_exact_support_keeps_the_foot_fixed_in_the_world(kinematics, paper_body, i):
    kin = kinematics[i]
    t = np.linspace(0.0, 3.0, 121)
    foothold = _foothold(kin, paper_body)
    assert foothold[2] == pytest.approx(0.0, abs=1e-12)  # on the ground
    support = plan_support_exact(kin, t, foothold, paper_body)
    body = paper_body.at(t).position_world
    np.testing.assert_allclose(
        body + kin.fk_body(support.q), np.tile(foothold, (121, 1)), atol=1e-12
    )
    assert support.foot_error_m.max() < 1e-12
    # ends at x = -0.07 in the leg frame: the stroke
    np.testing.assert_allclose(support.foot_leg[-1], _back_front(kin)[0], atol=1e-12)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_exact_support_derivatives(kinematics, paper_body, i):
    kin = kinematics[i]
    foothold = _foothold(kin, paper_body)
    t = np.linspace(0.02, 2.98, 75)
    t = t[(np.abs(t - 0.5) > 1e-3) & (np.abs(t - 2.5) > 1e-3)]  # the trapezoid's kinks

    def at(tt):
        return plan_support_exact(kin, tt, foothold, paper_body)

    support = at(t)
    np.testing.assert_allclose(support.qd, _central_difference(lambda x: at(x).q, t), atol=1e-8)
    np.testing.assert_allclose(support.qdd, _central_difference(lambda x: at(x).qd, t), atol=1e-6)
    # foot velocity is minus the body velocity
    foot_velocity = np.einsum("nij,nj->ni", kin.jacobian(support.q), support.qd)
    np.testing.assert_allclose(foot_velocity, -paper_body.at(t).velocity_world, atol=1e-12)


def test_paper_support_reproduces_table4(kinematics, paper_body):
    kin = kinematics[0]
    t = np.linspace(0.0, 3.0, 301)
    foothold = _foothold(kin, paper_body)
    support = plan_support_paper(kin, t, foothold, paper_body, touchdown_s=0.0, duration_s=3.0)
    assert support.coeffs.shape == (3, 7)
    np.testing.assert_allclose(np.diff(support.fit_t_s), 0.1)  # 30 intervals over 3 s
    q_table4 = np.stack([npoly.polyval(t, c) for c in PAPER_TABLE4_DEG], axis=1)
    exact = plan_support_exact(kin, t, foothold, paper_body)
    # the printed table is off from exact IK by up to 1.72 deg (joint 2 at t = 3 s)
    assert np.abs(q_table4 - np.degrees(exact.q)).max() == pytest.approx(1.72, abs=0.01)
    # hexdyn's degree-6 fit stays within 0.11 deg of exact IK; the foot slips < 0.5 mm
    assert np.degrees(np.abs(support.q - exact.q)).max() < 0.11
    assert support.foot_error_m.max() < 5e-4
    # and within the table's own error of Table 4
    assert np.abs(q_table4 - np.degrees(support.q)).max() < 1.75
    # the fit's residuals are what they claim to be
    q_fit_points = plan_support_exact(kin, support.fit_t_s, foothold, paper_body).q
    np.testing.assert_allclose(
        support.fit_residuals, q_fit_points - polyval(support.coeffs, support.fit_t_s), atol=1e-12
    )


def test_degree_5_does_not_look_like_table4(kinematics, paper_body):
    kin = kinematics[0]
    foothold = _foothold(kin, paper_body)
    kwargs = {"touchdown_s": 0.0, "duration_s": 3.0}
    d6 = plan_support_paper(kin, [0.0], foothold, paper_body, degree=6, **kwargs)
    d5 = plan_support_paper(kin, [0.0], foothold, paper_body, degree=5, **kwargs)
    table = np.radians(PAPER_TABLE4_DEG)
    # joint 2's c_21 is -0.24 deg/s in the table
    assert abs(np.degrees(d6.coeffs[1, 1] - table[1, 1])) < 0.05
    assert abs(np.degrees(d5.coeffs[1, 1] - table[1, 1])) > 0.5


def test_paper_support_with_a_later_touchdown(kinematics, paper_body):
    kin = kinematics[1]
    # leg 2 supports during [3, 6) in the tripod; its foothold is placed at t = 3 s
    foothold = paper_body.at(3.0).position_world[0] + kin.leg_to_body(_back_front(kin)[1])
    t = np.linspace(3.0, 6.0, 31)
    support = plan_support_paper(kin, t, foothold, paper_body, touchdown_s=3.0, duration_s=3.0)
    exact = plan_support_exact(kin, t, foothold, paper_body)
    assert np.degrees(np.abs(support.q - exact.q)).max() < 0.11


def test_support_errors(kinematics, paper_body):
    kin = kinematics[0]
    foothold = _foothold(kin, paper_body)
    with pytest.raises(TrajectoryError, match=r"must lie in \[0, 3\] s"):
        plan_support_paper(kin, [3.5], foothold, paper_body, touchdown_s=0.0, duration_s=3.0)
    with pytest.raises(TrajectoryError, match="at least 7 distinct sample times"):
        plan_support_paper(
            kin, [0.0], foothold, paper_body, touchdown_s=0.0, duration_s=3.0, n_points=5
        )
    with pytest.raises(ParameterError, match="n_points must be an integer >= 2"):
        plan_support_paper(
            kin, [0.0], foothold, paper_body, touchdown_s=0.0, duration_s=3.0, n_points=1
        )
    with pytest.raises(InputError, match=r"foot_world must have shape \(3,\)"):
        plan_support_exact(kin, [0.0], foothold[:2], paper_body)
    # the body walks on: at t = 5 s it is 0.238 m ahead, the foot 0.168 m behind the hip
    behind = r"\(-0\.1680, 0\.1930, -0\.1400\) m \(leg frame\) at t = 5\.0000 s"
    with pytest.raises(UnreachableTarget, match=behind):
        plan_support_exact(kin, np.linspace(0.0, 6.0, 7), foothold, paper_body)


def test_body_motion_is_checked():
    profile = ConstantVelocityProfile(stroke_m=0.14, phase_duration_s=3.0)
    with pytest.raises(ParameterError, match="height_m must be a finite number"):
        BodyMotion(profile, float("inf"))
    with pytest.raises(InputError, match="profile must be a BodyProfile"):
        BodyMotion("trapezoid", 0.13)


# ----------------------------------------------------------------------------- tables
def test_coefficient_tables_in_the_papers_layout(robot):
    tables = coefficient_tables(robot)
    assert tables.swing_deg.shape == (3, 6)
    assert tables.support_deg.shape == (3, 7)
    assert (tables.swing_time_s, tables.support_time_s) == (3.0, 3.0)
    # the six conditions of each quintic: Table 3's recovered angles (rounded) and velocities
    start, middle, end = (tables.swing_conditions_deg[:, k] for k in range(3))
    np.testing.assert_allclose(start[:, 0], BC_START[0], atol=0.07)
    np.testing.assert_allclose(middle[:, 0], BC_MIDDLE[0], atol=0.005)
    np.testing.assert_allclose(end[:, 0], BC_END[0], atol=0.07)
    np.testing.assert_allclose(middle[:, 1], BC_MIDDLE[1], atol=1e-9)
    np.testing.assert_allclose(start[:, 1], 0.0, atol=1e-9)
    np.testing.assert_allclose(end[:, 1], 0.0, atol=1e-9)
    # Table 4: joint 1 is odd about mid-support, so its t^6 term vanishes (printed 0.0)
    assert tables.support_deg[0, 6] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(tables.support_deg, PAPER_TABLE4_DEG, rtol=0.13, atol=0.35)
    assert np.all(tables.support_fit_max_residual_deg < 0.11)
    rows = tables.rows()
    assert rows[0] == ["table", "joint", "coefficient", "hexdyn_deg", "paper_deg"]
    assert len(rows) == 1 + 18 + 21
    assert rows[1][:3] == ["swing", 1, 0] and rows[1][4] == 110.0
    text = tables.to_text()
    assert "Table 3" in text and "Table 4" in text and "5.926" in text


def test_coefficient_tables_of_a_right_leg_are_mirrored(robot):
    left = coefficient_tables(robot, leg_number=1)
    right = coefficient_tables(robot, leg_number=2)
    assert right.mirrored and not left.mirrored
    np.testing.assert_allclose(right.swing_deg, -left.swing_deg, atol=1e-9)
    np.testing.assert_allclose(right.support_deg, -left.support_deg, atol=1e-9)
    np.testing.assert_allclose(right.paper_support_deg, -PAPER_TABLE4_DEG)


def test_coefficient_tables_of_another_degree_have_no_paper_column(robot):
    tables = coefficient_tables(robot, degree=5)
    assert tables.support_deg.shape == (3, 6)
    support_rows = [r for r in tables.rows()[1:] if r[0] == "support"]
    assert all(r[4] is None for r in support_rows)
    with pytest.raises(ParameterError, match="foot_z_m"):
        coefficient_tables(robot, foot_z_m=0.0)


def test_printed_table_4_error_against_exact_ik_is_reported(kinematics):
    from hexdyn.trajectory import coefficient_tables
    from hexdyn.trajectory.tables import PAPER_TABLE4_DEG

    tables = coefficient_tables()
    # an independent check at lift-off (t = 3 s): the foot at the back of the stroke
    exact = np.degrees(kinematics[0].ik([-0.07, 0.193, -0.14]))
    printed = PAPER_TABLE4_DEG @ (3.0 ** np.arange(7))
    assert abs(printed[1] - exact[1]) == pytest.approx(1.72, abs=0.01)
    assert tables.paper_support_error_deg[1] >= abs(printed[1] - exact[1]) - 1e-9
    # the printed Table 3 ends the swing at its a_j0 + ... at 3 s; Table 4 starts at c_j0
    table3_end = tables.paper_swing_deg @ (3.0 ** np.arange(6))
    np.testing.assert_allclose(
        tables.paper_join_jumps_deg[0], PAPER_TABLE4_DEG[:, 0] - table3_end, atol=1e-12
    )
    text = tables.to_text()
    assert "the printed Table 4 against exact IK" in text and "1 paper" in text


def test_tables_of_another_walk_leave_the_paper_out():
    from hexdyn.trajectory import coefficient_tables

    tables = coefficient_tables(stroke_m=0.10, compare_with_paper=False)
    assert "paper" not in tables.to_text()
    assert all(row[4] is None for row in tables.rows()[1:])


def test_a_peak_speed_that_cannot_cover_the_stroke_names_the_fixes():
    tripod = GAITS[6]["tripod"]
    # 0.14 m in the 1.5 s phases of a 3 s tripod cycle needs more than 0.14 / 1.5 m/s
    with pytest.raises(TrajectoryError, match=r"needs a peak speed in \(0\.0933333") as info:
        body_profile_for_gait(tripod, 3.0, 0.14, peak_speed_mps=0.056)
    assert "peak_speed_mps=None" in str(info.value) and "(1/6)" in str(info.value)
    # the paper's ramp share instead: peak (T_p - T_p / 6) = stroke, T_p = 1.5 s: 0.14 / 1.25
    fitted = body_profile_for_gait(tripod, 3.0, 0.14)
    assert fitted.velocity(np.linspace(0.0, 3.0, 301)).max() == pytest.approx(0.14 / 1.25)
