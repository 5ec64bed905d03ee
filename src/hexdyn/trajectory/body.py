"""Body motion: the trunk's forward travel along the world x axis at a constant height.

The trunk moves straight ahead, parallel to the ground, without turning (the paper's
assumptions a-b). A *profile* gives its forward position, velocity and acceleration along x.
Every profile is periodic in *phases*: phase ``k`` covers
``[start_time_s + k T_p, start_time_s + (k + 1) T_p)``, the body advances ``stroke_m`` during
each, so ``x(t) = start_x_m + k stroke_m + s(tau)`` with ``tau`` the time into the phase. Any
number of cycles, and times before ``start_time_s``, follow from that.

Profiles:
    * :class:`TrapezoidalProfile` (the paper, Fig. 4): rest to rest within each phase,
      ``0 -> v_peak -> 0`` with linear ramps of ``t_a = T_p - stroke / v_peak``. For the paper
      (phase = half cycle 3 s, stroke 0.14 m, v_peak 0.056 m/s) ``t_a = 0.5 s`` and the
      acceleration is 0.112 m/s^2. The acceleration jumps at the ramp ends.
    * :class:`SmoothProfile`: the same rest-to-rest phases with raised-cosine velocity ramps;
      the same ``t_a`` covers the same stroke, and the acceleration is continuous (zero at the
      ramp ends and at the phase boundaries), peaking at ``pi/2`` times the trapezoid's.
    * :class:`ConstantVelocityProfile`: ``stroke / T_p`` throughout.

For a gait, :func:`body_profile_for_gait` chooses the phase. A foot in support stays put in the
world while the body advances by the foot stroke ``S`` (measured in the body frame), and it
supports for ``beta T``, so the mean body speed is ``S / (beta T)`` and the body advances
``S / beta`` per cycle. The rest-to-rest profiles put one phase between consecutive distinct
lift-off instants (the body comes to rest whenever legs lift off): for the tripod these are
the two half cycles of the paper, each with stroke ``S``; for the wave gait six phases of
``T / 6`` with ``S / 5`` each. The constant profile moves at ``S / (beta T)`` for any gait.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hexdyn.errors import GaitError, InputError, TrajectoryError
from hexdyn.gait import PHASE_TOLERANCE, GaitPattern
from hexdyn.trajectory._checks import as_times, finite_float, positive_float

#: Profile kinds accepted by :func:`body_profile_for_gait`.
PROFILE_KINDS = ("trapezoidal", "smooth", "constant")

#: The paper's ramp time as a fraction of the phase: t_a / T_p = 0.5 s / 3 s.
PAPER_RAMP_FRACTION = 1.0 / 6.0

Times = float | Sequence[float] | np.ndarray


class ProfileSamples(NamedTuple):
    """Forward motion of the body at sample times, each ``(N,)``.

    Attributes:
        position_m: x position, m.
        velocity_mps: x velocity, m/s.
        acceleration_mps2: x acceleration, m/s^2.
    """

    position_m: np.ndarray
    velocity_mps: np.ndarray
    acceleration_mps2: np.ndarray


class BodyTrajectory(NamedTuple):
    """The trunk's motion in the world frame (x forward, y left, z up); orientation constant.

    Attributes:
        t_s: ``(N,)`` sample times, s.
        position_world: ``(N, 3)`` body-frame origin (centre of gravity), m.
        velocity_world: ``(N, 3)`` m/s.
        acceleration_world: ``(N, 3)`` m/s^2.
    """

    t_s: np.ndarray
    position_world: np.ndarray
    velocity_world: np.ndarray
    acceleration_world: np.ndarray


class BodyProfile(ABC):
    """Base of the forward-motion profiles (see the module docstring for the phase model).

    Subclasses are frozen dataclasses with the fields ``stroke_m`` (body travel per phase, m),
    ``phase_duration_s`` (T_p, s), ``start_time_s`` (start of phase 0, s) and ``start_x_m``
    (x at ``start_time_s``, m), and implement :meth:`_within_phase`.
    """

    stroke_m: float
    phase_duration_s: float
    start_time_s: float
    start_x_m: float

    @abstractmethod
    def _within_phase(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Travel, velocity, acceleration at ``tau`` in ``[0, T_p)`` from the phase start."""

    def _check_common(self) -> None:
        object.__setattr__(self, "stroke_m", positive_float("stroke_m", self.stroke_m, " m"))
        object.__setattr__(
            self,
            "phase_duration_s",
            positive_float("phase_duration_s", self.phase_duration_s, " s"),
        )
        object.__setattr__(
            self, "start_time_s", finite_float("start_time_s", self.start_time_s, " s")
        )
        object.__setattr__(self, "start_x_m", finite_float("start_x_m", self.start_x_m, " m"))

    @property
    def average_speed_mps(self) -> float:
        """Mean forward speed, m/s: ``stroke_m / phase_duration_s``."""
        return self.stroke_m / self.phase_duration_s

    def evaluate(self, t_s: Times) -> ProfileSamples:
        """Position, velocity and acceleration along x at sample times.

        Args:
            t_s: ``(N,)`` sample times, s (any finite values).

        Returns:
            :class:`ProfileSamples` of ``(N,)`` arrays.

        Raises:
            InputError: if ``t_s`` is not 1-D or contains NaN/inf.
        """
        t = as_times(t_s)
        x = (t - self.start_time_s) / self.phase_duration_s
        k = np.floor(x)
        tau = np.clip((x - k) * self.phase_duration_s, 0.0, self.phase_duration_s)
        s, v, a = self._within_phase(tau)
        return ProfileSamples(self.start_x_m + k * self.stroke_m + s, v, a)

    def position(self, t_s: Times) -> np.ndarray:
        """``(N,)`` x position, m, at sample times ``t_s`` (N,) s."""
        return self.evaluate(t_s).position_m

    def velocity(self, t_s: Times) -> np.ndarray:
        """``(N,)`` x velocity, m/s, at sample times ``t_s`` (N,) s."""
        return self.evaluate(t_s).velocity_mps

    def acceleration(self, t_s: Times) -> np.ndarray:
        """``(N,)`` x acceleration, m/s^2, at sample times ``t_s`` (N,) s."""
        return self.evaluate(t_s).acceleration_mps2

    def world_trajectory(self, t_s: Times, height_m: float, *, y_m: float = 0.0) -> BodyTrajectory:
        """The body's motion in the world: along x by this profile, at constant y and height.

        Args:
            t_s: ``(N,)`` sample times, s.
            height_m: height of the body-frame origin above the ground (z = 0), m, > 0
                (the paper: 0.13 m).
            y_m: lateral position, m.

        Returns:
            :class:`BodyTrajectory` with ``(N, 3)`` arrays.

        Raises:
            ParameterError: if ``height_m`` is not finite and > 0, or ``y_m`` is not finite.
            InputError: if ``t_s`` is not 1-D or contains NaN/inf.
        """
        height = positive_float("height_m", height_m, " m", "the body's height above the ground")
        y = finite_float("y_m", y_m, " m")
        t = as_times(t_s)
        samples = self.evaluate(t)
        n = t.shape[0]
        position = np.empty((n, 3))
        position[:, 0] = samples.position_m
        position[:, 1] = y
        position[:, 2] = height
        velocity = np.zeros((n, 3))
        velocity[:, 0] = samples.velocity_mps
        acceleration = np.zeros((n, 3))
        acceleration[:, 0] = samples.acceleration_mps2
        return BodyTrajectory(t, position, velocity, acceleration)


