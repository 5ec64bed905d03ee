"""Dynamics terms: RNEA decomposition, fast against reference, G and J against finite
differences, the DH Jacobians, and the input checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from hexdyn import dynamics
from hexdyn.dynamics import DynamicsTerms, check_states, compute_dynamics_terms
from hexdyn.errors import InputError, ModelError
from hexdyn.model import example_robot_urdf, load_robot
from references import DYNAMICS_FIELDS as FIELDS
from references import pinocchio_feet, random_states


def base_rotation(q):
    return pin.XYZQUATToSE3(q[:7]).rotation


N_STATES = dynamics.LOOP_MAX_SAMPLES + 4  # a batch: not computed state by state


@pytest.fixture(scope="module")
def states(robot):
    return random_states(robot, N_STATES, np.random.default_rng(7))


@pytest.fixture(scope="module", params=[2, None], ids=["pinocchio-rnea", "compiled"])
def fast_terms(robot, states, request):
    """Both batched fast paths: Pinocchio's RNEA with compiled G and kinematics, all compiled."""
    return compute_dynamics_terms(robot, *states, method="fast", n_threads=request.param)


@pytest.fixture(scope="module")
def reference_terms(robot, states):
    return compute_dynamics_terms(robot, *states, method="reference")


def test_shapes_and_method(robot, fast_terms):
    n, nv, n_legs = N_STATES, robot.model.nv, robot.n_legs
    assert fast_terms.inertial.shape == (n, nv)
    assert fast_terms.nonlinear_h.shape == (n, nv)
    assert fast_terms.gravity.shape == (n, nv)
    assert fast_terms.rnea.shape == (n, nv)
    assert fast_terms.foot_jacobians.shape == (n, n_legs, 3, nv)
    assert fast_terms.foot_positions_world.shape == (n, n_legs, 3)
    assert fast_terms.com_world.shape == (n, 3)
    assert (fast_terms.n_samples, fast_terms.nv, fast_terms.n_legs) == (n, nv, n_legs)
    assert fast_terms.method == "fast"


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_rnea_equals_crba_decomposition(robot, states, method):
    """RNEA(q, v, a) = M(q) a + H + G with M from CRBA (computed here, not by hexdyn)."""
    model = robot.model
    data = model.createData()
    terms = compute_dynamics_terms(robot, *states, method=method)
    for k, (q, v, a) in enumerate(zip(*states, strict=True)):
        mass_matrix = pin.crba(model, data, q).copy()
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
        np.testing.assert_allclose(terms.inertial[k], mass_matrix @ a, rtol=0, atol=1e-9)
        rnea = pin.rnea(model, data, q, v, a)
        total = terms.inertial[k] + terms.nonlinear_h[k] + terms.gravity[k]
        np.testing.assert_allclose(total, rnea, rtol=0, atol=1e-9)
        np.testing.assert_allclose(terms.rnea[k], rnea, rtol=0, atol=1e-9)
        # H + G are the nonlinear effects (a = 0)
        nle = pin.nonLinearEffects(model, data, q, v)
        np.testing.assert_allclose(terms.nonlinear_h[k] + terms.gravity[k], nle, rtol=0, atol=1e-9)


@pytest.mark.parametrize("field", FIELDS)
def test_fast_equals_reference(fast_terms, reference_terms, field):
    np.testing.assert_allclose(
        getattr(fast_terms, field), getattr(reference_terms, field), rtol=0, atol=1e-9
    )


def test_fast_without_parallel_rnea_or_compiled_kinematics(
    robot, states, reference_terms, monkeypatch
):
    """The fallbacks (no rneaInParallel, a tree the compiled kernel cannot take)."""
    monkeypatch.delattr(pin, "rneaInParallel", raising=False)
    monkeypatch.setattr(dynamics, "_kinematic_tree", lambda model: None)
    terms = compute_dynamics_terms(robot, *states, method="fast")
    for field in FIELDS:
        np.testing.assert_allclose(
            getattr(terms, field), getattr(reference_terms, field), rtol=0, atol=1e-9
        )


