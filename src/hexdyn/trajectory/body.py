"""Body motion: the trunk's forward travel along the world x axis at a constant height.

The trunk moves straight ahead, parallel to the ground, without turning (the paper's
assumptions a-b). A *profile* gives its forward position, velocity and acceleration along x.
Every profile is periodic in *phases*: phase ``k`` covers
``[start_time_s + k T_p, start_time_s + (k + 1) T_p)``, the body advances ``stroke_m`` during
each, so ``x(t) = start_x_m + k stroke_m + s(tau)`` with ``tau`` the time into the phase. Any
number of cycles, and times before ``start_time_s``, follow from that.

A :class:`BodyMotion` may add a lateral *sway* to the forward profile: :class:`DiagonalSway`
keeps the body centre on the line through the two support footholds of a trot-like gait
(``y = y_0 + k (x - x_0)`` for the line of the current support phase), so ``y' = k x'`` and
``y'' = k x''``; :class:`SupportLine` is one such line for all times.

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
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import ClassVar, NamedTuple

import numpy as np

from hexdyn._checks import as_times, finite_float, positive_float
from hexdyn.errors import GaitError, InputError, TrajectoryError
from hexdyn.gait import PHASE_TOLERANCE, GaitPattern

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
        # a time within rounding of a phase start is in the phase it starts, as in the gait
        k = np.floor(x + PHASE_TOLERANCE)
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
            height_m: height of the body-frame origin above the ground (z = 0), m, finite
                (the paper: 0.13 m; <= 0 where the origin lies below the trunk, on the ground).
            y_m: lateral position, m.

        Returns:
            :class:`BodyTrajectory` with ``(N, 3)`` arrays.

        Raises:
            ParameterError: if ``height_m`` or ``y_m`` is not finite.
            InputError: if ``t_s`` is not 1-D or contains NaN/inf.
        """
        height = finite_float("height_m", height_m, " m")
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


#: Times closer than this to a phase switch of a :class:`DiagonalSway` belong to the phase
#: that starts there, s (the planner rounds its phase starts to 1e-9 s).
SWAY_TIME_TOLERANCE_S = 1e-9


