"""Foot-force distribution: which forces must the support feet exert to carry the body?

The module knows nothing about robots. It works on contact positions, contact normals and the
wrench the contacts must supply, all in the world frame (x forward, y left, z up, SI units). A
foot force is the force the ground exerts on the foot.

Two models:

* ``"paper"``: the minimum-norm least-squares solution of the wrench balance
  ``A f = w`` (eq. 11 of the paper), with no friction or unilaterality constraint.
* ``"qp"``: the same balance as a least-squares cost, ``||A f - w||^2 + reg ||f||^2``, subject
  to linearized friction cones and bounds on the normal force. The problem is built
  (:func:`build_force_qp`) apart from being solved (:func:`solve_force_qp`), so it can be
  inspected. With a least-squares cost and ``f_min_N = 0`` it is always feasible; a wrench the
  cones cannot balance gives the best-effort forces and the status ``"unbalanced"``.

:func:`distribute_forces` runs either model over a batch of samples. For ``"qp"`` it solves the
regularized least squares in closed form for every sample (that is the QP's unconstrained
optimum) and calls the QP solver only for the samples whose closed-form forces violate a
constraint. Batch loops that have validated their inputs once call
:func:`distribute_validated` with the :class:`ConeOptions` of :func:`cone_options` (the same
option handling :func:`distribute_forces` uses) and skip the per-call checks.

Layout of the decision vector: ``f = forces.ravel()``, i.e. ``[f_1x, f_1y, f_1z, f_2x, ...]``
for contacts 1..k. Wrenches are ``[force (N); moment (N·m) about the reference point]``.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import qpsolvers

from hexdyn.errors import InfeasibleContact, InputError, ParameterError, SolverError

#: Models of :func:`distribute_forces`.
FORCE_MODELS = ("paper", "qp")
#: Friction-pyramid linearizations: inscribed in the cone or circumscribed about it.
PYRAMIDS = ("inner", "outer")

#: Status codes of :class:`ForceBatch` (index into :data:`STATUS_NAMES`).
STATUS_OPTIMAL = 0
STATUS_UNBALANCED = 1
STATUS_SOLVER_FAILED = 2
STATUS_NAMES = ("optimal", "unbalanced", "solver_failed")

#: A wrench counts as balanced when ``||A f - w|| <= max(BALANCE_ATOL, BALANCE_RTOL * ||w||)``
#: (norm over the stacked force, N, and moment, N·m). The regularization of the QP alone leaves
#: a residual of about ``reg ||w|| / sigma_min(A)^2``: 4e-5 for the paper's hexapod at the
#: default ``reg = 1e-6``, far below this tolerance (4e-3 for its 39.4 N weight).
BALANCE_ATOL = 1e-6
BALANCE_RTOL = 1e-4

#: The fast path of :func:`distribute_forces` accepts the closed-form forces of a sample when no
#: constraint ``G f <= h`` is violated by more than this (N). Any other sample goes to the solver.
FAST_PATH_TOL_N = 1e-10

#: ``A A^T`` is inverted directly when its smallest eigenvalue exceeds this fraction of its
#: largest (``cond(A) < 1e6``); other samples use the pseudo-inverse of ``A``.
RANK_RTOL = 1e-12

#: Preference order of the solvers, fastest accurate first (see docs/force-distribution.md).
SOLVER_PREFERENCE = ("daqp", "quadprog", "proxqp", "clarabel", "osqp")

#: Settings passed to each solver unless the caller overrides them (measured in
#: docs/force-distribution.md). daqp and quadprog are active-set solvers: exact, no settings.
#: The others stop at a tolerance; their defaults leave forces off by up to several N.
#: ``primal_infeasibility_solving`` keeps ProxQP from declaring these always-feasible problems
#: infeasible. OSQP's polishing brings nothing here and prints to stdout, so it stays off.
SOLVER_SETTINGS: dict[str, dict[str, Any]] = {
    "daqp": {},
    "quadprog": {},
    "proxqp": {"eps_abs": 1e-12, "eps_rel": 0.0, "primal_infeasibility_solving": True},
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000},
}

#: Settings of a second attempt when the first finds no solution (and the caller gave no
#: settings): Clarabel ends about one problem in ten at 1e-10 with "AlmostSolved".
SOLVER_RETRY_SETTINGS: dict[str, dict[str, Any]] = {
    "clarabel": {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9},
}

# Solver names without a qpsolvers extra of the same name, and how to install them.
_INSTALL_HINTS = {
    "jaxopt_osqp": "pip install qpsolvers[jaxopt]",
    "hpipm": "pip install hpipm_python",
    "nppro": "pip install nppro",
    "pdhcg": "pip install pdhcg",
    "qpoases": "build qpOASES with its Python interface (https://github.com/coin-or/qpOASES)",
    "qpswift": "pip install qpSWIFT",
    "copt": "pip install coptpy",
    "gurobi": "pip install gurobipy",
    "mosek": "pip install mosek",
}


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ForceSolution:
    """Foot forces of one sample, from :func:`solve_force_qp`.

    Attributes:
        forces_world: (k, 3) N, the force of the ground on each foot, world frame.
        status: ``"optimal"`` (solved and balanced), ``"unbalanced"`` (solved, but the cones
            cannot balance the wrench: best-effort forces) or ``"solver_failed"`` (the solver
            gave no usable answer: ``forces_world`` is the closed-form regularized solution
            projected into the cones).
        residual_wrench: (6,) ``A f - w``, N then N·m.
        residual_norm: Euclidean norm of ``residual_wrench``.
        solver: name of the QP solver used.
        balanced: whether ``residual_norm`` is within the balance tolerance
            (:data:`BALANCE_ATOL`, :data:`BALANCE_RTOL`).
        max_violation_N: largest violation of the constraints ``G f <= h`` (0 when all hold).
        message: what the solver reported when it failed, else ``""``.
    """

    forces_world: np.ndarray
    status: str
    residual_wrench: np.ndarray
    residual_norm: float
    solver: str
    balanced: bool
    max_violation_N: float
    message: str = ""

    @property
    def forces(self) -> np.ndarray:
        """(k, 3) N: alias of :attr:`forces_world`."""
        return self.forces_world


@dataclass(frozen=True)
class ForceBatch:
    """Foot forces of N samples, from :func:`distribute_forces`.

    Attributes:
        forces_world: (N, k, 3) N, the force of the ground on each foot, world frame.
        status: (N,) int8 codes, :data:`STATUS_OPTIMAL`, :data:`STATUS_UNBALANCED` or
            :data:`STATUS_SOLVER_FAILED` (names in :data:`STATUS_NAMES`).
        residual_wrench: (N, 6) ``A f - w``, N then N·m.
        residual_norm: (N,) norms of ``residual_wrench``.
        balanced: (N,) bool, residual within the balance tolerance.
        qp_solved: (N,) bool, the samples that went to the QP solver (always False for the
            ``"paper"`` model; only constraint-violating samples on the fast path).
        model: ``"paper"`` or ``"qp"``.
        solver: the QP solver's name, ``None`` for the ``"paper"`` model.
    """

    forces_world: np.ndarray
    status: np.ndarray
    residual_wrench: np.ndarray
    residual_norm: np.ndarray
    balanced: np.ndarray
    qp_solved: np.ndarray
    model: str
    solver: str | None

    @property
    def forces(self) -> np.ndarray:
        """(N, k, 3) N: alias of :attr:`forces_world`."""
        return self.forces_world

    def status_labels(self) -> np.ndarray:
        """(N,) str: the status of every sample by name."""
        return np.asarray(STATUS_NAMES)[self.status]

    def status_counts(self) -> dict[str, int]:
        """Number of samples per status name."""
        counts = np.bincount(self.status, minlength=len(STATUS_NAMES))
        return {name: int(n) for name, n in zip(STATUS_NAMES, counts, strict=True)}


class ForceProblem(qpsolvers.Problem):
    """The force QP of one sample: a :class:`qpsolvers.Problem` that remembers its origin.

    ``minimize 1/2 f^T P f + q^T f  subject to  G f <= h`` with ``P = A^T A + reg I`` and
    ``q = -A^T w`` (half the cost ``||A f - w||^2 + reg ||f||^2``, less a constant).
    Rows of ``G`` are grouped by contact: the ``n_facets`` facets of its pyramid, then
    ``-n.f <= -f_min`` if ``f_min > 0`` (``n.f >= 0`` already follows from the facets), then
    ``n.f <= f_max`` if ``f_max`` is finite.

    Attributes:
        contact_map: (6, 3k) the matrix ``A`` of :func:`contact_map`.
        wrench: (6,) the required wrench ``w``, N then N·m.
        normals_world: (k, 3) unit contact normals, world frame.
        mu_effective: (k,) the facets' friction coefficient (``mu cos(pi/n)`` for an inner
            pyramid, ``mu`` for an outer one).
        f_min_N: (k,) lower bounds of the normal forces, N.
        f_max_N: (k,) upper bounds of the normal forces, N (may be inf).
        regularization: the dimensionless weight ``reg`` of ``||f||^2`` in the cost.
        n_facets: number of facets of each pyramid.
    """

    def __init__(
        self,
        P: np.ndarray,
        q: np.ndarray,
        G: np.ndarray,
        h: np.ndarray,
        *,
        contact_map: np.ndarray,
        wrench: np.ndarray,
        normals_world: np.ndarray,
        mu_effective: np.ndarray,
        f_min_N: np.ndarray,
        f_max_N: np.ndarray,
        regularization: float,
        n_facets: int,
    ) -> None:
        super().__init__(P, q, G, h)
        self.contact_map = contact_map
        self.wrench = wrench
        self.normals_world = normals_world
        self.mu_effective = mu_effective
        self.f_min_N = f_min_N
        self.f_max_N = f_max_N
        self.regularization = regularization
        self.n_facets = n_facets

    @property
    def n_contacts(self) -> int:
        """Number of contacts k."""
        return int(self.normals_world.shape[0])


# --------------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------------


def _finite_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float array, or InputError if it holds NaN/inf or is not numeric."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a numeric array, got {type(value).__name__}") from exc
    if not np.all(np.isfinite(array)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise InputError(
            f"{name} with shape {array.shape} contains NaN or inf (first at index {bad})"
        )
    return array


def _vectors(value: Any, name: str, max_batch_dims: int) -> np.ndarray:
    """A (..., 3) array with at most ``max_batch_dims`` leading dimensions."""
    array = _finite_array(value, name)
    if array.ndim < 1 or array.ndim > max_batch_dims + 1 or array.shape[-1] != 3:
        shapes = ["(3,)", "(N, 3)", "(N, k, 3)"][: max_batch_dims + 1]
        raise InputError(f"{name} must have shape {' or '.join(shapes)}, got {array.shape}")
    return array


def _check_system(A_in: Any, w_in: Any) -> tuple[np.ndarray, np.ndarray, bool]:
    """Validate a system ``A f = w`` and broadcast it to a batch.

    Returns:
        (A (N, 6, 3k), w (N, 6), single) where ``single`` says that neither input had a
        batch dimension.
    """
    A = _finite_array(A_in, "A")
    w = _finite_array(w_in, "w")
    if A.ndim not in (2, 3) or A.shape[-2] != 6 or A.shape[-1] % 3 or A.shape[-1] == 0:
        raise InputError(
            f"A must have shape (6, 3k) or (N, 6, 3k) with k >= 1 contacts, got {A.shape}"
        )
    if w.ndim not in (1, 2) or w.shape[-1] != 6:
        raise InputError(f"w must have shape (6,) or (N, 6), got {w.shape}")
    single = A.ndim == 2 and w.ndim == 1
    A3 = A.reshape((-1, *A.shape[-2:]))
    w2 = w.reshape(-1, 6)
    n = max(A3.shape[0], w2.shape[0])
    if A3.shape[0] not in (1, n) or w2.shape[0] not in (1, n):
        raise InputError(f"A {A.shape} and w {w.shape} have different numbers of samples")
    return np.broadcast_to(A3, (n, *A3.shape[1:])), np.broadcast_to(w2, (n, 6)), single


def _choice(value: str, name: str, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``, else InputError listing them."""
    if value not in choices:
        raise InputError(f"unknown {name} {value!r}; valid choices: {', '.join(choices)}")
    return value


