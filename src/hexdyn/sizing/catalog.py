"""Actuator records and the catalog they come from (TOML, the shipped one or a user's).

Every number of a record is the maker's (the record's ``source`` names the document). A value
the maker does not give is None; the sizing then leaves out what needs it and says so.
"""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from hexdyn.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

RPM_TO_RAD_S = 2.0 * math.pi / 60.0

#: Fields every catalog record must have (the speed as ``no_load_speed_rpm`` or ``_rad_s``).
REQUIRED_FIELDS = ("name", "stall_torque_Nm", "voltage_V", "mass_kg", "source")
#: Numeric fields a record may leave out.
OPTIONAL_NUMBERS = (
    "rated_torque_Nm",
    "stall_current_A",
    "torque_constant_Nm_per_A",
    "resistance_ohm",
    "gear_ratio",
    "rotor_inertia_kgm2",
)
_SPEED_FIELDS = ("no_load_speed_rpm", "no_load_speed_rad_s")
_KNOWN = {*REQUIRED_FIELDS, *OPTIONAL_NUMBERS, *_SPEED_FIELDS, "maker"}


@dataclass(frozen=True)
class Actuator:
    """An actuator as its datasheet gives it, at the voltage its figures are given at.

    Torques, speeds and the torque constant are at the output shaft; the rotor inertia is on
    the motor side (it reaches the joint as ``rotor_inertia_kgm2 * gear_ratio**2``).

    Attributes:
        name: the maker's model name.
        stall_torque_Nm: stall torque at ``voltage_V``, N·m.
        rated_torque_Nm: continuous torque the maker states, N·m; None where none is given.
        no_load_speed_rad_s: no-load speed at ``voltage_V``, rad/s.
        voltage_V: supply voltage of the figures, V.
        torque_constant_Nm_per_A: output torque per ampere, N·m/A (stall torque / stall
            current where the datasheet gives those); None if unknown.
        resistance_ohm: winding (terminal) resistance, Ω; None if unknown.
        mass_kg: mass, kg.
        gear_ratio: reduction ratio N; None if unknown.
        rotor_inertia_kgm2: rotor inertia, motor side, kg m²; None if unknown.
        source: maker and document of the values, and what the document does not give.
    """

    name: str
    stall_torque_Nm: float
    rated_torque_Nm: float | None
    no_load_speed_rad_s: float
    voltage_V: float
    torque_constant_Nm_per_A: float | None
    resistance_ohm: float | None
    mass_kg: float
    gear_ratio: float | None
    rotor_inertia_kgm2: float | None
    source: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError(f"an actuator's name must be a non-empty string, got {self.name!r}")
        for field in ("stall_torque_Nm", "no_load_speed_rad_s", "voltage_V", "mass_kg"):
            _check_positive(f"actuator {self.name!r}", field, getattr(self, field))
        for field in OPTIONAL_NUMBERS:
            if field != "stall_current_A" and getattr(self, field) is not None:
                _check_positive(f"actuator {self.name!r}", field, getattr(self, field))

    def available_torque_Nm(self, speed_rad_s: Any) -> Any:
        """The DC-motor line ``stall * (1 - |ω| / ω_no-load)`` at the speeds given, N·m.

        Negative above the no-load speed (the motor cannot reach that speed at all).
        """
        import numpy as np

        speed = np.abs(np.asarray(speed_rad_s, dtype=float))
        return self.stall_torque_Nm * (1.0 - speed / self.no_load_speed_rad_s)

    @property
    def terminal_resistance_ohm(self) -> float | None:
        """The resistance the electrical power uses, Ω.

        The datasheet's ``resistance_ohm`` where given; otherwise the DC-motor line's own,
        ``voltage / stall current`` (at stall the back-EMF is zero, so all of the supply drops
        across the resistance of winding and driver); None without a torque constant.
        """
        if self.resistance_ohm is not None:
            return self.resistance_ohm
        if self.torque_constant_Nm_per_A is None:
            return None
        stall_current_A = self.stall_torque_Nm / self.torque_constant_Nm_per_A
        return self.voltage_V / stall_current_A

    @property
    def reflected_inertia_kgm2(self) -> float | None:
        """``rotor_inertia * gear_ratio**2``, kg m², the rotor's inertia seen at the joint."""
        if self.rotor_inertia_kgm2 is None or self.gear_ratio is None:
            return None
        return self.rotor_inertia_kgm2 * self.gear_ratio**2

    def record(self) -> dict[str, Any]:
        """The actuator as a JSON-ready dict (its fields)."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


def _check_positive(label: str, field: str, value: object) -> float:
    """``value`` as a finite float > 0; ``label`` (already quoted) names the record."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{label}: field {field!r} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(f"{label}: field {field!r} must be a finite number > 0, got {value!r}")
    return number


#: Relative difference beyond which two fields giving the same quantity conflict (a
#: datasheet's rounding stays well inside it).
CONFLICT_TOLERANCE = 0.01


def _check_agree(label: str, fields: tuple[str, str], values: tuple[float, float], unit: str):
    """Two fields of a record that give the same quantity must agree within 1 %."""
    first, second = values
    if abs(first - second) > CONFLICT_TOLERANCE * max(abs(first), abs(second)):
        raise InputError(
            f"{label}: fields {fields[0]!r} and {fields[1]!r} conflict ({first:.6g} against "
            f"{second:.6g} {unit}, more than {CONFLICT_TOLERANCE:.0%} apart); give one of them"
        )