class LateralSway(ABC):
    """A lateral body offset that follows a line in the ground plane: ``y = y_0 + k (x - x_0)``.

    Subclasses give, for each time, the line the body centre follows (:meth:`lines`); the
    offset and its derivatives follow from the body's forward motion.
    """

    @abstractmethod
    def lines(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The line followed at each time: ``(x_0 m, y_0 m, slope k)``, each ``(N,)``."""

    def lateral(
        self,
        t_s: np.ndarray,
        x_m: np.ndarray,
        xd_mps: np.ndarray,
        xdd_mps2: np.ndarray,
        *,
        line_time_s: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lateral position (m), velocity (m/s) and acceleration (m/s^2), each ``(N,)``.

        Args:
            t_s: ``(N,)`` sample times, s.
            x_m: ``(N,)`` the body's x, m; ``xd_mps``, ``xdd_mps2`` its derivatives.
            xd_mps: ``(N,)`` x velocity, m/s.
            xdd_mps2: ``(N,)`` x acceleration, m/s^2.
            line_time_s: ``(N,)`` times whose line to follow instead of ``t_s``'s (a support
                phase's touchdown picks its line up to and including its lift-off).
        """
        x0, y0, slope = self.lines(t_s if line_time_s is None else line_time_s)
        return self._adjusted(t_s, y0 + slope * (x_m - x0), slope * xd_mps, slope * xdd_mps2)

    def _adjusted(
        self, t_s: np.ndarray, y_m: np.ndarray, yd_mps: np.ndarray, ydd_mps2: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The offset at ``t_s`` from the line's (m, m/s, m/s^2, each ``(N,)``): the line's.

        Subclasses that add to the line's offset override this.
        """
        return y_m, yd_mps, ydd_mps2


@dataclass(frozen=True)
class SupportLine(LateralSway):
    """One line ``y = y_m + slope (x - x_m)`` followed at every time (world frame).

    Args:
        x_m: x of a point on the line, m.
        y_m: y of that point, m.
        slope: dy/dx of the line.
    """

    x_m: float
    y_m: float
    slope: float

    def lines(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same line at every time: three ``(N,)`` arrays."""
        n = np.shape(t_s)[0]
        return np.full(n, self.x_m), np.full(n, self.y_m), np.full(n, self.slope)


@dataclass(frozen=True)
class DiagonalSway(LateralSway):
    """Per support phase, the line through the two support footholds; repeats every cycle.

    Phase ``j`` covers ``[start_s[j], start_s[j + 1])`` (the last one up to
    ``start_s[0] + cycle_time_s``) and follows ``y = y_m[j] + slope[j] (x - x_m[j])``; in the
    next cycle the footholds, so the lines, are ``advance_m`` further along x. A time at a
    switch belongs to the phase that starts there.

    Args:
        cycle_time_s: the gait cycle T, s, > 0.
        start_s: ``(m,)`` increasing phase starts within ``[start_s[0], start_s[0] + T)``, s.
        x_m: ``(m,)`` x of a point on each phase's line (the first foothold), m.
        y_m: ``(m,)`` y of that point, m.
        slope: ``(m,)`` dy/dx of each line.
        advance_m: the body's travel per cycle, m.

    Raises:
        ParameterError: a value is not finite, or the cycle time is not > 0.
        TrajectoryError: the arrays differ in length, or the starts are not increasing within
            one cycle.
    """

    cycle_time_s: float
    start_s: tuple[float, ...]
    x_m: tuple[float, ...]
    y_m: tuple[float, ...]
    slope: tuple[float, ...]
    advance_m: float

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "cycle_time_s", positive_float("cycle_time_s", self.cycle_time_s, " s")
        )
        object.__setattr__(self, "advance_m", finite_float("advance_m", self.advance_m, " m"))
        for name in ("start_s", "x_m", "y_m", "slope"):
            values = tuple(finite_float(name, v, "") for v in getattr(self, name))
            object.__setattr__(self, name, values)
        sizes = {len(self.start_s), len(self.x_m), len(self.y_m), len(self.slope)}
        if len(sizes) != 1 or not self.start_s:
            raise TrajectoryError(
                "DiagonalSway needs one start, point and slope per phase, got "
                f"{len(self.start_s)}, {len(self.x_m)}, {len(self.y_m)}, {len(self.slope)}"
            )
        starts = np.asarray(self.start_s)
        if np.any(np.diff(starts) <= 0.0) or starts[-1] - starts[0] >= self.cycle_time_s:
            raise TrajectoryError(
                f"DiagonalSway phase starts {self.start_s} s must increase within one cycle of "
                f"{self.cycle_time_s:g} s"
            )

    def phase_index(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(cycle index, phase index)`` of each time, both ``(N,)`` int."""
        t = np.asarray(t_s, dtype=float)
        period, first = self.cycle_time_s, self.start_s[0]
        shifted = t - first + SWAY_TIME_TOLERANCE_S
        cycle = np.floor(shifted / period)
        into = shifted - cycle * period
        relative = np.asarray(self.start_s) - first
        phase = np.clip(np.searchsorted(relative, into, side="right") - 1, 0, len(relative) - 1)
        return cycle.astype(np.int64), phase

    def lines(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The line of each time's support phase: three ``(N,)`` arrays."""
        cycle, phase = self.phase_index(t_s)
        x0 = np.asarray(self.x_m)[phase] + cycle * self.advance_m
        return x0, np.asarray(self.y_m)[phase], np.asarray(self.slope)[phase]

    def line_at(self, t_s: float) -> SupportLine:
        """The line of the support phase that ``t_s`` is in (a switch: the one it starts)."""
        x0, y0, slope = self.lines(np.array([float(t_s)]))
        return SupportLine(float(x0[0]), float(y0[0]), float(slope[0]))

    def switches(self, t_from_s: float, t_to_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Phase switches in ``[t_from_s, t_to_s)`` and the start of the phase before each, s."""
        period, first = self.cycle_time_s, self.start_s[0]
        starts = np.asarray(self.start_s)
        before = np.roll(starts, 1)
        before[0] -= period
        k0 = math.floor((t_from_s - first) / period) - 1
        k1 = math.ceil((t_to_s - first) / period) + 1
        cycles = np.arange(k0, k1 + 1)[:, None] * period
        at, prev = (starts + cycles).ravel(), (before + cycles).ravel()
        keep = (at >= t_from_s - SWAY_TIME_TOLERANCE_S) & (at < t_to_s - SWAY_TIME_TOLERANCE_S)
        return at[keep], prev[keep]


@dataclass(frozen=True)
class BodyMotion:
    """The trunk's motion: a forward profile at a constant height and lateral position.

    The trunk stays parallel to the ground and heads along world +x (the paper's assumptions),
    so the body frame is the world frame translated by :meth:`at`'s positions. A ``sway`` adds
    a lateral offset that follows a line through the ground plane (the y of the line at the
    body's x), with its velocity and acceleration.

    Args:
        profile: the forward-motion profile.
        height_m: height of the body-frame origin above the ground, m, finite (the paper:
            0.13 m; <= 0 where the origin lies below the trunk, e.g. on the ground).
        y_m: lateral position of the body, m.
        sway: a :class:`LateralSway` added to ``y_m`` (None: none).

    Raises:
        InputError: if ``profile`` is not a :class:`BodyProfile` or ``sway`` not a
            :class:`LateralSway`.
        ParameterError: if ``height_m`` or ``y_m`` is not finite.
    """

    profile: BodyProfile
    height_m: float
    y_m: float = 0.0
    sway: LateralSway | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.profile, BodyProfile):
            raise InputError(
                f"profile must be a BodyProfile (e.g. TrapezoidalProfile), got "
                f"{type(self.profile).__name__}"
            )
        if self.sway is not None and not isinstance(self.sway, LateralSway):
            raise InputError(
                f"sway must be a LateralSway (e.g. DiagonalSway) or None, got "
                f"{type(self.sway).__name__}"
            )
        object.__setattr__(
            self,
            "height_m",
            finite_float("height_m", self.height_m, " m"),
        )
        object.__setattr__(self, "y_m", finite_float("y_m", self.y_m, " m"))

    def at(self, t_s: Times, *, line_time_s: Times | None = None) -> BodyTrajectory:
        """The body's position, velocity and acceleration in the world at ``t_s`` (N,) s.

        Args:
            t_s: ``(N,)`` sample times, s.
            line_time_s: ``(N,)`` with a :class:`DiagonalSway`, the times whose support phase's
                line each sample follows (e.g. the touchdown of the support that ends at a
                lift-off, for the body just before that lift-off); default ``t_s``.
        """
        trajectory = self.profile.world_trajectory(t_s, self.height_m, y_m=self.y_m)
        if self.sway is None:
            return trajectory
        line_t = None if line_time_s is None else as_times(line_time_s)
        y, yd, ydd = self.sway.lateral(
            trajectory.t_s,
            trajectory.position_world[:, 0],
            trajectory.velocity_world[:, 0],
            trajectory.acceleration_world[:, 0],
            line_time_s=line_t,
        )
        trajectory.position_world[:, 1] += y
        trajectory.velocity_world[:, 1] = yd
        trajectory.acceleration_world[:, 1] = ydd
        return trajectory

    def path(self) -> BodyMotion:
        """The same motion without the sway (the path the footholds are placed from)."""
        return self if self.sway is None else replace(self, sway=None)

    def holding_line(self, t_s: float) -> BodyMotion:
        """The motion that follows the line of the support phase at ``t_s`` at every time.

        With a :class:`DiagonalSway` the line of the phase ``t_s`` is in (at a switch, the
        phase it starts), extended to all times: a support phase's own motion up to and
        including its lift-off. Otherwise this motion.
        """
        if isinstance(self.sway, DiagonalSway):
            return replace(self, sway=self.sway.line_at(t_s))
        return self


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
            f"phase of {period:g} s needs a peak speed in ({low:.6g}, {high:.6g}] m/s; give "
            f"one in that range, or peak_speed_mps=None for ramps of the paper's share of each "
            f"phase ({Fraction(PAPER_RAMP_FRACTION).limit_denominator(100)}), whatever the cycle "
            "time and stroke"
        )
    return min(period - stroke / peak, 0.5 * period)


@dataclass(frozen=True, kw_only=True)
class _RestToRestProfile(BodyProfile):
    """Rest-to-rest phases: ramp up to a cruise speed and back to rest within each phase.

    The ramp time follows from the stroke, ``t_a = T_p - stroke / peak``; subclasses give the
    ramps' shape (:meth:`_within_phase`).
    """

    stroke_m: float
    phase_duration_s: float
    peak_speed_mps: float
    start_time_s: float = 0.0
    start_x_m: float = 0.0

    #: Name used in error messages.
    _kind: ClassVar[str] = "rest-to-rest"

    def __post_init__(self) -> None:
        self._check_common()
        peak = positive_float("peak_speed_mps", self.peak_speed_mps, " m/s")
        object.__setattr__(self, "peak_speed_mps", peak)
        _ramp_time(self.stroke_m, self.phase_duration_s, peak, self._kind)

    @property
    def ramp_time_s(self) -> float:
        """Duration of each ramp, s: ``T_p - stroke / peak``."""
        return _ramp_time(self.stroke_m, self.phase_duration_s, self.peak_speed_mps, "")


@dataclass(frozen=True, kw_only=True)
class TrapezoidalProfile(_RestToRestProfile):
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

    @property
    def ramp_acceleration_mps2(self) -> float:
        """Magnitude of the ramp acceleration, m/s^2: ``peak / t_a``."""
        return self.peak_speed_mps / self.ramp_time_s

    def _within_phase(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        period, ta, vp = self.phase_duration_s, self.ramp_time_s, self.peak_speed_mps
        acc = vp / ta
        rest = period - tau
        # a time within rounding of a ramp's end is in the segment that starts there
        slack = PHASE_TOLERANCE * period
        up = tau < ta - slack
        down = tau >= period - ta - slack
        s = np.where(
            up,
            0.5 * acc * tau**2,
            np.where(down, self.stroke_m - 0.5 * acc * rest**2, vp * (tau - 0.5 * ta)),
        )
        v = np.where(up, acc * tau, np.where(down, acc * rest, vp))
        a = np.where(up, acc, np.where(down, -acc, 0.0))
        return s, v, a


@dataclass(frozen=True, kw_only=True)
class SmoothProfile(_RestToRestProfile):
    """Rest-to-rest phases with raised-cosine velocity ramps: continuous acceleration.

    Ramp up: ``v = peak (1 - cos(pi tau / t_a)) / 2``; ramp down mirrored; cruise at the peak in
    between. A cosine ramp covers the same distance as a linear one, so the ramp time is the
    trapezoid's, ``t_a = T_p - stroke / peak``, and each phase covers ``stroke_m``. The
    acceleration ``peak pi / (2 t_a) sin(pi tau / t_a)`` is zero at both ends of each ramp.

    Args and Raises: as :class:`TrapezoidalProfile` (the same fields, checked alike).
    """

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
    # x at 0 and at every leg's touchdown and lift-off, in one evaluation
    spans = gait.support_intervals(period)
    x_unshifted = profile0.position(np.concatenate([[0.0], spans[:, 0], spans[:, 1]]))
    n_legs = spans.shape[0]
    travel = x_unshifted[1 + n_legs :] - x_unshifted[1 : 1 + n_legs]
    _check_support_strokes(gait, stroke, travel)
    # the same profile, shifted so that x(0) = start_x_m
    return cls(
        stroke_m=phase_stroke,
        phase_duration_s=phase,
        peak_speed_mps=peak_speed_mps,
        start_time_s=start,
        start_x_m=x0 - float(x_unshifted[0]),
    )


def _check_support_strokes(gait: GaitPattern, stroke: float, travel: np.ndarray) -> None:
    """Raise GaitError if some leg's support does not move the body by exactly ``stroke``.

    Args:
        gait: the gait pattern.
        stroke: the support stroke, m.
        travel: (n_legs,) the body's travel over each leg's support, m.
    """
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
    "DiagonalSway",
    "LateralSway",
    "ProfileSamples",
    "SmoothProfile",
    "SupportLine",
    "TrapezoidalProfile",
    "body_profile_for_gait",
]
