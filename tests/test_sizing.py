"""Actuator sizing: formulas by hand, the paper's hexapod with AX-12A, suggest, iterate."""

from __future__ import annotations

import json
import math
import sys
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

import hexdyn
from hexdyn.cli import main
from hexdyn.errors import InputError
from hexdyn.model import example_robot_urdf, load_robot
from hexdyn.sizing import (
    Actuator,
    SizingError,
    catalog,
    iterate,
    joint_groups,
    robot_with_armature,
    robot_with_masses,
    size,
    suggest,
)
from hexdyn.sizing.catalog import default_catalog_path
from hexdyn.sizing.checks import distance_walked_m

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def make_actuator(**changes):
    values = dict(
        name="test", stall_torque_Nm=4.0, rated_torque_Nm=1.5, no_load_speed_rad_s=10.0,
        voltage_V=10.0, torque_constant_Nm_per_A=2.0, resistance_ohm=None, mass_kg=0.1,
        gear_ratio=None, rotor_inertia_kgm2=None, source="test values",
    )
    values.update(changes)
    return Actuator(**values)


class FakeResult:
    """The parts of a GaitAnalysis that sizing reads: two joints of one leg, four samples."""

    def __init__(self, tau, speed, base_speed_mps=0.5, rate_hz=10.0):
        self.tau = np.asarray(tau, dtype=float)
        self.joint_velocities = np.asarray(speed, dtype=float)
        n = len(self.tau)
        self.t = np.arange(n) / rate_hz
        self.n_samples = n
        self.rate_hz = rate_hz
        self.cycle_time_s = n / rate_hz
        self.q = np.zeros((n, 9))
        self.q[:, 6] = 1.0  # base upright, facing +x
        self.v = np.zeros((n, 8))
        self.v[:, 0] = base_speed_mps
        self.contact = np.array([[True], [True], [False], [False]])[:n]
        self.joint_names = ("j1", "j2")
        self.joint_leg_index = np.array([0, 0])
        leg = SimpleNamespace(number=1, joint_names=("j1", "j2"), n_joints=2)
        self.robot = SimpleNamespace(
            legs=(leg,), floating_base=True, total_mass_kg=2.0,
            gravity_world=np.array([0.0, 0.0, -10.0]), joint_names=("j1", "j2"),
        )


TAU = [[1.0, 0.5], [-1.0, 0.5], [2.0, 0.5], [0.0, 0.5]]
SPEED = [[0.0, 1.0], [2.0, 1.0], [-1.0, 1.0], [0.0, 1.0]]


# ------------------------------------------------------------------ formulas by hand
def test_checks_and_energy_match_a_hand_computation():
    # stall 4 N m, no-load 10 rad/s, k_t 2 N m/A, 10 V: R = V / I_stall = 10 / 2 = 5 ohm
    report = size(FakeResult(TAU, SPEED), make_actuator(), safety_factor=1.5)
    j1, j2 = report.joints
    # j1: available 4 (1 - |w|/10) = 4, 3.2, 3.6, 4; needed 1.5 |tau| = 1.5, 1.5, 3, 0
    assert j1.torque_speed_ok
    assert j1.margin_Nm == pytest.approx(0.6)
    assert j1.worst_time_s == pytest.approx(0.2)
    assert j1.worst_phase == "swing" and j1.worst_leg == 1
    # RMS = sqrt((1 + 1 + 4 + 0) / 4); 1.5 * 1.2247 = 1.837 > rated 1.5
    assert j1.rms_torque_Nm == pytest.approx(math.sqrt(1.5))
    assert j1.thermal_ok is False and not j1.ok
    assert j1.thermal_margin_Nm == pytest.approx(1.5 - 1.5 * math.sqrt(1.5))
    assert j1.peak_power_W == pytest.approx(2.0)
    # j2: 1.5 * 0.5 = 0.75 against 3.6 at 1 rad/s; RMS 0.5, 0.75 <= 1.5
    assert j2.ok and j2.margin_Nm == pytest.approx(2.85)
    # power tau w + (tau/2)^2 5: j1 1.25, -0.75, 3, 0; j2 0.8125 each; dt 0.1 s
    assert j1.electrical_energy_J == pytest.approx(0.1 * (1.25 + 3.0))
    assert j2.electrical_energy_J == pytest.approx(0.1 * 4 * 0.8125)
    assert report.electrical_energy_J == pytest.approx(0.425 + 0.325)
    assert report.mechanical_energy_J == pytest.approx(0.1 * 4 * 0.5)
    assert report.duration_s == pytest.approx(0.4)
    assert report.mean_electrical_power_W == pytest.approx(0.75 / 0.4)
    assert report.distance_m == pytest.approx(0.5 * 0.4)
    assert report.cost_of_transport == pytest.approx(0.75 / (2.0 * 10.0 * 0.2))
    assert report.energy_per_cycle_J == pytest.approx(0.75)
    assert not report.passed and report.failing() == ["j1"]


