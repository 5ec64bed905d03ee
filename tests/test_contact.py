"""Tests of hexdyn.contact: wrench balance, the paper's least squares and the friction-cone QP."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import qpsolvers

from hexdyn import ForceOptions, contact
from hexdyn.contact.cones import tangent_basis
from hexdyn.contact.least_squares import gram_solve
from hexdyn.contact.solvers import known_force_solvers
from hexdyn.errors import InfeasibleContact, InputError, ParameterError, SolverError

G_MPS2 = 9.81
MASS_KG = 4.016  # the paper's robot (reproduction notes)
GRAVITY = np.array([0.0, 0.0, -G_MPS2])
ORIGIN = np.zeros(3)

# Tripod A of the paper: legs 1 (front-left), 4 (middle-right), 5 (rear-left).
HIPS_BODY = np.array([[0.2328, 0.06, 0.01], [0.0, -0.06, 0.01], [-0.2328, 0.06, 0.01]])
LEFT = np.array([1.0, -1.0, 1.0])  # +1 left leg, -1 right leg
FOOT_Y_M, FOOT_Z_M = 0.193, -0.14  # foot in the leg frame


def tripod_feet(x_leg_m: float) -> np.ndarray:
    """(3, 3) feet of legs 1, 4, 5, body centre at the origin (body height 0.13 m)."""
    offsets = np.stack([np.full(3, x_leg_m), LEFT * FOOT_Y_M, np.full(3, FOOT_Z_M)], axis=1)
    return HIPS_BODY + offsets


def tripod_problem(x_leg_m: float = 0.0, acc=(0.0, 0.0, 0.0), com=(0.0, 0.0, 0.0)):
    feet = tripod_feet(x_leg_m)
    A = contact.contact_map(feet, ORIGIN)
    w = contact.paper_body_wrench(MASS_KG, np.asarray(com), np.asarray(acc), ORIGIN)
    return feet, A, w


def random_batch(rng: np.random.Generator, n: int, acc_max: float = 4.0):
    """n tripod samples with random stance and body acceleration; (A (n,6,9), w (n,6))."""
    x_leg = rng.uniform(-0.07, 0.07, n)
    feet = np.stack([tripod_feet(x) for x in x_leg])
    feet[..., 2] += rng.uniform(-0.02, 0.02, (n, 3))
    acc = np.c_[rng.uniform(-acc_max, acc_max, (n, 2)), rng.uniform(-1.0, 1.0, n)]
    com = np.c_[rng.uniform(-0.03, 0.03, (n, 2)), np.zeros(n)]
    return contact.contact_map(feet, ORIGIN), contact.paper_body_wrench(MASS_KG, com, acc, ORIGIN)


def in_true_cone(forces: np.ndarray, normals: np.ndarray, mu_bound: float, tol: float) -> bool:
    """Whether every force lies in the round cone |f_t| <= mu_bound f_n (checked directly)."""
    f_n = np.sum(forces * normals, axis=-1)
    f_t = np.linalg.norm(forces - f_n[..., None] * normals, axis=-1)
    return bool(np.all(f_n >= -tol) and np.all(f_t <= mu_bound * f_n + tol))


# --------------------------------------------------------------------------------------------
# contact_map and the body wrench
# --------------------------------------------------------------------------------------------


def test_contact_map_matches_cross_products():
    rng = np.random.default_rng(42)
    feet = rng.normal(size=(5, 3))
    reference = rng.normal(size=3)
    forces = rng.normal(size=(5, 3))
    expected = np.zeros(6)
    for p, f in zip(feet, forces, strict=True):
        expected[:3] += f
        expected[3:] += np.cross(p - reference, f)
    A = contact.contact_map(feet, reference)
    assert A.shape == (6, 15)
    np.testing.assert_allclose(A @ forces.ravel(), expected, rtol=0, atol=1e-12)


def test_contact_map_batched_equals_single():
    rng = np.random.default_rng(42)
    feet = rng.normal(size=(4, 6, 3))
    reference = rng.normal(size=(4, 3))
    batch = contact.contact_map(feet, reference)
    assert batch.shape == (4, 6, 18)
    for i in range(4):
        np.testing.assert_array_equal(batch[i], contact.contact_map(feet[i], reference[i]))
    shared = contact.contact_map(feet, reference[0])
    np.testing.assert_array_equal(shared[2], contact.contact_map(feet[2], reference[0]))


def test_paper_body_wrench_is_newton_euler_of_a_point_mass():
    rng = np.random.default_rng(42)
    com = rng.normal(size=(7, 3))
    acc = rng.normal(size=(7, 3))
    reference = rng.normal(size=3)
    w = contact.paper_body_wrench(MASS_KG, com, acc, reference)
    assert w.shape == (7, 6)
    for i in range(7):
        # Feet supply W so that W + m g = m a, and no net moment about the centre of mass.
        np.testing.assert_allclose(w[i, :3] + MASS_KG * GRAVITY, MASS_KG * acc[i], atol=1e-12)
        moment_about_com = w[i, 3:] + np.cross(reference - com[i], w[i, :3])
        np.testing.assert_allclose(moment_about_com, 0.0, atol=1e-12)
    single = contact.paper_body_wrench(MASS_KG, com[3], acc[3], reference)
    np.testing.assert_array_equal(single, w[3])


# --------------------------------------------------------------------------------------------
# The paper model (minimum-norm least squares)
# --------------------------------------------------------------------------------------------


def test_least_squares_balances_the_wrench_and_newton_euler():
    rng = np.random.default_rng(42)
    feet = rng.uniform(-0.3, 0.3, (6, 3))
    com = rng.uniform(-0.05, 0.05, 3)
    acc = rng.normal(size=3)
    A = contact.contact_map(feet, ORIGIN)
    w = contact.paper_body_wrench(MASS_KG, com, acc, ORIGIN)
    forces = contact.least_squares_forces(A, w)
    np.testing.assert_allclose(A @ forces.ravel(), w, rtol=0, atol=1e-9)
    # Independent: total force and moment about the centre of mass from the forces themselves.
    np.testing.assert_allclose(forces.sum(axis=0), MASS_KG * (acc - GRAVITY), atol=1e-9)
    moment = sum(np.cross(p - com, f) for p, f in zip(feet, forces, strict=True))
    np.testing.assert_allclose(moment, 0.0, atol=1e-9)
    # Minimum norm: orthogonal to the null space of A.
    _, _, vt = np.linalg.svd(A)
    np.testing.assert_allclose(vt[6:] @ forces.ravel(), 0.0, atol=1e-9)


@pytest.mark.parametrize("x_leg_m", [0.07, 0.0, -0.07])
def test_paper_tripod_middle_leg_carries_half_the_weight(x_leg_m):
    feet, A, w = tripod_problem(x_leg_m)
    forces = contact.least_squares_forces(A, w)
    np.testing.assert_allclose(A @ forces.ravel(), w, atol=1e-9)
    # Moment balance about the line through the two corner feet (parallel to x, at equal
    # height): only the middle foot's vertical force and the weight have a moment about it.
    y_line = feet[0, 1]
    arm_weight = y_line - 0.0  # centre of mass at y = 0
    arm_middle = y_line - feet[1, 1]
    expected = MASS_KG * G_MPS2 * arm_weight / arm_middle
    np.testing.assert_allclose(expected, MASS_KG * G_MPS2 / 2, rtol=1e-12)
    np.testing.assert_allclose(forces[1, 2], expected, rtol=1e-9)
    np.testing.assert_allclose(forces[1, 2], 19.70, atol=0.005)


def trapezoid_motion(t_s: np.ndarray, v_peak=0.056, t_ramp=0.5, t_half=3.0):
    """Body displacement (m) and acceleration (m/s^2) of the paper's trapezoidal speed."""
    a = v_peak / t_ramp
    s = np.where(
        t_s <= t_ramp,
        0.5 * a * t_s**2,
        np.where(
            t_s <= t_half - t_ramp,
            v_peak * (t_s - t_ramp / 2),
            v_peak * (t_half - t_ramp) - 0.5 * a * (t_half - t_s) ** 2,
        ),
    )
    acc = np.where(t_s < t_ramp, a, np.where(t_s > t_half - t_ramp, -a, 0.0))
    return s, acc


