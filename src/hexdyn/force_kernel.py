"""Compiled per-sample loops of the force distribution: solves, checks, residuals, gathers.

The force models solve one small system per sample (A is 6 x 3k, k <= 6 feet). NumPy's batched
``matmul`` and ``linalg.solve`` spend most of their time on per-matrix overhead at this size;
these kernels work one sample at a time in compiled code (numba, compiled on first use and
cached on disk):

* :func:`gram_solve`: ``A^T (A A^T + reg I)^-1 w`` by Cholesky, saying where the factorisation
  failed or was too ill-conditioned to trust (a pivot below :data:`PIVOT_RTOL` of the largest
  diagonal entry), so the caller can solve those samples another way;
* :func:`violated_rows`: which samples violate shared linear constraints;
* :func:`residuals`: ``A x - w``, its norm and the balance test;
* :func:`contact_maps`, :func:`transposed_blocks`: the matrices ``A`` of some feet of some
  samples, built without intermediate arrays;
* :func:`scatter_feet`: per-foot results written back into an (N, n_legs, 3) array.

Every wrapper converts its inputs to C-contiguous float64 (int64 for indices) arrays, so that
each kernel has one compiled variant and computes in double precision. They check no index:
the sample and foot indices given to :func:`contact_maps`, :func:`transposed_blocks` and
:func:`scatter_feet` must lie within the arrays (the callers take them from
:func:`hexdyn.analysis.contact_groups` of the same arrays), and the shapes must agree as
documented; an index out of range reads or writes outside the arrays.
"""

from __future__ import annotations

import numba
import numpy as np

from hexdyn._kernel_arrays import check_output

#: Samples factored together by :func:`gram_solve` (its temporaries stay in the L1/L2 cache).
_GRAM_BLOCK = 64

#: Smallest Cholesky pivot :func:`gram_solve` accepts, relative to the largest diagonal entry
#: of ``A A^T + reg I``: below it the normal equations are too ill-conditioned for their
#: solution to be trusted (its rounding error grows as the inverse of that ratio).
PIVOT_RTOL = 1e-8


