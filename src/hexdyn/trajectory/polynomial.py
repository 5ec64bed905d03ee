"""Polynomials in time: the paper's swing quintic (eq. 8) and support least-squares fit (eq. 9).

Coefficients are stored lowest power first, ``q(t) = c[..., 0] + c[..., 1] t + c[..., 2] t^2 +
...``, in the power basis of the absolute time ``t`` (as the paper's Tables 3 and 4 print them),
with any leading axes (joints, legs) in front. Units are the caller's: angles in rad (or deg)
give coefficients in rad/s^k (or deg/s^k). Evaluations put samples first: ``(N, ...)``.

Solves and fits run in a shifted, scaled time ``s = (t - t_c) / h`` and are converted back to
the power basis of ``t``. The power basis itself loses accuracy far from ``t = 0`` (the terms
``c_k t^k`` grow and cancel), so pass times measured from the start of the phase, as the paper
does (``t`` from 0 to 3 s); the swing and support planners do.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hexdyn._checks import as_times, finite_array, finite_float
from hexdyn.errors import InputError, ParameterError, TrajectoryError


class PolynomialSamples(NamedTuple):
    """A polynomial and its first two derivatives at sample times, each ``(N, ...)``.

    Attributes:
        position: values (e.g. rad).
        velocity: first time derivative (e.g. rad/s).
        acceleration: second time derivative (e.g. rad/s^2).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


class PolynomialFit(NamedTuple):
    """Result of :func:`fit_polynomial`; unpacks as ``coeffs, residuals``.

    Attributes:
        coeffs: ``(..., degree + 1)`` coefficients, lowest power first.
        residuals: ``(N, ...)`` sample minus fitted value at each sample time.
    """

    coeffs: np.ndarray
    residuals: np.ndarray

    @property
    def rms(self) -> np.ndarray:
        """``(...)`` root-mean-square residual over the samples."""
        return np.sqrt(np.mean(self.residuals**2, axis=0))

    @property
    def max_abs(self) -> np.ndarray:
        """``(...)`` largest absolute residual over the samples."""
        return np.max(np.abs(self.residuals), axis=0)


def _rebase(b: np.ndarray, t_c: float, h: float) -> np.ndarray:
    """Coefficients in ``s = (t - t_c) / h`` (..., K) to coefficients in ``t`` (..., K)."""
    k = b.shape[-1]
    m = np.zeros((k, k))
    for i in range(k):
        for j in range(i + 1):
            m[i, j] = math.comb(i, j) * (-t_c) ** (i - j) / h**i
    return b @ m


def polyder(coeffs: np.ndarray | Sequence[float], order: int = 1) -> np.ndarray:
    """Coefficients of a time derivative.

    Args:
        coeffs: ``(..., K)`` coefficients, lowest power first.
        order: derivative order, >= 0.

    Returns:
        ``(..., max(K - order, 1))`` coefficients of the ``order``-th derivative.

    Raises:
        ParameterError: if ``order`` is not an integer >= 0.
        InputError: if ``coeffs`` is a scalar or holds NaN/inf.
    """
    c = finite_array("coeffs", coeffs)
    if c.ndim == 0:
        raise InputError("coeffs must have shape (..., K) with K >= 1, got a scalar")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ParameterError("order", order, f"order must be an integer >= 0, got {order!r}")
    for _ in range(int(order)):
        if c.shape[-1] == 1:
            return np.zeros_like(c)
        c = c[..., 1:] * np.arange(1, c.shape[-1])
    return c


def polyval(
    coeffs: np.ndarray | Sequence[float],
    t_s: float | Sequence[float] | np.ndarray,
    derivative: int = 0,
) -> np.ndarray:
    """Evaluate a polynomial (or one of its derivatives) at sample times.

    Args:
        coeffs: ``(..., K)`` coefficients, lowest power first.
        t_s: ``(N,)`` times, s.
        derivative: 0 for the value, 1 for the velocity, 2 for the acceleration, ...

    Returns:
        ``(N, ...)`` values.

    Raises:
        InputError: if ``t_s`` is not 1-D or anything holds NaN/inf.
        ParameterError: if ``derivative`` is not an integer >= 0.
    """
    c = polyder(coeffs, derivative)
    times = as_times(t_s)
    t = times.reshape((-1,) + (1,) * (c.ndim - 1))
    out = np.zeros((times.size, *c.shape[:-1]))
    for k in range(c.shape[-1] - 1, -1, -1):
        out = out * t + c[..., k]
    return out