def test_paper_corner_leg_peak_force():
    t = np.linspace(0.0, 3.0, 61)
    s, acc_x = trapezoid_motion(t)
    np.testing.assert_allclose(s[-1], 0.14, atol=1e-12)  # stroke of the paper
    x_leg = 0.07 - s
    feet = np.stack([tripod_feet(x) for x in x_leg])
    A = contact.contact_map(feet, ORIGIN)
    acc = np.c_[acc_x, np.zeros_like(t), np.zeros_like(t)]
    w = contact.paper_body_wrench(MASS_KG, np.zeros(3), acc, ORIGIN)
    forces = contact.least_squares_forces(A, w)
    # Vertical forces from the balance alone: f1 + f5 = m g / 2 (roll, see the middle-leg
    # test) and pitch about the origin: sum x_i f_iz = z_feet * sum f_ix = z_feet * m a_x.
    corner_x = HIPS_BODY[0, 0]
    z_feet = FOOT_Z_M + HIPS_BODY[0, 2]
    weight = MASS_KG * G_MPS2
    diff = (z_feet * MASS_KG * acc_x - x_leg * weight) / corner_x  # f1 - f5
    f1 = (weight / 2 + diff) / 2
    f5 = (weight / 2 - diff) / 2
    np.testing.assert_allclose(forces[:, 0, 2], f1, atol=1e-9)
    np.testing.assert_allclose(forces[:, 2, 2], f5, atol=1e-9)
    peak = forces[:, [0, 2], 2].max()
    np.testing.assert_allclose(peak, 15.9, rtol=0.01)
    np.testing.assert_allclose(forces[:, 1, 2], weight / 2, rtol=1e-9)


def test_least_squares_batched_equals_single_and_handles_rank_deficiency():
    rng = np.random.default_rng(42)
    A, w = random_batch(rng, 5)
    batch = contact.least_squares_forces(A, w)
    assert batch.shape == (5, 3, 3)
    for i in range(5):
        np.testing.assert_allclose(batch[i], contact.least_squares_forces(A[i], w[i]), atol=1e-12)
    # Two contacts: A has rank 5; the result must be numpy's minimum-norm least squares.
    feet2 = rng.normal(size=(4, 2, 3))
    A2 = contact.contact_map(feet2, ORIGIN)
    w2 = rng.normal(size=(4, 6))
    two = contact.least_squares_forces(A2, w2)
    for i in range(4):
        expected = np.linalg.lstsq(A2[i], w2[i], rcond=None)[0]
        np.testing.assert_allclose(two[i].ravel(), expected, atol=1e-9)


# --------------------------------------------------------------------------------------------
# The QP
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("pyramid", ["inner", "outer"])
@pytest.mark.parametrize("n_facets", [3, 4, 8])
def test_qp_forces_satisfy_cones_and_bounds(pyramid, n_facets):
    mu, f_min, f_max = 0.4, 2.0, 17.0
    _, A, w = tripod_problem(0.03, acc=(2.5, 1.5, 0.0))
    lsq = contact.least_squares_forces(A, w)
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    assert not in_true_cone(lsq, normals, mu, 0.0)  # the constraints must bind
    problem = contact.build_force_qp(
        A, w, ForceOptions(mu=mu, n_facets=n_facets, pyramid=pyramid, f_min_N=f_min, f_max_N=f_max)
    )
    result = contact.solve_force_qp(problem)
    tol = 1e-7
    assert result.status in ("optimal", "unbalanced")
    assert result.max_violation_N <= tol
    f_n = result.forces[:, 2]
    assert np.all(f_n >= f_min - tol) and np.all(f_n <= f_max + tol)
    # Inner pyramid: inside the round cone. Outer: inside the cone widened by 1/cos(pi/n).
    bound = mu if pyramid == "inner" else mu / np.cos(np.pi / n_facets)
    assert in_true_cone(result.forces, normals, bound, tol)
    # ... and some force is on the boundary of its pyramid (the cone binds).
    ratio = np.linalg.norm(result.forces[:, :2], axis=1) / f_n
    assert ratio.max() >= mu * np.cos(np.pi / n_facets) * (1 - 1e-6) or np.any(
        np.isclose(f_n, [f_min, f_max], atol=1e-6)
    )