def test_the_distance_is_the_world_displacement_not_the_swayed_path():
    result = FakeResult(TAU, SPEED, base_speed_mps=0.5)
    result.v[:, 1] = [0.3, -0.3, 0.3, -0.3]  # sideways sway, back where it started
    assert distance_walked_m(result) == pytest.approx(0.5 * 0.4)
    # rolled by 90 degrees: the base's y axis points up, so its y velocity is a climb
    result.q[:, 3], result.q[:, 6] = np.sin(np.pi / 4), np.cos(np.pi / 4)
    result.v[:, 1] = 0.3
    assert distance_walked_m(result) == pytest.approx(0.5 * 0.4)
    # yawed by 90 degrees: the base's x axis points along world y; the length is the same
    result.q[:, 3], result.q[:, 5] = 0.0, np.sin(np.pi / 4)
    result.v[:, 1] = 0.0
    assert distance_walked_m(result) == pytest.approx(0.5 * 0.4)


def test_the_trot_sway_of_solo12_is_not_counted_as_walking():
    robot = load_robot(example_robot_urdf("solo12"))
    result = hexdyn.analyze(robot, "trot", rate_hz=100)
    # the base's own start-to-end displacement, to the O(dt) of summing v dt over the samples
    forward = result.q[-1, :2] - result.q[0, :2] + result.v[-1, :2] / result.rate_hz
    assert distance_walked_m(result) == pytest.approx(np.linalg.norm(forward), rel=2e-3)
    swayed_path = np.sum(np.linalg.norm(result.v[:, :2], axis=1)) / result.rate_hz
    assert distance_walked_m(result) < 0.9 * swayed_path  # the sway is a fifth of the path


def test_regeneration_lets_joints_share_energy():
    report = size(FakeResult(TAU, SPEED), make_actuator(), regenerate=True)
    # no clipping: j1 1.25 - 0.75 + 3 + 0 = 3.5, j2 3.25
    assert report.electrical_energy_J == pytest.approx(0.1 * (3.5 + 3.25))
    assert report.joints[0].electrical_energy_J == pytest.approx(0.35)


def test_a_speed_above_no_load_fails_even_without_torque():
    report = size(FakeResult([[0.0, 0.0]] * 4, [[11.0, 0.0]] * 4), make_actuator())
    assert not report.joints[0].torque_speed_ok
    assert report.joints[0].margin_Nm == pytest.approx(4.0 * (1 - 1.1))
    assert report.joints[1].ok


def test_a_datasheet_resistance_is_used_and_no_rated_torque_is_not_checked():
    report = size(FakeResult(TAU, SPEED), make_actuator(resistance_ohm=1.0, rated_torque_Nm=None))
    j1 = report.joints[0]
    assert j1.thermal_ok is None and not j1.thermal_checked and j1.ok
    # power tau w + (tau/2)^2 1: 0 + 0.25, -2 + 0.25, -2 + 1, 0 -> clipped sum 0.25
    assert j1.electrical_energy_J == pytest.approx(0.025)
    assert any("thermal check not made" in note for note in report.notes)


# ------------------------------------------------------------------ the catalog
def shipped_records():
    """The shipped catalog's raw TOML tables (with the ``maker`` field the Actuator drops)."""
    return tomllib.loads(default_catalog_path().read_text(encoding="utf-8"))["actuator"]


def test_catalog_provenance_is_said_per_record():
    # the AX rated torques are 1/5 of stall (a guideline), the CubeMars output-side k_t is the
    # motor K_t times N: neither is a figure the maker prints, so the records say "derived";
    # records whose maker's document was not read say who transcribed it
    text = default_catalog_path().read_text(encoding="utf-8")
    assert "every value is the\n# maker's" not in text and "quoted" in text
    shipped = catalog()
    for name in ("AX-12A", "AX-18A"):
        record = shipped[name]
        assert record.rated_torque_Nm == pytest.approx(record.stall_torque_Nm / 5)
        assert "Rated torque derived, not stated by the maker" in record.source
    for name in ("AK80-9", "AK70-10"):
        assert "(derived: motor Kt x gear ratio)" in shipped[name].source
        assert "transcribed in" in shipped[name].source
    assert "verlab/cubemarsPyCAN" in shipped["AK80-9"].source
    assert "the PDF itself was not read" in shipped["MG996R"].source