@dataclass(frozen=True)
class BodyMotion:
    """The trunk's motion: a forward profile at a constant height and lateral position.

    The trunk stays parallel to the ground and heads along world +x (the paper's assumptions),
    so the body frame is the world frame translated by :meth:`at`'s positions.

    Args:
        profile: the forward-motion profile.
        height_m: height of the body-frame origin above the ground, m, > 0 (the paper: 0.13 m).
        y_m: lateral position of the body, m.

    Raises:
        InputError: if ``profile`` is not a :class:`BodyProfile`.
        ParameterError: if ``height_m`` is not finite and > 0 or ``y_m`` is not finite.
    """

    profile: BodyProfile
    height_m: float
    y_m: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.profile, BodyProfile):
            raise InputError(
                f"profile must be a BodyProfile (e.g. TrapezoidalProfile), got "
                f"{type(self.profile).__name__}"
            )
        object.__setattr__(
            self,
            "height_m",
            positive_float("height_m", self.height_m, " m", "the body's height above the ground"),
        )
        object.__setattr__(self, "y_m", finite_float("y_m", self.y_m, " m"))

    def at(self, t_s: Times) -> BodyTrajectory:
        """The body's position, velocity and acceleration in the world at ``t_s`` (N,) s."""
        return self.profile.world_trajectory(t_s, self.height_m, y_m=self.y_m)