def test_qp_tilted_normals_respect_the_tilted_cones():
    tilt = np.deg2rad(20.0)
    normal = np.array([np.sin(tilt), 0.0, np.cos(tilt)])  # a slope rising in -x
    _, A, w = tripod_problem(0.0, acc=(0.5, 0.0, 0.0))
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.6), normals=normal)
    result = contact.solve_force_qp(problem)
    assert result.status == "optimal"
    assert in_true_cone(result.forces, np.tile(normal, (3, 1)), 0.6, 1e-7)


def test_qp_with_large_friction_equals_least_squares():
    _, A, w = tripod_problem(-0.05, acc=(0.3, -0.2, 0.1))
    reg = 1e-6
    problem = contact.build_force_qp(A, w, ForceOptions(mu=10.0, regularization=reg))
    result = contact.solve_force_qp(problem)
    assert result.status == "optimal" and result.balanced
    lsq = contact.least_squares_forces(A, w)
    # f_reg - f_lsq = -reg A^T (A A^T + reg I)^-1 (A A^T)^-1 w, whose norm is at most
    # reg ||w|| / sigma_min^3 (sigma_min: smallest singular value of A); 1e-8 for the solver.
    sigma_min = np.linalg.svd(A, compute_uv=False).min()
    tol = reg * np.linalg.norm(w) / sigma_min**3 + 1e-8
    assert tol < 2e-3
    assert np.linalg.norm(result.forces - lsq) <= tol


def test_qp_tiny_friction_is_unbalanced_not_nan():
    mu = 1e-3
    _, A, w = tripod_problem(0.0, acc=(2.0, 0.0, 0.0))
    problem = contact.build_force_qp(A, w, ForceOptions(mu=mu, pyramid="outer"))
    result = contact.solve_force_qp(problem)
    assert result.status == "unbalanced" and not result.balanced
    assert np.all(np.isfinite(result.forces))
    # |sum f_x| <= mu sum f_z at best, so ||r|| >= (|w_x| - mu w_z) / sqrt(1 + mu^2).
    lower = (abs(w[0]) - mu * w[2]) / np.hypot(1.0, mu)
    assert lower > 7.0
    assert result.residual_norm >= lower * (1 - 1e-9)
    np.testing.assert_allclose(result.residual_wrench, A @ result.forces.ravel() - w, atol=1e-12)


def test_qp_centre_of_mass_outside_support_polygon_is_unbalanced():
    feet, A, w = tripod_problem(0.0, com=(0.5, 0.0, 0.0))
    assert np.any(contact.least_squares_forces(A, w)[:, 2] < 0)  # the feet would have to pull
    result = contact.solve_force_qp(contact.build_force_qp(A, w, ForceOptions(mu=0.8)))
    assert result.status == "unbalanced"
    assert np.all(np.isfinite(result.forces)) and np.all(result.forces[:, 2] >= -1e-9)
    # About q = (x_front, 0, z_feet) the feet (f_z >= 0, x_i <= x_front) give M_y >= 0, the
    # body needs -(c_x - x_front) m g; moving the residual to q scales it by at most 1 + |q|.
    q = np.array([feet[:, 0].max(), 0.0, feet[0, 2]])
    lower = (0.5 - q[0]) * MASS_KG * G_MPS2 / (1 + np.linalg.norm(q))
    assert result.residual_norm >= lower


def test_every_installed_solver_gives_the_same_forces():
    # Well-posed: regularization 1e-2 makes P well conditioned, and the cones bind.
    _, A, w = tripod_problem(0.02, acc=(1.5, 2.5, 0.0))
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.5, regularization=1e-2))
    reference = kkt_reference(problem)
    for solver in contact.available_force_solvers():
        result = contact.solve_force_qp(problem, ForceOptions(solver=solver))
        assert result.solver == solver and result.status != "solver_failed"
        np.testing.assert_allclose(result.forces.ravel(), reference, atol=1e-6, err_msg=solver)


def kkt_reference(problem) -> np.ndarray:
    """Solve the QP exactly on the active set found by an active-set solver; check the KKT."""
    x = qpsolvers.solve_problem(problem, "quadprog").x
    active = np.flatnonzero(problem.G @ x - problem.h > -1e-9)
    assert active.size > 0
    G_a = problem.G[active]
    n, m = x.size, active.size
    kkt = np.block([[problem.P, G_a.T], [G_a, np.zeros((m, m))]])
    sol = np.linalg.solve(kkt, np.r_[-problem.q, problem.h[active]])
    x_ref, multipliers = sol[:n], sol[n:]
    assert np.all(multipliers >= 0) and np.all(problem.G @ x_ref - problem.h <= 1e-12)
    return x_ref


def test_solver_returning_nan_gives_solver_failed_with_finite_forces(monkeypatch):
    _, A, w = tripod_problem(0.0, acc=(3.0, 0.0, 0.0))

    def broken(problem, solver, **kwargs):
        solution = qpsolvers.Solution(problem)
        solution.found = True
        solution.x = np.full(problem.q.shape, np.nan)
        return solution

    monkeypatch.setattr(qpsolvers, "solve_problem", broken)
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.3))
    result = contact.solve_force_qp(problem)
    assert result.status == "solver_failed"
    assert np.all(np.isfinite(result.forces))
    assert in_true_cone(result.forces, np.tile([0.0, 0.0, 1.0], (3, 1)), 0.3, 1e-12)
    batch = contact.distribute_forces(A[None], w[None], ForceOptions(model="qp", mu=0.3))
    assert batch.status_labels().tolist() == ["solver_failed"]
    np.testing.assert_allclose(batch.forces[0], result.forces, atol=1e-12)
    with pytest.raises(SolverError, match="failed on sample 0"):
        contact.distribute_forces(A[None], w[None], ForceOptions(model="qp", mu=0.3), strict=True)


def test_solver_finding_nothing_gives_solver_failed(monkeypatch):
    _, A, w = tripod_problem(0.0, acc=(3.0, 0.0, 0.0))

    def nothing(problem, solver, **kwargs):
        solution = qpsolvers.Solution(problem)
        solution.found = False
        return solution

    monkeypatch.setattr(qpsolvers, "solve_problem", nothing)
    result = contact.solve_force_qp(contact.build_force_qp(A, w, ForceOptions(mu=0.3)))
    assert result.status == "solver_failed" and result.message
    assert np.all(np.isfinite(result.forces)) and result.max_violation_N == 0.0


