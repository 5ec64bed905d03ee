"""hexdyn.rotations against Pinocchio's rotations (pin.Quaternion, rpy, exp3, log3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hexdyn import rotations as rot


@pytest.fixture
def quats(rng):
    """(40, 4) random unit quaternions ``x y z w`` (both signs of w)."""
    q = rng.normal(size=(40, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def pin_matrix(quat_xyzw):
    return pin.Quaternion(np.asarray(quat_xyzw, dtype=float)).toRotationMatrix()


def test_quaternion_matrices_are_pinocchios(quats):
    out = rot.quaternion_matrices(quats)
    assert out.shape == (40, 3, 3)
    for q, r in zip(quats, out, strict=True):
        np.testing.assert_allclose(r, pin_matrix(q), atol=1e-15, rtol=0)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14, rtol=0)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
    # any leading shape, and a quaternion view with strides (a configuration's q[:, 3:7])
    np.testing.assert_array_equal(rot.quaternion_matrices(quats[0]), out[0])
    np.testing.assert_array_equal(rot.quaternion_matrices(quats.reshape(5, 8, 4)),
                                  out.reshape(5, 8, 3, 3))
    q = np.zeros((40, 10))
    q[:, 3:7] = quats
    np.testing.assert_array_equal(rot.quaternion_matrices(q[:, 3:7]), out)


def test_rotate_vectors_is_the_matrix_product(quats, rng):
    vectors = rng.normal(size=(40, 3))
    expected = np.array([pin_matrix(q) @ v for q, v in zip(quats, vectors, strict=True)])
    np.testing.assert_allclose(rot.rotate_vectors(quats, vectors), expected, atol=1e-14, rtol=0)
    one = np.array([0.1, -0.2, 0.3])
    np.testing.assert_allclose(rot.rotate_vectors(quats, one),
                               [pin_matrix(q) @ one for q in quats], atol=1e-15, rtol=0)


def test_quaternion_product_composes_rotations(quats):
    a, b = quats[:20], quats[20:]
    ab = rot.quaternion_product(a, b)
    for qa, qb, qab in zip(a, b, ab, strict=True):
        expected = pin.Quaternion(qa) * pin.Quaternion(qb)
        np.testing.assert_allclose(qab, expected.coeffs(), atol=1e-15, rtol=0)
        np.testing.assert_allclose(
            pin_matrix(qab), pin_matrix(qa) @ pin_matrix(qb), atol=1e-14, rtol=0
        )


def test_the_conjugate_inverts(quats):
    conj = rot.quaternion_conjugate(quats)
    np.testing.assert_array_equal(conj[:, 3], quats[:, 3])
    identity = rot.quaternion_product(quats, conj)
    np.testing.assert_allclose(identity, np.tile([0.0, 0.0, 0.0, 1.0], (40, 1)), atol=1e-15, rtol=0)
    for q, c in zip(quats, conj, strict=True):
        np.testing.assert_allclose(pin_matrix(c), pin_matrix(q).T, atol=1e-15, rtol=0)


def test_quaternion_log_is_log3(quats):
    out = rot.quaternion_log(quats)
    for q, w in zip(quats, out, strict=True):
        np.testing.assert_allclose(w, pin.log3(pin_matrix(q)), atol=1e-12, rtol=0)
        assert np.linalg.norm(w) <= np.pi + 1e-12
    np.testing.assert_allclose(rot.quaternion_log(-quats), out, atol=1e-15, rtol=0)  # q and -q
    np.testing.assert_array_equal(rot.quaternion_log(np.array([[0.0, 0.0, 0.0, 1.0]])), 0.0)
    small = np.array([1e-14, -2e-14, 3e-14, 1.0])
    np.testing.assert_allclose(rot.quaternion_log(small), 2.0 * small[:3], rtol=1e-12)


def test_yaw_is_pinocchios_rpy_yaw(quats):
    yaw = rot.quaternion_yaw(quats)
    for q, y in zip(quats, yaw, strict=True):
        assert y == pytest.approx(pin.rpy.matrixToRpy(pin_matrix(q))[2], abs=1e-12)


def test_matrix_quaternions_round_trip(quats):
    matrices = np.array([pin_matrix(q) for q in quats])
    out = rot.matrix_quaternions(matrices)
    assert out.shape == (40, 4)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-15, rtol=0)
    for r, q, p in zip(matrices, out, quats, strict=True):
        np.testing.assert_allclose(pin_matrix(q), r, atol=1e-14, rtol=0)
        np.testing.assert_allclose(q * np.sign(q @ p), p, atol=1e-14, rtol=0)  # p or -p
        assert q[np.argmax(np.abs(q))] > 0.0  # its largest component positive
        eigen = pin.Quaternion(r).coeffs()
        np.testing.assert_allclose(abs(float(q @ eigen)), 1.0, atol=1e-14, rtol=0)
    np.testing.assert_allclose(rot.matrix_quaternions(matrices.reshape(4, 10, 3, 3)),
                               out.reshape(4, 10, 4), atol=0.0)
    # the half turns, where the trace is -1
    for axis in np.eye(3):
        q = rot.matrix_quaternions(pin.exp3(np.pi * axis))
        np.testing.assert_allclose(q, [*axis, 0.0], atol=1e-15, rtol=0)


def test_shortest_arc_turns_the_axis_onto_each_direction(rng):
    directions = rng.normal(size=(30, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    z = np.array([0.0, 0.0, 1.0])
    for axis, half_turn in ((z, np.array([1.0, 0.0, 0.0])), (np.array([1.0, 0.0, 0.0]), z)):
        quat = rot.shortest_arc_quaternions(axis, directions, half_turn)
        for q, d in zip(quat, directions, strict=True):
            np.testing.assert_allclose(pin_matrix(q) @ axis, d, atol=1e-14, rtol=0)
            assert q @ q == pytest.approx(1.0, abs=1e-15)
            # the shortest: about axis x d, by the angle between them
            rotvec = pin.log3(pin_matrix(q))
            angle = np.arccos(np.clip(axis @ d, -1.0, 1.0))
            assert np.linalg.norm(rotvec) == pytest.approx(angle, abs=1e-12)
            np.testing.assert_allclose(rotvec @ axis, 0.0, atol=1e-12, rtol=0)
        # -axis: half a turn about the given perpendicular axis
        np.testing.assert_allclose(rot.shortest_arc_quaternions(axis, -axis, half_turn),
                                   [*half_turn, 0.0], atol=0.0)
    np.testing.assert_allclose(rot.z_onto_quaternions(directions),
                               rot.shortest_arc_quaternions(z, directions, [1.0, 0.0, 0.0]))
    np.testing.assert_allclose(rot.z_onto_quaternions(z), [0.0, 0.0, 0.0, 1.0], atol=0.0)


def test_axis_angle_matrices_are_exp3(rng):
    axes = rng.normal(size=(20, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(-4.0, 4.0, 20)
    out = rot.axis_angle_matrices(axes, angles)
    assert out.shape == (20, 3, 3)
    for a, t, r in zip(axes, angles, out, strict=True):
        np.testing.assert_allclose(r, pin.exp3(a * t), atol=1e-14, rtol=0)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14, rtol=0)
    one_axis = rot.axis_angle_matrices(axes[0], angles)  # one axis, many angles
    expected = [pin.exp3(axes[0] * t) for t in angles]
    np.testing.assert_allclose(one_axis, expected, atol=1e-14, rtol=0)
    assert rot.axis_angle_matrices(axes[0], 0.3).shape == (3, 3)


def test_zyx_angles_are_pinocchios_rpy(rng):
    yaw, pitch, roll = rng.uniform(-3.0, 3.0, (3, 25))
    pitch = np.clip(pitch, -1.5, 1.5)
    matrices = rot.zyx_rotations(yaw, pitch, roll)
    quats = rot.zyx_quaternions(yaw, pitch, roll)
    for y, p, r, m, q in zip(yaw, pitch, roll, matrices, quats, strict=True):
        expected = pin.rpy.rpyToMatrix(r, p, y)
        np.testing.assert_allclose(m, expected, atol=1e-14, rtol=0)
        np.testing.assert_allclose(pin_matrix(q), expected, atol=1e-14, rtol=0)
        assert q @ q == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(rot.quaternion_yaw(quats), yaw, atol=1e-12, rtol=0)


def test_mujoco_order_round_trip(quats):
    wxyz = rot.wxyz_from_xyzw(quats)
    np.testing.assert_array_equal(wxyz[:, 0], quats[:, 3])
    np.testing.assert_array_equal(wxyz[:, 1:], quats[:, :3])
    np.testing.assert_array_equal(rot.xyzw_from_wxyz(wxyz), quats)
    np.testing.assert_array_equal(rot.wxyz_from_xyzw([0.0, 0.0, 0.0, 1.0]), [1.0, 0.0, 0.0, 0.0])


def test_rotate_about_axis_is_exp3_applied(rng):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angles = rng.uniform(-4.0, 4.0, 30)
    vectors = rng.normal(size=(30, 3))
    expected = np.array([pin.exp3(axis * a) @ v for a, v in zip(angles, vectors, strict=True)])
    out = rot.rotate_about_axis(axis, angles, vectors)
    np.testing.assert_allclose(out, expected, atol=1e-14, rtol=0)


def test_cross_is_numpys(rng):
    a, b = rng.normal(size=(7, 5, 3)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(rot.cross(a, b), np.cross(a, b), atol=1e-15, rtol=0)
