"""Compiled loops of the motion planner for legs of the paper's closed-form 3R pattern.

Each loop runs over stacked points of several legs (the leg of each point in ``leg``) and
evaluates, point by point, the formulas of :mod:`hexdyn.kinematics` (closed-form IK, foot
Jacobian, its inverse by the adjugate, ``J' qd``, forward kinematics), the quintics of
:func:`hexdyn.trajectory.quintic_coefficients` and the Horner scheme of
:func:`hexdyn.trajectory.paired_poly_states`. The sines and cosines of the IK's angles come
from the IK's own intermediate values (the foot's direction, the law of cosines) and the
angle-sum identities where that saves a call of the library's functions; they agree with the
library's values to rounding. The loops never raise: a point the NumPy code would reject (out
of reach, outside a joint limit, a Jacobian to look at closely) is flagged, and the caller
redoes the work in NumPy, which raises the error or treats the point as it does.

Leg parameters are per leg: ``table`` (n_legs, 5) holds ``(a1, a2, a3, cos alpha1, sin
alpha1)``, ``sign`` (n_legs,) the sign of ``sin alpha1``, ``lower``/``upper`` (n_legs, 3) the
joint limits, rad, ``hip`` (n_legs, 3) the leg-frame origins in the body frame, m, and
``rotation`` (n_legs, 3, 3) the leg frames' orientations in the body frame.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _wrap(angle: float) -> float:
    """The angle in ``[-pi, pi)``, rad, as NumPy's ``(angle + pi) % (2 pi) - pi``."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True)
