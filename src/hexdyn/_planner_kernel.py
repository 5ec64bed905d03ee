"""Compiled loops of the motion planner for legs of the paper's closed-form 3R pattern.

Each loop runs over stacked points of several legs (the leg of each point in ``leg``) and
evaluates, point by point, the formulas of :mod:`hexdyn.kinematics` (closed-form IK, foot
Jacobian, its inverse by the adjugate, ``J' qd``, forward kinematics) and the Horner scheme of
:func:`hexdyn.trajectory.paired_poly_states`. They never raise: a point the NumPy code would
reject (out of reach, outside a joint limit, a Jacobian to look at closely) is flagged, and the
caller redoes the work in NumPy, which raises the error or treats the point as it does.

Leg parameters are per leg: ``table`` (n_legs, 5) holds ``(a1, a2, a3, cos alpha1, sin
alpha1)``, ``sign`` (n_legs,) the sign of ``sin alpha1``, ``lower``/``upper`` (n_legs, 3) the
joint limits, rad, ``hip`` (n_legs, 3) the leg-frame origins in the body frame, m, and
``rotation`` (n_legs, 3, 3) the leg frames' orientations in the body frame.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Flags of :func:`support_points`.
OK, REJECTED, SUSPECT = 0, 1, 2


@njit(cache=True)
def _wrap(angle: float) -> float:
    """The angle in ``[-pi, pi)``, rad, as NumPy's ``(angle + pi) % (2 pi) - pi``."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True)