def poly_states(
    coeffs: np.ndarray | Sequence[float], t_s: float | Sequence[float] | np.ndarray
) -> PolynomialSamples:
    """Position, velocity and acceleration of a polynomial at sample times, each ``(N, ...)``.

    Args:
        coeffs: ``(..., K)`` coefficients, lowest power first.
        t_s: ``(N,)`` times, s.

    Returns:
        :class:`PolynomialSamples`.
    """
    return PolynomialSamples(
        polyval(coeffs, t_s, 0), polyval(coeffs, t_s, 1), polyval(coeffs, t_s, 2)
    )


def paired_poly_states(
    coeffs: np.ndarray, t_s: np.ndarray, rows: np.ndarray | None = None
) -> PolynomialSamples:
    """Position, velocity and acceleration of N polynomials, each at its own time.

    Row ``n`` of ``coeffs`` is evaluated at ``t_s[n]`` only (where :func:`poly_states` evaluates
    every polynomial at every time): one call evaluates the swings or supports of many phases,
    each sample with the coefficients of its own phase. No input checks (callers pass arrays
    they built); Horner's scheme.

    Args:
        coeffs: ``(N, ..., K)`` coefficients, lowest power first; ``(P, ..., K)`` with ``rows``.
        t_s: ``(N,)`` times, s, one per row of ``coeffs``.
        rows: ``(N,)`` the row of ``coeffs`` (of P) each time evaluates; None: row ``n``.

    Returns:
        :class:`PolynomialSamples` of ``(N, ...)`` arrays.
    """
    c = np.asarray(coeffs, dtype=float)
    if rows is not None:
        c = np.take(c, rows, axis=0)
    # the powers first, each a contiguous (N, ...) block; updated in place
    c = np.ascontiguousarray(np.moveaxis(c, -1, 0))
    k = c.shape[0]
    position = c[k - 1].copy()
    # the times repeated to the blocks' shape: in-place products without broadcasting, which
    # NumPy runs row by row over the short trailing axes
    t = np.repeat(np.asarray(t_s, dtype=float), math.prod(position.shape[1:]))
    t = t.reshape(position.shape)
    velocity = np.zeros_like(position)
    acceleration = np.zeros_like(position)
    for power in range(k - 1, 0, -1):
        # d/dt of (p t + c): p' t + p, d2/dt2: p'' t + 2 p'
        acceleration *= t
        acceleration += 2.0 * velocity
        velocity *= t
        velocity += position
        position *= t
        position += c[power - 1]
    return PolynomialSamples(position, velocity, acceleration)


def quintic_through(
    t0_s: float,
    q0: float | np.ndarray,
    v0: float | np.ndarray,
    tm_s: float,
    qm: float | np.ndarray,
    vm: float | np.ndarray,
    t1_s: float,
    q1: float | np.ndarray,
    v1: float | np.ndarray,
) -> np.ndarray:
    """The quintic through a value and a slope at a start, a middle and an end time (eq. 8).

    Solves the six conditions ``q(t0) = q0, q'(t0) = v0, q(tm) = qm, q'(tm) = vm, q(t1) = q1,
    q'(t1) = v1`` for the coefficients of ``q(t) = sum_k c_k t^k``, k = 0..5. The values and
    slopes broadcast against each other, so one call plans every joint of a leg (or of all legs).

    Args:
        t0_s: start time, s.
        q0: values at the start, shape ``(...)`` (e.g. joint angles, rad).
        v0: slopes at the start, the unit of ``q0`` per second (e.g. rad/s).
        tm_s: middle time, s, with ``t0_s < tm_s < t1_s`` (any, not only the midpoint).
        qm: values at the middle time, shape ``(...)``.
        vm: slopes at the middle time.
        t1_s: end time, s.
        q1: values at the end, shape ``(...)``.
        v1: slopes at the end.

    Returns:
        ``(..., 6)`` coefficients, lowest power first, in powers of the absolute time ``t``.

    Raises:
        TrajectoryError: if the times are not strictly increasing.
        ParameterError: if a time is not finite.
        InputError: if a value or slope holds NaN/inf or the shapes do not broadcast.
    """
    t0 = finite_float("t0_s", t0_s, " s")
    tm = finite_float("tm_s", tm_s, " s")
    t1 = finite_float("t1_s", t1_s, " s")
    if not (t0 < tm < t1):
        raise TrajectoryError(
            f"quintic times must satisfy t0 < tm < t1, got t0 = {t0} s, tm = {tm} s, t1 = {t1} s"
        )
    names = ("q0", "v0", "qm", "vm", "q1", "v1")
    values = [finite_array(n, x) for n, x in zip(names, (q0, v0, qm, vm, q1, v1), strict=True)]
    try:
        stacked = np.stack(np.broadcast_arrays(*values), axis=-1)  # (..., 6)
    except ValueError as exc:
        shapes = ", ".join(f"{n} {v.shape}" for n, v in zip(names, values, strict=True))
        raise InputError(f"boundary values do not broadcast: {shapes}") from exc
    return quintic_coefficients(t0, tm, t1, stacked)