def _per_contact(value: Any, name: str, k: int) -> np.ndarray:
    """A scalar or (k,) parameter as a (k,) array."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, f"{name} must be a number or (k,) array") from exc
    if array.ndim > 1 or (array.ndim == 1 and array.shape[0] != k):
        raise ParameterError(
            name, value, f"{name} must be a scalar or have shape ({k},), got {array.shape}"
        )
    return np.full(k, array) if array.ndim == 0 else array.copy()


def _check_mu(mu: Any, k: int) -> np.ndarray:
    """Friction coefficients (k,), each finite and > 0."""
    if mu is None:
        raise ParameterError("mu", mu, "the 'qp' model needs a friction coefficient mu > 0")
    mu_k = _per_contact(mu, "mu", k)
    if not (np.isfinite(mu_k) & (mu_k > 0.0)).all():
        raise ParameterError(
            "mu", mu, f"mu must be finite and > 0 (typically 0.3 to 1.0), got {mu}"
        )
    return mu_k


def _check_bounds(f_min_N: Any, f_max_N: Any, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Normal-force bounds (k,), ``0 <= f_min <= f_max`` (f_max may be inf)."""
    lo = _per_contact(f_min_N, "f_min_N", k)
    hi = _per_contact(f_max_N, "f_max_N", k)
    if not (np.isfinite(lo) & (lo >= 0.0)).all():
        raise ParameterError(
            "f_min_N",
            f_min_N,
            f"f_min_N must be finite and >= 0 N (a foot cannot pull), got {f_min_N}",
        )
    if np.isnan(hi).any() or (hi < lo).any():
        raise ParameterError(
            "f_max_N",
            f_max_N,
            f"f_max_N must be >= f_min_N ({f_min_N} N) and may be inf, got {f_max_N}",
        )
    return lo, hi