@numba.njit(cache=True, error_model="numpy")
def _gram_solve_kernel(  # pragma: no cover - compiled; tested through gram_solve
    A: np.ndarray,
    w: np.ndarray,
    regularization: float,
    pivot_rtol: float,
    block: int,
    x: np.ndarray,
    factored: np.ndarray,
) -> None:
    # Samples are the innermost index of every temporary, so that each step of the
    # factorisation is one loop over a block of samples (SIMD); every sample sees the same
    # operations in the same order as a one-sample-at-a-time factorisation would.
    n, rows, cols = A.shape
    a_t = np.empty((rows, cols, block))
    gram = np.empty((rows, rows, block))
    lower = np.empty((rows, rows, block))
    lam = np.empty((rows, block))
    total_t = np.empty(block)
    floor_t = np.empty(block)
    ok = np.empty(block, dtype=np.bool_)
    for start in range(0, n, block):
        m = min(block, n - start)
        for t in range(m):
            for i in range(rows):
                for c in range(cols):
                    a_t[i, c, t] = A[start + t, i, c]
            ok[t] = True
        # gram = A A^T + reg I (lower triangle)
        for i in range(rows):
            for j in range(i + 1):
                for t in range(m):
                    gram[i, j, t] = 0.0
                for c in range(cols):
                    for t in range(m):
                        gram[i, j, t] += a_t[i, c, t] * a_t[j, c, t]
            for t in range(m):
                gram[i, i, t] += regularization
        for t in range(m):
            floor_t[t] = 0.0
        for i in range(rows):
            for t in range(m):
                floor_t[t] = max(floor_t[t], pivot_rtol * gram[i, i, t])
        # Cholesky: gram = L L^T; a sample whose pivot is not above the floor is flagged (its
        # values are then garbage, never read)
        for j in range(rows):
            for t in range(m):
                total_t[t] = gram[j, j, t]
            for c in range(j):
                for t in range(m):
                    total_t[t] -= lower[j, c, t] * lower[j, c, t]
            for t in range(m):
                if not (total_t[t] > floor_t[t] and total_t[t] > 0.0):
                    ok[t] = False
                lower[j, j, t] = np.sqrt(total_t[t])
            for i in range(j + 1, rows):
                for t in range(m):
                    total_t[t] = gram[i, j, t]
                for c in range(j):
                    for t in range(m):
                        total_t[t] -= lower[i, c, t] * lower[j, c, t]
                for t in range(m):
                    lower[i, j, t] = total_t[t] / lower[j, j, t]
        # L y = w, then L^T lam = y
        for i in range(rows):
            for t in range(m):
                total_t[t] = w[start + t, i]
            for c in range(i):
                for t in range(m):
                    total_t[t] -= lower[i, c, t] * lam[c, t]
            for t in range(m):
                lam[i, t] = total_t[t] / lower[i, i, t]
        for i in range(rows - 1, -1, -1):
            for t in range(m):
                total_t[t] = lam[i, t]
            for c in range(i + 1, rows):
                for t in range(m):
                    total_t[t] -= lower[c, i, t] * lam[c, t]
            for t in range(m):
                lam[i, t] = total_t[t] / lower[i, i, t]
        # x = A^T lam (0 where the factorisation failed)
        for c in range(cols):
            for t in range(m):
                total_t[t] = 0.0
            for i in range(rows):
                for t in range(m):
                    total_t[t] += a_t[i, c, t] * lam[i, t]
            for t in range(m):
                x[start + t, c] = total_t[t] if ok[t] else 0.0
        for t in range(m):
            factored[start + t] = ok[t]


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
        numerically positive definite or a Cholesky pivot is at most :data:`PIVOT_RTOL`
        times its largest diagonal entry (``x`` is 0 there: solve those samples another way).
    """
    A = np.ascontiguousarray(A, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    n, _, cols = A.shape
    x = np.empty((n, cols))
    factored = np.empty(n, dtype=np.bool_)
    _gram_solve_kernel(A, w, float(regularization), PIVOT_RTOL, _GRAM_BLOCK, x, factored)
    return x, factored


@numba.njit(cache=True)
def _determinant_trace_kernel(  # pragma: no cover - compiled; tested through determinant_trace
    gram: np.ndarray, det: np.ndarray, trace: np.ndarray
) -> None:
    n, rows, _ = gram.shape
    lower = np.empty((rows, rows))
    for s in range(n):
        total = 0.0
        for i in range(rows):
            total += gram[s, i, i]
        trace[s] = total
        product = 1.0
        for j in range(rows):
            diagonal = gram[s, j, j]
            for c in range(j):
                diagonal -= lower[j, c] * lower[j, c]
            if not diagonal > 0.0:
                product = 0.0
                break
            root = np.sqrt(diagonal)
            lower[j, j] = root
            product *= diagonal
            for i in range(j + 1, rows):
                value = gram[s, i, j]
                for c in range(j):
                    value -= lower[i, c] * lower[j, c]
                lower[i, j] = value / root
        det[s] = product


def determinant_trace(gram: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Determinants and traces of symmetric positive semi-definite matrices, by Cholesky.

    Args:
        gram: (N, r, r) symmetric matrices (only the lower triangle is read).

    Returns:
        ``det`` (N,), the product of the squared Cholesky pivots: 0 where a pivot is not
        positive (the matrix is singular or indefinite to rounding); ``trace`` (N,).
    """
    gram = np.ascontiguousarray(gram, dtype=float)
    det = np.empty(gram.shape[0])
    trace = np.empty(gram.shape[0])
    _determinant_trace_kernel(gram, det, trace)
    return det, trace


@numba.njit(cache=True)
def _violated_kernel(  # pragma: no cover - compiled; tested through violated_rows
    x: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    tol: float,
    violated: np.ndarray,
) -> None:
    n, cols = x.shape
    rows = G.shape[0]
    for s in range(n):
        violated[s] = False
        for r in range(rows):
            total = 0.0
            for c in range(cols):
                total += x[s, c] * G[r, c]
            if total - h[r] > tol:
                violated[s] = True
                break