def _ramp_time(stroke: float, period: float, peak: float, kind: str) -> float:
    """Ramp time of a rest-to-rest phase, s, from ``peak (T_p - t_a) = stroke``."""
    low, high = stroke / period, 2.0 * stroke / period
    if not (low < peak <= high * (1.0 + 1e-12)):
        if peak <= low:
            why = "is too low to cover the stroke even without ramps"
        else:
            why = "is too high: the ramps would overlap (a triangle needs only 2 stroke / T_p)"
        raise TrajectoryError(
            f"{kind} profile: peak speed {peak:g} m/s {why}; a stroke of {stroke:g} m in a "
            f"phase of {period:g} s needs a peak speed in ({low:.6g}, {high:.6g}] m/s"
        )
    return min(period - stroke / peak, 0.5 * period)


@dataclass(frozen=True, kw_only=True)
class TrapezoidalProfile(BodyProfile):
    """Rest-to-rest trapezoidal velocity per phase (the paper's Fig. 4).

    Velocity ``0 -> peak_speed_mps -> 0`` within each phase: a linear ramp up over ``t_a``, a
    cruise, a linear ramp down over ``t_a``, with ``t_a = T_p - stroke_m / peak_speed_mps`` so
    the phase covers ``stroke_m``. At a ramp end the acceleration takes its value of the
    segment that starts there.

    Args:
        stroke_m: body travel per phase, m, > 0 (the paper: 0.14 m per half cycle).
        phase_duration_s: T_p, s, > 0 (the paper: 3 s).
        peak_speed_mps: cruise speed, m/s, in ``(stroke / T_p, 2 stroke / T_p]`` (the paper:
            0.056 m/s, so ``t_a = 0.5 s``).
        start_time_s: start of phase 0, s.
        start_x_m: x at ``start_time_s``, m.

    Raises:
        ParameterError: if a value is not finite or a length/duration/speed is not > 0.
        TrajectoryError: if the stroke cannot be covered at that peak speed in one phase.
    """

    stroke_m: float
    phase_duration_s: float
    peak_speed_mps: float
    start_time_s: float = 0.0
    start_x_m: float = 0.0

    def __post_init__(self) -> None:
        self._check_common()
        peak = positive_float("peak_speed_mps", self.peak_speed_mps, " m/s")
        object.__setattr__(self, "peak_speed_mps", peak)
        _ramp_time(self.stroke_m, self.phase_duration_s, peak, "trapezoidal")

    @property
    def ramp_time_s(self) -> float:
        """Duration of each ramp, s: ``T_p - stroke / peak``."""
        return _ramp_time(self.stroke_m, self.phase_duration_s, self.peak_speed_mps, "")

    @property
    def ramp_acceleration_mps2(self) -> float:
        """Magnitude of the ramp acceleration, m/s^2: ``peak / t_a``."""
        return self.peak_speed_mps / self.ramp_time_s

    def _within_phase(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        period, ta, vp = self.phase_duration_s, self.ramp_time_s, self.peak_speed_mps
        acc = vp / ta
        rest = period - tau
        up = tau < ta
        down = tau >= period - ta
        s = np.where(
            up,
            0.5 * acc * tau**2,
            np.where(down, self.stroke_m - 0.5 * acc * rest**2, vp * (tau - 0.5 * ta)),
        )
        v = np.where(up, acc * tau, np.where(down, acc * rest, vp))
        a = np.where(up, acc, np.where(down, -acc, 0.0))
        return s, v, a


@dataclass(frozen=True, kw_only=True)
class SmoothProfile(BodyProfile):
    """Rest-to-rest phases with raised-cosine velocity ramps: continuous acceleration.

    Ramp up: ``v = peak (1 - cos(pi tau / t_a)) / 2``; ramp down mirrored; cruise at the peak in
    between. A cosine ramp covers the same distance as a linear one, so the ramp time is the
    trapezoid's, ``t_a = T_p - stroke / peak``, and each phase covers ``stroke_m``. The
    acceleration ``peak pi / (2 t_a) sin(pi tau / t_a)`` is zero at both ends of each ramp.

    Args:
        stroke_m: body travel per phase, m, > 0.
        phase_duration_s: T_p, s, > 0.
        peak_speed_mps: cruise speed, m/s, in ``(stroke / T_p, 2 stroke / T_p]``.
        start_time_s: start of phase 0, s.
        start_x_m: x at ``start_time_s``, m.

    Raises:
        ParameterError: if a value is not finite or a length/duration/speed is not > 0.
        TrajectoryError: if the stroke cannot be covered at that peak speed in one phase.
    """

    stroke_m: float
    phase_duration_s: float
    peak_speed_mps: float
    start_time_s: float = 0.0
    start_x_m: float = 0.0

    def __post_init__(self) -> None:
        self._check_common()
        peak = positive_float("peak_speed_mps", self.peak_speed_mps, " m/s")
        object.__setattr__(self, "peak_speed_mps", peak)
        _ramp_time(self.stroke_m, self.phase_duration_s, peak, "smooth")

    @property
    def ramp_time_s(self) -> float:
        """Duration of each ramp, s: ``T_p - stroke / peak``."""
        return _ramp_time(self.stroke_m, self.phase_duration_s, self.peak_speed_mps, "")

    @property
    def peak_acceleration_mps2(self) -> float:
        """Largest acceleration magnitude, m/s^2: ``pi peak / (2 t_a)``."""
        return math.pi * self.peak_speed_mps / (2.0 * self.ramp_time_s)

    def _within_phase(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        period, ta, vp = self.phase_duration_s, self.ramp_time_s, self.peak_speed_mps
        w = math.pi / ta
        rest = period - tau
        up = tau < ta
        down = tau >= period - ta

        def ramp(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return (
                0.5 * vp * (x - np.sin(w * x) / w),
                0.5 * vp * (1.0 - np.cos(w * x)),
                0.5 * vp * w * np.sin(w * x),
            )

        s_up, v_up, a_up = ramp(tau)
        s_dn, v_dn, a_dn = ramp(rest)
        s = np.where(up, s_up, np.where(down, self.stroke_m - s_dn, vp * (tau - 0.5 * ta)))
        v = np.where(up, v_up, np.where(down, v_dn, vp))
        a = np.where(up, a_up, np.where(down, -a_dn, 0.0))
        return s, v, a


@dataclass(frozen=True, kw_only=True)
class ConstantVelocityProfile(BodyProfile):
    """Constant forward speed ``stroke_m / phase_duration_s``.

    Args:
        stroke_m: body travel per phase, m, > 0.
        phase_duration_s: T_p, s, > 0 (any: only the ratio matters).
        start_time_s: the time at which x = ``start_x_m``, s.
        start_x_m: x at ``start_time_s``, m.

    Raises:
        ParameterError: if a value is not finite or a length/duration is not > 0.
    """

    stroke_m: float
    phase_duration_s: float
    start_time_s: float = 0.0
    start_x_m: float = 0.0

    def __post_init__(self) -> None:
        self._check_common()

    def _within_phase(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        speed = self.average_speed_mps
        return speed * tau, np.full_like(tau, speed), np.zeros_like(tau)


def body_profile_for_gait(
    gait: GaitPattern,
    cycle_time_s: float,
    foot_stroke_m: float,
    *,
    kind: str = "trapezoidal",
    peak_speed_mps: float | None = None,
    ramp_fraction: float | None = None,
    start_x_m: float = 0.0,
) -> BodyProfile:
    """The body profile that moves each support foot by ``foot_stroke_m`` relative to the body.

    Mean speed ``S / (beta T)``. For ``"trapezoidal"`` and ``"smooth"`` the phase is the time
    between consecutive distinct lift-off instants (they must be evenly spaced), phase 0 starts
    at the first lift-off in ``[0, T)``, and the body travels ``S / (beta m)`` per phase with
    ``m`` lift-off instants per cycle; the body is at rest at every lift-off. The paper's tripod
    (T = 6 s, S = 0.14 m, peak 0.056 m/s) gives two 3 s phases of 0.14 m with ``t_a = 0.5 s``.

    Args:
        gait: the gait pattern.
        cycle_time_s: gait cycle time T, s, > 0.
        foot_stroke_m: distance a support foot travels backwards in the body frame during its
            support, m, > 0 (the paper: 0.14 m).
        kind: ``"trapezoidal"`` (the paper's), ``"smooth"`` or ``"constant"``.
        peak_speed_mps: cruise speed for the rest-to-rest kinds, m/s. Give this or
            ``ramp_fraction``, not both.
        ramp_fraction: ramp time over phase time ``t_a / T_p``, in ``(0, 0.5]``; default the
            paper's 1/6 when ``peak_speed_mps`` is not given.
        start_x_m: body x at time 0, m.

    Returns:
        A :class:`TrapezoidalProfile`, :class:`SmoothProfile` or
        :class:`ConstantVelocityProfile`.

    Raises:
        InputError: if ``kind`` is unknown (the message lists the valid kinds).
        ParameterError: if a number is not finite or out of range.
        TrajectoryError: if both ``peak_speed_mps`` and ``ramp_fraction`` are given, or the
            peak speed cannot cover the stroke.
        GaitError: for a rest-to-rest kind, if the gait's lift-off instants are not evenly
            spaced, or a support phase would not move the body by exactly ``foot_stroke_m``
            (use ``kind="constant"``).
    """
    if kind not in PROFILE_KINDS:
        raise InputError(f"unknown body profile kind {kind!r}; valid: {', '.join(PROFILE_KINDS)}")
    if not isinstance(gait, GaitPattern):
        raise InputError(f"gait must be a GaitPattern, got {type(gait).__name__}")
    period = positive_float("cycle_time_s", cycle_time_s, " s")
    stroke = positive_float("foot_stroke_m", foot_stroke_m, " m")
    x0 = finite_float("start_x_m", start_x_m, " m")
    mean_speed = stroke / (gait.duty_factor * period)
    if kind == "constant":
        if peak_speed_mps is not None or ramp_fraction is not None:
            raise TrajectoryError(
                "a constant-velocity profile takes neither peak_speed_mps nor ramp_fraction"
            )
        return ConstantVelocityProfile(
            stroke_m=mean_speed * period, phase_duration_s=period, start_x_m=x0
        )

    lift_offs = np.array(gait.lift_off_phases)
    m = lift_offs.size
    gaps = np.diff(np.append(lift_offs, lift_offs[0] + 1.0))
    if np.max(np.abs(gaps - 1.0 / m)) > 1e-6:
        raise GaitError(
            f"gait {gait.name!r}: lift-offs at phases "
            f"{', '.join(f'{p:.4g}' for p in lift_offs)} are not evenly spaced, so a "
            f"{kind} profile has no common phase; use kind='constant'"
        )
    phase = period / m
    phase_stroke = mean_speed * phase
    if peak_speed_mps is not None and ramp_fraction is not None:
        raise TrajectoryError("give peak_speed_mps or ramp_fraction, not both")
    if peak_speed_mps is None:
        fraction = PAPER_RAMP_FRACTION if ramp_fraction is None else ramp_fraction
        fraction = positive_float("ramp_fraction", fraction, "", "t_a / T_p in (0, 0.5]")
        if fraction > 0.5:
            raise TrajectoryError(
                f"ramp_fraction {fraction:g} is outside (0, 0.5]: the ramps would overlap"
            )
        peak_speed_mps = phase_stroke / (phase * (1.0 - fraction))
    start = (float(lift_offs[0]) * period) % phase  # phases begin at lift-off instants
    cls = TrapezoidalProfile if kind == "trapezoidal" else SmoothProfile
    profile0 = cls(
        stroke_m=phase_stroke,
        phase_duration_s=phase,
        peak_speed_mps=peak_speed_mps,
        start_time_s=start,
    )
    # the same profile, shifted so that x(0) = start_x_m
    profile: BodyProfile = cls(
        stroke_m=phase_stroke,
        phase_duration_s=phase,
        peak_speed_mps=peak_speed_mps,
        start_time_s=start,
        start_x_m=x0 - float(profile0.position(0.0)[0]),
    )
    _check_support_strokes(gait, period, stroke, profile)
    return profile


def _check_support_strokes(
    gait: GaitPattern, period: float, stroke: float, profile: BodyProfile
) -> None:
    """Raise GaitError if some leg's support does not move the body by exactly ``stroke``."""
    spans = gait.support_intervals(period)
    travel = profile.position(spans[:, 1]) - profile.position(spans[:, 0])
    off = np.abs(travel - stroke) > max(1e-9, PHASE_TOLERANCE * stroke)
    if np.any(off):
        i = int(np.flatnonzero(off)[0])
        raise GaitError(
            f"gait {gait.name!r}: with a rest-to-rest body profile the body would move "
            f"{travel[i]:.6g} m instead of the stroke {stroke:g} m while leg index {i} supports "
            "(its touchdown is not at a phase boundary or mid-phase); use kind='constant'"
        )


__all__ = [
    "PAPER_RAMP_FRACTION",
    "PROFILE_KINDS",
    "BodyMotion",
    "BodyProfile",
    "BodyTrajectory",
    "ConstantVelocityProfile",
    "ProfileSamples",
    "SmoothProfile",
    "TrapezoidalProfile",
    "body_profile_for_gait",
]
