"""A balanced lateral sway: the zero-moment point (ZMP) kept on the feet that support.

The body's sideways motion keeps the ZMP on the support line (two feet) or well inside the
support polygon (three or more).

On flat ground the ZMP of a robot whose centre of mass is at height ``h`` above the ground moves
with a lateral shift ``d(t)`` of the centre of mass by ``d - tau d''`` with ``tau = h / (g +
c_z'')``: the linear inverted pendulum. To move the ZMP by ``rho(t)`` the body follows the
periodic solution of

    d(t) - tau(t) d''(t) = rho(t),

which is unique (the operator is positive), continuous in position and velocity, and whose
acceleration jumps where ``rho`` does: at the switches of the support phases, where the ZMP may
jump from one support line to the next while the body cannot. :class:`SwayCorrection` is that
solution as a periodic cubic spline over the gait cycle, collocated at chosen knots (the
analysis' sample instants), twice differentiable within each support phase and once at its
ends; :class:`BalancedSway` adds it to a :class:`~hexdyn.trajectory.body.DiagonalSway` (the
trot's support lines; zero lines for the crawl).

:func:`zmp_shift_needed` says, per sample, how far sideways the ZMP must move: onto the line
through the two support feet, or into the middle of the support polygon's chord at the ZMP's
x (at least :data:`BAND_FRACTION` of the chord from either side).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from hexdyn._checks import as_times
from hexdyn.errors import TrajectoryError
from hexdyn.gait import GaitPattern
from hexdyn.trajectory.body import BodyMotion, BodyProfile, DiagonalSway, TrapezoidalProfile

#: A polygon's ZMP must be this fraction of the chord (the polygon's width at the ZMP's x) away
#: from either side: inside the middle half of the chord.
BAND_FRACTION = 0.25

#: Knots closer than this to a phase switch are left out (the switch is a knot itself), s.
KNOT_GAP_S = 1e-6

#: Knots of a sway over a cycle away from the switches; a denser grid of samples is thinned.
MAX_KNOTS = 400

#: Fewest knot intervals of a support phase.
MIN_PHASE_KNOTS = 4


@dataclass(frozen=True, eq=False)
class SwayKnots:
    """Where a sway is collocated over one gait cycle ``[first, first + T)``.

    Attributes:
        cycle_time_s: the cycle T, s.
        boundaries_s: (P,) the phases' starts within one cycle, increasing: the support
            phases' and the instants where the body's acceleration jumps, s.
        knot_s: tuple of P arrays: each phase's knots from its start to the next phase's start
            (both included), s.
        sample_s: (K,) the instants whose dynamics the collocation reads: every knot, the last
            of each phase moved ``KNOT_GAP_S`` back into it (its left limit), s.
    """

    cycle_time_s: float
    boundaries_s: np.ndarray
    knot_s: tuple[np.ndarray, ...]
    sample_s: np.ndarray


def acceleration_breaks(profile: BodyProfile, cycle_time_s: float) -> np.ndarray:
    """The instants in ``[0, T)`` where a profile's acceleration jumps, s (sorted).

    A trapezoid's phase starts and ramp ends; none for the smooth and constant profiles.
    """
    if not isinstance(profile, TrapezoidalProfile):
        return np.zeros(0)
    phase, ramp = profile.phase_duration_s, profile.ramp_time_s
    k = np.arange(-1, math.ceil(cycle_time_s / phase) + 1)[:, None]
    times = profile.start_time_s + k * phase + np.array([0.0, ramp, phase - ramp])
    times = np.sort(np.mod(times.ravel(), cycle_time_s))
    # the same instant from two phases differs by rounding; a cycle's end is its start
    distinct = np.concatenate([[True], np.diff(times) > KNOT_GAP_S])
    times = times[distinct]
    if len(times) > 1 and times[-1] > cycle_time_s - KNOT_GAP_S:
        times = times[:-1]
    return times


def sway_knots(
    boundaries_s: np.ndarray,
    cycle_time_s: float,
    rate_hz: float,
    breaks_s: np.ndarray | None = None,
) -> SwayKnots:
    """Knots of a sway: the phase switches and the sample instants ``k / rate_hz`` in a cycle.

    When a cycle holds a whole number of samples, those are the knots (every m-th of them
    beyond :data:`MAX_KNOTS`, and all within 2 m samples of a switch), so the balance is
    collocated where the analysis samples it; otherwise a uniform grid of :data:`MAX_KNOTS`.
    Each phase gets at least :data:`MIN_PHASE_KNOTS` intervals. Instants where the body's
    acceleration jumps (``breaks_s``) end phases too: the ZMP jumps there.

    Args:
        boundaries_s: (P,) the support phases' starts within ``[0, T)``, s.
        cycle_time_s: the cycle T, s.
        rate_hz: the sampling rate, Hz.
        breaks_s: more instants in ``[0, T)`` where the spline may lose its continuity of the
            second derivative (:func:`acceleration_breaks`), s.
    """
    period = float(cycle_time_s)
    starts = np.sort(np.asarray(boundaries_s, dtype=float))
    if breaks_s is not None and len(breaks_s):
        extra = np.asarray(breaks_s, dtype=float)
        gap = np.min(np.abs(extra[:, None] - np.append(starts, starts[0] + period)), axis=1)
        merged = np.sort(np.concatenate([starts, extra[gap > KNOT_GAP_S]]))
        starts = merged[np.concatenate([[True], np.diff(merged) > KNOT_GAP_S])]
    per_cycle = period * float(rate_hz)
    if abs(per_cycle - round(per_cycle)) < 1e-6:
        # the analysis' own sample times, computed as it computes them (k / rate): every
        # m-th, and all of them within 2 m samples of a switch, where the dynamics jump
        instants = np.arange(round(per_cycle)) / float(rate_hz)
        every = max(1, math.ceil(len(instants) / MAX_KNOTS))
        near = np.min(np.abs(instants[:, None] - np.append(starts, starts[0] + period)), axis=1)
        keep = (np.arange(len(instants)) % every == 0) | (near <= 2.0 * every / float(rate_hz))
        grid = instants[keep]
    else:
        grid = np.arange(MAX_KNOTS) * (period / MAX_KNOTS)
    ends = np.append(starts[1:], starts[0] + period)
    grid = starts[0] + np.mod(grid - starts[0], period)
    knots, samples = [], []
    for start, end in zip(starts, ends, strict=True):
        inside = grid[(grid > start + KNOT_GAP_S) & (grid < end - KNOT_GAP_S)]
        if inside.size < MIN_PHASE_KNOTS - 1:
            inside = np.linspace(start, end, MIN_PHASE_KNOTS + 1)[1:-1]
        phase = np.concatenate([[start], np.sort(inside), [end]])
        knots.append(phase)
        samples.append(np.concatenate([phase[:-1], [end - KNOT_GAP_S]]))
    return SwayKnots(period, starts, tuple(knots), np.concatenate(samples))


@dataclass(frozen=True, eq=False)
class SwayCorrection:
    """A periodic lateral offset ``d(t)``, m: a cubic spline per support phase, C1 at switches.

    Built by :func:`solve_sway_correction`. Within each interval between knots
    ``d(t) = M_i b^3 / (6 h) + M_j a^3 / (6 h) + (d_i / h - M_i h / 6) b + (d_j / h - M_j h / 6) a``
    with ``a = t - t_i``, ``b = h - a``; ``M`` the second derivatives at the ends.

    Attributes:
        cycle_time_s: the period T, s.
        start_s: (I,) the intervals' starts within one cycle, increasing, s.
        width_s: (I,) the intervals' lengths, s.
        value_m: (I, 2) d at each interval's ends, m.
        second_mps2: (I, 2) d'' at each interval's ends (one-sided), m/s^2.
        rho_m: (K,) the ZMP shifts collocated, m (at :attr:`SwayKnots.sample_s`).
    """

    cycle_time_s: float
    start_s: np.ndarray
    width_s: np.ndarray
    value_m: np.ndarray
    second_mps2: np.ndarray
    rho_m: np.ndarray

    def evaluate(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``d`` (m), ``d'`` (m/s) and ``d''`` (m/s^2) at times ``t_s`` (N,), each (N,).

        A time at a phase switch takes the values of the phase it starts.
        """
        t = as_times(t_s)
        first = float(self.start_s[0])
        u = first + np.mod(t - first, self.cycle_time_s)
        last = len(self.start_s) - 1
        i = np.clip(np.searchsorted(self.start_s, u + 1e-9, side="right") - 1, 0, last)
        h = self.width_s[i]
        a = u - self.start_s[i]
        b = h - a
        m0, m1 = self.second_mps2[i, 0], self.second_mps2[i, 1]
        c0 = self.value_m[i, 0] / h - m0 * h / 6.0
        c1 = self.value_m[i, 1] / h - m1 * h / 6.0
        d = (m0 * b**3 + m1 * a**3) / (6.0 * h) + c0 * b + c1 * a
        dd = (-m0 * b**2 + m1 * a**2) / (2.0 * h) - c0 + c1
        ddd = (m0 * b + m1 * a) / h
        return d, dd, ddd