def test_the_shipped_catalog_has_sourced_records_at_a_stated_voltage():
    records = catalog()
    assert len(records) >= 14
    for actuator in records.values():
        assert f"at {actuator.voltage_V:.1f} V" in actuator.source or (
            f"at {actuator.voltage_V:g} V" in actuator.source
        )
    ax12 = records["AX-12A"]
    assert ax12.stall_torque_Nm == 1.5 and ax12.voltage_V == 12.0
    assert ax12.no_load_speed_rad_s == pytest.approx(59 * 2 * math.pi / 60)
    assert ax12.torque_constant_Nm_per_A == pytest.approx(1.5 / 1.5)
    assert ax12.rotor_inertia_kgm2 is None and ax12.resistance_ohm is None


DOCUMENTS = ("e-Manual", "datasheet", "product page")


def test_every_shipped_record_names_its_maker_and_document():
    raw = shipped_records()
    assert {r["maker"] for r in raw} >= {"ROBOTIS", "TowerPro", "Hitec", "CubeMars"}
    for record in raw:
        source = record["source"]
        assert source.startswith(record["maker"]) or source.startswith(
            f"{record['maker']} e-Manual"
        ), record["name"]
        assert any(document in source for document in DOCUMENTS), record["name"]
        assert "http" in source, record["name"]  # where the document is


def test_every_shipped_field_is_positive_or_left_out():
    for actuator in catalog().values():
        for field in ("stall_torque_Nm", "no_load_speed_rad_s", "voltage_V", "mass_kg"):
            value = getattr(actuator, field)
            assert math.isfinite(value) and value > 0.0, (actuator.name, field)
        for field in ("rated_torque_Nm", "torque_constant_Nm_per_A", "resistance_ohm",
                      "gear_ratio", "rotor_inertia_kgm2"):
            value = getattr(actuator, field)
            assert value is None or (math.isfinite(value) and value > 0.0), (actuator.name, field)
        if actuator.rated_torque_Nm is not None:
            assert actuator.rated_torque_Nm <= actuator.stall_torque_Nm


KGF_CM_TO_NM = 0.0980665


def test_the_mg996r_record_converts_the_datasheets_own_figures():
    mg996r = catalog()["MG996R"]
    # the datasheet's 6 V column as the source quotes it: 11 kgf·cm, 0.14 s/60°, 2.5 A, 55 g
    for printed in ("11 kgf·cm at 6 V", "0.14 s/60° at 6 V", "2.5 A at 6 V", "55 g"):
        assert printed in mg996r.source
    assert mg996r.voltage_V == 6.0
    assert mg996r.stall_torque_Nm == pytest.approx(11 * KGF_CM_TO_NM, rel=1e-7)
    assert mg996r.no_load_speed_rad_s == pytest.approx((math.pi / 3) / 0.14, rel=1e-7)
    assert mg996r.torque_constant_Nm_per_A == pytest.approx(11 * KGF_CM_TO_NM / 2.5, rel=1e-7)
    assert mg996r.mass_kg == pytest.approx(0.055)
    assert mg996r.rated_torque_Nm is None and mg996r.gear_ratio is None


def test_the_hs311_record_converts_the_datasheets_own_figures():
    hs311 = catalog()["HS-311"]
    # the Hitec sheet's 4.8 V column as the source quotes it: 3.0 kg.cm, 0.19 s/60°, 700 mA, 43 g
    for printed in ("3.0 kg.cm (42 oz.in) at 4.8 V", "0.19 s/60° at 4.8 V", "700 mA at 4.8 V",
                    "weight 43 g"):
        assert printed in hs311.source
    assert hs311.voltage_V == 4.8
    assert hs311.stall_torque_Nm == pytest.approx(3.0 * KGF_CM_TO_NM, rel=1e-7)
    assert hs311.no_load_speed_rad_s == pytest.approx((math.pi / 3) / 0.19, rel=1e-7)
    assert hs311.torque_constant_Nm_per_A == pytest.approx(3.0 * KGF_CM_TO_NM / 0.7, rel=1e-7)
    # the DC-motor line's own resistance: 4.8 V over the 0.7 A stall current
    assert hs311.terminal_resistance_ohm == pytest.approx(4.8 / 0.7)
    assert hs311.mass_kg == pytest.approx(0.043)
    for unknown in ("rated_torque_Nm", "gear_ratio", "resistance_ohm", "rotor_inertia_kgm2"):
        assert getattr(hs311, unknown) is None, unknown
    assert hs311.reflected_inertia_kgm2 is None


def test_two_maker_sourced_pwm_servos_are_shipped():
    makers = {r["name"]: r["maker"] for r in shipped_records()}
    assert makers["MG996R"] == "TowerPro" and makers["HS-311"] == "Hitec"


