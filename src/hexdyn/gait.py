"""Gaits as data: which feet are on the ground at which instant of a periodic cycle.

A gait is a :class:`GaitPattern`: a duty factor ``beta`` (the fraction of the cycle each leg
spends in support) and, per leg, the phase at which it lifts off. Phases are fractions of the
cycle in ``[0, 1)``; times are seconds once a cycle time is given. Every leg swings exactly once
per cycle, for ``(1 - beta)`` of it.

Conventions:
    * Leg ``i`` swings on the half-open interval ``[lift_off, touchdown)`` and supports on
      ``[touchdown, next lift_off)``. At a switching instant the leg that lifts off is already
      in swing and the leg that touches down is already in support, so the alternating tripod
      has exactly three feet down at every instant, the switching instants included.
    * Instants closer than ``1e-9`` of a cycle to a switching instant count as that instant,
      so sample times computed in floating point (``k * dt``) land on the intended side.
    * Leg indices are 0-based positions in ``phase_offsets``. For the built-in hexapod gaits the
      order is the paper's: index 0..5 = leg 1 front-left, 2 front-right, 3 middle-left,
      4 middle-right, 5 rear-left, 6 rear-right. For quadrupeds: front-left, front-right,
      hind-left, hind-right.

Example:
    >>> import numpy as np
    >>> from hexdyn.gait import gait_by_name
    >>> tripod = gait_by_name("tripod")
    >>> tripod.contact(np.array([0.0, 3.0]), cycle_time_s=6.0).astype(int)
    array([[1, 0, 0, 1, 1, 0],
           [0, 1, 1, 0, 0, 1]])
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from hexdyn._checks import as_times, positive_float
from hexdyn.errors import GaitError, InputError

#: Instants closer than this (a fraction of the cycle) to a switching instant count as it.
PHASE_TOLERANCE = 1e-9


class LegPhase(NamedTuple):
    """Where each leg is in its swing or support at sample times.

    All arrays have shape ``(N, n_legs)``.

    Attributes:
        in_support: True where the foot is in support (on the ground).
        time_in_phase_s: time since the current phase began, s: since lift-off for a swinging
            leg, since touchdown for a supporting leg. In ``[0, phase_duration_s)``.
        phase_duration_s: duration of the current phase, s: the swing time ``(1 - beta) T`` for a
            swinging leg, the support time ``beta T`` for a supporting leg.
        fraction: ``time_in_phase_s / phase_duration_s``, in ``[0, 1)``.
        cycle_index: index ``k`` of the leg's latest lift-off, which happened at
            ``(k + phase_offset) * T``; the current swing (or the swing before the current
            support) is the leg's ``k``-th. Negative before the leg's first lift-off after 0.
    """

    in_support: np.ndarray
    time_in_phase_s: np.ndarray
    phase_duration_s: np.ndarray
    fraction: np.ndarray
    cycle_index: np.ndarray


class SupportPhase(NamedTuple):
    """An interval of the cycle during which the set of supporting legs does not change.

    Attributes:
        start_s: start of the interval, s (included).
        end_s: end of the interval, s (excluded).
        support_legs: 0-based indices of the legs in support, ascending.
    """

    start_s: float
    end_s: float
    support_legs: tuple[int, ...]


def _check_cycle_time(cycle_time_s: float) -> float:
    """``cycle_time_s`` as a float, or ParameterError if it is not finite and > 0."""
    return positive_float("cycle_time_s", cycle_time_s, " s", "the gait cycle time")


def _format_interval(start: float, end: float) -> str:
    return f"[{start:.4g}, {end:.4g})"


@dataclass(frozen=True)
class GaitPattern:
    """A periodic gait: duty factor and lift-off phase of every leg.

    Args:
        name: a label, e.g. ``"tripod"``.
        duty_factor: fraction of the cycle each leg spends in support, in the open interval
            ``(0, 1)``.
        phase_offsets: ``(n_legs,)`` fraction of the cycle at which each leg lifts off, each in
            ``[0, 1)``. Stored as a tuple of floats.
        min_support: the fewest legs that must be in support at every instant (``0`` allows a
            flight phase). Checked exactly over the whole cycle.

    Raises:
        GaitError: if the duty factor is outside ``(0, 1)``, an offset is outside ``[0, 1)``,
            ``min_support`` is not an integer in ``[0, n_legs]``, or fewer than ``min_support``
            legs are in support during some part of the cycle (the message lists those phase
            intervals).
    """

    name: str
    duty_factor: float
    phase_offsets: tuple[float, ...]
    min_support: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise GaitError(f"gait name must be a non-empty string, got {self.name!r}")
        try:
            beta = float(self.duty_factor)
        except (TypeError, ValueError) as exc:
            raise GaitError(
                f"gait {self.name!r}: duty factor must be a number in (0, 1), "
                f"got {self.duty_factor!r}"
            ) from exc
        if not (0.0 < beta < 1.0):
            raise GaitError(
                f"gait {self.name!r}: duty factor {self.duty_factor!r} is outside the valid range "
                "(0, 1) (the fraction of the cycle each leg is in support; 0.5 for a tripod)"
            )
        object.__setattr__(self, "duty_factor", beta)

        offsets = np.asarray(self.phase_offsets, dtype=float)
        if offsets.ndim != 1 or offsets.size == 0:
            raise GaitError(
                f"gait {self.name!r}: phase_offsets must be a non-empty 1-D sequence (n_legs,), "
                f"got shape {offsets.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(offsets) | (offsets < 0.0) | (offsets >= 1.0))
        if bad.size:
            raise GaitError(
                f"gait {self.name!r}: phase offset of leg index {bad[0]} is "
                f"{float(offsets[bad[0]])}; offsets are fractions of the cycle in [0, 1) "
                "(use offset % 1)"
            )
        object.__setattr__(self, "phase_offsets", tuple(float(o) for o in offsets))

        n_legs = offsets.size
        if (
            isinstance(self.min_support, bool)
            or not isinstance(self.min_support, (int, np.integer))
            or not (0 <= self.min_support <= n_legs)
        ):
            raise GaitError(
                f"gait {self.name!r}: min_support must be an integer in [0, {n_legs}], "
                f"got {self.min_support!r}"
            )
        object.__setattr__(self, "min_support", int(self.min_support))

        short = [p for p in self._support_phases_unit() if len(p.support_legs) < self.min_support]
        if short:
            merged: list[list[float]] = []
            for p in short:
                if merged and abs(merged[-1][1] - p.start_s) <= PHASE_TOLERANCE:
                    merged[-1][1] = p.end_s
                    merged[-1][2] = min(merged[-1][2], len(p.support_legs))
                else:
                    merged.append([p.start_s, p.end_s, len(p.support_legs)])
            where = ", ".join(
                f"{_format_interval(a, b)} (down to {int(n)} in support)" for a, b, n in merged
            )
            raise GaitError(
                f"gait {self.name!r}: fewer than min_support={self.min_support} of {n_legs} legs "
                f"are in support during the phase interval(s) {where} (fractions of the cycle); "
                "raise the duty factor, spread the lift-off phases, or lower min_support"
            )

    # ------------------------------------------------------------------ basic properties
    @property
    def n_legs(self) -> int:
        """Number of legs."""
        return len(self.phase_offsets)

    @property
    def swing_fraction(self) -> float:
        """Fraction of the cycle each leg spends in swing, ``1 - duty_factor``."""
        return 1.0 - self.duty_factor

    @property
    def touchdown_phases(self) -> tuple[float, ...]:
        """``(n_legs,)`` fraction of the cycle at which each leg touches down, in ``[0, 1)``."""
        return tuple(self._wrap(o + self.swing_fraction) for o in self.phase_offsets)

    @property
    def event_phases(self) -> tuple[float, ...]:
        """Sorted distinct phases in ``[0, 1)`` at which some leg lifts off or touches down."""
        return self._events(self.phase_offsets + self.touchdown_phases)

    @property
    def lift_off_phases(self) -> tuple[float, ...]:
        """Sorted distinct phases in ``[0, 1)`` at which some leg lifts off."""
        return self._events(self.phase_offsets)

    @property
    def min_support_count(self) -> int:
        """The fewest legs in support at any instant of the cycle."""
        return min(len(p.support_legs) for p in self._support_phases_unit())

    def swing_duration_s(self, cycle_time_s: float) -> float:
        """Swing time of every leg, s: ``(1 - duty_factor) * cycle_time_s``."""
        return self.swing_fraction * _check_cycle_time(cycle_time_s)

    def support_duration_s(self, cycle_time_s: float) -> float:
        """Support time of every leg, s: ``duty_factor * cycle_time_s``."""
        return self.duty_factor * _check_cycle_time(cycle_time_s)

    # ------------------------------------------------------------------ schedules
    def contact(self, t_s: float | Sequence[float] | np.ndarray, cycle_time_s: float) -> np.ndarray:
        """Contact state of every leg at sample times.

        Args:
            t_s: ``(N,)`` sample times, s (any finite values; the gait repeats every cycle).
            cycle_time_s: duration of one gait cycle, s, > 0.

        Returns:
            ``(N, n_legs)`` bool, True where the foot is in support.

        Raises:
            ParameterError: if ``cycle_time_s`` is not finite and > 0.
            InputError: if ``t_s`` is not 1-D or contains NaN/inf.
        """
        return self.leg_phase(t_s, cycle_time_s).in_support

    def support_count(
        self, t_s: float | Sequence[float] | np.ndarray, cycle_time_s: float
    ) -> np.ndarray:
        """``(N,)`` number of legs in support at each sample time (see :meth:`contact`)."""
        return self.contact(t_s, cycle_time_s).sum(axis=1)

    def leg_phase(self, t_s: float | Sequence[float] | np.ndarray, cycle_time_s: float) -> LegPhase:
        """Where every leg is in its swing or support at sample times.

        Args:
            t_s: ``(N,)`` sample times, s.
            cycle_time_s: duration of one gait cycle, s, > 0.

        Returns:
            A :class:`LegPhase` of ``(N, n_legs)`` arrays.

        Raises:
            ParameterError: if ``cycle_time_s`` is not finite and > 0.
            InputError: if ``t_s`` is not 1-D or contains NaN/inf.
        """
        period = _check_cycle_time(cycle_time_s)
        t = as_times(t_s)
        offsets = np.asarray(self.phase_offsets)
        swing = self.swing_fraction
        x = t[:, None] / period - offsets[None, :]  # cycles since lift-off 0
        k = np.floor(x)
        u = x - k  # fraction of the cycle since the latest lift-off, in [0, 1)
        wrap = u > 1.0 - PHASE_TOLERANCE
        k = k + wrap
        u = np.where(wrap | (u < PHASE_TOLERANCE), 0.0, u)
        u = np.where(np.abs(u - swing) <= PHASE_TOLERANCE, swing, u)
        in_swing = u < swing
        since = np.where(in_swing, u, u - swing)
        duration = np.where(in_swing, swing, self.duty_factor)
        return LegPhase(
            in_support=~in_swing,
            time_in_phase_s=since * period,
            phase_duration_s=duration * period,
            fraction=since / duration,
            cycle_index=k.astype(np.int64),
        )

    def swing_interval(self, leg_index: int, cycle_time_s: float) -> tuple[float, float]:
        """Swing of one leg in the first cycle, s.

        Args:
            leg_index: 0-based leg index (the paper's leg number minus 1 for the hexapod).
            cycle_time_s: duration of one gait cycle, s, > 0.

        Returns:
            ``(lift_off_s, touchdown_s)``: lift-off in ``[0, T)``; touchdown
            ``= lift_off_s + (1 - beta) T``, which may exceed ``T`` (the swing then ends in the
            next cycle). The leg swings on ``[lift_off_s, touchdown_s)``.

        Raises:
            InputError: if ``leg_index`` is not in ``[0, n_legs)``.
            ParameterError: if ``cycle_time_s`` is not finite and > 0.
        """
        return self._interval(self.phase_offsets, self.swing_fraction, leg_index, cycle_time_s)

    def support_interval(self, leg_index: int, cycle_time_s: float) -> tuple[float, float]:
        """Support of one leg that starts in the first cycle, s.

        Args:
            leg_index: 0-based leg index.
            cycle_time_s: duration of one gait cycle, s, > 0.

        Returns:
            ``(touchdown_s, lift_off_s)``: touchdown in ``[0, T)``; the next lift-off
            ``= touchdown_s + beta T`` may exceed ``T``. The leg supports on
            ``[touchdown_s, lift_off_s)``.

        Raises:
            InputError: if ``leg_index`` is not in ``[0, n_legs)``.
            ParameterError: if ``cycle_time_s`` is not finite and > 0.
        """
        return self._interval(self.touchdown_phases, self.duty_factor, leg_index, cycle_time_s)

    def swing_intervals(self, cycle_time_s: float) -> np.ndarray:
        """``(n_legs, 2)`` ``[lift_off_s, touchdown_s]`` per leg; see :meth:`swing_interval`."""
        return np.array([self.swing_interval(i, cycle_time_s) for i in range(self.n_legs)])

    def support_intervals(self, cycle_time_s: float) -> np.ndarray:
        """``(n_legs, 2)`` ``[touchdown_s, lift_off_s]`` per leg; see :meth:`support_interval`."""
        period = _check_cycle_time(cycle_time_s)
        start = np.array(self.touchdown_phases, dtype=float) * period
        return np.stack([start, start + self.duty_factor * period], axis=1)

    def support_phases(self, cycle_time_s: float) -> tuple[SupportPhase, ...]:
        """The cycle ``[0, T)`` cut into intervals with a constant set of supporting legs.

        Args:
            cycle_time_s: duration of one gait cycle, s, > 0.

        Returns:
            Consecutive :class:`SupportPhase` intervals covering ``[0, cycle_time_s)``, in time
            order (the first starts at 0, the last ends at ``cycle_time_s``).

        Raises:
            ParameterError: if ``cycle_time_s`` is not finite and > 0.
        """
        period = _check_cycle_time(cycle_time_s)
        return tuple(
            SupportPhase(p.start_s * period, p.end_s * period, p.support_legs)
            for p in self._support_phases_unit()
        )

    # ------------------------------------------------------------------ helpers
    def _check_leg(self, leg_index: int) -> int:
        if (
            isinstance(leg_index, bool)
            or not isinstance(leg_index, (int, np.integer))
            or not (0 <= leg_index < self.n_legs)
        ):
            raise InputError(
                f"leg_index must be an integer in [0, {self.n_legs - 1}] for gait "
                f"{self.name!r} ({self.n_legs} legs), got {leg_index!r}"
            )
        return int(leg_index)

    def _interval(
        self, start_phases: tuple[float, ...], fraction: float, leg_index: int, cycle_time_s: float
    ) -> tuple[float, float]:
        """``(start, start + fraction T)`` s of one leg, its start at ``start_phases[leg] T``."""
        period = _check_cycle_time(cycle_time_s)
        start = start_phases[self._check_leg(leg_index)] * period
        return start, start + fraction * period

    @staticmethod
    def _wrap(phase: float) -> float:
        """Phase modulo 1 in ``[0, 1)``, with values within the tolerance of 1 sent to 0."""
        w = phase % 1.0
        return 0.0 if w > 1.0 - PHASE_TOLERANCE else w

    @classmethod
    def _events(cls, phases: Sequence[float]) -> tuple[float, ...]:
        """Sorted phases in ``[0, 1)`` with values closer than the tolerance merged."""
        events: list[float] = []
        for p in sorted(cls._wrap(x) for x in phases):
            if not events or p - events[-1] > PHASE_TOLERANCE:
                events.append(p)
        return tuple(events)

    def _support_phases_unit(self) -> tuple[SupportPhase, ...]:
        """Support phases of a cycle of length 1 (times are phase fractions)."""
        cuts = list(self._events((0.0, *self.phase_offsets, *self.touchdown_phases)))
        cuts.append(1.0)
        spans = list(itertools.pairwise(cuts))
        mids = np.array([(a + b) / 2.0 for a, b in spans])
        support = self.leg_phase(mids, 1.0).in_support
        phases: list[SupportPhase] = []
        for (a, b), row in zip(spans, support, strict=True):
            legs = tuple(int(i) for i in np.flatnonzero(row))
            if phases and phases[-1].support_legs == legs:
                phases[-1] = SupportPhase(phases[-1].start_s, b, legs)
            else:
                phases.append(SupportPhase(a, b, legs))
        return tuple(phases)


# ---------------------------------------------------------------------- built-in gaits
def _hexapod(**by_leg: float) -> tuple[float, ...]:
    """Offsets in the paper's leg order from keyword offsets L1..R3 (L = left, 1 = front)."""
    order = ("L1", "R1", "L2", "R2", "L3", "R3")  # legs 1 FL, 2 FR, 3 ML, 4 MR, 5 RL, 6 RR
    return tuple(by_leg[k] for k in order)


def _quadruped(**by_leg: float) -> tuple[float, ...]:
    """Offsets in the order front-left, front-right, hind-left, hind-right."""
    return tuple(by_leg[k] for k in ("FL", "FR", "HL", "HR"))


_HEXAPOD_GAITS = (
    # The paper's alternating tripod: legs 1, 4, 5 support during [0, T/2) while 2, 3, 6 swing.
    GaitPattern("tripod", 0.5, _hexapod(L1=0.5, R1=0.0, L2=0.0, R2=0.5, L3=0.5, R3=0.0)),
    # Three pairs swing in turn, each side a back-to-front wave: (5, 4), (3, 2), (1, 6).
    GaitPattern(
        "tetrapod", 2.0 / 3.0, _hexapod(L3=0.0, R2=0.0, L2=1 / 3, R1=1 / 3, L1=2 / 3, R3=2 / 3)
    ),
    # Each side a back-to-front wave with lift-offs T/3 apart, the right side half a cycle
    # behind the left; lift-offs T/6 apart overall, swings of T/4 overlap by T/12.
    GaitPattern(
        "ripple",
        0.75,
        _hexapod(L3=0.0, R1=1 / 6, L2=1 / 3, R3=0.5, L1=2 / 3, R2=5 / 6),
    ),
    # One leg at a time, back to front on the left side, then back to front on the right.
    GaitPattern(
        "wave", 5.0 / 6.0, _hexapod(L3=0.0, L2=1 / 6, L1=2 / 6, R3=3 / 6, R2=4 / 6, R1=5 / 6)
    ),
)

_QUADRUPED_GAITS = (
    # Diagonal pairs (FL, HR) and (FR, HL) alternate.
    GaitPattern("trot", 0.5, _quadruped(FL=0.0, HR=0.0, FR=0.5, HL=0.5), min_support=2),
    # Lateral pairs (FL, HL) and (FR, HR) alternate.
    GaitPattern("pace", 0.5, _quadruped(FL=0.0, HL=0.0, FR=0.5, HR=0.5), min_support=2),
    # Lateral-sequence walk, one leg at a time: HL, FL, HR, FR.
    GaitPattern("crawl", 0.75, _quadruped(HL=0.0, FL=0.25, HR=0.5, FR=0.75), min_support=3),
)

#: Built-in gaits by number of legs, then by name: ``GAITS[6]["tripod"]``.
GAITS: Mapping[int, Mapping[str, GaitPattern]] = MappingProxyType(
    {
        6: MappingProxyType({g.name: g for g in _HEXAPOD_GAITS}),
        4: MappingProxyType({g.name: g for g in _QUADRUPED_GAITS}),
    }
)


def gait_by_name(name: str, n_legs: int = 6) -> GaitPattern:
    """A built-in gait.

    Args:
        name: the gait's name, case-insensitive: for 6 legs ``tripod``, ``tetrapod``,
            ``ripple``, ``wave``; for 4 legs ``trot``, ``pace``, ``crawl``.
        n_legs: number of legs of the robot (6 or 4).

    Returns:
        The :class:`GaitPattern` (immutable, shared).

    Raises:
        GaitError: if there are no built-in gaits for ``n_legs`` or ``name`` is unknown; the
            message lists the valid choices.
    """
    if n_legs not in GAITS:
        raise GaitError(
            f"no built-in gaits for {n_legs!r} legs; built-in gaits exist for "
            f"{', '.join(str(n) for n in sorted(GAITS))} legs (or build a GaitPattern)"
        )
    table = GAITS[n_legs]
    key = name.strip().lower() if isinstance(name, str) else None
    if key not in table:
        raise GaitError(
            f"unknown gait {name!r} for {n_legs} legs; valid choices: {', '.join(table)}"
        )
    return table[key]


#: The gait used when none is named, by number of legs.
DEFAULT_GAITS: Mapping[int, str] = MappingProxyType({6: "tripod", 4: "trot"})


def default_gait_name(n_legs: int) -> str:
    """The gait used when none is named: ``tripod`` for six legs, ``trot`` for four.

    Raises:
        GaitError: no built-in gait for ``n_legs`` legs.
    """
    if n_legs not in DEFAULT_GAITS:
        raise GaitError(
            f"no built-in gait for {n_legs} legs (built-in: "
            f"{', '.join(f'{n} legs' for n in sorted(GAITS))}); pass a GaitPattern"
        )
    return DEFAULT_GAITS[n_legs]


__all__ = [
    "DEFAULT_GAITS",
    "GAITS",
    "PHASE_TOLERANCE",
    "GaitPattern",
    "LegPhase",
    "SupportPhase",
    "default_gait_name",
    "gait_by_name",
]