def held_feet(
    foothold: np.ndarray,
    phase: np.ndarray,
    body_row: np.ndarray,
    body: tuple[np.ndarray, np.ndarray, np.ndarray],
    leg: np.ndarray,
    row: np.ndarray,
    with_acceleration: bool,
    branch: tuple[float, float],
    model: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    out: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> bool:
    """Joint states of feet held at footholds while the body moves, point by point.

    Point ``n`` is the foot ``foothold[phase[n]]`` of leg ``leg[n]`` with the body in row
    ``body_row[n]``; its results go to row ``row[n]`` of the outputs.

    Args:
        foothold: (P, 3) the footholds, world, m.
        phase: (M,) index into ``foothold`` of each point.
        body_row: (M,) index into the body's arrays of each point.
        body: ``(position, velocity, acceleration)`` of the body, (B, 3) each, world (= body
            axes), m, m/s, m/s^2; the foot moves at minus the body's velocity relative to it.
        leg: (M,) leg index of each point.
        row: (M,) output row of each point.
        with_acceleration: compute the joint accelerations (else ``qdd`` is left alone).
        branch: ``(knee, singular_bound)``: +1 for the knee-up branch, -1 for knee-down, and
            the largest ``||J|| ||J^-1||`` (Frobenius) taken without a closer look.
        model: ``(table, sign, lower, upper, hip, rotation)`` (module docstring).
        out: ``(q, qd, qdd, feet, inverse)``: joint angles, velocities and accelerations
            (R, 3) rad, rad/s, rad/s^2, the footholds (R, 3) m, and inverse Jacobians
            (R, 3, 3) rad/m; ``feet`` and ``inverse`` may have no rows (not written).

    Returns:
        True where every point is within reach, within its limits and away from a
        singularity; False at the first one that is not (``out`` is then partly written).
    """
    body_p, body_v, body_a = body
    knee, singular_bound = branch
    table, sign, lower, upper, hip, rotation = model
    q_out, qd_out, qdd_out, feet_out, inv_out = out
    p = np.empty(3)
    v = np.empty(3)
    acc = np.empty(3)
    jac = np.empty((3, 3))
    inv = np.empty((3, 3))
    for n in range(phase.shape[0]):
        i, f, b, o = leg[n], phase[n], body_row[n], row[n]
        a1, a2, a3, ca, sa = table[i, 0], table[i, 1], table[i, 2], table[i, 3], table[i, 4]
        r = rotation[i]
        d0 = foothold[f, 0] - body_p[b, 0] - hip[i, 0]
        d1 = foothold[f, 1] - body_p[b, 1] - hip[i, 1]
        d2 = foothold[f, 2] - body_p[b, 2] - hip[i, 2]
        w0, w1, w2 = -body_v[b, 0], -body_v[b, 1], -body_v[b, 2]
        for j in range(3):
            p[j] = d0 * r[0, j] + d1 * r[1, j] + d2 * r[2, j]
            v[j] = w0 * r[0, j] + w1 * r[1, j] + w2 * r[2, j]
        # inverse kinematics (DHLeg.ik)
        theta1 = math.atan2(p[1], p[0])
        radial = math.hypot(p[0], p[1])
        x = radial - a1
        y = p[2] * sign[i]
        dist = math.hypot(x, y)
        cos3 = (dist**2 - a2**2 - a3**2) / (2.0 * a2 * a3)
        if not abs(cos3) <= 1.0 + 1e-12:
            return False
        c3 = min(max(cos3, -1.0), 1.0)
        turn = -knee * sign[i]
        theta3 = turn * math.acos(c3)
        s3 = turn * math.sqrt((1.0 - c3) * (1.0 + c3))  # sin(theta3)
        theta2 = _wrap(math.atan2(y, x) - math.atan2(a3 * s3, a2 + a3 * c3))
        q_out[o, 0], q_out[o, 1], q_out[o, 2] = theta1, theta2, theta3
        for j in range(3):
            if q_out[o, j] < lower[i, j] - 1e-12 or q_out[o, j] > upper[i, j] + 1e-12:
                return False
        # the foot Jacobian (_closed_jacobian) and its inverse (_inverse_3x3)
        if radial > 0.0:
            c1, s1 = p[0] / radial, p[1] / radial
        else:  # atan2(0, 0) = 0
            c1, s1 = 1.0, 0.0
        c2, s2 = math.cos(theta2), math.sin(theta2)
        c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
        x3, y3 = a3 * c23, a3 * s23
        xx = a2 * c2 + x3
        yy = a2 * s2 + y3
        rr = a1 + xx
        jac[0, 0] = -(rr * s1 + ca * yy * c1)
        jac[1, 0] = rr * c1 - ca * yy * s1
        jac[2, 0] = 0.0
        jac[0, 1] = -yy * c1 - ca * xx * s1
        jac[1, 1] = -yy * s1 + ca * xx * c1
        jac[2, 1] = sa * xx
        jac[0, 2] = -y3 * c1 - ca * x3 * s1
        jac[1, 2] = -y3 * s1 + ca * x3 * c1
        jac[2, 2] = sa * x3
        if not _inverse_3x3(jac, inv, singular_bound):
            return False
        for j in range(3):
            qd_out[o, j] = inv[j, 0] * v[0] + inv[j, 1] * v[1] + inv[j, 2] * v[2]
        if feet_out.shape[0]:
            for j in range(3):
                feet_out[o, j] = foothold[f, j]
        if inv_out.shape[0]:
            inv_out[o] = inv
        if not with_acceleration:
            continue
        # J' qd (_closed_jdot_qdot), then qdd = J^-1 (p'' - J' qd)
        u0, u1, u2 = -body_a[b, 0], -body_a[b, 1], -body_a[b, 2]
        for j in range(3):
            acc[j] = u0 * r[0, j] + u1 * r[1, j] + u2 * r[2, j]
        wd1, wd2 = qd_out[o, 0], qd_out[o, 1]
        w23 = wd2 + qd_out[o, 2]
        xd = -a2 * s2 * wd2 - a3 * s23 * w23
        yd = a2 * c2 * wd2 + a3 * c23 * w23
        w2sq, w23sq, w1sq = wd2 * wd2, w23 * w23, wd1 * wd1
        xdd = -a2 * c2 * w2sq - a3 * c23 * w23sq
        ydd = -a2 * s2 * w2sq - a3 * s23 * w23sq
        b0 = xdd - 2.0 * ca * wd1 * yd - w1sq * rr
        b1 = ca * ydd + 2.0 * wd1 * xd - w1sq * ca * yy
        acc[0] -= c1 * b0 - s1 * b1
        acc[1] -= s1 * b0 + c1 * b1
        acc[2] -= sa * ydd
        for j in range(3):
            qdd_out[o, j] = inv[j, 0] * acc[0] + inv[j, 1] * acc[1] + inv[j, 2] * acc[2]
    return True


@njit(cache=True)
def _inverse_3x3(m: np.ndarray, out: np.ndarray, singular_bound: float) -> bool:
    """``out = m^-1`` by the adjugate; False where ``||m|| ||m^-1||`` is not within the bound."""
    a, b, c = m[0, 0], m[0, 1], m[0, 2]
    d, e, f = m[1, 0], m[1, 1], m[1, 2]
    g, h, i = m[2, 0], m[2, 1], m[2, 2]
    cof_a, cof_b, cof_c = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * cof_a + b * cof_b + c * cof_c
    if det == 0.0:
        return False
    out[0, 0], out[1, 0], out[2, 0] = cof_a / det, cof_b / det, cof_c / det
    out[0, 1] = (c * h - b * i) / det
    out[0, 2] = (b * f - c * e) / det
    out[1, 1] = (a * i - c * g) / det
    out[1, 2] = (c * d - a * f) / det
    out[2, 1] = (b * g - a * h) / det
    out[2, 2] = (a * e - b * d) / det
    norm_m = 0.0
    norm_inv = 0.0
    for j in range(3):
        for k in range(3):
            norm_m += m[j, k] * m[j, k]
            norm_inv += out[j, k] * out[j, k]
    bound = math.sqrt(norm_m * norm_inv)
    return bound <= singular_bound


@njit(cache=True)
def quintics(
    conditions: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    t_mid_s: float,
    duration_s: float,
) -> np.ndarray:
    """The swings' joint quintics, as :func:`~hexdyn.trajectory.quintic_coefficients` from 0.

    Args:
        conditions: ``(q0, qd0, q_mid, qd_mid, q1, qd1)``, (S, 3) each: the values and slopes
            at 0, ``t_mid_s`` and ``duration_s``, rad and rad/s.
        t_mid_s: the middle instant, s, in (0, duration_s).
        duration_s: the swing time, s, > 0.

    Returns:
        (S, 3, 6) coefficients in powers of the time since lift-off, lowest first.
    """
    h = duration_s
    sm = t_mid_s / h
    # the conditions in s = t / h (slopes dq/ds = h dq/dt): the 6 x 6 system's LU factors
    # with partial pivoting, in LAPACK's order of operations (getrf, getrs)
    a = np.zeros((6, 6))
    for row, s in enumerate((0.0, sm, 1.0)):
        for k in range(6):
            a[2 * row, k] = s**k
            a[2 * row + 1, k] = k * s ** (k - 1) if k else 0.0
    order = np.arange(6)
    for col in range(6):
        pivot = col
        for r in range(col + 1, 6):
            if abs(a[r, col]) > abs(a[pivot, col]):
                pivot = r
        if pivot != col:
            for k in range(6):
                a[col, k], a[pivot, k] = a[pivot, k], a[col, k]
            order[col], order[pivot] = order[pivot], order[col]
        reciprocal = 1.0 / a[col, col]
        for r in range(col + 1, 6):
            a[r, col] *= reciprocal
        for r in range(col + 1, 6):
            for k in range(col + 1, 6):
                a[r, k] -= a[r, col] * a[col, k]
    rhs_scale = (1.0, h, 1.0, h, 1.0, h)
    count = conditions[0].shape[0]
    coeffs = np.empty((count, 3, 6))
    b = np.empty(6)
    for n in range(count):
        for j in range(3):
            for c in range(6):
                b[c] = conditions[order[c]][n, j] * rhs_scale[order[c]]
            for k in range(6):  # L y = P rhs, L unit lower
                for r in range(k + 1, 6):
                    b[r] -= b[k] * a[r, k]
            for k in range(5, -1, -1):  # U x = y
                b[k] /= a[k, k]
                for r in range(k):
                    b[r] -= b[k] * a[r, k]
            for k in range(6):
                coeffs[n, j, k] = b[k] * (1.0 / h**k)
    return coeffs


@njit(cache=True, inline="always")
def _horner(coeffs: np.ndarray, s: int, j: int, t: float) -> tuple[float, float, float]:
    """Value, first and second derivative of polynomial ``coeffs[s, j]`` at ``t``."""
    k = coeffs.shape[2]
    position = coeffs[s, j, k - 1]
    velocity = 0.0
    acceleration = 0.0
    for power in range(k - 1, 0, -1):
        acceleration = acceleration * t + 2.0 * velocity
        velocity = velocity * t + position
        position = position * t + coeffs[s, j, power - 1]
    return position, velocity, acceleration


@njit(cache=True)
def swing_samples(
    coeffs: np.ndarray,
    swing_of: np.ndarray,
    lifts: np.ndarray,
    t: np.ndarray,
    sample: np.ndarray,
    leg: np.ndarray,
    duration_s: float,
    model: tuple[np.ndarray, np.ndarray, np.ndarray],
    body_p: np.ndarray,
    out: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> None:
    """Joint states and world feet of the swing samples, written straight into the plan's arrays.

    Args:
        coeffs: (S, 3, K) each swing's joint polynomials in the time since lift-off, lowest
            power first.
        swing_of: (M,) index into ``coeffs`` and ``lifts`` of each sample's swing.
        lifts: (S,) the swings' lift-off instants, s.
        t: (N,) sample times, s.
        sample: (M,) sample index of each swing sample.
        leg: (M,) leg index of each swing sample.
        duration_s: the swing time, s (the time into the swing is clipped to [0, it]).
        model: ``(table, hip, rotation)`` (module docstring).
        body_p: (N, 3) the body position at the samples, world, m.
        out: joints q, v, a and foot targets (world), (N, n_legs, 3) each, written at
            ``(sample, leg)``: rad, rad/s, rad/s^2, m.
    """
    table, hip, rotation = model
    q_out, qd_out, qdd_out, feet_out = out
    p = np.empty(3)
    for n in range(sample.shape[0]):
        s, b, i = swing_of[n], sample[n], leg[n]
        tau = min(max(t[b] - lifts[s], 0.0), duration_s)
        for j in range(3):
            q_out[b, i, j], qd_out[b, i, j], qdd_out[b, i, j] = _horner(coeffs, s, j, tau)
        q = q_out[b, i]
        a1, a2, a3, ca, sa = table[i, 0], table[i, 1], table[i, 2], table[i, 3], table[i, 4]
        c1, s1 = math.cos(q[0]), math.sin(q[0])
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
        x = a2 * c2 + a3 * c23
        y = a2 * s2 + a3 * s23
        r = a1 + x
        p[0] = r * c1 - ca * y * s1
        p[1] = r * s1 + ca * y * c1
        p[2] = sa * y
        rot = rotation[i]
        for j in range(3):
            foot = hip[i, j] + rot[j, 0] * p[0] + rot[j, 1] * p[1] + rot[j, 2] * p[2]
            feet_out[b, i, j] = body_p[b, j] + foot


@njit(cache=True)
def swing_joins(
    coeffs: np.ndarray,
    lift_leg: np.ndarray,
    duration_s: float,
    ends: tuple[np.ndarray, np.ndarray],
    n_legs: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Per leg the largest jump of q and of qd where its swings join their supports.

    Args:
        coeffs: (S, 3, K) each swing's joint polynomials in the time since lift-off.
        lift_leg: (S,) leg index of each swing.
        duration_s: the swing time, s.
        ends: ``(q, qd)``, (2 S, 3) each: the support states each swing joins, the ends of
            the supports before the swings, then the starts of those after, rad and rad/s.
        n_legs: the number of legs.

    Returns:
        ``(q_jump, v_jump)``, (n_legs,) each, rad and rad/s.
    """
    ends_q, ends_qd = ends
    q_jump = np.zeros(n_legs)
    v_jump = np.zeros(n_legs)
    count = coeffs.shape[0]
    for n in range(2 * count):
        s = n % count
        tau = 0.0 if n < count else duration_s
        i = lift_leg[s]
        for j in range(3):
            position, velocity, _ = _horner(coeffs, s, j, tau)
            # max drops a NaN where np.maximum kept it; the planner's inputs are checked finite
            q_jump[i] = max(q_jump[i], abs(position - ends_q[n, j]))
            v_jump[i] = max(v_jump[i], abs(velocity - ends_qd[n, j]))
    return q_jump, v_jump