@pytest.mark.parametrize(
    ("name", "peak_Nm", "rated_Nm", "rpm", "kt_motor", "ratio", "inertia_gcm2", "grams"),
    [
        ("AK80-9", 22.0, 9.0, 570.0, 0.095, 9.0, 1118.3238, 490),
        ("AK70-10", 24.8, 8.3, 480.0, 0.123, 10.0, 753.4788, 621),
    ],
)
def test_the_cubemars_records_convert_the_makers_table(
    name, peak_Nm, rated_Nm, rpm, kt_motor, ratio, inertia_gcm2, grams
):
    motor = catalog()[name]
    for printed in (f"peak torque {peak_Nm:g} N.m", f"rated torque {rated_Nm:g} N.m",
                    f"no-load speed {rpm:g} rpm at 48 V", f"{kt_motor:g} N.m/A motor side",
                    f"reduction {ratio:g}:1", f"rotor inertia {inertia_gcm2} g·cm² motor side",
                    f"weight {grams} g"):
        assert printed in motor.source, printed
    assert motor.voltage_V == 48.0
    assert motor.stall_torque_Nm == peak_Nm and motor.rated_torque_Nm == rated_Nm
    assert motor.no_load_speed_rad_s == pytest.approx(rpm * 2 * math.pi / 60)
    # output-side torque constant: the motor's Kt times the gear ratio
    assert motor.torque_constant_Nm_per_A == pytest.approx(kt_motor * ratio)
    assert motor.gear_ratio == ratio
    assert motor.rotor_inertia_kgm2 == pytest.approx(inertia_gcm2 * 1e-7)
    assert motor.reflected_inertia_kgm2 == pytest.approx(inertia_gcm2 * 1e-7 * ratio**2)
    assert motor.mass_kg == pytest.approx(grams / 1000)


