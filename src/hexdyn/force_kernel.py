"""Compiled batched solves of the force distribution: ``A^T (A A^T + reg I)^-1 w`` per sample.

The force models solve one small system per sample (A is 6 x 3k, k <= 6 feet). NumPy's batched
``matmul`` and ``linalg.solve`` spend most of their time on per-matrix overhead at this size;
this kernel forms ``A A^T + reg I``, factors it by Cholesky and back-substitutes, one sample at a
time in compiled code (numba, compiled on first use and cached on disk).

It also says where the factorisation failed (a matrix that is not numerically positive
definite), so the caller can solve those samples another way.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _gram_solve_kernel(  # pragma: no cover - compiled; tested through gram_solve
    A: np.ndarray,
    w: np.ndarray,
    regularization: float,
    x: np.ndarray,
    factored: np.ndarray,
) -> None:
    n, rows, cols = A.shape
    gram = np.empty((rows, rows))
    lower = np.empty((rows, rows))
    lam = np.empty(rows)
    for s in range(n):
        # gram = A A^T + reg I (lower triangle)
        for i in range(rows):
            for j in range(i + 1):
                total = 0.0
                for c in range(cols):
                    total += A[s, i, c] * A[s, j, c]
                gram[i, j] = total
            gram[i, i] += regularization
        # Cholesky: gram = L L^T
        ok = True
        for j in range(rows):
            diagonal = gram[j, j]
            for c in range(j):
                diagonal -= lower[j, c] * lower[j, c]
            if not diagonal > 0.0:
                ok = False
                break
            root = np.sqrt(diagonal)
            lower[j, j] = root
            for i in range(j + 1, rows):
                total = gram[i, j]
                for c in range(j):
                    total -= lower[i, c] * lower[j, c]
                lower[i, j] = total / root
        factored[s] = ok
        if not ok:
            for c in range(cols):
                x[s, c] = 0.0
            continue
        # L y = w, then L^T lam = y
        for i in range(rows):
            total = w[s, i]
            for c in range(i):
                total -= lower[i, c] * lam[c]
            lam[i] = total / lower[i, i]
        for i in range(rows - 1, -1, -1):
            total = lam[i]
            for c in range(i + 1, rows):
                total -= lower[c, i] * lam[c]
            lam[i] = total / lower[i, i]
        # x = A^T lam
        for c in range(cols):
            total = 0.0
            for i in range(rows):
                total += A[s, i, c] * lam[i]
            x[s, c] = total


def gram_solve(
    A: np.ndarray, w: np.ndarray, regularization: float
) -> tuple[np.ndarray, np.ndarray]:
    """``x = A^T (A A^T + reg I)^-1 w`` for every sample, by Cholesky.

    Args:
        A: (N, r, c) matrices (finite).
        w: (N, r) right-hand sides.
        regularization: ``reg >= 0`` added to the diagonal of ``A A^T``.

    Returns:
        ``x`` (N, c) and ``factored`` (N,) bool, False where ``A A^T + reg I`` is not
        numerically positive definite (``x`` is 0 there).
    """
    A = np.ascontiguousarray(A, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    n, _, cols = A.shape
    x = np.empty((n, cols))
    factored = np.empty(n, dtype=np.bool_)
    _gram_solve_kernel(A, w, float(regularization), x, factored)
    return x, factored


__all__ = ["gram_solve"]