def solve_sway_correction(
    knots: SwayKnots, tau_s2: np.ndarray, rho_m: np.ndarray
) -> SwayCorrection:
    """The periodic solution of ``d - tau d'' = rho`` collocated at the knots.

    Unknowns: d at every knot (shared at a switch) and d'' at every knot (one per side at a
    switch). Equations: the collocation at every knot (a phase's last knot with that phase's
    left limit), C2 at the knots inside a phase, C1 at every switch.

    Args:
        knots: the knots (:func:`sway_knots`).
        tau_s2: (K,) ``h / (g + c_z'')`` at :attr:`SwayKnots.sample_s`, s^2, >= 0.
        rho_m: (K,) the ZMP shift wanted there, m.

    Returns:
        The :class:`SwayCorrection`.

    Raises:
        TrajectoryError: tau or rho are not finite, or of the wrong length.
    """
    tau = np.asarray(tau_s2, dtype=float)
    rho = np.asarray(rho_m, dtype=float)
    k_total = knots.sample_s.shape[0]
    if tau.shape != (k_total,) or rho.shape != (k_total,):
        raise TrajectoryError(
            f"a sway over {k_total} knots needs {k_total} tau and rho values, got "
            f"{tau.shape} and {rho.shape}"
        )
    if not (np.isfinite(tau).all() and np.isfinite(rho).all()) or np.any(tau < 0.0):
        raise TrajectoryError("the pendulum's tau (>= 0, s^2) and the ZMP shifts must be finite")
    n_int = [len(phase) - 1 for phase in knots.knot_s]
    n_phases = len(n_int)
    value_start = np.concatenate([[0], np.cumsum(n_int)[:-1]])
    n_values = int(sum(n_int))
    second_start = n_values + np.concatenate([[0], np.cumsum([n + 1 for n in n_int])[:-1]])
    size = n_values + sum(n + 1 for n in n_int)

    def value(j: int, i: int) -> int:
        if i == n_int[j]:
            return int(value_start[(j + 1) % n_phases])
        return int(value_start[j] + i)

    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    rhs = np.zeros(size)
    eq = 0

    def put(row: int, col: int, v: float) -> None:
        rows.append(row)
        cols.append(col)
        vals.append(v)

    sample = 0
    for j, phase in enumerate(knots.knot_s):
        widths = np.diff(phase)
        for i in range(n_int[j] + 1):  # collocation
            put(eq, value(j, i), 1.0)
            put(eq, int(second_start[j] + i), -float(tau[sample]))
            rhs[eq] = rho[sample]
            eq += 1
            sample += 1
        for i in range(1, n_int[j]):  # C2 inside the phase: equal slopes from both sides
            hl, hr = float(widths[i - 1]), float(widths[i])
            m = int(second_start[j])
            put(eq, value(j, i - 1), -1.0 / hl)
            put(eq, value(j, i), 1.0 / hl + 1.0 / hr)
            put(eq, value(j, i + 1), -1.0 / hr)
            put(eq, m + i - 1, hl / 6.0)
            put(eq, m + i, (hl + hr) / 3.0)
            put(eq, m + i + 1, hr / 6.0)
            eq += 1
    for j in range(n_phases):  # C1 at the switch from phase j to phase j + 1
        nxt = (j + 1) % n_phases
        hl = float(np.diff(knots.knot_s[j])[-1])
        hr = float(np.diff(knots.knot_s[nxt])[0])
        n = n_int[j]
        put(eq, value(j, n - 1), -1.0 / hl)
        put(eq, value(j, n), 1.0 / hl + 1.0 / hr)
        put(eq, value(nxt, 1), -1.0 / hr)
        put(eq, int(second_start[j] + n - 1), hl / 6.0)
        put(eq, int(second_start[j] + n), hl / 3.0)
        put(eq, int(second_start[nxt]), hr / 3.0)
        put(eq, int(second_start[nxt] + 1), hr / 6.0)
        eq += 1
    matrix = scipy.sparse.csc_matrix((vals, (rows, cols)), shape=(size, size))
    solution = scipy.sparse.linalg.spsolve(matrix, rhs)
    if not np.isfinite(solution).all():  # pragma: no cover - the operator is positive
        raise TrajectoryError("the balanced sway's collocation is singular")
    starts, widths_all, values, seconds = [], [], [], []
    for j, phase in enumerate(knots.knot_s):
        starts.append(phase[:-1])
        widths_all.append(np.diff(phase))
        ends = [value(j, i) for i in range(n_int[j] + 1)]
        d = solution[ends]
        m = solution[int(second_start[j]) : int(second_start[j]) + n_int[j] + 1]
        values.append(np.stack([d[:-1], d[1:]], axis=1))
        seconds.append(np.stack([m[:-1], m[1:]], axis=1))
    return SwayCorrection(
        cycle_time_s=knots.cycle_time_s,
        start_s=np.concatenate(starts),
        width_s=np.concatenate(widths_all),
        value_m=np.concatenate(values),
        second_mps2=np.concatenate(seconds),
        rho_m=rho.copy(),
    )


