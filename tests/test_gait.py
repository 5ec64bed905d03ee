"""Gaits as data: schedules, validation, built-ins."""

from __future__ import annotations

import dataclasses
import itertools
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from hexdyn.errors import GaitError, InputError, ParameterError
from hexdyn.gait import GAITS, GaitPattern, gait_by_name

CYCLE_S = 6.0  # the paper's cycle time

# Leg numbers of the paper (1 FL, 2 FR, 3 ML, 4 MR, 5 RL, 6 RR) -> 0-based indices.
TRIPOD_A = {1, 4, 5}
TRIPOD_B = {2, 3, 6}

ALL_GAITS = [(n, name) for n, table in GAITS.items() for name in table]


def _indices(numbers):
    return sorted(n - 1 for n in numbers)


def _dense_times(cycles=2, per_cycle=1200, period=CYCLE_S):
    """Sample times k * dt (floating point, as a user would compute them)."""
    dt = period / per_cycle
    return np.arange(cycles * per_cycle + 1) * dt


def _event_times(gait, period=CYCLE_S, cycles=2):
    """Every lift-off and touchdown instant in the first cycles, computed from the offsets."""
    offs = np.array(gait.phase_offsets)
    events = np.concatenate([offs, (offs + 1.0 - gait.duty_factor) % 1.0])
    return np.concatenate([(events + k) * period for k in range(cycles)])


# ----------------------------------------------------------------------------- the tripod
def test_tripod_first_half_cycle_has_legs_1_4_5_down():
    tripod = gait_by_name("tripod")
    t = np.linspace(0.0, 3.0, 301)[:-1]  # [0, 3)
    contact = tripod.contact(t, CYCLE_S)
    assert np.all(contact[:, _indices(TRIPOD_A)])
    assert not np.any(contact[:, _indices(TRIPOD_B)])


def test_tripod_second_half_cycle_has_legs_2_3_6_down():
    tripod = gait_by_name("tripod")
    t = np.linspace(3.0, 6.0, 301)[:-1]  # [3, 6)
    contact = tripod.contact(t, CYCLE_S)
    assert np.all(contact[:, _indices(TRIPOD_B)])
    assert not np.any(contact[:, _indices(TRIPOD_A)])


@pytest.mark.parametrize("t_s", [0.0, 3.0, 6.0, 9.0, 12.0, 300 * 0.01, 0.1 * 30, 1 / 3 * 9])
def test_tripod_switching_instants_have_exactly_three_feet_down(t_s):
    tripod = gait_by_name("tripod")
    contact = tripod.contact([t_s], CYCLE_S)[0]
    assert contact.sum() == 3
    half = round(t_s / 3.0) % 2  # 0: legs 1, 4, 5 take over; 1: legs 2, 3, 6
    expected = TRIPOD_A if half == 0 else TRIPOD_B
    assert set(np.flatnonzero(contact) + 1) == expected


def test_tripod_has_exactly_three_feet_down_at_every_instant(rng):
    tripod = gait_by_name("tripod")
    t = np.concatenate(
        [_dense_times(cycles=3), _event_times(tripod, cycles=3), rng.uniform(-20, 20, 500)]
    )
    counts = tripod.support_count(t, CYCLE_S)
    np.testing.assert_array_equal(counts, 3)


def test_tripod_support_phases_are_the_papers():
    phases = gait_by_name("tripod").support_phases(CYCLE_S)
    assert [(p.start_s, p.end_s) for p in phases] == [(0.0, 3.0), (3.0, 6.0)]
    assert [set(np.array(p.support_legs) + 1) for p in phases] == [TRIPOD_A, TRIPOD_B]


def test_tripod_intervals():
    tripod = gait_by_name("tripod")
    assert tripod.swing_interval(1, CYCLE_S) == (0.0, 3.0)  # leg 2
    assert tripod.swing_interval(0, CYCLE_S) == (3.0, 6.0)  # leg 1
    assert tripod.support_interval(0, CYCLE_S) == (0.0, 3.0)
    assert tripod.support_interval(1, CYCLE_S) == (3.0, 6.0)
    assert tripod.swing_duration_s(CYCLE_S) == 3.0
    assert tripod.support_duration_s(CYCLE_S) == 3.0