@pytest.mark.parametrize("n_threads", [1, 2, 3])
def test_thread_counts_agree(robot, n_threads, monkeypatch):
    """Large batches go through rneaInParallel when threads are asked for, small ones do not."""
    calls = []
    parallel = pin.rneaInParallel

    def spy(*args):
        calls.append(args[0])
        return parallel(*args)

    monkeypatch.setattr(pin, "rneaInParallel", spy)
    states = random_states(robot, 30, np.random.default_rng(9))
    terms = compute_dynamics_terms(robot, *states, n_threads=n_threads)
    assert calls == ([] if n_threads == 1 else [n_threads])
    reference = compute_dynamics_terms(robot, *states, method="reference")
    for field in ("inertial", "nonlinear_h", "gravity", "rnea"):
        np.testing.assert_allclose(
            getattr(terms, field), getattr(reference, field), rtol=0, atol=1e-9
        )
    calls.clear()
    compute_dynamics_terms(robot, *[x[:5] for x in states], n_threads=n_threads)
    assert calls == []


@pytest.mark.parametrize("floating_base", [True, False])
def test_fast_equals_reference_fixed_and_floating_base(floating_base):
    robot = load_robot(floating_base=floating_base)
    states = random_states(robot, 5, np.random.default_rng(3))
    fast = compute_dynamics_terms(robot, *states)
    reference = compute_dynamics_terms(robot, *states, method="reference")
    for field in FIELDS:
        np.testing.assert_allclose(
            getattr(fast, field), getattr(reference, field), rtol=0, atol=1e-9
        )