# --------------------------------------------------------------------------------------------
# Batches
# --------------------------------------------------------------------------------------------


def test_fast_path_equals_per_sample_qp():
    rng = np.random.default_rng(42)
    A, w = random_batch(rng, 40)
    options = dict(model="qp", mu=0.5, f_max_N=25.0)
    fast = contact.distribute_forces(A, w, ForceOptions(**options))
    every = contact.distribute_forces(A, w, ForceOptions(**options, fast=False))
    assert 0 < fast.qp_solved.sum() < 40  # some samples violate the cones, some do not
    assert every.qp_solved.all()
    np.testing.assert_allclose(fast.forces, every.forces, rtol=0, atol=1e-8)
    np.testing.assert_array_equal(fast.status, every.status)
    # Each sample equals the single-sample QP.
    for i in (int(np.argmax(fast.qp_solved)), int(np.argmin(fast.qp_solved))):
        single = contact.solve_force_qp(
            contact.build_force_qp(A[i], w[i], ForceOptions(mu=0.5, f_max_N=25.0))
        )
        np.testing.assert_allclose(fast.forces[i], single.forces, atol=1e-8)


def test_distribute_forces_paper_model_and_status_bookkeeping():
    rng = np.random.default_rng(42)
    A, w = random_batch(rng, 6)
    batch = contact.distribute_forces(A, w, ForceOptions(model="paper"))
    np.testing.assert_allclose(batch.forces, contact.least_squares_forces(A, w), atol=1e-12)
    assert batch.solver is None and not batch.qp_solved.any()
    assert batch.status_counts() == {
        "optimal": 6,
        "unbalanced": 0,
        "solver_failed": 0,
        "non_finite": 0,
    }
    np.testing.assert_allclose(batch.residual_norm, 0.0, atol=1e-9)


def test_distribute_forces_reports_unbalanced_samples():
    _, A, w_ok = tripod_problem(0.0)
    _, _, w_bad = tripod_problem(0.0, com=(0.5, 0.0, 0.0))
    batch = contact.distribute_forces(A, np.stack([w_ok, w_bad]), ForceOptions(model="qp", mu=0.8))
    assert batch.status_labels().tolist() == ["optimal", "unbalanced"]
    assert batch.balanced.tolist() == [True, False]
    assert np.all(np.isfinite(batch.forces))
    with pytest.raises(InfeasibleContact, match="sample 1: the contacts cannot balance"):
        contact.distribute_forces(
            A, np.stack([w_ok, w_bad]), ForceOptions(model="qp", mu=0.8), strict=True
        )


def test_distribute_forces_per_sample_normals():
    rng = np.random.default_rng(42)
    A, w = random_batch(rng, 8)
    tilt = rng.uniform(-0.3, 0.3, (8, 3))
    normals = np.stack([-np.sin(tilt), np.zeros((8, 3)), np.cos(tilt)], axis=-1)
    batch = contact.distribute_forces(A, w, ForceOptions(model="qp", mu=0.5), normals=normals)
    assert in_true_cone(batch.forces, normals, 0.5, 1e-7)
    i = 3
    single = contact.solve_force_qp(
        contact.build_force_qp(A[i], w[i], ForceOptions(mu=0.5), normals=normals[i])
    )
    np.testing.assert_allclose(batch.forces[i], single.forces, atol=1e-8)


# --------------------------------------------------------------------------------------------
# Solvers
# --------------------------------------------------------------------------------------------


def test_available_and_default_solvers():
    available = contact.available_force_solvers()
    assert set(available) == set(qpsolvers.available_solvers)
    assert contact.default_force_solver() == available[0]
    assert set(available) <= set(known_force_solvers())


def test_unknown_solver_lists_the_valid_names():
    _, A, w = tripod_problem()
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.5))
    with pytest.raises(SolverError, match=r"unknown QP solver 'nosuch'.*quadprog"):
        contact.solve_force_qp(problem, ForceOptions(solver="nosuch"))
    with pytest.raises(SolverError, match="unknown QP solver"):
        contact.distribute_forces(A, w, ForceOptions(model="qp", mu=0.5, solver="nosuch"))


def test_missing_solver_says_how_to_install_it():
    missing = [
        name
        for name in ("cvxopt", "ecos", "scs", "piqp", "highs", "qpalm")
        if name not in qpsolvers.available_solvers
    ]
    if not missing:
        pytest.skip("every candidate solver is installed")
    _, A, w = tripod_problem()
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.5))
    name = missing[0]
    with pytest.raises(SolverError, match=rf"not installed: pip install qpsolvers\[{name}\]"):
        contact.solve_force_qp(problem, ForceOptions(solver=name))


def test_bad_solver_settings_raise_solver_error():
    _, A, w = tripod_problem()
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.5))
    with pytest.raises(SolverError, match="rejected its settings"):
        contact.solve_force_qp(
            problem, ForceOptions(solver="proxqp", solver_settings={"no_such_option": 1})
        )


# --------------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------------


def test_contact_map_input_errors():
    with pytest.raises(InputError, match=r"foot_positions_world must have shape .* got \(3, 2\)"):
        contact.contact_map(np.zeros((3, 2)), ORIGIN)
    feet = np.zeros((3, 3))
    feet[1, 2] = np.nan
    with pytest.raises(InputError, match=r"foot_positions_world with shape \(3, 3\) contains NaN"):
        contact.contact_map(feet, ORIGIN)
    with pytest.raises(InputError, match="reference_point_world with shape"):
        contact.contact_map(np.zeros((3, 3)), [0.0, np.inf, 0.0])
    with pytest.raises(InputError, match="different numbers of samples"):
        contact.contact_map(np.zeros((4, 3, 3)), np.zeros((5, 3)))
    with pytest.raises(InputError, match="k >= 1"):
        contact.contact_map(np.zeros((0, 3)), ORIGIN)


def test_system_input_errors():
    _, A, w = tripod_problem()
    with pytest.raises(InputError, match=r"A must have shape \(6, 3k\).*got \(5, 9\)"):
        contact.least_squares_forces(A[:5], w)
    with pytest.raises(InputError, match=r"w must have shape \(6,\) or \(N, 6\), got \(5,\)"):
        contact.least_squares_forces(A, w[:5])
    with pytest.raises(InputError, match="different numbers of samples"):
        contact.least_squares_forces(np.stack([A, A]), np.stack([w, w, w]))
    with pytest.raises(InputError, match=r"w with shape \(6,\) contains NaN or inf"):
        contact.least_squares_forces(A, np.r_[w[:5], np.nan])
    with pytest.raises(InputError, match=r"A must have shape .* got \(6, 8\)"):
        contact.distribute_forces(A[:, :8], w)
    with pytest.raises(InputError, match="takes one sample"):
        contact.build_force_qp(np.stack([A, A]), np.stack([w, w]), ForceOptions(mu=0.5))