def quintic_coefficients(
    t0_s: float, tm_s: float, t1_s: float, conditions: np.ndarray
) -> np.ndarray:
    """The quintics of :func:`quintic_through` from their stacked conditions, unchecked.

    Args:
        t0_s: start time, s.
        tm_s: middle time, s, with ``t0_s < tm_s < t1_s``.
        t1_s: end time, s.
        conditions: ``(..., 6)`` finite ``(q0, v0, qm, vm, q1, v1)`` per quintic.

    Returns:
        ``(..., 6)`` coefficients, lowest power first, in powers of the absolute time ``t``.
    """
    t0, tm, t1, stacked = t0_s, tm_s, t1_s, conditions
    h = t1 - t0
    sm = (tm - t0) / h
    # Conditions in s = (t - t0) / h: values as given, slopes dq/ds = h dq/dt.
    rows = []
    for s in (0.0, sm, 1.0):
        rows.append([s**k for k in range(6)])
        rows.append([k * s ** (k - 1) if k else 0.0 for k in range(6)])
    a = np.array(rows)
    rhs = stacked * np.array([1.0, h, 1.0, h, 1.0, h])
    b = np.linalg.solve(a, rhs.reshape(-1, 6).T).T.reshape(stacked.shape)
    return _rebase(b, t0, h)


def fit_polynomial(
    t_s: Sequence[float] | np.ndarray, q: np.ndarray | Sequence[float], degree: int
) -> PolynomialFit:
    """Least-squares polynomial through samples (eq. 9), vectorised over trailing axes.

    The paper fits degree 6 to 31 samples (30 intervals) of each support joint angle (Table 4).

    Args:
        t_s: ``(N,)`` sample times, s, at least ``degree + 1`` distinct.
        q: ``(N, ...)`` samples (e.g. ``(N, 3)`` joint angles of a leg, rad).
        degree: polynomial degree, >= 0.

    Returns:
        :class:`PolynomialFit` with ``coeffs (..., degree + 1)`` (lowest power first, powers of
        the absolute time) and ``residuals (N, ...)`` (sample minus fit).

    Raises:
        ParameterError: if ``degree`` is not an integer >= 0.
        InputError: if the shapes disagree or anything holds NaN/inf.
        TrajectoryError: if there are fewer distinct times than coefficients.
    """
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or degree < 0:
        raise ParameterError("degree", degree, f"degree must be an integer >= 0, got {degree!r}")
    t = as_times(t_s)
    y = finite_array("q", q)
    if y.ndim == 0 or y.shape[0] != t.shape[0]:
        raise InputError(
            f"q must have shape (N, ...) with N = len(t_s) = {t.shape[0]}, got {y.shape}"
        )
    n_coeffs = int(degree) + 1
    n_distinct = np.unique(t).size
    if n_distinct < n_coeffs:
        raise TrajectoryError(
            f"a degree-{degree} fit needs at least {n_coeffs} distinct sample times, got "
            f"{n_distinct}; sample more points or lower the degree"
        )
    t_c = 0.5 * (t.max() + t.min())
    h = 0.5 * (t.max() - t.min()) if t.max() > t.min() else 1.0
    s = (t - t_c) / h
    vander = s[:, None] ** np.arange(n_coeffs)
    flat = y.reshape(t.shape[0], -1)
    b, *_ = np.linalg.lstsq(vander, flat, rcond=None)  # (K, M)
    coeffs = _rebase(b.T, t_c, h).reshape((*y.shape[1:], n_coeffs))
    residuals = y - polyval(coeffs, t)
    return PolynomialFit(coeffs, residuals)


__all__ = ["fit_polynomial", "poly_states", "quintic_through"]