def test_a_catalog_record_without_a_field_is_named(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(
        '[[actuator]]\nname = "a"\nstall_torque_Nm = 1.0\nvoltage_V = 6.0\nmass_kg = 0.05\n'
        'no_load_speed_rpm = 60.0\nsource = "maker sheet"\n\n'
        '[[actuator]]\nname = "b"\nvoltage_V = 6.0\nmass_kg = 0.05\n'
        'no_load_speed_rpm = 60.0\nsource = "maker sheet"\n'
    )
    with pytest.raises(InputError, match=r"record 2 \('b'\): missing field 'stall_torque_Nm'"):
        catalog(path)


@pytest.mark.parametrize("value", ["0.0", "-2.0", "nan", '"big"'])
def test_a_catalog_value_that_is_not_positive_is_named(tmp_path, value):
    path = tmp_path / "mine.toml"
    path.write_text(
        f'[[actuator]]\nname = "servo"\nstall_torque_Nm = 1.0\nvoltage_V = 6.0\n'
        f'mass_kg = {value}\nno_load_speed_rpm = 60.0\nsource = "maker sheet"\n'
    )
    with pytest.raises(InputError, match=r"record 1 \('servo'\).*'mass_kg'") as caught:
        catalog(path)
    assert "\"mine.toml" not in str(caught.value)  # the record's label is quoted once
    assert str(caught.value).startswith("mine.toml: record 1 ('servo'): field 'mass_kg'")


@pytest.mark.parametrize(
    ("fields", "named"),
    [
        # 1.0 N m / 2.0 A = 0.5 N m/A, against 0.6 given
        ("stall_current_A = 2.0\ntorque_constant_Nm_per_A = 0.6\nno_load_speed_rpm = 60.0\n",
         "'torque_constant_Nm_per_A' and 'stall_current_A' conflict"),
        # 60 rev/min = 2 pi rad/s = 6.283, against 7.0 given
        ("no_load_speed_rpm = 60.0\nno_load_speed_rad_s = 7.0\n",
         "'no_load_speed_rad_s' and 'no_load_speed_rpm' conflict"),
    ],
)
def test_a_catalog_record_with_conflicting_fields_is_named(tmp_path, fields, named):
    path = tmp_path / "mine.toml"
    head = '[[actuator]]\nname = "servo"\nstall_torque_Nm = 1.0\nvoltage_V = 6.0\nmass_kg = 0.05\n'
    path.write_text(head + fields + 'source = "maker sheet"\n')
    with pytest.raises(InputError, match=r"record 1 \('servo'\): fields " + named):
        catalog(path)
    # the same quantity given twice, agreeing to the datasheet's rounding, is accepted
    path.write_text(
        head + "stall_current_A = 1.4\ntorque_constant_Nm_per_A = 0.714\n"
        "no_load_speed_rpm = 60.0\nno_load_speed_rad_s = 6.28\nsource = \"maker sheet\"\n"
    )
    servo = catalog(path)["servo"]
    assert servo.torque_constant_Nm_per_A == 0.714 and servo.no_load_speed_rad_s == 6.28


def test_torque_speed_picture_marks_each_joints_rms_against_the_rated_line(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from hexdyn.sizing.output import write_torque_speed_figures

    drawn = []
    monkeypatch.setattr(Figure, "savefig", lambda fig, *a, **k: drawn.append(fig))
    fake = FakeResult(TAU, SPEED)
    report = size(fake, make_actuator(), safety_factor=1.5)
    write_torque_speed_figures(report, joint_groups(fake.robot), tmp_path)
    assert len(drawn) == 2  # "joint 1" (j1) and "joint 2" (j2)
    ax = drawn[0].axes[0]
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert "1.5 x RMS tau per joint (thermal, vs rated)" in labels and "test rated" in labels
    (marker,) = [c for c in ax.collections if "RMS" in c.get_label()]
    # j1: RMS tau sqrt(1.5) -> 1.5 x 1.2247; RMS speed sqrt((0 + 4 + 1 + 0) / 4)
    np.testing.assert_allclose(
        marker.get_offsets(), [[math.sqrt(5 / 4), 1.5 * math.sqrt(1.5)]], rtol=1e-12
    )


def test_an_unknown_actuator_lists_the_catalog():
    result = FakeResult(TAU, SPEED)
    with pytest.raises(InputError) as info:
        size(result, "AX-99")
    assert "AX-99" in str(info.value)
    for name in ("AX-12A", "MX-64", "XM430-W350", "XH540-W270"):
        assert name in str(info.value)


def test_a_joint_without_an_actuator_is_named():
    with pytest.raises(InputError, match="joint 'j2' has no actuator"):
        size(FakeResult(TAU, SPEED), {"j1": make_actuator()})
    with pytest.raises(InputError, match="no joint 'knee'"):
        size(FakeResult(TAU, SPEED), {"j1": "AX-12A", "j2": "AX-12A", "knee": "AX-12A"})


def test_a_safety_factor_below_one_is_refused():
    with pytest.raises(InputError, match="safety_factor"):
        size(FakeResult(TAU, SPEED), make_actuator(), safety_factor=0.5)


# ------------------------------------------------------------------ the paper's hexapod
@pytest.fixture(scope="module")
def paper_result(robot):
    return hexdyn.analyze(robot, "tripod")


def test_ax12a_on_the_papers_hexapod_femurs_fail_coxae_and_tibiae_pass(paper_result):
    report = hexdyn.size(paper_result, "AX-12A")
    ax12 = catalog()["AX-12A"]
    # the expectation from the analysis's own summaries, not from the sizing code: a joint
    # surely fails where 1.5 x its peak |tau| exceeds the stall torque; it surely passes where
    # 1.5 x its peak |tau| stays under the line at its peak speed (worst of both at once)
    stats = {row["joint"]: row for row in paper_result.torque_stats()}
    for row in report.joints:
        peak, speed = stats[row.joint]["peak_abs"], stats[row.joint]["peak_speed"]
        surely_fails = 1.5 * peak > ax12.stall_torque_Nm
        surely_passes = 1.5 * peak <= ax12.stall_torque_Nm * (1 - speed / ax12.no_load_speed_rad_s)
        assert surely_fails or surely_passes
        assert row.torque_speed_ok == surely_passes
        thermal = 1.5 * stats[row.joint]["rms"] <= ax12.rated_torque_Nm
        assert row.thermal_ok == thermal
    failing = {row.joint for row in report.joints if not row.ok}
    assert failing == {name for name in paper_result.joint_names if "femur" in name}
    assert not report.passed


def test_suggest_passes_its_own_checks(paper_result):
    report = suggest(paper_result)
    assert report.passed
    again = size(paper_result, dict(report.actuators))
    assert again.passed and [r.margin_Nm for r in again.joints] == [
        r.margin_Nm for r in report.joints
    ]
    records = sorted(catalog().values(), key=lambda a: (a.mass_kg, a.name))
    for group, joints in joint_groups(paper_result.robot).items():
        chosen = report.actuators[joints[0]]
        assert all(report.actuators[j] is chosen for j in joints)
        for other in records[: records.index(chosen)]:  # every lighter one fails the group
            trial = size(paper_result, other)
            assert not all(r.ok for r in trial.joints if r.joint in joints), (group, other.name)
        if chosen.rated_torque_Nm is None:  # said so, with the lightest rated one that passes
            assert [n for n in report.notes if n.startswith(f"{group} joints: {chosen.name}")]


def test_suggest_says_where_the_thermal_check_was_not_made():
    # j1: RMS sqrt(1.5), 1.5 x 1.2247 = 1.84 N m of rated torque needed; peak 1.5 x 2 = 3 N m
    # at 1 rad/s against 4 (1 - 0.1) = 3.6. j2: 1.5 x 0.5 = 0.75 N m RMS.
    light = make_actuator(name="light", rated_torque_Nm=None, mass_kg=0.05)
    rated = make_actuator(name="rated", rated_torque_Nm=2.0, mass_kg=0.2)
    weak = make_actuator(name="weak", rated_torque_Nm=1.0, mass_kg=0.1)
    fake = FakeResult(TAU, SPEED)
    assert size(fake, light).passed  # the lighter one passes, without the thermal check
    said = "thermal not checked (no rated torque in the catalog record)"
    # the lightest that passes, and the lightest rated alternative named
    plain = suggest(fake, catalog={"light": light, "rated": rated})
    assert {a.name for a in plain.actuators.values()} == {"light"}
    assert all(not row.thermal_checked and row.thermal_note == said for row in plain.joints)
    assert [n for n in plain.notes
            if "joint 1 joints: light passes" in n and "is rated (200 g)" in n]
    # without the search for a rated alternative: the same choice, the note without the name
    quick = suggest(fake, catalog={"light": light, "rated": rated}, rated_alternatives=False)
    assert quick.actuators == plain.actuators
    assert [n for n in quick.notes if "joint 1 joints: light passes" in n]
    assert not [n for n in quick.notes if "rated (200 g)" in n]
    # require_rated: the rated one where it passes
    both = suggest(fake, catalog={"light": light, "rated": rated}, require_rated=True)
    assert {a.name for a in both.actuators.values()} == {"rated"}
    assert all(row.thermal_checked and row.thermal_note is None for row in both.joints)
    assert not any("thermal check was not made" in note for note in both.notes)
    # no rated actuator passes j1's group (1.84 > 1): the unrated one, said so
    fallback = suggest(fake, catalog={"light": light, "weak": weak}, require_rated=True)
    assert fallback.actuators["j1"].name == "light" and fallback.actuators["j2"].name == "weak"
    j1, j2 = fallback.joints
    assert not j1.thermal_checked and j1.thermal_ok is None and j1.ok and j2.thermal_checked
    assert [n for n in fallback.notes if "joint 1 joints: no catalog actuator with a rated" in n]
    assert not [n for n in fallback.notes if "joint 2 joints" in n]
    rows = fallback.to_dict()["joints"]
    assert rows[0]["thermal_note"] == said and rows[1]["thermal_note"] is None
    assert rows[0]["thermal_checked"] is False
    from hexdyn.sizing.output import report_table

    table = report_table(fallback).splitlines()
    assert table[1].startswith("j1") and said in table[1] and said not in table[2]


def test_the_iteration_converges_for_the_papers_hexapod(paper_result):
    iteration = iterate(paper_result)
    assert iteration.converged and iteration.report is not None and iteration.report.passed
    assert len(iteration.rounds) >= 2
    assert iteration.rounds[-1].choice == iteration.rounds[-2].choice
    # the final robot carries exactly the chosen actuators' masses on top of the base robot
    masses = sum(a.mass_kg for a in iteration.report.actuators.values())
    assert iteration.robot.total_mass_kg == pytest.approx(paper_result.robot.total_mass_kg + masses)
    first, last = iteration.rounds[0], iteration.rounds[-1]
    assert last.peak_torque_Nm["femur"] > first.peak_torque_Nm["femur"]


def test_masses_go_to_the_xacro_parameters_of_the_carrying_links(robot):
    masses = {name: 0.1 for name in robot.joint_names}
    heavier = robot_with_masses(robot, masses)

    def link_mass(r, name):
        return r.model.inertias[r.model.getJointId(name)].mass

    legs = robot.legs[0].joint_names
    # the coxa motor sits on the trunk, the femur motor on the coxa, the tibia motor on the femur
    assert link_mass(heavier, legs[0]) == pytest.approx(link_mass(robot, legs[0]) + 0.1)
    assert link_mass(heavier, legs[1]) == pytest.approx(link_mass(robot, legs[1]) + 0.1)
    assert link_mass(heavier, legs[2]) == pytest.approx(link_mass(robot, legs[2]))
    assert heavier.total_mass_kg == pytest.approx(robot.total_mass_kg + 0.1 * len(masses))


def test_masses_go_to_the_urdf_inertials_of_another_robot(robot, tmp_path):
    other = tmp_path / "copy.urdf"
    other.write_text(robot.urdf_path.read_text())
    copy = hexdyn.load_robot(other)
    masses = {name: 0.05 * (i + 1) for i, name in enumerate(copy.joint_names)}
    heavier = robot_with_masses(copy, masses)
    assert heavier.total_mass_kg == pytest.approx(copy.total_mass_kg + sum(masses.values()))
    femur = copy.legs[2].joint_names[1]  # its motor is carried by the coxa link of leg 3

    def parent_mass(r):
        return r.model.inertias[r.model.parents[r.model.getJointId(femur)]].mass

    assert parent_mass(heavier) == pytest.approx(parent_mass(copy) + masses[femur])


def test_an_impossible_iteration_stops_with_each_rounds_numbers(robot, tmp_path):
    result = hexdyn.analyze(robot, "tripod", force_model="paper", rate_hz=50)
    # "light" carries the bare robot's femurs (1.5 x 2.24 = 3.36 N m); its own 18 x 0.25 kg
    # makes the femurs need more than the strongest "heavy" can give
    path = tmp_path / "heavy.toml"
    path.write_text(
        '[[actuator]]\nname = "light"\nstall_torque_Nm = 3.6\nvoltage_V = 12.0\n'
        'mass_kg = 0.25\nno_load_speed_rad_s = 20.0\nsource = "test record"\n\n'
        '[[actuator]]\nname = "heavy"\nstall_torque_Nm = 4.0\nvoltage_V = 12.0\n'
        'mass_kg = 1.0\nno_load_speed_rad_s = 20.0\nsource = "test record"\n'
    )
    iteration = iterate(result, catalog=path)
    assert not iteration.converged and iteration.report is None
    first, last = iteration.rounds[0], iteration.rounds[-1]
    assert first.choice["femur"] == "light" and first.added_mass_kg == 0.0
    assert last.error and "femur" in last.error
    assert last.added_mass_kg == pytest.approx(18 * 0.25)
    assert last.robot_mass_kg == pytest.approx(robot.total_mass_kg + 18 * 0.25)
    assert last.peak_torque_Nm["femur"] > 4.0 / 1.5
    assert "round 2" in last.line() and "N m" in last.line()
    with pytest.raises(SizingError, match="femur"):
        suggest(hexdyn.analyze(robot_with_masses(robot, {j: 1.0 for j in robot.joint_names}),
                               "tripod", force_model="paper", rate_hz=50), catalog=path)


# ------------------------------------------------------------------ armature
def test_reflected_inertia_enters_as_pinocchios_armature(paper_result):
    robot = paper_result.robot
    motor = make_actuator(name="geared", stall_torque_Nm=50.0, rotor_inertia_kgm2=1e-5,
                          gear_ratio=200.0)
    report = size(paper_result, motor)
    armature = 1e-5 * 200.0**2
    a_joints = paper_result.a[:, robot.idx_v_joints]
    # M q̈ gains armature * q̈ on each joint's own row
    np.testing.assert_allclose(report.tau_Nm - paper_result.tau, armature * a_joints, atol=1e-9)
    assert report.joints[0].armature_kgm2 == pytest.approx(armature)
    assert report.joints[0].armature_peak_torque_Nm == pytest.approx(
        np.max(np.abs(armature * a_joints[:, 0]))
    )
    # a second method: the armature model's CRBA and nonlinear terms give its RNEA
    loaded = robot_with_armature(robot, {name: armature for name in robot.joint_names}).model
    assert np.all(robot.model.armature == 0.0)  # the robot's own model is left alone
    data = loaded.createData()
    k = int(np.argmax(np.abs(a_joints).sum(axis=1)))
    q, v, a = paper_result.q[k], paper_result.v[k], paper_result.a[k]
    mass_matrix = pin.crba(loaded, data, q)
    mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
    np.testing.assert_allclose(
        pin.rnea(loaded, loaded.createData(), q, v, a),
        mass_matrix @ a + pin.nonLinearEffects(loaded, loaded.createData(), q, v),
        atol=1e-9,
    )


def test_a_shipped_qdd_record_brings_its_reflected_inertia_into_the_torques(paper_result):
    # the AK80-9 page: rotor 1118.3238 g·cm² behind 9:1, so J N² = 1.1183238e-4 x 81 kg m²
    armature = 1118.3238e-7 * 9.0**2
    report = size(paper_result, "AK80-9")
    assert all(row.armature_kgm2 == pytest.approx(armature) for row in report.joints)
    a_joints = paper_result.a[:, paper_result.robot.idx_v_joints]
    np.testing.assert_allclose(report.tau_Nm - paper_result.tau, armature * a_joints, atol=1e-9)


# ------------------------------------------------------------------ the command
def test_size_command_writes_table_json_csv_and_pictures(tmp_path, capsys):
    assert main(["size", "--actuator", "AX-12A", "--rate", "50", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "front_left_femur_joint" in out and "FAIL" in out and "cost of transport" in out
    data = json.loads((tmp_path / "sizing.json").read_text())
    assert data["passed"] is False and data["actuators"]["AX-12A"]["stall_torque_Nm"] == 1.5
    assert (tmp_path / "sizing.csv").read_text().startswith("joint,actuator,peak_torque_Nm")
    for group in ("coxa", "femur", "tibia"):
        assert (tmp_path / f"torque_speed_{group}.png").stat().st_size > 1000


def test_size_command_suggests_and_iterates(tmp_path, capsys):
    argv = ["size", "--suggest", "--iterate", "--rate", "50", "--no-figures"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "round 1" in out and "fixed point" in out and "suggested:" in out
    assert json.loads((tmp_path / "sizing.json").read_text())["passed"] is True


def test_size_command_require_rated_reaches_the_suggestion(tmp_path):
    argv = ["size", "--suggest", "--rate", "20", "--no-figures"]
    picks = {}
    for flag in ([], ["--require-rated"]):
        out = tmp_path / ("rated" if flag else "plain")
        assert main([*argv, *flag, "--out", str(out)]) == 0
        rows = json.loads((out / "sizing.json").read_text())["joints"]
        picks[bool(flag)] = {row["actuator"] for row in rows if "femur" in row["joint"]}
    rated = {a.name for a in catalog().values() if a.rated_torque_Nm is not None}
    assert picks[True] <= rated and not picks[False] <= rated


def test_size_command_writes_its_folder_as_one_unit_beside_analyze(tmp_path, capsys):
    # analyze's folder is neither polluted by size nor taken over; size's own folder has a
    # manifest naming it, so that a second size run replaces it
    shared, own = tmp_path / "shared", tmp_path / "own"
    quick = ["--rate", "20", "--no-figures"]
    assert main(["analyze", *quick, "--out", str(shared)]) == 0
    before = sorted(p.name for p in shared.iterdir())
    assert main(["size", "--actuator", "AX-12A", *quick, "--out", str(shared)]) == 2
    assert "holds the output of `hexdyn analyze`" in capsys.readouterr().err
    assert sorted(p.name for p in shared.iterdir()) == before
    assert main(["analyze", *quick, "--out", str(shared)]) == 0
    for _ in range(2):
        assert main(["size", "--actuator", "AX-12A", *quick, "--out", str(own)]) == 0
    manifest = json.loads((own / "manifest.json").read_text())
    assert manifest["command"] == "size"
    assert sorted(manifest["files"]) == ["sizing.csv", "sizing.json"]
    assert sorted(p.name for p in own.iterdir()) == ["manifest.json", "sizing.csv", "sizing.json"]


def test_size_command_that_fails_while_writing_leaves_no_half_output(tmp_path, monkeypatch):
    import hexdyn.sizing.output as output

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(output, "write_torque_speed_figures", broken)
    out = tmp_path / "out"
    assert main(["size", "--actuator", "AX-12A", "--rate", "20", "--out", str(out)]) == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("mode", [["--suggest"], ["--suggest", "--iterate"]])
def test_size_command_regenerates_when_suggesting_too(mode, tmp_path):
    quick = ["--rate", "20", "--no-figures", "--force-model", "paper"]
    energy = {}
    for flag in ([], ["--regenerate"]):
        out = tmp_path / ("regen" if flag else "plain")
        assert main(["size", *mode, *flag, *quick, "--out", str(out)]) == 0
        data = json.loads((out / "sizing.json").read_text())
        assert data["regenerate"] is bool(flag)
        energy[bool(flag)] = data["electrical_energy_J"]
    # braking joints lend their energy to the others: less drawn from the supply
    assert energy[True] < energy[False]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--actuator", "AX-99"], "unknown actuator 'AX-99'"),
        (["--actuator", "AX-12A", "--iterate"], "--iterate needs --suggest"),
        (["--actuator", "AX-12A", "--safety", "0.5"], "safety_factor"),
        (["--actuator", "AX-12A", "--catalog", "missing.toml"], "cannot read the actuator"),
    ],
)
def test_size_command_bad_input_is_one_line_and_exit_2(argv, message, tmp_path, capsys):
    assert main(["size", *argv, "--rate", "20", "--no-figures", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_a_catalog_file_replaces_the_shipped_catalog(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text(
        '[[actuator]]\nname = "mine"\nstall_torque_Nm = 3.6\nvoltage_V = 12.0\n'
        'mass_kg = 0.25\nno_load_speed_rad_s = 20.0\nsource = "test record"\n'
    )
    assert set(catalog(path)) == {"mine"}
    argv = ["size", "--actuator", "AX-12A", "--catalog", str(path), "--rate", "20"]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "unknown actuator 'AX-12A'" in err and "mine" in err


def test_size_command_without_a_fixed_point_prints_the_rounds_and_exits_1(tmp_path, capsys):
    path = tmp_path / "heavy.toml"
    path.write_text(
        '[[actuator]]\nname = "light"\nstall_torque_Nm = 3.6\nvoltage_V = 12.0\n'
        'mass_kg = 0.25\nno_load_speed_rad_s = 20.0\nsource = "test record"\n'
    )
    argv = ["size", "--suggest", "--iterate", "--catalog", str(path), "--force-model", "paper"]
    assert main([*argv, "--rate", "20", "--no-figures", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "round 1:" in captured.out and "round 2:" in captured.out
    assert "no catalog actuator passes the femur joints" in captured.out
    assert "no fixed point after 2 round(s)" in captured.err