# ----------------------------------------------------------------------------- the others
def test_wave_never_has_fewer_than_five_feet_down(rng):
    wave = gait_by_name("wave")
    t = np.concatenate([_dense_times(), _event_times(wave), rng.uniform(0, 60, 500)])
    assert wave.support_count(t, CYCLE_S).min() >= 5
    assert wave.min_support_count == 5


def test_wave_moves_back_to_front_on_each_side():
    wave = gait_by_name("wave")
    lift = np.array(wave.phase_offsets)
    left, right = lift[[4, 2, 0]], lift[[5, 3, 1]]  # rear, middle, front
    assert np.all(np.diff(left) > 0) and np.all(np.diff(right) > 0)
    assert right[0] > left[-1]  # the whole left side first


def test_wave_swings_one_leg_at_a_time():
    wave = gait_by_name("wave")
    swinging = ~wave.contact(_dense_times(), CYCLE_S)
    np.testing.assert_array_equal(swinging.sum(axis=1), 1)


def test_tetrapod_swings_two_legs_at_a_time():
    tetrapod = gait_by_name("tetrapod")
    assert tetrapod.duty_factor == pytest.approx(2 / 3)
    swinging = ~tetrapod.contact(_dense_times(), CYCLE_S)
    np.testing.assert_array_equal(swinging.sum(axis=1), 2)


def test_ripple_lifts_off_every_sixth_of_a_cycle_with_sides_half_a_cycle_apart():
    ripple = gait_by_name("ripple")
    assert ripple.duty_factor == 0.75
    np.testing.assert_allclose(np.diff(ripple.lift_off_phases), 1 / 6, atol=1e-12)
    lift = np.array(ripple.phase_offsets)
    np.testing.assert_allclose((lift[[1, 3, 5]] - lift[[0, 2, 4]]) % 1.0, 0.5, atol=1e-12)
    assert ripple.min_support_count == 4


@pytest.mark.parametrize(
    ("name", "pairs"),
    [("trot", [{0, 3}, {1, 2}]), ("pace", [{0, 2}, {1, 3}])],
)
def test_quadruped_pairs(name, pairs):
    gait = gait_by_name(name, n_legs=4)
    swinging = ~gait.contact(_dense_times(), CYCLE_S)
    observed = {frozenset(np.flatnonzero(row)) for row in swinging}
    assert observed == {frozenset(p) for p in pairs}
    assert gait.min_support == 2


def test_crawl_swings_one_leg_at_a_time():
    crawl = gait_by_name("crawl", n_legs=4)
    swinging = ~crawl.contact(_dense_times(), CYCLE_S)
    np.testing.assert_array_equal(swinging.sum(axis=1), 1)
    assert crawl.min_support == 3


# ----------------------------------------------------------------------------- every gait
@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_every_leg_swings_exactly_once_per_cycle(n_legs, name):
    gait = gait_by_name(name, n_legs)
    per_cycle = 1200
    t = _dense_times(cycles=1, per_cycle=per_cycle)[:-1]
    contact = gait.contact(t, CYCLE_S)
    lift_offs = np.roll(contact, 1, axis=0) & ~contact  # support -> swing, cyclically
    np.testing.assert_array_equal(lift_offs.sum(axis=0), 1)
    # and for (1 - beta) of the cycle, to the sampling resolution
    np.testing.assert_allclose(
        (~contact).mean(axis=0), 1.0 - gait.duty_factor, atol=1.0 / per_cycle
    )


@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_min_support_holds_at_every_instant(n_legs, name, rng):
    gait = gait_by_name(name, n_legs)
    t = np.concatenate([_dense_times(), _event_times(gait), rng.uniform(-30, 30, 300)])
    assert gait.support_count(t, CYCLE_S).min() >= gait.min_support
    assert gait.support_count(t, CYCLE_S).min() == gait.min_support_count