def test_parameter_errors():
    _, A, w = tripod_problem()
    with pytest.raises(ParameterError, match=r"mu must be finite and > 0 \(typically"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.0))
    with pytest.raises(ParameterError, match="mu must be finite and > 0"):
        contact.distribute_forces(A, w, ForceOptions(model="qp", mu=-0.2))
    with pytest.raises(ParameterError, match="needs a friction coefficient"):
        contact.distribute_forces(A, w, ForceOptions(model="qp", mu=None))
    with pytest.raises(ParameterError, match=r"mu must be one number or 3 \(one a contact\)"):
        contact.build_force_qp(A, w, ForceOptions(mu=[0.5, 0.5]))
    with pytest.raises(ParameterError, match="n_facets must be an integer >= 3 and <= 360, got 2"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5, n_facets=2))
    with pytest.raises(ParameterError, match="f_max_N must be >= f_min_N"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5, f_min_N=5.0, f_max_N=4.0))
    with pytest.raises(ParameterError, match="f_min_N must be finite and >= 0 N"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5, f_min_N=-1.0))
    with pytest.raises(ParameterError, match="regularization must be finite and > 0"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5, regularization=0.0))
    with pytest.raises(ParameterError, match="mass_kg must be a finite number > 0 kg"):
        contact.paper_body_wrench(0.0, ORIGIN, ORIGIN, ORIGIN)


def test_choice_errors_list_the_valid_choices():
    _, A, w = tripod_problem()
    with pytest.raises(InputError, match="unknown pyramid 'middle'; valid choices: inner, outer"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5, pyramid="middle"))
    with pytest.raises(InputError, match="unknown force model 'lsq'; valid: paper, qp, whole-body"):
        contact.distribute_forces(A, w, ForceOptions(model="lsq"))
    with pytest.raises(InputError, match=r"options must be a hexdyn\.ForceOptions, got dict"):
        contact.distribute_forces(A, w, {"model": "qp"})
    with pytest.raises(InputError, match="build_force_qp needs the cones"):
        contact.build_force_qp(A, w, ForceOptions(model="paper"))


def test_normals_and_problem_errors():
    _, A, w = tripod_problem()
    with pytest.raises(InputError, match="normals must have 3 rows"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5), normals=np.tile([0.0, 0.0, 1.0], (2, 1)))
    with pytest.raises(InputError, match="normals must be nonzero"):
        contact.build_force_qp(A, w, ForceOptions(mu=0.5), normals=[0.0, 0.0, 0.0])
    problem = contact.build_force_qp(A, w, ForceOptions(mu=0.5))
    assert problem.n_contacts == 3
    plain = qpsolvers.Problem(problem.P, problem.q, problem.G, problem.h)
    with pytest.raises(InputError, match="problem must be a ForceProblem"):
        contact.solve_force_qp(plain)
    with pytest.raises(InfeasibleContact, match="cannot balance"):
        _, A_bad, w_bad = tripod_problem(0.0, com=(0.5, 0.0, 0.0))
        contact.solve_force_qp(
            contact.build_force_qp(A_bad, w_bad, ForceOptions(mu=0.5)), strict=True
        )


# --------------------------------------------------------------------------- Cholesky solve
def test_gram_solve_equals_numpy_and_flags_what_it_cannot_factor():
    rng = np.random.default_rng(7)
    A = rng.normal(size=(50, 6, 9))
    A[:5, :, 3:] = 0.0  # rank 3: A A^T is singular
    w = rng.normal(size=(50, 6))
    x, factored = gram_solve(A, w, 0.0)
    assert not factored[:5].any() and factored[5:].all()
    np.testing.assert_array_equal(x[:5], 0.0)
    gram = A[5:] @ np.swapaxes(A[5:], -1, -2)
    expected = (np.swapaxes(A[5:], -1, -2) @ np.linalg.solve(gram, w[5:, :, None]))[..., 0]
    np.testing.assert_allclose(x[5:], expected, rtol=1e-10, atol=1e-12)
    # regularized: every sample factors, and the optimality condition holds
    x, factored = gram_solve(A, w, 1e-3)
    assert factored.all()
    lam = np.linalg.solve(A @ np.swapaxes(A, -1, -2) + 1e-3 * np.eye(6), w[..., None])
    np.testing.assert_allclose(x, (np.swapaxes(A, -1, -2) @ lam)[..., 0], rtol=1e-10, atol=1e-12)