def _check_cone_options(n_facets: Any, pyramid: str, regularization: Any) -> None:
    """Validate the facet count, pyramid name and regularization weight."""
    if isinstance(n_facets, bool) or not isinstance(n_facets, (int, np.integer)) or n_facets < 3:
        raise ParameterError(
            "n_facets", n_facets, f"n_facets must be an integer >= 3, got {n_facets!r}"
        )
    _choice(pyramid, "pyramid", PYRAMIDS)
    _check_regularization(regularization)


def _check_regularization(regularization: Any) -> None:
    """The QP's regularization weight: finite and > 0."""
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


def check_force_options(
    mu: Any,
    *,
    n_facets: Any = 4,
    pyramid: str = "inner",
    f_min_N: Any = 0.0,
    f_max_N: Any = np.inf,
    regularization: Any = 1e-6,
) -> None:
    """Check the QP's options before any work: the errors :func:`build_force_qp` would raise.

    Raises:
        ParameterError, InputError: naming the option, its value and the valid range.
    """
    _check_mu(mu, 1)
    _check_cone_options(n_facets, pyramid, regularization)
    _check_bounds(f_min_N, f_max_N, 1)


def _check_normals(normals: Any, k: int, max_batch_dims: int) -> np.ndarray:
    """Unit normals, shape (..., k, 3); default +z."""
    if normals is None:
        up = np.zeros((k, 3))
        up[:, 2] = 1.0
        return up
    n = _vectors(normals, "normals", max_batch_dims)
    if n.ndim >= 2 and n.shape[-2] != k:
        raise InputError(f"normals must have {k} rows (one a contact), got shape {n.shape}")
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise InputError("normals must be nonzero vectors")
    n = n / norm
    return np.broadcast_to(n, (*n.shape[:-2], k, 3)) if n.ndim >= 2 else np.tile(n, (k, 1))