@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_swing_interval_matches_contact(n_legs, name):
    gait = gait_by_name(name, n_legs)
    for leg in range(gait.n_legs):
        lift, touch = gait.swing_interval(leg, CYCLE_S)
        assert 0.0 <= lift < CYCLE_S
        assert touch - lift == pytest.approx((1 - gait.duty_factor) * CYCLE_S)
        inside = np.linspace(lift, touch, 50, endpoint=False)
        assert not np.any(gait.contact(inside, CYCLE_S)[:, leg])
        assert gait.contact([lift - 1e-6, touch, touch + 1e-6], CYCLE_S)[:, leg].all()
        down, up = gait.support_interval(leg, CYCLE_S)
        assert up - down == pytest.approx(gait.duty_factor * CYCLE_S)
        wrapped = (down - touch) % CYCLE_S  # support starts at touchdown, modulo a cycle
        assert min(wrapped, CYCLE_S - wrapped) < 1e-9


@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_leg_phase_against_brute_force(n_legs, name, rng):
    gait = gait_by_name(name, n_legs)
    t = rng.uniform(-13.0, 25.0, 200)
    phase = gait.leg_phase(t, CYCLE_S)
    swing_s = (1 - gait.duty_factor) * CYCLE_S
    for leg, offset in enumerate(gait.phase_offsets):
        lift_offs = (np.arange(-5, 7) + offset) * CYCLE_S
        for j, tj in enumerate(t):
            last = lift_offs[lift_offs <= tj].max()
            swinging = tj < last + swing_s
            assert phase.in_support[j, leg] == (not swinging)
            since = tj - last if swinging else tj - last - swing_s
            assert phase.time_in_phase_s[j, leg] == pytest.approx(since, abs=1e-9)
            assert phase.phase_duration_s[j, leg] == pytest.approx(
                swing_s if swinging else CYCLE_S - swing_s
            )
            assert phase.cycle_index[j, leg] == round((last / CYCLE_S) - offset)
    assert np.all((phase.fraction >= 0) & (phase.fraction < 1))


@pytest.mark.parametrize(("n_legs", "name"), ALL_GAITS)
def test_support_phases_tile_the_cycle(n_legs, name):
    gait = gait_by_name(name, n_legs)
    phases = gait.support_phases(CYCLE_S)
    assert phases[0].start_s == 0.0
    assert phases[-1].end_s == pytest.approx(CYCLE_S)
    for a, b in itertools.pairwise(phases):
        assert a.end_s == pytest.approx(b.start_s)
        assert a.support_legs != b.support_legs
    for p in phases:
        mid = gait.contact([(p.start_s + p.end_s) / 2], CYCLE_S)[0]
        assert tuple(np.flatnonzero(mid)) == p.support_legs