def test_gram_solve_of_a_sample_does_not_depend_on_the_others_that_fail(rng):
    A = rng.normal(size=(40, 6, 9))
    A[::4, :, 4:] = 0.0  # rank 4: the fifth pivot fails
    A[1::4, 2:] = 0.0  # rank 2: the third pivot fails
    A[2::4, 5] = A[2::4, 4]  # two equal rows: the last pivot fails
    w = rng.normal(size=(40, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the failed samples' NaN stay silent
        x, factored = gram_solve(A, w, 0.0)
    np.testing.assert_array_equal(factored, np.arange(40) % 4 == 3)
    np.testing.assert_array_equal(x[~factored], 0.0)
    for i in np.flatnonzero(factored):
        alone, ok = gram_solve(A[i : i + 1], w[i : i + 1], 0.0)
        assert ok[0]
        np.testing.assert_array_equal(x[i], alone[0])


# --------------------------------------------------------------------------- cone rows
def _pyramid_rows_by_definition(normal, t1, t2, mu_eff, n_facets):
    """The facet rows d_j - mu_eff n of one contact, d_j at angle 2 pi j / n from t1."""
    rows = []
    for j in range(n_facets):
        angle = 2.0 * np.pi * j / n_facets
        rows.append(np.cos(angle) * t1 + np.sin(angle) * t2 - mu_eff * normal)
    return np.array(rows)


@pytest.mark.parametrize("f_min, f_max", [(0.0, np.inf), (1.0, 30.0)])
def test_constraint_rows_of_upward_normals_follow_the_definition(f_min, f_max):
    k, n_facets = 3, 5
    mu = np.array([0.3, 0.4, 0.5])
    _, A, w = tripod_problem()
    options = ForceOptions(
        mu=tuple(mu), n_facets=n_facets, pyramid="outer", f_min_N=f_min, f_max_N=f_max
    )
    problem = contact.build_force_qp(A, w, options)
    np.testing.assert_array_equal(problem.mu_effective, mu)  # outer: mu itself
    x_axis, y_axis, z_axis = np.eye(3)
    expected_G, expected_h = [], []
    for c in range(k):
        block = [_pyramid_rows_by_definition(z_axis, x_axis, y_axis, mu[c], n_facets)]
        expected_h += [0.0] * n_facets
        if f_min > 0.0:
            block.append([-z_axis])
            expected_h.append(-f_min)
        if np.isfinite(f_max):
            block.append([z_axis])
            expected_h.append(f_max)
        rows = np.concatenate(block)
        full = np.zeros((len(rows), 3 * k))
        full[:, 3 * c : 3 * c + 3] = rows
        expected_G.append(full)
    np.testing.assert_allclose(problem.G, np.concatenate(expected_G), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(problem.h, expected_h)


def test_constraint_rows_of_tilted_normals_follow_the_definition(rng):
    k, n_facets = 4, 4
    normals = rng.normal(size=(k, 3)) + np.array([0.0, 0.0, 2.0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    A = contact.contact_map(rng.normal(size=(k, 3)), ORIGIN)
    options = ForceOptions(mu=0.6, n_facets=n_facets, pyramid="outer")
    G = contact.build_force_qp(A, rng.normal(size=6), options, normals=normals).G
    t1, t2 = tangent_basis(normals)
    for c in range(k):
        # a right-handed orthonormal frame (t1, t2, n)
        frame = np.array([t1[c], t2[c], normals[c]])
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(np.linalg.det(frame), 1.0, atol=1e-14)
        rows = G[c * n_facets : (c + 1) * n_facets, 3 * c : 3 * c + 3]
        expected = _pyramid_rows_by_definition(normals[c], t1[c], t2[c], 0.6, n_facets)
        np.testing.assert_allclose(rows, expected, rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- regularized solve
def _normal_equations(A, w, regularization):
    """``(A^T A + reg I) f = A^T w`` solved by NumPy, (N, 3k)."""
    At = np.swapaxes(A, -1, -2)
    P = At @ A + regularization * np.eye(A.shape[-1])
    return np.linalg.solve(P, (At @ w[..., None]))[..., 0]


def test_regularized_forces_solve_the_normal_equations(rng):
    A = rng.normal(size=(20, 6, 9))
    A[:4, :, 3:] = 0.0  # one foot: A A^T singular, A^T A + reg I is not
    w = rng.normal(size=(20, 6))
    for reg in (1e-6, 1e-2):
        forces = contact.regularized_forces(A, w, reg)
        assert forces.shape == (20, 3, 3)
        np.testing.assert_allclose(
            forces.reshape(20, 9), _normal_equations(A, w, reg), rtol=1e-7, atol=1e-9
        )
    one = contact.regularized_forces(A[7], w[7], 1e-3)
    np.testing.assert_allclose(one.ravel(), _normal_equations(A[7], w[7], 1e-3), rtol=1e-9)
    with pytest.raises(ParameterError, match="regularization must be finite and > 0"):
        contact.regularized_forces(A, w, 0.0)


def test_regularized_forces_where_cholesky_fails_to_rounding(rng):
    """A A^T + reg I whose Cholesky meets a zero pivot: the fallback still solves it.

    First maps of full column rank, then rank-deficient ones (a repeated foot: ``A`` (6, 9)
    of rank 5), whose forces are the minimum-norm forces ``pinv(A) w`` to a relative
    ``reg / s_min^2``, far below the tolerance.
    """
    A = rng.normal(size=(4, 6, 3))
    A[:2] = 0.0
    A[:2, 0, 0] = A[:2, 1, 0] = 1.0  # two equal rows: A A^T + reg I rounds to singular
    A[:2, 2, 1] = 1.0
    A[:2, 3, 2] = 2.0
    A[:2, 4, 1] = 3.0
    w = rng.normal(size=(4, 6))
    reg = 1e-20  # far below the rounding of A A^T
    _, factored = gram_solve(A, w, reg)
    assert not factored[:2].any()  # the fallback is reached for these samples
    forces = contact.regularized_forces(A, w, reg)
    # A has full column rank, so the primal normal equations are well conditioned
    np.testing.assert_allclose(forces.reshape(4, 3), _normal_equations(A, w, reg), rtol=1e-9)

    feet = rng.normal(size=(200, 3, 3)) * 0.2
    feet[:, 2] = feet[:, 1]  # a repeated foot
    A = contact.contact_map(feet, np.zeros((200, 3)))
    w = rng.normal(size=(200, 6)) * 10.0
    for reg in (1e-30, 1e-20, 1e-18):
        _, factored = gram_solve(A, w, reg)
        bad = ~factored  # the samples the fallback solves
        assert bad.sum() > 10
        forces = contact.regularized_forces(A[bad], w[bad], reg).reshape(-1, 9)
        expected = (np.linalg.pinv(A[bad]) @ w[bad][..., None])[..., 0]
        np.testing.assert_allclose(forces, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


# --------------------------------------------------------------------------- options
@pytest.mark.parametrize("pyramid", ["inner", "outer"])
@pytest.mark.parametrize("n_facets", [3, 4, 8])
def test_per_contact_options_reach_the_problem(pyramid, n_facets):
    _, A, w = tripod_problem()
    options = ForceOptions(
        mu=[0.4, 0.5, 0.6], n_facets=n_facets, pyramid=pyramid, f_min_N=1.0, f_max_N=20.0
    )
    assert options.mu == (0.4, 0.5, 0.6) and options.solver == contact.default_force_solver()
    problem = contact.build_force_qp(A, w, options)
    factor = np.cos(np.pi / n_facets) if pyramid == "inner" else 1.0
    np.testing.assert_allclose(problem.mu_effective, np.array([0.4, 0.5, 0.6]) * factor)
    np.testing.assert_array_equal(problem.normals_world, np.tile([0.0, 0.0, 1.0], (3, 1)))
    np.testing.assert_array_equal(problem.f_min_N, np.full(3, 1.0))
    np.testing.assert_array_equal(problem.f_max_N, np.full(3, 20.0))
    assert problem.n_facets == n_facets and problem.regularization == 1e-6
    assert problem.G.shape == (3 * (n_facets + 2), 9)


@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({"mu": None}, ParameterError, r"needs a friction coefficient mu > 0"),
        ({"mu": np.nan}, ParameterError, r"mu must be finite and > 0"),
        ({"mu": np.inf}, ParameterError, r"mu must be finite and > 0"),
        ({"mu": "0.5x"}, ParameterError, r"mu must be finite and > 0"),
        ({"n_facets": 2}, ParameterError, r"n_facets must be an integer >= 3"),
        ({"n_facets": 10**6}, ParameterError, r"n_facets must be an integer >= 3 and <= 360"),
        ({"n_facets": 4.0}, ParameterError, r"n_facets must be an integer"),
        ({"pyramid": "round"}, InputError, r"unknown pyramid 'round'"),
        ({"f_min_N": 3.0, "f_max_N": 1.0}, ParameterError, r"f_max_N must be >="),
        ({"f_min_N": np.inf}, ParameterError, r"f_min_N must be finite and >= 0"),
        ({"f_max_N": np.nan}, ParameterError, r"f_max_N must be a number >= f_min_N"),
        ({"regularization": np.nan}, ParameterError, r"regularization must be finite and > 0"),
        ({"regularization": np.inf}, ParameterError, r"regularization must be finite and > 0"),
        ({"balance_atol": np.nan}, ParameterError, r"balance_atol must be a finite number in"),
        ({"balance_atol": np.inf}, ParameterError, r"balance_atol must be a finite number in"),
        ({"balance_atol": -1e-6}, ParameterError, r"balance_atol must be a finite number in"),
        ({"balance_rtol": np.nan}, ParameterError, r"balance_rtol must be a finite number in"),
        (
            {"balance_rtol": 1.5},
            ParameterError,
            r"balance_rtol must be a finite number in \[0, 1\)",
        ),
        ({"balance_rtol": "tight"}, ParameterError, r"balance_rtol must be a finite number in"),
        ({"fast": "yes"}, ParameterError, r"fast must be True or False"),
        ({"solver_settings": 3}, ParameterError, r"solver_settings must be a mapping"),
        ({"solver": "nope"}, SolverError, r"unknown QP solver 'nope'"),
    ],
)
def test_force_options_refuse_every_bad_value_by_name(options, error, match):
    with pytest.raises(error, match=match) as raised:
        ForceOptions(model="qp", **options)
    if error is ParameterError:
        assert raised.value.name in options


def test_force_options_are_frozen_and_shared_by_analyze():
    import dataclasses

    import hexdyn

    assert hexdyn.ForceOptions is contact.ForceOptions
    options = ForceOptions(mu=0.7)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.mu = 0.1  # type: ignore[misc]
    assert ForceOptions(model="paper", mu=None).mu is None  # the paper model needs no mu


def test_bad_normals_are_refused_by_distribute_forces():
    _, A, w = tripod_problem()
    with pytest.raises(InputError, match=r"normals must have 3 rows"):
        contact.distribute_forces(A, w, ForceOptions(), normals=[[0, 0, 1.0]] * 2)
    with pytest.raises(ParameterError, match=r"mu must be one number or 2 \(one a contact\)"):
        contact.distribute_forces(A[:, :6], w, ForceOptions(mu=[0.5, 0.5, 0.5]))


def _force_qp_by_hand(A, w, mu_eff, n_facets, f_min, f_max, reg):
    """The force QP of one sample with +z normals, written out and solved by quadprog.

    ``minimize ||A f - w||^2 + reg ||f||^2`` subject to, at every contact,
    ``cos(a_j) f_x + sin(a_j) f_y <= mu_eff f_z`` (a_j = 2 pi j / n_facets),
    ``f_z >= f_min`` and ``f_z <= f_max`` (when finite).
    """
    k = A.shape[1] // 3
    rows, h = [], []
    for i in range(k):
        for j in range(n_facets):
            row = np.zeros(3 * k)
            angle = 2.0 * np.pi * j / n_facets
            row[3 * i : 3 * i + 3] = [np.cos(angle), np.sin(angle), -mu_eff]
            rows.append(row)
            h.append(0.0)
        row = np.zeros(3 * k)
        row[3 * i + 2] = -1.0
        rows.append(row)
        h.append(-f_min)
        if np.isfinite(f_max):
            rows.append(-row)
            h.append(f_max)
    G, h = np.array(rows), np.array(h)
    P = 2.0 * (A.T @ A + reg * np.eye(3 * k))
    x = qpsolvers.solve_qp(P, -2.0 * A.T @ w, G, h, solver="quadprog")
    assert x is not None
    return x, G @ x - h


@pytest.mark.parametrize(
    ("mu", "pyramid", "n_facets", "f_max_N"),
    [(0.05, "outer", 6, 18.0), (0.3, "inner", 4, np.inf), (0.15, "inner", 8, 20.0)],
)
def test_distribute_forces_solves_the_force_qp(mu, pyramid, n_facets, f_max_N):
    """The QP model's forces are those of the QP built by hand, where the cones bind too."""
    rng = np.random.default_rng(5)
    feet = tripod_feet(0.0)
    com = rng.uniform(-0.08, 0.08, (30, 3))
    A = contact.contact_map(np.broadcast_to(feet, (30, 3, 3)), com)
    w = contact.paper_body_wrench(MASS_KG, com, rng.normal(0, 3.0, (30, 3)), com)
    options = ForceOptions(mu=mu, pyramid=pyramid, n_facets=n_facets, f_max_N=f_max_N)
    mu_eff = mu * np.cos(np.pi / n_facets) if pyramid == "inner" else mu
    reg = 1e-6  # the default
    batch = contact.distribute_forces(A, w, options)
    assert batch.model == "qp" and batch.forces_world.shape == (30, 3, 3)
    binding = 0
    for s in range(30):
        expected, slack = _force_qp_by_hand(A[s], w[s], mu_eff, n_facets, 0.0, f_max_N, reg)
        np.testing.assert_allclose(batch.forces_world[s].ravel(), expected, rtol=0, atol=1e-6)
        binding += bool(np.any(slack > -1e-6))
        residual = np.linalg.norm(A[s] @ batch.forces_world[s].ravel() - w[s])
        assert batch.residual_norm[s] == pytest.approx(residual, rel=1e-9, abs=1e-12)
        assert batch.balanced[s] == (residual <= max(1e-6, 1e-4 * np.linalg.norm(w[s])))
    assert binding >= 5  # the cones or the bounds decide some of the samples
    np.testing.assert_array_equal(batch.status, np.where(batch.balanced, 0, 1))


def test_distribute_forces_paper_model_is_the_minimum_norm_solution():
    rng = np.random.default_rng(5)
    A, w = random_batch(rng, 30)
    batch = contact.distribute_forces(A, w, ForceOptions(model="paper"))
    expected = (np.linalg.pinv(A) @ w[..., None])[..., 0]
    np.testing.assert_allclose(batch.forces_world.reshape(30, 9), expected, rtol=1e-9, atol=1e-9)
    assert batch.model == "paper" and batch.solver is None
    assert batch.status.tolist() == [0] * 30  # three feet balance any wrench


def test_distribute_forces_takes_lists_and_checks_batched_normals():
    rng = np.random.default_rng(6)
    A, w = random_batch(rng, 5)
    # lists are arrays: the paper model's forces are the minimum-norm forces
    batch = contact.distribute_forces(A.tolist(), w.tolist(), ForceOptions(model="paper"))
    expected = (np.linalg.pinv(A) @ w[..., None])[..., 0]
    np.testing.assert_allclose(batch.forces_world.reshape(5, 9), expected, rtol=1e-9, atol=1e-9)
    with pytest.raises(InputError, match=r"A must have shape \(6, 3k\) or \(N, 6, 3k\).*\(5, 6\)"):
        contact.distribute_forces(A[:, :, 0].tolist(), w)
    # normals of 4 samples for maps of 5
    normals = np.broadcast_to([0.0, 0.0, 1.0], (4, 3, 3))
    with pytest.raises(
        InputError, match=r"normals \(4, 3, 3\) and A \(5, 6, 9\) have different numbers"
    ):
        contact.distribute_forces(A, w, ForceOptions(), normals=normals)


# --------------------------------------------------------------------------- non-finite results
@pytest.mark.parametrize("model", ["paper", "qp"])
def test_forces_whose_residual_overflows_are_non_finite_never_optimal(model):
    """A wrench near the largest float (a mass of 1e300 kg): the residual norm overflows.

    ``||A f - w||`` of such forces is inf in double precision: nothing says they balance
    the wrench, so they are reported as non-finite, and ``strict`` raises.
    """
    _, A, w = tripod_problem(0.0, acc=(0.5, 0.0, 0.0))
    huge = w * 1e299  # about 4e301 N
    batch = contact.distribute_forces(A, np.stack([w, huge]), ForceOptions(model=model))
    assert not np.isfinite(batch.residual_norm[1])
    assert batch.status_labels().tolist() == ["optimal", "non_finite"]
    assert batch.balanced.tolist() == [True, False]
    with pytest.raises(
        InfeasibleContact, match=r"sample 1: the forces or their residual overflowed"
    ):
        contact.distribute_forces(A, np.stack([w, huge]), ForceOptions(model=model), strict=True)
    if model == "qp":
        result = contact.solve_force_qp(contact.build_force_qp(A, huge, ForceOptions()))
        assert result.status == "non_finite" and not result.balanced


@pytest.mark.parametrize("reg", [1e-18, 1e-16, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6])
def test_regularized_forces_of_a_rank_deficient_map_are_pinv_within_the_ridge_bias(reg):
    """A repeated foot (two contact points: rank 5) at any reg: pinv(A) w, up to its bias.

    The regularized solution differs from the minimum-norm one by at most ``reg / s_min^2``
    relative (s_min the smallest nonzero singular value of A); rounding may add 1e-6.
    """
    rng = np.random.default_rng(5)
    feet = rng.normal(scale=0.2, size=(60, 3, 3))
    feet[:, 2] = feet[:, 1]  # two feet at one point
    A = contact.contact_map(feet, np.zeros((60, 3)))
    w = rng.normal(size=(60, 6)) * 20.0
    forces = contact.regularized_forces(A, w, reg).reshape(60, -1)
    for A_i, w_i, f_i in zip(A, w, forces, strict=True):
        s = np.linalg.svd(A_i, compute_uv=False)
        s_min = s[s > 1e-10 * s[0]][-1]
        expected = np.linalg.pinv(A_i, rcond=1e-10) @ w_i
        allowed = (1e-6 + 10.0 * reg / s_min**2) * np.abs(expected).max()
        np.testing.assert_allclose(f_i, expected, rtol=0, atol=allowed)


@pytest.mark.parametrize("force_model", ["paper", "qp", "whole-body"])
def test_an_analysis_whose_forces_overflow_says_so(tmp_path, force_model):
    """A body of 1e300 kg: weights near the largest float leave an infinite residual norm.

    No sample may be reported optimal beside an infinite residual; the summary's status
    counts name them non-finite. A URDF stating such a mass is refused when it is loaded, so
    the model is changed in memory, as a user's own code could.
    """
    import pinocchio as pin

    import hexdyn

    robot = hexdyn.load_robot()
    trunk = robot.model.inertias[1]
    robot.model.inertias[1] = pin.Inertia(1e300, trunk.lever, trunk.inertia)
    with np.errstate(over="ignore", invalid="ignore"):  # the torques overflow too
        result = hexdyn.analyze(robot, force_model=force_model, rate_hz=20.0)
        counts = result.summary()["force_status_counts"]
    finite = np.isfinite(result.wrench_residual) & np.isfinite(result.foot_forces).all(axis=(1, 2))
    assert not finite.all()
    assert not np.any(result.force_status[~finite] == "optimal")
    assert set(result.force_status[~finite]) == {"non_finite"}
    assert counts.get("non_finite", 0) == np.count_nonzero(~finite)


def test_an_analysis_refuses_per_contact_options():
    import hexdyn

    with pytest.raises(ParameterError, match=r"an analysis takes one mu for every foot"):
        hexdyn.analyze(forces=ForceOptions(mu=(0.5, 0.5, 0.5)))