def _cone_parameters(
    k: int,
    mu: Any,
    normals: Any,
    n_facets: Any,
    pyramid: str,
    f_min_N: Any,
    f_max_N: Any,
    regularization: Any,
    *,
    max_batch_dims: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The checked cone parameters of :func:`build_force_qp` and :func:`cone_options`.

    Returns:
        Unit normals (..., k, 3), ``mu_eff``, ``f_min`` and ``f_max`` (k,).

    Raises:
        InputError: bad normals, unknown pyramid.
        ParameterError: mu, n_facets, bounds or regularization out of range.
    """
    _check_cone_options(n_facets, pyramid, regularization)
    mu_eff = effective_friction(_check_mu(mu, k), int(n_facets), pyramid)
    f_min, f_max = _check_bounds(f_min_N, f_max_N, k)
    return _check_normals(normals, k, max_batch_dims), mu_eff, f_min, f_max


# --------------------------------------------------------------------------------------------
# Wrench balance and the paper model
# --------------------------------------------------------------------------------------------


def skew(vectors: np.ndarray) -> np.ndarray:
    """Cross-product matrices: ``skew(r) @ f == np.cross(r, f)``.

    Args:
        vectors: (..., 3) vectors.

    Returns:
        (..., 3, 3) skew-symmetric matrices (the paper's ``R_i``).
    """
    r = np.asarray(vectors, dtype=float)
    out = np.zeros((*r.shape, 3))
    out[..., 0, 1], out[..., 0, 2] = -r[..., 2], r[..., 1]
    out[..., 1, 0], out[..., 1, 2] = r[..., 2], -r[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -r[..., 1], r[..., 0]
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (..., 3) arrays of the same shape, component by component."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def contact_map(foot_positions_world: Any, reference_point_world: Any) -> np.ndarray:
    """The matrix that maps foot forces to their total wrench (the paper's ``A_pqr``).

    ``A @ f.ravel() = [sum_i f_i; sum_i (p_i - o) x f_i]``; column block i is
    ``[I3; skew(p_i - o)]``.

    Args:
        foot_positions_world: (k, 3) or (N, k, 3) contact points p_i, m, world frame.
        reference_point_world: (3,) or (N, 3) point o about which moments are taken, m.

    Returns:
        (6, 3k), or (N, 6, 3k) if either input is batched.

    Raises:
        InputError: wrong shapes, NaN/inf, no contact, or different numbers of samples.
    """
    p = _vectors(foot_positions_world, "foot_positions_world", 2)
    o = _vectors(reference_point_world, "reference_point_world", 1)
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
    A[..., :3, :] = np.tile(np.eye(3), k)
    moment_blocks = skew(r)  # (..., k, 3 row, 3 col)
    A[..., 3:, :] = np.moveaxis(moment_blocks, -3, -2).reshape((*r.shape[:-2], 3, 3 * k))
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
        _vectors(value, name, 1)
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
    wrench[..., 3:] = _cross(c - o, f_req)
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
    A3, w2, single = _check_system(A, w)
    forces = _min_norm_solve(A3, w2).reshape(A3.shape[0], -1, 3)
    return forces[0] if single else forces


#: Safety factor of the determinant test of :func:`_clearly_regular` over :data:`RANK_RTOL`.
_DET_TEST_MARGIN = 10.0


def _clearly_regular(AAT: np.ndarray) -> np.ndarray:
    """(N,) bool: samples whose ``A A^T`` certainly passes the :data:`RANK_RTOL` test.

    For a symmetric positive semi-definite 6x6 matrix ``det = prod(eig) <= eig_min eig_max^5``
    and ``eig_max <= trace``, so ``det > rtol trace^6`` implies ``eig_min > rtol eig_max``.
    The margin keeps the rounding of the determinant and of the eigenvalues away from the
    threshold; samples it leaves undecided get the eigenvalue test. The determinants come
    from a compiled Cholesky factorisation (:func:`hexdyn.force_kernel.determinant_trace`;
    0 where it fails, which leaves the sample to the eigenvalue test).
    """
    from hexdyn.force_kernel import determinant_trace

    det, trace = determinant_trace(AAT)
    with np.errstate(over="ignore", invalid="ignore"):
        bound = (_DET_TEST_MARGIN * RANK_RTOL) * trace**6
        return (det > bound) & (trace > 0.0)


def _min_norm_solve(A: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``A^T (A A^T)^-1 w`` batched, with a pseudo-inverse for ill-conditioned samples."""
    AAT = A @ np.swapaxes(A, -1, -2)
    regular = _clearly_regular(AAT)
    if not np.all(regular):
        undecided = ~regular
        eig = np.linalg.eigvalsh(AAT[undecided])
        regular[undecided] = eig[:, 0] > RANK_RTOL * eig[:, -1]
    x = np.empty((A.shape[0], A.shape[-1]))
    if np.all(regular):
        lam = np.linalg.solve(AAT, w[..., None])
        x[...] = (np.swapaxes(A, -1, -2) @ lam)[..., 0]
    elif np.any(regular):
        lam = np.linalg.solve(AAT[regular], w[regular][..., None])
        x[regular] = (np.swapaxes(A[regular], -1, -2) @ lam)[..., 0]
    if not np.all(regular):
        x[~regular] = (np.linalg.pinv(A[~regular]) @ w[~regular][..., None])[..., 0]
    return x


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
    A3, w2, single = _check_system(A, w)
    _check_regularization(regularization)
    forces = _regularized_solve(A3, w2, float(regularization)).reshape(A3.shape[0], -1, 3)
    return forces[0] if single else forces


def _regularized_solve(A: np.ndarray, w: np.ndarray, regularization: float) -> np.ndarray:
    """``A^T (A A^T + reg I)^-1 w`` batched: (N, 3k), factored in compiled code.

    ``A A^T + reg I`` is positive definite (reg > 0): Cholesky, sample by sample
    (:func:`hexdyn.force_kernel.gram_solve`). Where a pivot falls below
    :data:`hexdyn.force_kernel.PIVOT_RTOL` of the largest diagonal entry (a nearly rank
    deficient ``A`` with a ``reg`` too small to condition ``A A^T``), the sample is solved
    from the singular values of ``A`` instead (:func:`_regularized_svd_solve`).
    """
    from hexdyn.force_kernel import gram_solve

    x, factored = gram_solve(A, w, regularization)
    if not np.all(factored):
        bad = np.flatnonzero(~factored)
        x[bad] = _regularized_svd_solve(A[bad], w[bad], regularization)
    return x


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


# --------------------------------------------------------------------------------------------
# Friction cones
# --------------------------------------------------------------------------------------------


def tangent_basis(normals_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) with (t1, t2, n) right-handed; for n = +z: t1 = x, t2 = y.

    Args:
        normals_world: (..., 3) unit normals.

    Returns:
        t1, t2: (..., 3) each.
    """
    n = np.asarray(normals_world, dtype=float)
    # seed x, or y for a normal close to x
    seed_x = np.abs(n[..., 0]) < 0.9
    seed = np.zeros(n.shape)
    seed[..., 0] = seed_x
    seed[..., 1] = ~seed_x
    t1 = seed - np.sum(seed * n, axis=-1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    return t1, _cross(n, t1)


def effective_friction(mu: Any, n_facets: int, pyramid: str) -> np.ndarray:
    """Friction coefficient of the pyramid's facets.

    The facets are ``d_j . f <= mu_eff (n . f)`` with ``d_j`` the unit tangent at angle
    ``2 pi j / n_facets`` from t1. ``"outer"`` (``mu_eff = mu``) circumscribes the cone: it
    admits a little more than the true cone (up to ``1/cos(pi/n)``). ``"inner"``
    (``mu_eff = mu cos(pi/n)``) is inscribed in it: every force it admits is inside the cone.

    Args:
        mu: friction coefficient(s), scalar or array.
        n_facets: number of facets, >= 3.
        pyramid: ``"inner"`` or ``"outer"``.

    Returns:
        ``mu_eff`` with the shape of ``mu``.
    """
    factor = np.cos(np.pi / n_facets) if pyramid == "inner" else 1.0
    return np.asarray(mu, dtype=float) * factor


def _constraint_rows(
    normals: np.ndarray, mu_eff: np.ndarray, f_min: np.ndarray, f_max: np.ndarray, n_facets: int
) -> tuple[np.ndarray, np.ndarray]:
    """Inequalities ``G f <= h`` of k contacts, grouped by contact (see :class:`ForceProblem`).

    Args:
        normals: (..., k, 3) unit normals.
        mu_eff: (k,) facet friction coefficients.
        f_min: (k,) lower bounds of the normal forces, N.
        f_max: (k,) upper bounds of the normal forces, N (inf: no row).
        n_facets: facets per pyramid.

    Returns:
        G (..., m, 3k) and h (m,).
    """
    batch, k = normals.shape[:-2], normals.shape[-2]
    angles = 2.0 * np.pi * np.arange(n_facets) / n_facets
    cos, sin = np.cos(angles)[:, None], np.sin(angles)[:, None]
    r = n_facets + 2
    G = np.zeros((*batch, k, r, k, 3))
    if normals.ndim == 2 and np.all(normals == _UP):
        # +z: t1 = x, t2 = y, facet j is (cos, sin, -mu_eff), exactly as below
        index = np.arange(k)
        G[index, :n_facets, index, 0] = cos[:, 0]
        G[index, :n_facets, index, 1] = sin[:, 0]
        G[index, :n_facets, index, 2] = -mu_eff[:, None]
        G[index, n_facets, index, 2] = -1.0
        G[index, n_facets + 1, index, 2] = 1.0
    else:
        _cone_blocks(G, normals, mu_eff, cos, sin)
    G = G.reshape((*batch, k * r, 3 * k))
    h = np.zeros((k, r))
    h[:, n_facets] = -f_min
    h[:, n_facets + 1] = f_max
    kept = np.ones((k, r), dtype=bool)
    kept[:, n_facets] = f_min > 0.0
    kept[:, n_facets + 1] = np.isfinite(f_max)
    keep = kept.reshape(-1)
    return G[..., keep, :], h.reshape(-1)[keep]


def _cone_blocks(
    G: np.ndarray, normals: np.ndarray, mu_eff: np.ndarray, cos: np.ndarray, sin: np.ndarray
) -> None:
    """Write the pyramid rows of every contact into its block of G, in place.

    Args:
        G: (..., k, n_facets + 2, k, 3) zeros, the rows of each contact against its columns.
        normals: (..., k, 3) unit normals.
        mu_eff: (k,) facet friction coefficients.
        cos: (n_facets, 1) cosines of the facets' angles from t1.
        sin: (n_facets, 1) their sines.
    """
    n_facets = cos.shape[0]
    t1, t2 = tangent_basis(normals)
    for c in range(normals.shape[-2]):
        normal = normals[..., c, None, :]  # (..., 1, 3)
        block = G[..., c, :, c, :]  # (..., r, 3), a view of contact c's rows and columns
        directions = cos * t1[..., c, None, :] + sin * t2[..., c, None, :]  # (..., n, 3)
        block[..., :n_facets, :] = directions - mu_eff[c] * normal
        block[..., n_facets, :] = -normals[..., c, :]
        block[..., n_facets + 1, :] = normals[..., c, :]


#: The default contact normal, +z, world frame.
_UP = np.array([0.0, 0.0, 1.0])
_UP.flags.writeable = False


def _project_into_cones(
    forces: np.ndarray,
    normals: np.ndarray,
    mu_eff: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
) -> np.ndarray:
    """Clip forces (..., k, 3) into their pyramids.

    The normal part is clipped to [f_min, f_max], the tangential part to a length of at most
    ``mu_eff f_n`` (a disc inside every facet), so the result satisfies every row of G.
    """
    f_n = np.sum(forces * normals, axis=-1)
    tangential = forces - f_n[..., None] * normals
    f_n_clipped = np.clip(f_n, f_min, f_max)
    length = np.linalg.norm(tangential, axis=-1)
    limit = mu_eff * f_n_clipped
    scale = np.where(length > limit, limit / np.maximum(length, 1e-300), 1.0)
    return f_n_clipped[..., None] * normals + scale[..., None] * tangential


# --------------------------------------------------------------------------------------------
# The QP
# --------------------------------------------------------------------------------------------


def build_force_qp(
    A: Any,
    w: Any,
    *,
    mu: Any,
    normals: Any = None,
    n_facets: int = 4,
    pyramid: str = "inner",
    f_min_N: Any = 0.0,
    f_max_N: Any = np.inf,
    regularization: float = 1e-6,
) -> ForceProblem:
    """Build the force QP of one sample (solve it with :func:`solve_force_qp`).

    ``minimize ||A f - w||^2 + reg ||f||^2`` over the foot forces f, subject to a linearized
    friction cone and ``f_min <= n.f <= f_max`` at every contact.

    Args:
        A: (6, 3k) contact map from :func:`contact_map`.
        w: (6,) required wrench, N then N·m.
        mu: friction coefficient, > 0, scalar or (k,).
        normals: (3,) or (k, 3) contact normals, world frame (normalized here); default +z.
        n_facets: facets of each friction pyramid, >= 3.
        pyramid: ``"inner"`` (inscribed, ``mu cos(pi/n)``) or ``"outer"`` (circumscribed, ``mu``).
        f_min_N: lower bound of the normal forces, N, >= 0; scalar or (k,).
        f_max_N: upper bound of the normal forces, N, >= f_min_N, may be inf; scalar or (k,).
        regularization: weight of ``||f||^2``, > 0 (makes P positive definite and picks the
            smallest forces among equally good ones).

    Returns:
        The problem, a :class:`qpsolvers.Problem` with its origin attached.

    Raises:
        InputError: wrong shapes, NaN/inf, unknown pyramid.
        ParameterError: mu, n_facets, bounds or regularization out of range.
    """
    A3, w2, single = _check_system(A, w)
    if not single:
        raise InputError(
            f"build_force_qp takes one sample: A (6, 3k) and w (6,), got {np.shape(A)} and "
            f"{np.shape(w)}; use distribute_forces for batches"
        )
    A2, w1 = np.array(A3[0]), np.array(w2[0])
    k = A2.shape[1] // 3
    unit_normals, mu_eff, f_min, f_max = _cone_parameters(
        k, mu, normals, n_facets, pyramid, f_min_N, f_max_N, regularization, max_batch_dims=1
    )
    unit_normals = np.array(unit_normals)
    G, h = _constraint_rows(unit_normals, mu_eff, f_min, f_max, int(n_facets))
    P = A2.T @ A2 + regularization * np.eye(3 * k)
    return ForceProblem(
        0.5 * (P + P.T),
        -A2.T @ w1,
        G,
        h,
        contact_map=A2,
        wrench=w1,
        normals_world=unit_normals,
        mu_effective=mu_eff,
        f_min_N=f_min,
        f_max_N=f_max,
        regularization=float(regularization),
        n_facets=int(n_facets),
    )


def known_force_solvers() -> tuple[str, ...]:
    """Every QP solver qpsolvers can drive, installed or not."""
    suffix = "_solve_problem"
    names = (name[: -len(suffix)] for name in dir(qpsolvers.solvers) if name.endswith(suffix))
    return tuple(sorted(names))


def available_force_solvers() -> tuple[str, ...]:
    """The installed QP solvers, in the measured order of preference, then the others."""
    installed = set(qpsolvers.available_solvers)
    preferred = [name for name in SOLVER_PREFERENCE if name in installed]
    return (*preferred, *sorted(installed - set(preferred)))


def default_force_solver() -> str:
    """The solver used when none is named: the first of :data:`SOLVER_PREFERENCE` installed.

    Raises:
        SolverError: no QP solver is installed.
    """
    installed = available_force_solvers()
    if not installed:
        raise SolverError("no QP solver is installed: pip install qpsolvers[daqp]")
    return installed[0]


def _install_hint(name: str) -> str:
    return _INSTALL_HINTS.get(name, f"pip install qpsolvers[{name}]")


def resolve_force_solver(solver: str | None) -> str:
    """The name of an installed solver: ``solver`` itself, or the default for ``None``.

    Raises:
        SolverError: ``solver`` is unknown to qpsolvers (the message lists the known names)
            or not installed (the message says how to install it).
    """
    if solver is None:
        return default_force_solver()
    if solver in qpsolvers.available_solvers:
        return solver
    if solver not in known_force_solvers():
        raise SolverError(
            f"unknown QP solver {solver!r}; solvers qpsolvers knows: "
            f"{', '.join(known_force_solvers())} (installed: "
            f"{', '.join(available_force_solvers()) or 'none'})"
        )
    raise SolverError(
        f"QP solver {solver!r} is not installed: {_install_hint(solver)} "
        f"(installed: {', '.join(available_force_solvers()) or 'none'})"
    )


def _solver_settings(
    solver: str, overrides: Mapping[str, Any] | None
) -> tuple[dict[str, Any], ...]:
    """The settings of each attempt: the defaults with the caller's overrides, then a retry."""
    if overrides:
        return ({**SOLVER_SETTINGS.get(solver, {}), **overrides},)
    attempts = [dict(SOLVER_SETTINGS.get(solver, {}))]
    if solver in SOLVER_RETRY_SETTINGS:
        attempts.append(dict(SOLVER_RETRY_SETTINGS[solver]))
    return tuple(attempts)


def _run_solver(
    problem: qpsolvers.Problem, solver: str, attempts: tuple[dict[str, Any], ...]
) -> tuple[np.ndarray | None, str]:
    """Solve and return (x, message); x is None when no attempt gave a finite solution."""
    message = ""
    for settings in attempts:
        x, message = _attempt(problem, solver, settings)
        if x is not None:
            return x, ""
    return None, message


def _attempt(
    problem: qpsolvers.Problem, solver: str, settings: dict[str, Any]
) -> tuple[np.ndarray | None, str]:
    """One call of the solver with the given settings; solver warnings go to the message."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            solution = qpsolvers.solve_problem(problem, solver=solver, **settings)
        except qpsolvers.SolverNotFound as exc:
            raise SolverError(f"QP solver {solver!r} is not installed: {exc}") from exc
        except TypeError as exc:
            raise SolverError(
                f"QP solver {solver!r} rejected its settings {settings}: {exc}"
            ) from exc
        except (qpsolvers.QPError, ValueError, ArithmeticError) as exc:
            return None, f"{solver} raised {type(exc).__name__}: {exc}"
    notes = "; ".join(str(w.message) for w in caught)
    x = solution.x
    if not solution.found or x is None:
        return None, notes or f"{solver} found no solution"
    x = np.asarray(x, dtype=float)
    if x.shape != problem.q.shape or not np.all(np.isfinite(x)):
        return None, notes or f"{solver} returned a non-finite solution"
    return x, ""


def _balance_tolerance(w_norm: np.ndarray | float, atol: float, rtol: float) -> np.ndarray:
    return np.maximum(atol, rtol * np.asarray(w_norm))


def solve_force_qp(
    problem: ForceProblem,
    k: int | None = None,
    solver: str | None = None,
    *,
    solver_settings: Mapping[str, Any] | None = None,
    strict: bool = False,
    balance_atol: float = BALANCE_ATOL,
    balance_rtol: float = BALANCE_RTOL,
) -> ForceSolution:
    """Solve a force QP from :func:`build_force_qp`.

    Never returns NaN. If the solver gives no usable answer, the forces are the closed-form
    regularized solution projected into the cones and the status is ``"solver_failed"``.

    Args:
        problem: the problem.
        k: number of contacts, checked against the problem when given.
        solver: a name from :func:`available_force_solvers`; ``None`` for the default.
        solver_settings: settings passed to the solver, over :data:`SOLVER_SETTINGS` (then
            no retry with :data:`SOLVER_RETRY_SETTINGS`).
        strict: raise instead of returning a status other than ``"optimal"``.
        balance_atol: absolute balance tolerance on ``||A f - w||``.
        balance_rtol: balance tolerance relative to ``||w||``.

    Returns:
        The forces, their status and residual.

    Raises:
        InputError: ``problem`` is not a :class:`ForceProblem` or ``k`` does not match it.
        SolverError: unknown or missing solver; with ``strict``, a failed solve.
        InfeasibleContact: with ``strict``, a wrench the cones cannot balance.
    """
    if not isinstance(problem, ForceProblem):
        raise InputError(
            f"problem must be a ForceProblem from build_force_qp, got {type(problem).__name__}"
        )
    if k is not None and k != problem.n_contacts:
        raise InputError(f"k = {k} but the problem has {problem.n_contacts} contacts")
    name = resolve_force_solver(solver)
    x, message = _run_solver(problem, name, _solver_settings(name, solver_settings))
    A, w = problem.contact_map, problem.wrench
    failed = x is None
    if x is None:
        fallback = _regularized_solve(A[None], w[None], problem.regularization)[0]
        x = _project_into_cones(
            fallback.reshape(-1, 3),
            problem.normals_world,
            problem.mu_effective,
            problem.f_min_N,
            problem.f_max_N,
        ).reshape(-1)
    residual = A @ x - w
    residual_norm = float(np.linalg.norm(residual))
    balanced = bool(
        residual_norm <= _balance_tolerance(float(np.linalg.norm(w)), balance_atol, balance_rtol)
    )
    status = "solver_failed" if failed else ("optimal" if balanced else "unbalanced")
    result = ForceSolution(
        forces_world=x.reshape(-1, 3),
        status=status,
        residual_wrench=residual,
        residual_norm=residual_norm,
        solver=name,
        balanced=balanced,
        max_violation_N=float(max(0.0, np.max(problem.G @ x - problem.h))),
        message=message,
    )
    if strict:
        _raise_if_not_optimal(
            np.array([STATUS_NAMES.index(status)]), result.residual_norm, name, message
        )
    return result


def _raise_if_not_optimal(
    status: np.ndarray, residual_norm: np.ndarray | float, solver: str | None, message: str = ""
) -> None:
    """Raise for the first sample whose status is not optimal (used with ``strict``)."""
    residual = np.atleast_1d(residual_norm)
    failed = np.flatnonzero(status == STATUS_SOLVER_FAILED)
    if failed.size:
        i = int(failed[0])
        raise SolverError(
            f"QP solver {solver!r} failed on sample {i} ({failed.size} failed in all)"
            + (f": {message}" if message else "")
        )
    unbalanced = np.flatnonzero(status == STATUS_UNBALANCED)
    if unbalanced.size:
        i = int(unbalanced[0])
        raise InfeasibleContact(
            f"sample {i}: the contacts cannot balance the wrench (residual {residual[i]:.3g}; "
            f"{unbalanced.size} sample(s) unbalanced); check the centre of mass against the "
            "support polygon, mu and the force bounds"
        )


# --------------------------------------------------------------------------------------------
# Batches
# --------------------------------------------------------------------------------------------


def distribute_forces(
    A: Any,
    w: Any,
    *,
    model: str = "paper",
    mu: Any = None,
    normals: Any = None,
    n_facets: int = 4,
    pyramid: str = "inner",
    f_min_N: Any = 0.0,
    f_max_N: Any = np.inf,
    regularization: float = 1e-6,
    solver: str | None = None,
    solver_settings: Mapping[str, Any] | None = None,
    fast: bool = True,
    strict: bool = False,
    balance_atol: float = BALANCE_ATOL,
    balance_rtol: float = BALANCE_RTOL,
) -> ForceBatch:
    """Foot forces for a batch of samples with the same number of contacts k.

    ``"paper"``: :func:`least_squares_forces` (cone options are not used). ``"qp"``: the QP of
    :func:`build_force_qp` for every sample; with ``fast`` the closed-form unconstrained
    optimum ``A^T (A A^T + reg I)^-1 w`` is kept for the samples where it violates no
    constraint by more than :data:`FAST_PATH_TOL_N`, and only the others are solved.

    Args:
        A: (N, 6, 3k) (or (6, 3k), shared) contact maps from :func:`contact_map`.
        w: (N, 6) (or (6,), shared) required wrenches, N then N·m.
        model: ``"paper"`` or ``"qp"``.
        mu: friction coefficient, > 0, scalar or (k,); needed by ``"qp"``.
        normals: (3,), (k, 3) or (N, k, 3) contact normals, world frame; default +z.
        n_facets: facets of each friction pyramid, >= 3.
        pyramid: ``"inner"`` or ``"outer"`` (see :func:`effective_friction`).
        f_min_N: lower bound of the normal forces, N, >= 0; scalar or (k,).
        f_max_N: upper bound of the normal forces, N, may be inf; scalar or (k,).
        regularization: weight of ``||f||^2`` in the QP cost, > 0.
        solver: QP solver name; ``None`` for :func:`default_force_solver`.
        solver_settings: settings passed to the solver, over :data:`SOLVER_SETTINGS` (then
            no retry with :data:`SOLVER_RETRY_SETTINGS`).
        fast: skip the solver where the closed form is feasible; ``False`` solves every sample.
        strict: raise on the first sample that is not optimal.
        balance_atol: absolute balance tolerance on ``||A f - w||``.
        balance_rtol: balance tolerance relative to ``||w||``.

    Returns:
        The forces (N, k, 3) with their status and residuals. The inputs always count as
        batched: N = 1 for a single (6, 3k) and (6,).

    Raises:
        InputError: wrong shapes, NaN/inf, unknown model or pyramid.
        ParameterError: mu, n_facets, bounds or regularization out of range.
        SolverError: unknown or missing solver; with ``strict``, a failed solve.
        InfeasibleContact: with ``strict``, a wrench that cannot be balanced.
    """
    _choice(model, "model", FORCE_MODELS)
    A, w, _ = _check_system(A, w)
    cones = None
    if model == "qp":
        cones = cone_options(
            A.shape[-1] // 3,
            mu=mu,
            normals=normals,
            n_facets=n_facets,
            pyramid=pyramid,
            f_min_N=f_min_N,
            f_max_N=f_max_N,
            regularization=regularization,
            solver=solver,
            solver_settings=solver_settings,
            n_samples=A.shape[0],
        )
    batch = distribute_validated(
        A, w, cones, fast=fast, balance_atol=balance_atol, balance_rtol=balance_rtol
    )
    if strict:
        _raise_if_not_optimal(batch.status, batch.residual_norm, batch.solver)
    return batch


@dataclass(frozen=True, eq=False)
class ConeOptions:
    """The validated options of the ``"qp"`` model for k contacts, from :func:`cone_options`.

    Attributes:
        normals: (k, 3) or (N, k, 3) unit contact normals, world frame.
        mu_eff: (k,) facet friction coefficients (:func:`effective_friction`).
        f_min: (k,) lower bounds of the normal forces, N, >= 0.
        f_max: (k,) upper bounds of the normal forces, N, >= f_min, may be inf.
        n_facets: facets of each pyramid, >= 3.
        regularization: weight of ``||f||^2`` in the cost, > 0.
        solver: name of an installed QP solver.
        settings: the settings of each attempt of the solver: the defaults of
            :data:`SOLVER_SETTINGS` with the caller's overrides, or else a retry with
            :data:`SOLVER_RETRY_SETTINGS`.
    """

    normals: np.ndarray
    mu_eff: np.ndarray
    f_min: np.ndarray
    f_max: np.ndarray
    n_facets: int
    regularization: float
    solver: str
    settings: tuple[dict[str, Any], ...]

    @property
    def k(self) -> int:
        """Number of contacts."""
        return int(self.mu_eff.shape[0])


def cone_options(
    k: int,
    *,
    mu: Any = None,
    normals: Any = None,
    n_facets: int = 4,
    pyramid: str = "inner",
    f_min_N: Any = 0.0,
    f_max_N: Any = np.inf,
    regularization: float = 1e-6,
    solver: str | None = None,
    solver_settings: Mapping[str, Any] | None = None,
    n_samples: int | None = None,
) -> ConeOptions:
    """Validate the ``"qp"`` model's options for k contacts, as :func:`distribute_forces` does.

    Args:
        k: number of contacts, >= 1.
        mu: friction coefficient, > 0, scalar or (k,).
        normals: (3,), (k, 3) or (N, k, 3) contact normals, world frame; default +z.
        n_facets: facets of each friction pyramid, >= 3.
        pyramid: ``"inner"`` or ``"outer"`` (see :func:`effective_friction`).
        f_min_N: lower bound of the normal forces, N, >= 0; scalar or (k,).
        f_max_N: upper bound of the normal forces, N, may be inf; scalar or (k,).
        regularization: weight of ``||f||^2`` in the QP cost, > 0.
        solver: QP solver name; ``None`` for :func:`default_force_solver`.
        solver_settings: settings passed to the solver, over :data:`SOLVER_SETTINGS` (then
            no retry with :data:`SOLVER_RETRY_SETTINGS`).
        n_samples: when given, the number N that batched (N, k, 3) normals must have.

    Returns:
        The :class:`ConeOptions`, for :func:`distribute_validated`.

    Raises:
        InputError: bad normals, unknown pyramid.
        ParameterError: mu, n_facets, bounds or regularization out of range.
        SolverError: unknown or missing solver.
    """
    unit_normals, mu_eff, f_min, f_max = _cone_parameters(
        k, mu, normals, n_facets, pyramid, f_min_N, f_max_N, regularization, max_batch_dims=2
    )
    if n_samples is not None and unit_normals.ndim == 3 and unit_normals.shape[0] != n_samples:
        raise InputError(
            f"normals {unit_normals.shape} and A ({n_samples}, 6, {3 * k}) have different "
            "numbers of samples"
        )
    name = resolve_force_solver(solver)
    return ConeOptions(
        normals=unit_normals,
        mu_eff=mu_eff,
        f_min=f_min,
        f_max=f_max,
        n_facets=int(n_facets),
        regularization=float(regularization),
        solver=name,
        settings=_solver_settings(name, solver_settings),
    )


def distribute_validated(
    A: np.ndarray,
    w: np.ndarray,
    cones: ConeOptions | None,
    *,
    fast: bool = True,
    balance_atol: float = BALANCE_ATOL,
    balance_rtol: float = BALANCE_RTOL,
) -> ForceBatch:
    """:func:`distribute_forces` of inputs already validated: the batch loops' entry point.

    Only the shapes are checked here; the values are not (``A`` and ``w`` must be finite,
    ``cones`` from :func:`cone_options`).

    Args:
        A: (N, 6, 3k) finite contact maps (an array or nested sequences).
        w: (N, 6) finite wrenches, N then N·m.
        cones: the ``"qp"`` model's options for the k contacts, or None for ``"paper"``.
        fast: skip the solver where the closed form is feasible.
        balance_atol: absolute balance tolerance on ``||A f - w||``.
        balance_rtol: balance tolerance relative to ``||w||``.

    Returns:
        The forces (N, k, 3), their status and residuals (no ``strict`` check).

    Raises:
        InputError: ``A`` is not (N, 6, 3k), ``w`` not (N, 6), or ``cones`` is for another k
            or has batched normals of another N.
    """
    n, rows, cols = np.shape(A) if np.ndim(A) == 3 else (0, 0, 0)
    if rows != 6 or cols % 3 or cols == 0 or np.shape(w) != (n, 6):
        raise InputError(
            f"A must have shape (N, 6, 3k) and w (N, 6), got {np.shape(A)} and {np.shape(w)}; "
            "validate the inputs with distribute_forces"
        )
    if cones is not None and cones.k != cols // 3:
        raise InputError(
            f"cones are for {cones.k} contacts, A has {cols // 3}; build them with "
            f"cone_options({cols // 3}, ...)"
        )
    if cones is not None and cones.normals.ndim == 3 and cones.normals.shape[0] != n:
        raise InputError(
            f"cones have normals of {cones.normals.shape[0]} samples {cones.normals.shape}, "
            f"A has {n}; build them with cone_options(..., n_samples={n}) of (N, k, 3) normals "
            "of these samples"
        )
    from hexdyn.force_kernel import residuals

    k = cols // 3
    A = np.ascontiguousarray(A, dtype=float)
    w = np.ascontiguousarray(w, dtype=float)
    if cones is None:
        x = _min_norm_solve(A, w)
        qp_solved = np.zeros(n, dtype=bool)
        failed = np.zeros(n, dtype=bool)
        name = None
    else:
        x, qp_solved, failed = _qp_batch(A, w, cones, fast)
        name = cones.solver
    residual, residual_norm, balanced = residuals(A, x, w, balance_atol, balance_rtol)
    status = np.where(balanced, STATUS_OPTIMAL, STATUS_UNBALANCED).astype(np.int8)
    status[failed] = STATUS_SOLVER_FAILED
    return ForceBatch(
        forces_world=x.reshape(n, k, 3),
        status=status,
        residual_wrench=residual,
        residual_norm=residual_norm,
        balanced=balanced,
        qp_solved=qp_solved,
        model="paper" if cones is None else "qp",
        solver=name,
    )


def _qp_batch(
    A: np.ndarray, w: np.ndarray, cones: ConeOptions, fast: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The QP over a batch: forces (N, 3k), which samples were solved, which failed."""
    from hexdyn.force_kernel import violated_rows

    n, dim = A.shape[0], A.shape[-1]
    normals, regularization = cones.normals, cones.regularization
    G, h = _constraint_rows(
        normals, cones.mu_eff, cones.f_min, cones.f_max, cones.n_facets
    )  # (m, 3k) or (N, m, 3k)
    x0 = _regularized_solve(A, w, regularization)
    if not fast:
        to_solve = np.ones(n, dtype=bool)
    elif G.ndim == 2:
        to_solve = violated_rows(x0, G, h, FAST_PATH_TOL_N)
    else:
        violation = np.einsum("nij,nj->ni", G, x0) - h
        to_solve = np.any(violation > FAST_PATH_TOL_N, axis=-1)
    failed = np.zeros(n, dtype=bool)
    solve = np.flatnonzero(to_solve)
    if solve.size == 0:
        return x0, to_solve, failed
    x = x0.copy()
    identity = regularization * np.eye(dim)
    zeros = np.zeros(dim)
    for i in solve:
        G_i = G if G.ndim == 2 else G[i]
        P_i = A[i].T @ A[i] + identity
        # The same QP in the correction d = f - x0 from the unconstrained optimum x0 (the cost's
        # gradient vanishes there): P is ill-conditioned (reg against A^T A), so a solver's
        # error scales with the size of its unknown, and d is zero where no constraint binds.
        problem = qpsolvers.Problem(0.5 * (P_i + P_i.T), zeros, G_i, h - G_i @ x0[i])
        di, _ = _run_solver(problem, cones.solver, cones.settings)
        if di is None:
            failed[i] = True
        else:
            x[i] = x0[i] + di
    if np.any(failed):
        normals_failed = normals if normals.ndim == 2 else normals[failed]
        x[failed] = _project_into_cones(
            x0[failed].reshape(-1, dim // 3, 3),
            normals_failed,
            cones.mu_eff,
            cones.f_min,
            cones.f_max,
        ).reshape(-1, dim)
    return x, to_solve, failed


__all__ = [
    "BALANCE_ATOL",
    "BALANCE_RTOL",
    "FAST_PATH_TOL_N",
    "FORCE_MODELS",
    "PYRAMIDS",
    "RANK_RTOL",
    "SOLVER_PREFERENCE",
    "SOLVER_RETRY_SETTINGS",
    "SOLVER_SETTINGS",
    "STATUS_NAMES",
    "STATUS_OPTIMAL",
    "STATUS_SOLVER_FAILED",
    "STATUS_UNBALANCED",
    "ConeOptions",
    "ForceBatch",
    "ForceProblem",
    "ForceSolution",
    "available_force_solvers",
    "build_force_qp",
    "cone_options",
    "contact_map",
    "default_force_solver",
    "distribute_forces",
    "distribute_validated",
    "effective_friction",
    "known_force_solvers",
    "least_squares_forces",
    "paper_body_wrench",
    "regularized_forces",
    "resolve_force_solver",
    "skew",
    "solve_force_qp",
    "tangent_basis",
]