# ----------------------------------------------------------------------------- construction
def test_pattern_is_frozen_and_normalises_offsets():
    gait = GaitPattern("custom", 0.5, np.array([0.5, 0.0, 0.0, 0.5, 0.5, 0.0]))
    assert gait.phase_offsets == (0.5, 0.0, 0.0, 0.5, 0.5, 0.0)
    assert all(type(o) is float for o in gait.phase_offsets)
    assert gait == GaitPattern("custom", 0.5, (0.5, 0, 0, 0.5, 0.5, 0))
    assert hash(gait) == hash(GaitPattern("custom", 0.5, (0.5, 0, 0, 0.5, 0.5, 0)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        gait.duty_factor = 0.6  # type: ignore[misc]


def test_a_flight_phase_is_allowed_with_min_support_zero():
    bound = GaitPattern("bound", 0.4, (0.0, 0.0, 0.5, 0.5), min_support=0)
    assert bound.min_support_count == 0


def test_gait_by_name_is_case_insensitive():
    assert gait_by_name(" Tripod ") is gait_by_name("tripod")


@pytest.mark.parametrize("duty", [0.0, 1.0, 1.2, -0.1, float("nan"), "half"])
def test_bad_duty_factor_lists_the_valid_range(duty):
    with pytest.raises(GaitError, match=r"duty factor .* \(0, 1\)"):
        GaitPattern("bad", duty, (0.5, 0.0, 0.0, 0.5, 0.5, 0.0))


@pytest.mark.parametrize("offset", [1.0, -0.25, float("inf")])
def test_bad_offset_lists_the_valid_range(offset):
    with pytest.raises(GaitError, match=r"leg index 2 .* \[0, 1\)"):
        GaitPattern("bad", 0.5, (0.5, 0.0, offset, 0.5, 0.5, 0.0))


def test_empty_offsets_raise():
    with pytest.raises(GaitError, match="non-empty 1-D"):
        GaitPattern("bad", 0.5, ())


@pytest.mark.parametrize("min_support", [7, -1, 2.5, True])
def test_bad_min_support_raises(min_support):
    with pytest.raises(GaitError, match=r"min_support must be an integer in \[0, 6\]"):
        GaitPattern("bad", 0.5, (0.5, 0.0, 0.0, 0.5, 0.5, 0.0), min_support=min_support)


def test_too_few_feet_down_names_the_phase_interval():
    # legs 0-3 swing together during the first half: only two feet down on [0, 0.5)
    with pytest.raises(
        GaitError, match=r"phase interval\(s\) \[0, 0\.5\) \(down to 2 in support\)"
    ):
        GaitPattern("bad", 0.5, (0.0, 0.0, 0.0, 0.0, 0.5, 0.5))


def test_too_few_feet_down_lists_every_bad_interval():
    # duty 0.4 tripod: both tripods in the air on [0, 0.1) and [0.5, 0.6)
    with pytest.raises(GaitError, match=r"\[0, 0\.1\) .*\[0\.5, 0\.6\)"):
        GaitPattern("bad", 0.4, (0.5, 0.0, 0.0, 0.5, 0.5, 0.0))


def test_unknown_gait_lists_the_choices_for_that_leg_count():
    with pytest.raises(GaitError, match="valid choices: tripod, tetrapod, ripple, wave"):
        gait_by_name("gallop")
    with pytest.raises(GaitError, match="valid choices: trot, pace, crawl"):
        gait_by_name("tripod", n_legs=4)
    with pytest.raises(GaitError, match="unknown gait"):
        gait_by_name(["tripod"])  # type: ignore[arg-type]


def test_unsupported_leg_count_lists_the_supported_ones():
    with pytest.raises(GaitError, match="built-in gaits exist for 4, 6 legs"):
        gait_by_name("tripod", n_legs=8)


@pytest.mark.parametrize("cycle", [0.0, -6.0, float("nan"), float("inf")])
def test_bad_cycle_time_raises(cycle):
    message = r"cycle_time_s must be a finite number > 0 s \(the gait cycle time\)"
    with pytest.raises(ParameterError, match=message):
        gait_by_name("tripod").contact([0.0], cycle)


def test_bad_times_raise():
    tripod = gait_by_name("tripod")
    with pytest.raises(InputError, match="finite"):
        tripod.contact([0.0, np.nan], CYCLE_S)
    with pytest.raises(InputError, match="1-D"):
        tripod.contact(np.zeros((2, 2)), CYCLE_S)


@pytest.mark.parametrize("leg", [-1, 6, 1.0, True])
def test_bad_leg_index_lists_the_valid_range(leg):
    with pytest.raises(InputError, match=r"leg_index must be an integer in \[0, 5\]"):
        gait_by_name("tripod").swing_interval(leg, CYCLE_S)


def test_scalar_time_gives_one_row():
    assert gait_by_name("tripod").contact(1.0, CYCLE_S).shape == (1, 6)


def test_the_gait_table_in_the_docs_matches_the_built_ins():
    doc = Path(__file__).resolve().parents[1] / "docs" / "gaits.md"
    rows = [
        line.split("|")[1:-1]
        for line in doc.read_text(encoding="utf-8").splitlines()
        if line.startswith("| ") and line.split("|")[1].strip() in GAITS[6]
    ]
    assert sorted(r[0].strip() for r in rows) == sorted(GAITS[6])
    for cells in rows:
        gait = GAITS[6][cells[0].strip()]
        values = [float(Fraction(c.strip())) for c in cells[1:8]]
        assert gait.duty_factor == pytest.approx(values[0])
        np.testing.assert_allclose(gait.phase_offsets, values[1:], atol=1e-12)