def violated_rows(x: np.ndarray, G: np.ndarray, h: np.ndarray, tol: float) -> np.ndarray:
    """Which samples violate a shared constraint ``G x <= h`` by more than ``tol``.

    Args:
        x: (N, c) decision vectors (finite).
        G: (m, c) constraint rows, the same for every sample.
        h: (m,) right-hand sides (may be inf).
        tol: allowed violation, in the units of ``h``.

    Returns:
        (N,) bool, True where some row has ``G_r x - h_r > tol``.
    """
    violated = np.empty(x.shape[0], dtype=np.bool_)
    _violated_kernel(
        np.ascontiguousarray(x, dtype=float),
        np.ascontiguousarray(G, dtype=float),
        np.ascontiguousarray(h, dtype=float),
        float(tol),
        violated,
    )
    return violated


@numba.njit(cache=True)
def _residual_kernel(  # pragma: no cover - compiled; tested through residuals
    A: np.ndarray,
    x: np.ndarray,
    w: np.ndarray,
    atol: float,
    rtol: float,
    residual: np.ndarray,
    residual_norm: np.ndarray,
    balanced: np.ndarray,
) -> None:
    n, rows, cols = A.shape
    for s in range(n):
        squares = 0.0
        w_squares = 0.0
        for i in range(rows):
            total = 0.0
            for c in range(cols):
                total += A[s, i, c] * x[s, c]
            value = total - w[s, i]
            residual[s, i] = value
            squares += value * value
            w_squares += w[s, i] * w[s, i]
        residual_norm[s] = np.sqrt(squares)
        balanced[s] = residual_norm[s] <= max(atol, rtol * np.sqrt(w_squares))


