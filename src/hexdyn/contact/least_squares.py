"""The wrench balance ``A f = w`` and its least-squares solutions (eq. 11 of the paper).

:func:`contact_map` and :func:`paper_body_wrench` build the balance; :func:`least_squares_forces`
is the paper's minimum-norm solution, :func:`regularized_forces` the unconstrained optimum of the
friction-cone QP. Every sample of a batch is solved at once: NumPy's stacked ``solve`` for the
paper's model, and a Cholesky factorisation written over the sample axis for the regularized
one (:func:`gram_solve`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hexdyn.contact.checks import check_system, vectors
from hexdyn.errors import InputError, ParameterError
from hexdyn.rotations import cross

#: ``A A^T`` is inverted directly when its smallest eigenvalue exceeds this fraction of its
#: largest (``cond(A) < 1e6``); other samples use the pseudo-inverse of ``A``.
RANK_RTOL = 1e-12

#: Smallest squared Cholesky pivot of ``A A^T + reg I`` accepted, relative to its largest
#: diagonal entry: below it the normal equations are too ill-conditioned for their solution to
#: be trusted (its rounding error grows as the inverse of that ratio), and the sample is solved
#: from the singular values of ``A`` instead.
PIVOT_RTOL = 1e-8

#: Safety factor of the determinant test of :func:`_clearly_regular` over :data:`RANK_RTOL`.
_DET_TEST_MARGIN = 10.0


def contact_map(foot_positions_world: Any, reference_point_world: Any) -> np.ndarray:
    """The matrix that maps foot forces to their total wrench (the paper's ``A_pqr``).

    ``A @ f.ravel() = [sum_i f_i; sum_i (p_i - o) x f_i]``; column block i is
    ``[I3; R_i]``, ``R_i`` the cross-product matrix of ``p_i - o`` (``R_i @ f == (p_i - o) x f``).

    Args:
        foot_positions_world: (k, 3) or (N, k, 3) contact points p_i, m, world frame.
        reference_point_world: (3,) or (N, 3) point o about which moments are taken, m.

    Returns:
        (6, 3k), or (N, 6, 3k) if either input is batched.

    Raises:
        InputError: wrong shapes, NaN/inf, no contact, or different numbers of samples.
    """
    p = vectors(foot_positions_world, "foot_positions_world", 2)
    o = vectors(reference_point_world, "reference_point_world", 1)
    if p.ndim == 1 or p.shape[-2] == 0:
        raise InputError(
            f"foot_positions_world must have shape (k, 3) or (N, k, 3) with k >= 1, got {p.shape}"
        )
    if p.ndim == 3 and o.ndim == 2 and p.shape[0] != o.shape[0]:
        raise InputError(
            f"foot_positions_world {p.shape} and reference_point_world {o.shape} have "
            "different numbers of samples"
        )
    r = p - o[..., None, :]  # (..., k, 3)
    k = r.shape[-2]
    A = np.zeros((*r.shape[:-2], 6, 3 * k))
    for axis in range(3):
        A[..., axis, axis::3] = 1.0
    # column block i of the moment rows: the cross-product matrix of r_i (the paper's R_i),
    # [[0, -r_z, r_y], [r_z, 0, -r_x], [-r_y, r_x, 0]]
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    A[..., 3, 1::3], A[..., 3, 2::3] = -z, y
    A[..., 4, 0::3], A[..., 4, 2::3] = z, -x
    A[..., 5, 0::3], A[..., 5, 1::3] = -y, x
    return A


def _positive_scalar(value: Any) -> bool:
    """Whether ``value`` is one finite number > 0 (not a bool)."""
    if isinstance(value, bool) or np.ndim(value) != 0:
        return False
    try:
        number = float(value)
    except (TypeError, ValueError):
        return False
    return bool(np.isfinite(number) and number > 0.0)


def paper_body_wrench(
    mass_kg: float,
    com_world: Any,
    com_acc_world: Any,
    reference_point_world: Any,
    gravity_world: Any = (0.0, 0.0, -9.81),
) -> np.ndarray:
    """The wrench the feet must supply to carry the body of eq. 11 (legs massless).

    The body is a point mass at its centre of mass c: gravity ``m g`` plus the inertial force
    ``-m a`` (the paper's W) must be cancelled by the feet, so ``f_req = m (a - g)`` and
    ``m_req = (c - o) x f_req``. The body's rotational inertia is neglected, as in the paper.

    Args:
        mass_kg: total mass m, kg.
        com_world: (3,) or (N, 3) centre of mass c, m, world frame.
        com_acc_world: (3,) or (N, 3) acceleration a of the centre of mass, m/s^2.
        reference_point_world: (3,) or (N, 3) point o of the moments, m.
        gravity_world: (3,) or (N, 3) gravity g, m/s^2.

    Returns:
        (6,) or (N, 6): ``[f_req (N); m_req (N·m)]``, the argument ``w`` of the solvers.

    Raises:
        ParameterError: ``mass_kg`` not finite and > 0.
        InputError: wrong shapes, NaN/inf, different numbers of samples.
    """
    if not _positive_scalar(mass_kg):
        raise ParameterError(
            "mass_kg", mass_kg, f"mass_kg must be a finite number > 0 kg, got {mass_kg!r}"
        )
    arrays = [
        vectors(value, name, 1)
        for value, name in (
            (com_world, "com_world"),
            (com_acc_world, "com_acc_world"),
            (reference_point_world, "reference_point_world"),
            (gravity_world, "gravity_world"),
        )
    ]
    try:
        c, a, o, g = np.broadcast_arrays(*arrays)
    except ValueError as exc:
        shapes = ", ".join(str(x.shape) for x in arrays)
        raise InputError(f"inputs have different numbers of samples: {shapes}") from exc
    f_req = float(mass_kg) * (a - g)
    wrench = np.empty((*f_req.shape[:-1], 6))
    wrench[..., :3] = f_req
    wrench[..., 3:] = cross(c - o, f_req)
    return wrench


def least_squares_forces(A: Any, w: Any) -> np.ndarray:
    """Minimum-norm least-squares foot forces, the paper's solution of eq. 11.

    ``f = A^T (A A^T)^-1 w`` for every sample at once; samples whose ``A`` is rank deficient
    (``cond(A) >= 1e6``, e.g. two contacts or collinear feet) use the pseudo-inverse, which
    gives the minimum-norm least-squares solution there too. No friction or unilaterality:
    feet may pull.

    Args:
        A: (6, 3k) or (N, 6, 3k) contact maps from :func:`contact_map`.
        w: (6,) or (N, 6) required wrenches, N then N·m.

    Returns:
        (k, 3) or (N, k, 3) N: force of the ground on each foot, world frame.

    Raises:
        InputError: wrong shapes, NaN/inf, different numbers of samples.
    """
    A3, w2, single = check_system(A, w)
    forces = min_norm_solve(A3, w2).reshape(A3.shape[0], -1, 3)
    return forces[0] if single else forces


def _clearly_regular(AAT: np.ndarray) -> np.ndarray:
    """(N,) bool: samples whose ``A A^T`` certainly passes the :data:`RANK_RTOL` test.

    For a symmetric positive semi-definite 6x6 matrix ``det = prod(eig) <= eig_min eig_max^5``
    and ``eig_max <= trace``, so ``det > rtol trace^6`` implies ``eig_min > rtol eig_max``.
    The margin keeps the rounding of the determinant and of the eigenvalues away from the
    threshold; samples it leaves undecided (a negative or zero determinant of a singular
    matrix among them) get the eigenvalue test.
    """
    det = np.linalg.det(AAT)
    trace = np.trace(AAT, axis1=-2, axis2=-1)
    with np.errstate(over="ignore", invalid="ignore"):
        bound = (_DET_TEST_MARGIN * RANK_RTOL) * trace**6
        return (det > bound) & (trace > 0.0)


def min_norm_solve(A: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``A^T (A A^T)^-1 w`` batched, (N, 3k), with a pseudo-inverse for ill-conditioned samples."""
    AAT = A @ np.swapaxes(A, -1, -2)
    regular = _clearly_regular(AAT)
    if not np.all(regular):
        undecided = ~regular
        eig = np.linalg.eigvalsh(AAT[undecided])
        regular[undecided] = eig[:, 0] > RANK_RTOL * eig[:, -1]
    x = np.empty((A.shape[0], A.shape[-1]))
    if np.any(regular):
        lam = np.linalg.solve(AAT[regular], w[regular][..., None])
        x[regular] = (np.swapaxes(A[regular], -1, -2) @ lam)[..., 0]
    if not np.all(regular):
        x[~regular] = (np.linalg.pinv(A[~regular]) @ w[~regular][..., None])[..., 0]
    return x


def gram_solve(
    A: np.ndarray, w: np.ndarray, regularization: float
) -> tuple[np.ndarray, np.ndarray]:
    """``x = A^T (A A^T + reg I)^-1 w`` for every sample, by a Cholesky factorisation.

    The factorisation runs over all samples at once, one column of the r x r factor at a time,
    each step a few vector operations over the N samples (laid out last, contiguous); a
    stacked ``np.linalg.cholesky`` costs one LAPACK call per sample for these small matrices
    (r = 6). Every sample sees the operations of a textbook Cholesky in the textbook order
    (the Gram matrix's entries are einsum's dot products). A sample whose pivot fails goes on
    with NaN or inf, discarded at the end.

    Args:
        A: (N, r, c) finite matrices.
        w: (N, r) right-hand sides.
        regularization: ``reg >= 0`` added to the diagonal of ``A A^T``.

    Returns:
        ``x`` (N, c) and ``factored`` (N,) bool, False where ``A A^T + reg I`` is not
        numerically positive definite or a squared pivot is at most :data:`PIVOT_RTOL` times
        its largest diagonal entry (``x`` is 0 there: solve those samples another way).
    """
    n, rows = A.shape[0], A.shape[1]
    a = np.ascontiguousarray(np.swapaxes(A, 0, 1))  # (r, N, c): row i of every sample
    # the Gram matrix's lower triangle with w^T below it, then its factor with y below it: the
    # last row of the Cholesky factor of [[A A^T + reg I, w], [w^T, .]] solves L y = w, entry
    # by entry in the same operations as a forward substitution
    lower = np.zeros((rows + 1, rows, n))
    for i in range(rows):
        np.einsum("nc,jnc->jn", a[i], a[: i + 1], out=lower[i, : i + 1])
    lower[rows] = w.T
    diagonal = lower[:rows].reshape(rows * rows, n)[:: rows + 1]  # (r, N), a view
    diagonal += regularization
    # >= 0 (the diagonal is a sum of squares and reg): a pivot above it is positive
    floor = PIVOT_RTOL * diagonal.max(axis=0)
    pivots = np.empty((rows, n))
    with np.errstate(invalid="ignore", divide="ignore"):  # in the samples that do not factor
        for j in range(rows):
            # column j from the diagonal down (y_j last), less the products of the columns before
            column = lower[j:, j]  # (r + 1 - j, N), a view
            if j:
                column -= np.add.reduce(lower[j:, :j] * lower[j, :j], axis=1)
            pivots[j] = column[0]
            np.sqrt(column[0], out=column[0])
            column[1:] /= column[0]
        # L^T lam = y
        y = lower[rows]
        for i in range(rows - 1, -1, -1):
            if i < rows - 1:
                y[i] -= np.add.reduce(lower[i + 1 : rows, i] * y[i + 1 :], axis=0)
            y[i] /= lower[i, i]
    factored = np.logical_and.reduce(pivots > floor, axis=0)
    x = np.einsum("nrc,nr->nc", A, y.T)
    x[~factored] = 0.0
    return x, factored


def regularized_solve(A: np.ndarray, w: np.ndarray, regularization: float) -> np.ndarray:
    """``A^T (A A^T + reg I)^-1 w`` batched: (N, 3k).

    ``A A^T + reg I`` is positive definite (reg > 0): :func:`gram_solve`. Where a pivot falls
    below :data:`PIVOT_RTOL` (a nearly rank-deficient ``A`` with a ``reg`` too small to
    condition ``A A^T``), the sample is solved from the singular values of ``A`` instead
    (:func:`_regularized_svd_solve`).
    """
    x, factored = gram_solve(A, w, regularization)
    if not np.all(factored):
        bad = np.flatnonzero(~factored)
        x[bad] = _regularized_svd_solve(A[bad], w[bad], regularization)
    return x


def _check_regularization(regularization: Any) -> None:
    """The regularization weight: finite and > 0."""
    try:
        ok = bool(np.isfinite(regularization) and regularization > 0.0)
    except TypeError:
        ok = False
    if not ok:
        raise ParameterError(
            "regularization",
            regularization,
            f"regularization must be finite and > 0 (e.g. 1e-6), got {regularization!r}",
        )


def regularized_forces(A: Any, w: Any, regularization: float) -> np.ndarray:
    """Minimizer of ``||A f - w||^2 + reg ||f||^2``: ``f = A^T (A A^T + reg I)^-1 w``.

    This is the unconstrained optimum of the force QP.

    Args:
        A: (6, 3k) or (N, 6, 3k) contact maps.
        w: (6,) or (N, 6) required wrenches, N then N·m.
        regularization: reg > 0.

    Returns:
        (k, 3) or (N, k, 3) N, world frame.

    Raises:
        InputError: wrong shapes, NaN/inf.
        ParameterError: regularization not finite and > 0.
    """
    A3, w2, single = check_system(A, w)
    _check_regularization(regularization)
    forces = regularized_solve(A3, w2, float(regularization)).reshape(A3.shape[0], -1, 3)
    return forces[0] if single else forces


def _regularized_svd_solve(A: np.ndarray, w: np.ndarray, regularization: float) -> np.ndarray:
    """``A^T (A A^T + reg I)^-1 w = V diag(g) U^T w`` from the SVD ``A = U S V^T``, (N, c).

    ``g = s / (s^2 + reg)`` for each sample's singular values ``s > max(r, c) eps s_max``,
    and 0 for the others (zero in exact arithmetic, left by rounding, whose ``1 / s`` would
    amplify the rounding noise): the regularized minimum-norm solution to rounding, for any
    finite ``A``. For a rank-deficient ``A`` it is ``pinv(A) w`` to a relative
    ``reg / s_min^2`` of the smallest kept singular value.

    Args:
        A: (N, r, c) finite matrices.
        w: (N, r) right-hand sides.
        regularization: reg > 0.

    Returns:
        (N, c) solutions.
    """
    u, s, vt = np.linalg.svd(A, full_matrices=False)
    cutoff = max(A.shape[1:]) * np.finfo(float).eps * s[:, :1]
    kept = s > cutoff
    gain = np.divide(s, s * s + regularization, out=np.zeros_like(s), where=kept)
    coefficients = gain * np.einsum("nrm,nr->nm", u, w)
    return np.einsum("nmc,nm->nc", vt, coefficients)


__all__ = [
    "contact_map",
    "least_squares_forces",
    "paper_body_wrench",
    "regularized_forces",
]