def default_catalog_path() -> Path:
    """The shipped catalog, ``hexdyn/sizing/actuators.toml``."""
    return Path(str(resources.files("hexdyn.sizing") / "actuators.toml"))


def _parse_record(raw: Any, where: str) -> Actuator:
    """One ``[[actuator]]`` table as an :class:`Actuator`; InputError names record and field."""
    if not isinstance(raw, dict):
        raise InputError(f"{where}: each [[actuator]] must be a table, got {raw!r}")
    name = raw.get("name")
    label = f"{where} ({name!r})" if isinstance(name, str) else where
    unknown = sorted(set(raw) - _KNOWN)
    if unknown:
        raise InputError(
            f"{label}: unknown field {unknown[0]!r}; valid fields: {', '.join(sorted(_KNOWN))}"
        )
    for field in REQUIRED_FIELDS:
        if field not in raw:
            raise InputError(f"{label}: missing field {field!r}")
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{label}: field 'name' must be a non-empty string")
    source = raw["source"]
    if not isinstance(source, str) or not source.strip():
        raise InputError(f"{label}: field 'source' must name the maker's document")
    numbers = {}
    for field in ("stall_torque_Nm", "voltage_V", "mass_kg", *OPTIONAL_NUMBERS, *_SPEED_FIELDS):
        if field in raw:
            numbers[field] = _check_positive(label, field, raw[field])
    if "no_load_speed_rad_s" in numbers:
        speed = numbers["no_load_speed_rad_s"]
        if "no_load_speed_rpm" in numbers:
            _check_agree(
                label, ("no_load_speed_rad_s", "no_load_speed_rpm"),
                (speed, numbers["no_load_speed_rpm"] * RPM_TO_RAD_S), "rad/s",
            )
    elif "no_load_speed_rpm" in numbers:
        speed = numbers["no_load_speed_rpm"] * RPM_TO_RAD_S
    else:
        raise InputError(f"{label}: missing field 'no_load_speed_rpm' (or 'no_load_speed_rad_s')")
    k_t = numbers.get("torque_constant_Nm_per_A")
    if "stall_current_A" in numbers:
        from_stall = numbers["stall_torque_Nm"] / numbers["stall_current_A"]
        if k_t is None:
            k_t = from_stall
        else:  # the torque constant is stall torque / stall current (output side)
            _check_agree(
                label, ("torque_constant_Nm_per_A", "stall_current_A"), (k_t, from_stall),
                "N m/A (stall_torque_Nm / stall_current_A)",
            )
    rated = numbers.get("rated_torque_Nm")
    if rated is not None and rated > numbers["stall_torque_Nm"]:
        raise InputError(
            f"{label}: field 'rated_torque_Nm' = {rated:g} N m exceeds the stall torque "
            f"{numbers['stall_torque_Nm']:g} N m"
        )
    return Actuator(
        name=name.strip(),
        stall_torque_Nm=numbers["stall_torque_Nm"],
        rated_torque_Nm=rated,
        no_load_speed_rad_s=speed,
        voltage_V=numbers["voltage_V"],
        torque_constant_Nm_per_A=k_t,
        resistance_ohm=numbers.get("resistance_ohm"),
        mass_kg=numbers["mass_kg"],
        gear_ratio=numbers.get("gear_ratio"),
        rotor_inertia_kgm2=numbers.get("rotor_inertia_kgm2"),
        source=source.strip(),
    )


def catalog(path: str | Path | None = None) -> dict[str, Actuator]:
    """The actuators of a catalog file, by name.

    Args:
        path: a TOML file of ``[[actuator]]`` tables (fields: see the shipped
            ``actuators.toml``); the shipped catalog by default.

    Returns:
        ``{name: Actuator}`` in the file's order.

    Raises:
        InputError: the file is missing or not TOML; a record misses a field, has an unknown
            one, or a value that is not a finite number > 0 (the message names the record and
            the field); two records share a name.
    """
    if path is None:
        return dict(_shipped_catalog())
    return _read_catalog(Path(path))


@functools.lru_cache(maxsize=1)
def _shipped_catalog() -> dict[str, Actuator]:
    """The shipped catalog, read once (package data; a sweep sizes every design with it)."""
    return _read_catalog(default_catalog_path())


def _read_catalog(file: Path) -> dict[str, Actuator]:
    """The actuators of the catalog file ``file`` (see :func:`catalog`)."""
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read the actuator catalog {file}: {exc.strerror}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"actuator catalog {file} is not valid TOML: {exc}") from exc
    records = data.get("actuator")
    if not isinstance(records, list) or not records:
        raise InputError(f"actuator catalog {file} has no [[actuator]] tables")
    out: dict[str, Actuator] = {}
    for i, raw in enumerate(records, start=1):
        actuator = _parse_record(raw, f"{file.name}: record {i}")
        if actuator.name in out:
            raise InputError(f"{file.name}: record {i}: actuator {actuator.name!r} is listed twice")
        out[actuator.name] = actuator
    return out


def lookup(name: str, actuators: Mapping[str, Actuator]) -> Actuator:
    """An actuator by name (case-insensitive); InputError listing the catalog if unknown."""
    if name in actuators:
        return actuators[name]
    folded = {key.casefold(): value for key, value in actuators.items()}
    if name.casefold() in folded:
        return folded[name.casefold()]
    raise InputError(f"unknown actuator {name!r}; the catalog has: {', '.join(actuators)}")
