"""Input checks shared by the planning modules (gait, plan, trajectory), and sample-time grids."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hexdyn.errors import InputError, ParameterError


def _as_float(name: str, value: object, message: str, positive: bool) -> float:
    """``value`` as a finite float (> 0 when ``positive``), or ParameterError with ``message``."""
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, message) from exc
    if not math.isfinite(out) or (positive and out <= 0.0):
        raise ParameterError(name, value, message)
    return out


def finite_float(name: str, value: object, unit: str = "") -> float:
    """``value`` as a float, or ParameterError naming ``name`` if it is not a finite number."""
    what = f" ({unit.strip()})" if unit else ""
    message = f"{name} must be a finite number{what}, got {value!r}"
    return _as_float(name, value, message, positive=False)


def positive_float(name: str, value: object, unit: str = "", hint: str = "") -> float:
    """``value`` as a float, or ParameterError if it is not a finite number > 0."""
    extra = f" ({hint})" if hint else ""
    message = f"{name} must be a finite number > 0{unit}{extra}, got {value!r}"
    return _as_float(name, value, message, positive=True)


def as_times(t_s: float | Sequence[float] | np.ndarray, name: str = "t_s") -> np.ndarray:
    """Sample times as a finite 1-D float array, s (a scalar becomes shape (1,))."""
    t = np.asarray(t_s, dtype=float)
    if t.ndim == 0:
        t = t.reshape(1)
    if t.ndim != 1:
        raise InputError(
            f"{name} must be a scalar or a 1-D array (N,) of times, got shape {t.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise InputError(f"{name} must be finite; {name}[{bad[0]}] = {t[bad[0]]} ({bad.size} bad)")
    return t


def finite_array(name: str, value: object) -> np.ndarray:
    """``value`` as a float array, or InputError if it holds NaN or inf."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or inf")
    return arr


def sample_times(
    duration_s: float, rate_hz: float, *, start_s: float = 0.0, endpoint: bool = True
) -> np.ndarray:
    """A uniform grid of sample times at a given rate.

    Samples sit at ``start_s + k / rate_hz``. The last sample is ``start_s + duration_s`` when
    ``endpoint`` and the duration is a whole number of sample intervals (to 1e-9 of an
    interval); otherwise the grid stops at the last sample before the end.

    Args:
        duration_s: length of the interval, s, > 0.
        rate_hz: sampling rate, Hz, > 0.
        start_s: time of the first sample, s.
        endpoint: include the end of the interval when it falls on the grid.

    Returns:
        ``(N,)`` sample times, s.

    Raises:
        ParameterError: if ``rate_hz`` or ``duration_s`` is not finite and > 0.
    """
    rate = positive_float("rate_hz", rate_hz, " Hz", "a sampling rate, e.g. 100 Hz")
    duration = positive_float("duration_s", duration_s, " s")
    start = finite_float("start_s", start_s, " s")
    intervals = duration * rate
    n = math.floor(intervals + 1e-9)
    on_grid = abs(intervals - round(intervals)) <= 1e-9
    count = n + 1 if (endpoint or not on_grid) else n
    return start + np.arange(max(count, 1)) / rate