def test_fast_equals_reference_on_a_quadruped():
    """solo12: revolute joints about x and y, legs in a different tree order."""
    robot = load_robot(example_robot_urdf("solo12"))
    states = random_states(robot, 4, np.random.default_rng(11))
    fast = compute_dynamics_terms(robot, *states)
    reference = compute_dynamics_terms(robot, *states, method="reference")
    for field in FIELDS:
        np.testing.assert_allclose(
            getattr(fast, field), getattr(reference, field), rtol=0, atol=1e-9
        )


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_nonlinear_h_is_quadratic_in_velocity(robot, states, method):
    q, v, a = states
    base = compute_dynamics_terms(robot, q, v, a, method=method)
    doubled = compute_dynamics_terms(robot, q, 2.0 * v, a, method=method)
    at_rest = compute_dynamics_terms(robot, q, np.zeros_like(v), a, method=method)
    assert np.abs(base.nonlinear_h).max() > 1e-3  # the check below is not vacuous
    np.testing.assert_allclose(doubled.nonlinear_h, 4.0 * base.nonlinear_h, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(at_rest.nonlinear_h, 0.0, atol=1e-12)
    # G does not depend on the velocity, M qdd is linear in qdd
    np.testing.assert_allclose(doubled.gravity, base.gravity, atol=1e-12)
    twice_a = compute_dynamics_terms(robot, q, v, 2.0 * a, method=method)
    np.testing.assert_allclose(twice_a.inertial, 2.0 * base.inertial, rtol=1e-9, atol=1e-9)


def test_gravity_is_the_gradient_of_the_potential_energy(robot, states, fast_terms):
    model = robot.model
    data = model.createData()
    eps = 1e-6
    for k, q in enumerate(states[0][:4]):
        gradient = np.empty(model.nv)
        for i in range(model.nv):
            step = np.zeros(model.nv)
            step[i] = eps
            up = pin.computePotentialEnergy(model, data, pin.integrate(model, q, step))
            down = pin.computePotentialEnergy(model, data, pin.integrate(model, q, -step))
            gradient[i] = (up - down) / (2.0 * eps)
        np.testing.assert_allclose(fast_terms.gravity[k], gradient, rtol=0, atol=1e-7)


def test_gravity_base_force_is_the_weight(robot, states, fast_terms):
    """The base rows of G: the weight m g along +z world, in base-frame axes; no other force."""
    weight = robot.total_mass_kg * 9.81
    for k, q in enumerate(states[0]):
        expected = base_rotation(q).T @ np.array([0.0, 0.0, weight])
        np.testing.assert_allclose(fast_terms.gravity[k, :3], expected, rtol=1e-12, atol=1e-12)


def test_foot_jacobians_are_finite_differences_of_the_foot_positions(robot, states, fast_terms):
    model = robot.model
    eps = 1e-6
    for k, q in enumerate(states[0][:4]):
        np.testing.assert_allclose(
            fast_terms.foot_positions_world[k], pinocchio_feet(robot, [q])[0], atol=1e-12
        )
        numeric = np.empty((robot.n_legs, 3, model.nv))
        for i in range(model.nv):
            step = np.zeros(model.nv)
            step[i] = eps
            up = pinocchio_feet(robot, [pin.integrate(model, q, step)])[0]
            down = pinocchio_feet(robot, [pin.integrate(model, q, -step)])[0]
            numeric[:, :, i] = (up - down) / (2.0 * eps)
        np.testing.assert_allclose(fast_terms.foot_jacobians[k], numeric, rtol=0, atol=1e-8)


@pytest.mark.parametrize("base_identity", [True, False])
@pytest.mark.parametrize("method", ["fast", "reference"])
def test_leg_columns_equal_the_dh_jacobian(robot, kinematics, base_identity, method):
    q, v, a = random_states(
        robot, N_STATES, np.random.default_rng(5), base="identity" if base_identity else "random"
    )
    terms = compute_dynamics_terms(robot, q, v, a, method=method)
    for leg_index, (leg, kin) in enumerate(zip(robot.legs, kinematics, strict=True)):
        q_leg = q[:, list(leg.idx_q)]
        for k in range(q.shape[0]):
            rotation = base_rotation(q[k])
            expected = rotation @ kin.jacobian_body(q_leg[k])
            got = terms.foot_jacobians[k, leg_index][:, list(leg.idx_v)]
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
            foot = q[k, :3] + rotation @ kin.fk_body(q_leg[k])
            np.testing.assert_allclose(
                terms.foot_positions_world[k, leg_index], foot, rtol=0, atol=1e-12
            )
        # the foot does not move with the other legs' joints
        others = np.setdiff1d(robot.idx_v_joints, leg.idx_v)
        assert np.all(terms.foot_jacobians[:, leg_index][:, :, others] == 0.0)


def test_com_is_pinocchio_centre_of_mass(robot, states, fast_terms):
    model = robot.model
    data = model.createData()
    for k, q in enumerate(states[0]):
        np.testing.assert_allclose(
            fast_terms.com_world[k], pin.centerOfMass(model, data, q), rtol=0, atol=1e-12
        )


def test_single_state_is_promoted(robot, states, fast_terms):
    q, v, a = states
    one = compute_dynamics_terms(robot, q[3], v[3], a[3])
    assert one.n_samples == 1
    for field in FIELDS:
        np.testing.assert_allclose(
            getattr(one, field)[0], getattr(fast_terms, field)[3], rtol=0, atol=1e-12
        )


# --------------------------------------------------------------------------- errors
def _bad_inputs(robot):
    q, v, a = random_states(robot, 5, np.random.default_rng(1))
    nan_q = q.copy()
    nan_q[2, 9] = np.nan
    inf_v = v.copy()
    inf_v[1, 0] = np.inf
    unnormalised = q.copy()
    unnormalised[4, 3:7] *= 1.01
    return {
        "q width": ((q[:, :24], v, a), r"q must have shape \(N, 25\) or \(25,\).*got \(5, 24\)"),
        "v width": ((q, v[:, :23], a), r"v must have shape \(N, 24\) or \(24,\).*got \(5, 23\)"),
        "q ndim": ((q[None], v, a), r"q must have shape \(N, 25\).*got \(1, 5, 25\)"),
        "a samples": ((q, v, a[:4]), r"a has 4 samples but q has 5.*\(5, 24\), got \(4, 24\)"),
        "v one state": ((q, v[0], a), r"v has 1 samples but q has 5"),
        "empty": ((q[:0], v[:0], a[:0]), r"q must have shape .*got \(0, 25\)"),
        "nan": ((nan_q, v, a), r"q contains NaN or inf \(sample 2, index 9"),
        "inf": ((q, inf_v, a), r"v contains NaN or inf \(sample 1, index 0"),
        "not numbers": ((q, v, "fast"), r"a must be a numeric array"),
        "quaternion": (
            (unnormalised, v, a),
            r"q\[4, 3:7\] \(quaternion of joint 'root_joint'\) has norm 1\.01",
        ),
    }


@pytest.mark.parametrize(
    "case",
    [
        "q width",
        "v width",
        "q ndim",
        "a samples",
        "v one state",
        "empty",
        "nan",
        "inf",
        "not numbers",
        "quaternion",
    ],
)
def test_bad_states_raise_input_error(robot, case):
    args, match = _bad_inputs(robot)[case]
    with pytest.raises(InputError, match=match):
        compute_dynamics_terms(robot, *args)


def test_unknown_method_and_bad_threads(robot, states):
    with pytest.raises(InputError, match=r"unknown method 'slow'; valid: fast, reference"):
        compute_dynamics_terms(robot, *states, method="slow")
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InputError, match=r"n_threads must be a positive integer"):
            compute_dynamics_terms(robot, *states, n_threads=bad)