def support_points(
    p_body: np.ndarray,
    v_body: np.ndarray,
    a_body: np.ndarray,
    leg: np.ndarray,
    with_acceleration: bool,
    knee: float,
    singular_bound: float,
    table: np.ndarray,
    sign: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    hip: np.ndarray,
    rotation: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint states of feet held at points while the body moves, point by point.

    Args:
        p_body: (M, 3) foot minus body position (world axes = body axes), m.
        v_body: (M, 3) body velocity, m/s; the foot moves at minus this relative to the body.
        a_body: (M, 3) body acceleration, m/s^2 (read when ``with_acceleration``).
        leg: (M,) leg index of each point.
        with_acceleration: compute the joint accelerations (else they are zero).
        knee: +1 for the knee-up branch, -1 for knee-down.
        singular_bound: the largest ``||J|| ||J^-1||`` (Frobenius) taken without a closer look.
        table: (n_legs, 5) the legs' parameters (module docstring).
        sign: (n_legs,) the signs of the legs' ``sin alpha1``.
        lower: (n_legs, 3) the joints' lower limits, rad.
        upper: (n_legs, 3) the joints' upper limits, rad.
        hip: (n_legs, 3) the leg-frame origins in the body frame, m.
        rotation: (n_legs, 3, 3) the leg frames' orientations in the body frame.

    Returns:
        ``(q, inverse, qd, qdd, flag)``: joint angles (M, 3) rad, inverse Jacobians
        (M, 3, 3) rad/m, joint velocities (M, 3) rad/s, accelerations (M, 3) rad/s^2, and
        per point :data:`OK`, :data:`REJECTED` or :data:`SUSPECT` (M,).
    """
    m = p_body.shape[0]
    q_out = np.zeros((m, 3))
    inv_out = np.zeros((m, 3, 3))
    qd_out = np.zeros((m, 3))
    qdd_out = np.zeros((m, 3))
    flag = np.zeros(m, dtype=np.int8)
    p = np.empty(3)
    v = np.empty(3)
    acc = np.empty(3)
    jac = np.empty((3, 3))
    for n in range(m):
        i = leg[n]
        a1, a2, a3, ca, sa = table[i, 0], table[i, 1], table[i, 2], table[i, 3], table[i, 4]
        r = rotation[i]
        d0, d1, d2 = p_body[n, 0] - hip[i, 0], p_body[n, 1] - hip[i, 1], p_body[n, 2] - hip[i, 2]
        w0, w1, w2 = -v_body[n, 0], -v_body[n, 1], -v_body[n, 2]
        for j in range(3):
            p[j] = d0 * r[0, j] + d1 * r[1, j] + d2 * r[2, j]
            v[j] = w0 * r[0, j] + w1 * r[1, j] + w2 * r[2, j]
        # inverse kinematics (DHLeg.ik)
        theta1 = math.atan2(p[1], p[0])
        x = math.hypot(p[0], p[1]) - a1
        y = p[2] * sign[i]
        dist = math.hypot(x, y)
        cos3 = (dist**2 - a2**2 - a3**2) / (2.0 * a2 * a3)
        if not abs(cos3) <= 1.0 + 1e-12:
            flag[n] = REJECTED
            continue
        theta3 = -knee * sign[i] * math.acos(min(max(cos3, -1.0), 1.0))
        knee_angle = math.atan2(a3 * math.sin(theta3), a2 + a3 * math.cos(theta3))
        theta2 = _wrap(math.atan2(y, x) - knee_angle)
        q = (theta1, theta2, theta3)
        for j in range(3):
            if q[j] < lower[i, j] - 1e-12 or q[j] > upper[i, j] + 1e-12:
                flag[n] = REJECTED
            q_out[n, j] = q[j]
        if flag[n] != OK:
            continue
        # the foot Jacobian (_closed_jacobian) and its inverse (_inverse_3x3)
        c1, s1 = math.cos(theta1), math.sin(theta1)
        c2, s2 = math.cos(theta2), math.sin(theta2)
        c23, s23 = math.cos(theta2 + theta3), math.sin(theta2 + theta3)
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
        inv = inv_out[n]
        if not _inverse_3x3(jac, inv, singular_bound):
            flag[n] = SUSPECT
            continue
        for j in range(3):
            qd_out[n, j] = inv[j, 0] * v[0] + inv[j, 1] * v[1] + inv[j, 2] * v[2]
        if not with_acceleration:
            continue
        # J' qd (_closed_jdot_qdot), then qdd = J^-1 (p'' - J' qd)
        u0, u1, u2 = -a_body[n, 0], -a_body[n, 1], -a_body[n, 2]
        for j in range(3):
            acc[j] = u0 * r[0, j] + u1 * r[1, j] + u2 * r[2, j]
        wd1, wd2 = qd_out[n, 0], qd_out[n, 1]
        w23 = wd2 + qd_out[n, 2]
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
            qdd_out[n, j] = inv[j, 0] * acc[0] + inv[j, 1] * acc[1] + inv[j, 2] * acc[2]
    return q_out, inv_out, qd_out, qdd_out, flag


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
def swing_samples(
    coeffs: np.ndarray,
    swing_of: np.ndarray,
    tau: np.ndarray,
    leg: np.ndarray,
    table: np.ndarray,
    hip: np.ndarray,
    rotation: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint states and body-frame feet of swing samples, sample by sample.

    Args:
        coeffs: (S, 3, K) each swing's joint polynomials, lowest power first.
        swing_of: (M,) index into ``coeffs`` of each sample's swing.
        tau: (M,) each sample's time into its swing, s.
        leg: (M,) leg index of each sample.
        table: (n_legs, 5) the legs' parameters (module docstring).
        hip: (n_legs, 3) the leg-frame origins in the body frame, m.
        rotation: (n_legs, 3, 3) the leg frames' orientations in the body frame.

    Returns:
        ``(q, qd, qdd, foot_body)``, (M, 3) each: rad, rad/s, rad/s^2, m.
    """
    m = tau.shape[0]
    k = coeffs.shape[2]
    q = np.empty((m, 3))
    qd = np.empty((m, 3))
    qdd = np.empty((m, 3))
    foot = np.empty((m, 3))
    p = np.empty(3)
    for n in range(m):
        s, t = swing_of[n], tau[n]
        for j in range(3):
            position = coeffs[s, j, k - 1]
            velocity = 0.0
            acceleration = 0.0
            for power in range(k - 1, 0, -1):
                acceleration = acceleration * t + 2.0 * velocity
                velocity = velocity * t + position
                position = position * t + coeffs[s, j, power - 1]
            q[n, j], qd[n, j], qdd[n, j] = position, velocity, acceleration
        i = leg[n]
        a1, a2, a3, ca, sa = table[i, 0], table[i, 1], table[i, 2], table[i, 3], table[i, 4]
        c1, s1 = math.cos(q[n, 0]), math.sin(q[n, 0])
        c2, s2 = math.cos(q[n, 1]), math.sin(q[n, 1])
        c23, s23 = math.cos(q[n, 1] + q[n, 2]), math.sin(q[n, 1] + q[n, 2])
        x = a2 * c2 + a3 * c23
        y = a2 * s2 + a3 * s23
        r = a1 + x
        p[0] = r * c1 - ca * y * s1
        p[1] = r * s1 + ca * y * c1
        p[2] = sa * y
        rot = rotation[i]
        for j in range(3):
            foot[n, j] = hip[i, j] + rot[j, 0] * p[0] + rot[j, 1] * p[1] + rot[j, 2] * p[2]
    return q, qd, qdd, foot