@dataclass(frozen=True)
class BalancedSway(DiagonalSway):
    """Support lines (a :class:`DiagonalSway`) plus a :class:`SwayCorrection` that balances.

    The body's lateral offset is the line's ``y`` at the body's ``x`` plus ``correction(t)``
    (continuous in position and velocity), with their velocities and accelerations. For a gait
    without support lines (the crawl) the lines are ``y = 0``.

    Args:
        correction: the periodic offset (:func:`solve_sway_correction`).
        (the rest as :class:`DiagonalSway`)
    """

    correction: SwayCorrection = field(compare=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.correction, SwayCorrection):
            raise TrajectoryError(
                f"BalancedSway needs a SwayCorrection, got {type(self.correction).__name__}"
            )

    def _adjusted(
        self, t_s: np.ndarray, y_m: np.ndarray, yd_mps: np.ndarray, ydd_mps2: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The lines' offset (m, m/s, m/s^2, each ``(N,)``) plus the correction at ``t_s``."""
        d, dd, ddd = self.correction.evaluate(np.asarray(t_s, dtype=float))
        return y_m + d, yd_mps + dd, ydd_mps2 + ddd

    @classmethod
    def on(
        cls, lines: DiagonalSway | None, correction: SwayCorrection, advance_m: float
    ) -> BalancedSway:
        """A balanced sway on ``lines`` (None: the path itself, ``y = 0`` in every phase)."""
        if lines is None:
            lines = DiagonalSway(correction.cycle_time_s, (0.0,), (0.0,), (0.0,), (0.0,), advance_m)
        base = {item.name: getattr(lines, item.name) for item in fields(DiagonalSway)}
        return cls(**base, correction=correction)


def zmp_shift_needed(
    zmp_xy: np.ndarray,
    feet_world: np.ndarray,
    contact: np.ndarray,
    line_moment_Nm: np.ndarray,
    line_gain_N: np.ndarray,
) -> np.ndarray:
    """How far along world y the ZMP must move at each sample, m, (N,).

    Two feet: ``-moment / gain``, the shift that cancels the moment about the line through
    them (``line_moment_Nm``, with ``line_gain_N`` its change per metre of lateral shift of the
    centre of mass). Three or more: zero while the ZMP is inside the middle half of the
    polygon's chord at its x (:data:`BAND_FRACTION` from either side), else the shift onto
    that band's nearer edge. Otherwise (one foot, none, a degenerate polygon): zero.

    Args:
        zmp_xy: (N, 2) the ZMP, m, world.
        feet_world: (N, n_legs, 3) the feet, m, world.
        contact: (N, n_legs) bool.
        line_moment_Nm: (N,) moment about the two-foot support line, N·m (any value elsewhere).
        line_gain_N: (N,) its derivative with respect to a lateral shift, N.
    """
    n = zmp_xy.shape[0]
    shift = np.zeros(n)
    count = contact.sum(axis=1)
    two = count == 2
    gain = np.where(two & (np.abs(line_gain_N) > 0.0), line_gain_N, 1.0)
    shift[two] = -line_moment_Nm[two] / gain[two]
    for k in np.flatnonzero(count >= 3):
        lo, hi = _chord(feet_world[k, contact[k], :2], float(zmp_xy[k, 0]))
        if hi - lo <= 0.0:
            continue
        margin = BAND_FRACTION * (hi - lo)
        y = float(zmp_xy[k, 1])
        shift[k] = float(np.clip(y, lo + margin, hi - margin)) - y
    return shift


def _chord(points_xy: np.ndarray, x: float) -> tuple[float, float]:
    """The y range at ``x`` of the convex hull of ``points_xy`` (k, 2), x clipped to its range.

    The hull's section at ``x`` is spanned by the segments between two of the points that
    cross ``x`` (the hull's edges among them), so no hull is built.
    """
    px, py = points_xy[:, 0], points_xy[:, 1]
    x = float(np.clip(x, px.min(), px.max()))
    i, j = np.triu_indices(len(px), 1)
    span = px[j] - px[i]
    crosses = ((px[i] - x) * (px[j] - x) <= 0.0) & (np.abs(span) > 1e-12)
    at = np.abs(px - x) <= 1e-12
    ys = [py[at]]
    if crosses.any():
        s = (x - px[i][crosses]) / span[crosses]
        ys.append(py[i][crosses] + s * (py[j][crosses] - py[i][crosses]))
    y = np.concatenate(ys)
    return float(y.min()), float(y.max())


def zmp_on_ground(
    force_world: np.ndarray,
    moment_world: np.ndarray,
    point_world: np.ndarray,
    ground_z_m: np.ndarray,
) -> np.ndarray:
    """The zero-moment point of a contact wrench on the horizontal plane ``z = ground_z_m``.

    The point of the plane about which the wrench has no horizontal moment: with
    ``dz = point_z - ground_z``, ``x = point_x - (M_y + dz F_x) / F_z`` and
    ``y = point_y - (dz F_y - M_x) / F_z``. For feet on that plane pushing with ``F_z > 0`` it
    is their centre of pressure, so it lies in the support polygon exactly when the feet can
    carry the wrench.

    Args:
        force_world: (N, 3) the force the ground must apply on the robot, N, world.
        moment_world: (N, 3) its moment about ``point_world``, N·m, world.
        point_world: (N, 3) the point the moment is taken about, m, world.
        ground_z_m: (N,) the ground's height, m.

    Returns:
        (N, 2) the ZMP's x and y, m; NaN where ``F_z <= 0`` (no support can carry it).
    """
    f, m, b = force_world, moment_world, point_world
    dz = b[:, 2] - ground_z_m
    with np.errstate(divide="ignore", invalid="ignore"):
        fz = np.where(f[:, 2] > 0.0, f[:, 2], np.nan)
        x = b[:, 0] - (m[:, 1] + dz * f[:, 0]) / fz
        y = b[:, 1] - (dz * f[:, 1] - m[:, 0]) / fz
    return np.stack([x, y], axis=1)


def support_line_moment(
    force_world: np.ndarray,
    moment_world: np.ndarray,
    point_world: np.ndarray,
    feet_world: np.ndarray,
    contact: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The wrench's moment about the line through two support feet, and its lateral gain.

    Two point feet carry any wrench but its moment about the line through them. Per sample
    with exactly two feet down, ``u . (M + (b - p_a) x F)`` with ``u`` the unit vector from
    the first foot ``p_a`` to the second, and ``F . (u x e_y)``, the moment's change per metre
    of shift of the centre of mass along world y (N); zero elsewhere.

    Args:
        force_world: (N, 3) N, world; moment_world: (N, 3) about point_world, N·m.
        moment_world: (N, 3) N·m.
        point_world: (N, 3) m.
        feet_world: (N, n_legs, 3) m.
        contact: (N, n_legs) bool.

    Returns:
        ``(moment (N,) N·m, gain (N,) N)``.
    """
    n = force_world.shape[0]
    moment, gain = np.zeros(n), np.zeros(n)
    two = np.flatnonzero(contact.sum(axis=1) == 2)
    if two.size:
        legs = np.array([np.flatnonzero(contact[k]) for k in two])
        pa, pb = feet_world[two, legs[:, 0]], feet_world[two, legs[:, 1]]
        u = pb - pa
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        f = force_world[two]
        about_a = moment_world[two] + np.cross(point_world[two] - pa, f)
        moment[two] = np.sum(u * about_a, axis=1)
        gain[two] = np.sum(f * np.cross(u, np.array([0.0, 1.0, 0.0])), axis=1)
    return moment, gain


def phase_starts(pattern: GaitPattern, cycle_time_s: float) -> np.ndarray:
    """(P,) the starts of the gait's support phases within ``[0, T)``, s."""
    return np.array([phase.start_s for phase in pattern.support_phases(cycle_time_s)])


def held_feet(
    pattern: GaitPattern,
    cycle_time_s: float,
    path: BodyMotion,
    hold_body: np.ndarray,
    t_s: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The support feet at times ``t_s`` as the planner places them, and the contacts.

    A support foot stands where the un-swayed path put it at its touchdown: the path's
    position then plus the foothold in the body frame.

    Args:
        pattern: the gait.
        cycle_time_s: its cycle T, s.
        path: the un-swayed body motion.
        hold_body: (n_legs, 3) each leg's foothold in the body frame at touchdown, m.
        t_s: (K,) times, s.

    Returns:
        ``feet (K, n_legs, 3)`` m, world (meaningful where in contact), ``contact (K, n_legs)``.
    """
    phase = pattern.leg_phase(t_s, cycle_time_s)
    touchdown = np.round(t_s[:, None] - phase.time_in_phase_s, 9)
    body = path.at(touchdown.ravel()).position_world.reshape(*touchdown.shape, 3)
    return body + hold_body[None], phase.in_support


def trunk_sway(
    pattern: GaitPattern,
    cycle_time_s: float,
    path: BodyMotion,
    hold_body: np.ndarray,
    rate_hz: float,
    gravity_world: np.ndarray,
    centre_z_m: float = 0.0,
) -> BalancedSway | None:
    """The sway that keeps the ZMP of a point mass at the trunk's centre in its support polygons.

    For a quadruped's gaits with three or more feet down at every instant (the crawl; a
    hexapod's gaits stand on legs spread along the body, which its stance balances, and are
    left as planned): the paper's and the
    QP's model (legs massless, the mass at the trunk's origin), for which a lateral shift ``d``
    moves the ZMP by ``d - tau d''`` exactly, so one solve puts it at every knot inside the
    middle half of the polygon's chord (:func:`zmp_shift_needed`).

    Args:
        pattern: the gait.
        cycle_time_s: its cycle T, s.
        path: the un-swayed body motion.
        hold_body: (n_legs, 3) footholds in the body frame at touchdown, m.
        rate_hz: the sampling rate (the knots), Hz.
        gravity_world: (3,) gravity, m/s^2.
        centre_z_m: the point mass's height above the body origin, body z, m (the hips'
            centroid: a root link on the ground puts its origin below the trunk).

    Returns:
        The :class:`BalancedSway`, or None where the gait has fewer than three feet down
        somewhere or the ZMP is inside the band at every knot already.
    """
    period = float(cycle_time_s)
    if pattern.n_legs != 4 or any(
        len(phase.support_legs) < 3 for phase in pattern.support_phases(period)
    ):
        return None
    breaks = acceleration_breaks(path.profile, period)
    knots = sway_knots(phase_starts(pattern, period), period, rate_hz, breaks)
    t = knots.sample_s
    body = path.at(t)
    feet, contact = held_feet(pattern, period, path, hold_body, t)
    ground = np.sum(feet[..., 2] * contact, axis=1) / contact.sum(axis=1)
    force = body.acceleration_world - np.asarray(gravity_world, dtype=float)  # per kg
    centre = body.position_world.copy()
    centre[:, 2] += centre_z_m
    zmp = zmp_on_ground(force, np.zeros_like(force), centre, ground)
    n = len(t)
    shift = zmp_shift_needed(zmp, feet, contact, np.zeros(n), np.ones(n))
    if not np.any(shift):
        return None
    tau = (centre[:, 2] - ground) / force[:, 2]
    correction = solve_sway_correction(knots, tau, shift)
    ends = path.at(np.array([0.0, period])).position_world[:, 0]
    return BalancedSway.on(None, correction, float(ends[1] - ends[0]))


__all__ = [
    "BalancedSway",
    "SwayCorrection",
    "SwayKnots",
    "acceleration_breaks",
    "phase_starts",
    "solve_sway_correction",
    "support_line_moment",
    "sway_knots",
    "trunk_sway",
    "zmp_on_ground",
    "zmp_shift_needed",
]