def test_pinocchio_failure_is_a_model_error(robot, states, monkeypatch):
    def broken(*args):
        raise RuntimeError("boom")

    monkeypatch.setattr(pin, "rneaInParallel", broken)
    large = random_states(robot, 30, np.random.default_rng(2))
    with pytest.raises(ModelError, match=r"Pinocchio failed .*fast method.*boom"):
        compute_dynamics_terms(robot, *large)
    monkeypatch.setattr(pin, "rnea", broken)
    with pytest.raises(ModelError, match=r"Pinocchio failed .*fast method.*boom"):
        compute_dynamics_terms(robot, *states)
    monkeypatch.setattr(pin, "crba", broken)
    with pytest.raises(ModelError, match=r"Pinocchio failed .*reference method.*boom"):
        compute_dynamics_terms(robot, *states, method="reference")


def test_dynamics_terms_checks_its_shapes(fast_terms):
    fields = {field: getattr(fast_terms, field) for field in FIELDS}
    fields["gravity"] = fields["gravity"][:, :5]
    shape = rf"\({N_STATES}, 24\)"
    with pytest.raises(InputError, match=rf"DynamicsTerms.gravity must have shape {shape}"):
        DynamicsTerms(**fields)
    fields = {field: getattr(fast_terms, field) for field in FIELDS}
    fields["inertial"] = fields["inertial"][0]
    with pytest.raises(InputError, match=r"DynamicsTerms.inertial must have shape \(N, nv\)"):
        DynamicsTerms(**fields)
    fields = {field: getattr(fast_terms, field) for field in FIELDS}
    with pytest.raises(InputError, match=r"unknown method 'exact'"):
        DynamicsTerms(**fields, method="exact")


def test_check_states_promotes_and_validates(robot, states):
    q, v, a = states
    q1, v1, a1 = check_states(robot, q[0], v[0], a[0])
    assert (q1.shape, v1.shape, a1.shape) == ((1, 25), (1, 24), (1, 24))
    np.testing.assert_array_equal(q1[0], q[0])
    bad = q.copy()
    bad[1, 3:7] = 0.0
    with pytest.raises(InputError, match=r"q\[1, 3:7\] .* has norm 0\.0+, expected 1 within"):
        check_states(robot, bad, v, a)


def test_fast_equals_reference_on_a_perturbed_tree(robot):
    """Joint placements with arbitrary rotations and offsets, off-centre foot frames."""
    rng = np.random.default_rng(21)
    model = robot.model.copy()
    for j in range(2, model.njoints):
        model.jointPlacements[j] = pin.SE3(
            pin.exp3(rng.normal(size=3)),
            model.jointPlacements[j].translation + rng.normal(0, 0.05, 3),
        )
    for leg in robot.legs:
        frame = model.frames[leg.foot_frame_id]
        frame.placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(0, 0.05, 3))
        model.frames[leg.foot_frame_id] = frame
    perturbed = dataclasses.replace(robot, model=model)
    states = random_states(perturbed, 5, rng)
    fast = compute_dynamics_terms(perturbed, *states)
    reference = compute_dynamics_terms(perturbed, *states, method="reference")
    original = compute_dynamics_terms(robot, *states)
    assert np.abs(fast.foot_jacobians - original.foot_jacobians).max() > 1e-2  # really perturbed
    for field in FIELDS:
        np.testing.assert_allclose(
            getattr(fast, field), getattr(reference, field), rtol=0, atol=1e-9
        )