def residuals(
    A: np.ndarray, x: np.ndarray, w: np.ndarray, atol: float, rtol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Residuals ``A x - w`` of every sample and whether each is within the balance tolerance.

    Args:
        A: (N, r, c) matrices (finite).
        x: (N, c) solutions.
        w: (N, r) right-hand sides.
        atol: absolute tolerance on ``||A x - w||``.
        rtol: tolerance relative to ``||w||``.

    Returns:
        ``residual`` (N, r), ``residual_norm`` (N,) and ``balanced`` (N,) bool,
        ``residual_norm <= max(atol, rtol ||w||)``.
    """
    A = np.ascontiguousarray(A, dtype=float)
    n, rows, _ = A.shape
    residual = np.empty((n, rows))
    residual_norm = np.empty(n)
    balanced = np.empty(n, dtype=np.bool_)
    _residual_kernel(
        A,
        np.ascontiguousarray(x, dtype=float),
        np.ascontiguousarray(w, dtype=float),
        float(atol),
        float(rtol),
        residual,
        residual_norm,
        balanced,
    )
    return residual, residual_norm, balanced


@numba.njit(cache=True)
def _contact_maps_kernel(  # pragma: no cover - compiled; tested through contact_maps
    feet: np.ndarray, reference: np.ndarray, rows: np.ndarray, legs: np.ndarray, A: np.ndarray
) -> None:
    for s in range(rows.shape[0]):
        sample = rows[s]
        for j in range(legs.shape[0]):
            leg = legs[j]
            rx = feet[sample, leg, 0] - reference[sample, 0]
            ry = feet[sample, leg, 1] - reference[sample, 1]
            rz = feet[sample, leg, 2] - reference[sample, 2]
            c = 3 * j
            for i in range(6):
                for d in range(3):
                    A[s, i, c + d] = 0.0
            A[s, 0, c] = 1.0
            A[s, 1, c + 1] = 1.0
            A[s, 2, c + 2] = 1.0
            A[s, 3, c + 1] = -rz
            A[s, 3, c + 2] = ry
            A[s, 4, c] = rz
            A[s, 4, c + 2] = -rx
            A[s, 5, c] = -ry
            A[s, 5, c + 1] = rx


def contact_maps(
    feet_world: np.ndarray, reference_world: np.ndarray, rows: np.ndarray, legs: np.ndarray
) -> np.ndarray:
    """Contact maps ``[I3 ...; skew(p_i - o) ...]`` of some feet of some samples.

    Unchecked: the indices must be valid (``rows < N``, ``legs < n_legs``).

    Args:
        feet_world: (N, n_legs, 3) foot positions p, m, world frame (finite).
        reference_world: (N, 3) reference points o, m.
        rows: (s,) int, the samples.
        legs: (k,) int, the feet, in the order of the columns.

    Returns:
        (s, 6, 3k): the matrix of :func:`hexdyn.contact.contact_map` of every sample in ``rows``.
    """
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    legs = np.ascontiguousarray(legs, dtype=np.int64)
    A = np.empty((rows.shape[0], 6, 3 * legs.shape[0]))
    _contact_maps_kernel(
        np.ascontiguousarray(feet_world, dtype=float),
        np.ascontiguousarray(reference_world, dtype=float),
        rows,
        legs,
        A,
    )
    return A


@numba.njit(cache=True)
def _transposed_blocks_kernel(  # pragma: no cover - compiled; tested through transposed_blocks
    blocks: np.ndarray, rows: np.ndarray, legs: np.ndarray, out: np.ndarray
) -> None:
    width = blocks.shape[3]
    for s in range(rows.shape[0]):
        sample = rows[s]
        for j in range(legs.shape[0]):
            leg = legs[j]
            for d in range(3):
                for i in range(width):
                    out[s, i, 3 * j + d] = blocks[sample, leg, d, i]


def transposed_blocks(blocks: np.ndarray, rows: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """Side by side, the transposes of some feet's (3, b) blocks of some samples.

    Unchecked: the indices must be valid (``rows < N``, ``legs < n_legs``).

    Args:
        blocks: (N, n_legs, 3, b) per-foot blocks (e.g. the base columns of the foot Jacobians).
        rows: (s,) int, the samples.
        legs: (k,) int, the feet, in the order of the columns.

    Returns:
        (s, b, 3k): ``[B_{legs[0]}^T, B_{legs[1]}^T, ...]`` of every sample in ``rows``.
    """
    rows = np.ascontiguousarray(rows, dtype=np.int64)
    legs = np.ascontiguousarray(legs, dtype=np.int64)
    out = np.empty((rows.shape[0], blocks.shape[3], 3 * legs.shape[0]))
    _transposed_blocks_kernel(np.ascontiguousarray(blocks, dtype=float), rows, legs, out)
    return out


@numba.njit(cache=True)
def _scatter_kernel(  # pragma: no cover - compiled; tested through scatter_feet
    values: np.ndarray, rows: np.ndarray, legs: np.ndarray, out: np.ndarray
) -> None:
    for s in range(rows.shape[0]):
        for j in range(legs.shape[0]):
            for d in range(3):
                out[rows[s], legs[j], d] = values[s, 3 * j + d]


def scatter_feet(out: np.ndarray, rows: np.ndarray, legs: np.ndarray, values: np.ndarray) -> None:
    """``out[rows[s], legs[j]] = values[s, 3 j : 3 j + 3]`` for every sample and foot, in place.

    Unchecked: the indices must be valid (``rows < N``, ``legs < n_legs``).

    Args:
        out: (N, n_legs, 3) C-contiguous float64 per-foot vectors, written.
        rows: (s,) int, the samples.
        legs: (k,) int, the feet.
        values: (s, 3k) the vectors of those feet, foot by foot.

    Raises:
        InputError: ``out`` is not a writable C-contiguous float64 array (it would not be
            written).
    """
    check_output(out, "scatter_feet: out")
    _scatter_kernel(
        np.ascontiguousarray(values, dtype=float).reshape(len(rows), 3 * len(legs)),
        np.ascontiguousarray(rows, dtype=np.int64),
        np.ascontiguousarray(legs, dtype=np.int64),
        out,
    )


__all__ = [
    "contact_maps",
    "determinant_trace",
    "gram_solve",
    "residuals",
    "scatter_feet",
    "transposed_blocks",
    "violated_rows",
]