# --------------------------------------------------------------------------- J^T f checks
def _run_isolated(code):
    """Run ``code`` in a fresh interpreter (a crash there cannot take the test run down)."""
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False
    )


@pytest.mark.parametrize(
    ("forces", "match"),
    [
        ("np.ones((n, 2, 3))", r"foot_forces must have shape \(20, 6, 3\).*got \(20, 2, 3\)"),
        ("np.ones((3, 6, 3))", r"foot_forces must have shape \(20, 6, 3\).*got \(3, 6, 3\)"),
        ("np.ones((n, 6))", r"foot_forces must have shape \(20, 6, 3\).*got \(20, 6\)"),
        ("np.full((n, 6, 3), np.nan)", r"foot_forces contains NaN or inf"),
    ],
)
def test_jacobian_transpose_times_checks_the_forces(forces, match):
    code = (
        "import numpy as np, hexdyn\n"
        "from hexdyn.dynamics import compute_dynamics_terms\n"
        "from hexdyn.errors import InputError\n"
        "robot = hexdyn.load_robot()\n"
        "rng = np.random.default_rng(7)\n"
        "q = np.tile(robot.neutral_configuration(), (20, 1))\n"
        "v = rng.normal(size=(20, robot.model.nv)); a = rng.normal(size=(20, robot.model.nv))\n"
        "for method in ('fast', 'reference'):\n"
        "    terms = compute_dynamics_terms(robot, q, v, a, method=method, n_threads=None)\n"
        "    n = terms.n_samples\n"
        "    try:\n"
        f"        terms.jacobian_transpose_times({forces})\n"
        "        print(method, 'no error')\n"
        "    except InputError as exc:\n"
        "        print(method, 'InputError', exc)\n"
    )
    result = _run_isolated(code)
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stdout.splitlines()
    assert [line.split()[0] for line in lines] == ["fast", "reference"]
    import re

    for line in lines:
        assert "InputError" in line and re.search(match, line), line


def test_foot_jacobian_blocks_refuse_columns_beyond_nv(robot, states):
    """The blocks name v index 23: no Jacobian of nv <= 23, no terms of nv <= 23."""
    terms = compute_dynamics_terms(robot, *states)
    blocks = terms.foot_jacobian_blocks
    assert blocks.max_column == robot.model.nv - 1 == 23
    for nv in (5, 23):
        with pytest.raises(InputError, match=rf"column 23, beyond nv = {nv}"):
            blocks.dense(nv)
    narrow = {field: getattr(terms, field)[..., :23] for field in FIELDS[:4]}
    with pytest.raises(InputError, match=r"foot_jacobian_blocks name column 23, beyond nv = 23"):
        DynamicsTerms(
            **narrow,
            foot_jacobians=None,
            foot_positions_world=terms.foot_positions_world,
            com_world=terms.com_world,
            foot_jacobian_blocks=blocks,
        )


def test_foot_jacobian_blocks_refuse_bad_column_indices(robot):
    rng = np.random.default_rng(3)
    blocks = compute_dynamics_terms(robot, *random_states(robot, 20, rng)).foot_jacobian_blocks
    columns = blocks.joint_columns.copy()
    columns[0, 0] = -2
    with pytest.raises(InputError, match=r"column indices must be >= -1"):
        dataclasses.replace(blocks, joint_columns=columns)


def test_a_model_without_joints_uses_pinocchio():
    empty = pin.Model()
    assert dynamics._kinematic_tree(empty) is None
    assert dynamics._rnea_tree(empty) is None
