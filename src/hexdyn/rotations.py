"""Rotations: quaternions, rotation matrices, Euler angles and axis-angle, in batches.

One function per formula, used by every module that turns, so that each formula is written
(and tested) once. Conventions:

* A quaternion is ``(x, y, z, w)``, scalar last: Pinocchio's order (``q[3:7]`` of a free-flyer
  configuration) and three.js's (Meshcat's animation tracks). MuJoCo's ``w x y z`` is met at
  its boundary with :func:`wxyz_from_xyzw` and :func:`xyzw_from_wxyz`, never by a second
  formula.
* A rotation ``R`` maps vectors of the moving frame to the fixed one (world from body, as
  Pinocchio's placements): ``v_world = R v_body``; quaternion products compose the same way.
* The functions take batches: quaternions ``(..., 4)``, vectors ``(..., 3)``, matrices
  ``(..., 3, 3)``, angles ``(...)``, rad, unless a docstring gives narrower shapes (a fixed
  axis ``(3,)``, rows ``(M, 3)``).

This module sits low in the import order: it imports numpy and nothing of hexdyn's.
"""

from __future__ import annotations

import numpy as np

#: Angles, rad: an array (...) or one number.
Angles = np.ndarray | float

# --------------------------------------------------------------------------- orders


def wxyz_from_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` from ``x y z w`` to MuJoCo's ``w x y z`` order."""
    return np.roll(np.asarray(quat_xyzw, dtype=float), 1, axis=-1)


def xyzw_from_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` from MuJoCo's ``w x y z`` to the ``x y z w`` order."""
    return np.roll(np.asarray(quat_wxyz, dtype=float), -1, axis=-1)


# --------------------------------------------------------------------------- quaternions


def quaternion_matrices(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` in ``(x, y, z, w)`` order.

    The formula of Eigen's ``Quaternion::toRotationMatrix``, which Pinocchio's free-flyer joint
    applies to the configuration as given (unnormalised), so the result matches its placements
    to rounding for quaternions of norm 1 within the accepted tolerance. Normalise first where
    the input may be far from unit norm.
    """
    quat_xyzw = np.asarray(quat_xyzw, dtype=float)
    x, y, z, w = (quat_xyzw[..., i] for i in range(4))
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    out = np.empty((*np.shape(quat_xyzw)[:-1], 3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = 1.0 - (tyy + tzz), txy - twz, txz + twy
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = txy + twz, 1.0 - (txx + tzz), tyz - twx
    out[..., 2, 0], out[..., 2, 1], out[..., 2, 2] = txz - twy, tyz + twx, 1.0 - (txx + tyy)
    return out


def rotate_vectors(quat_xyzw: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``R v``: vectors (..., 3) turned by unit quaternions (..., 4) ``(x, y, z, w)``.

    The two broadcast (one vector for every quaternion, or one each). ``v + 2 w (u x v) +
    2 u x (u x v)``, ``u`` the vector part: no matrix is formed.
    """
    quat = np.asarray(quat_xyzw, dtype=float)
    u, w = quat[..., :3], quat[..., 3:]
    cross = np.cross(u, vectors)
    return np.asarray(vectors + 2.0 * w * cross + 2.0 * np.cross(u, cross))


def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a b`` of quaternions ``(x, y, z, w)``, (..., 4) each.

    ``R(a b) = R(a) R(b)``: ``b`` applied first.
    """
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quaternion_conjugate(quat_xyzw: np.ndarray) -> np.ndarray:
    """Conjugates ``(-x, -y, -z, w)`` of quaternions (..., 4): inverse rotations of unit ones."""
    out = np.array(quat_xyzw, dtype=float, copy=True)
    out[..., :3] *= -1.0
    return out


def quaternion_log(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` (axis times angle, angle in [0, pi], rad) of unit quaternions.

    The logarithm of the rotation (Pinocchio's ``log3`` of its matrix): ``q`` and ``-q`` give
    the same vector.
    """
    quat = np.asarray(quat_xyzw, dtype=float)
    q = quat * np.where(quat[..., 3:] < 0.0, -1.0, 1.0)
    sin_half = np.linalg.norm(q[..., :3], axis=-1)
    angle = 2.0 * np.arctan2(sin_half, q[..., 3])
    scale = np.where(sin_half > 1e-12, angle / np.maximum(sin_half, 1e-12), 2.0)
    return np.asarray(q[..., :3] * scale[..., None])


def quaternion_yaw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Yaw angles ``(...)`` (rad, in (-pi, pi]) of quaternions (..., 4) ``(x, y, z, w)``.

    The heading of the rotated x axis about world z: the ``yaw`` of ``R = Rz(yaw) Ry(pitch)
    Rx(roll)`` (:func:`zyx_rotations`).
    """
    quat = np.asarray(quat_xyzw, dtype=float)
    x, y, z, w = (quat[..., i] for i in range(4))
    return np.asarray(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def matrix_quaternions(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` ``(x, y, z, w)`` of rotation matrices ``(..., 3, 3)``.

    Shepperd's method, as SciPy's ``Rotation.from_matrix``: of ``w``, ``x``, ``y``, ``z`` the
    one of largest magnitude (the largest of ``trace``, ``R00``, ``R11``, ``R22``) is found
    from the diagonal and made positive, the others from the off-diagonal sums and differences.
    Its sign may differ from Eigen's (``pin.Quaternion``), which keeps ``w >= 0`` whenever the
    trace is positive. The matrices are taken as orthonormal.
    """
    m = np.asarray(rotation, dtype=float)
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    choice = np.argmax(np.stack([m[..., 0, 0], m[..., 1, 1], m[..., 2, 2], trace], -1), -1)
    cases = [
        [1.0 - trace + 2.0 * m[..., 0, 0], m[..., 1, 0] + m[..., 0, 1],
         m[..., 2, 0] + m[..., 0, 2], m[..., 2, 1] - m[..., 1, 2]],
        [m[..., 1, 0] + m[..., 0, 1], 1.0 - trace + 2.0 * m[..., 1, 1],
         m[..., 2, 1] + m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0]],
        [m[..., 2, 0] + m[..., 0, 2], m[..., 2, 1] + m[..., 1, 2],
         1.0 - trace + 2.0 * m[..., 2, 2], m[..., 1, 0] - m[..., 0, 1]],
        [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
         m[..., 1, 0] - m[..., 0, 1], 1.0 + trace],
    ]
    quat = np.choose(choice[..., None], [np.stack(case, axis=-1) for case in cases])
    return np.asarray(quat / np.linalg.norm(quat, axis=-1, keepdims=True))


def shortest_arc_quaternions(
    axis: np.ndarray, directions: np.ndarray, half_turn_axis: np.ndarray
) -> np.ndarray:
    """Unit quaternions (..., 4) ``(x, y, z, w)``: the shortest turns of ``axis`` onto each d.

    ``axis`` (3,) and the directions ``d`` (..., 3) are unit vectors. The turn is by the angle
    ``atan2(|axis x d|, axis . d)`` about ``axis x d`` (the identity for ``d = axis``); where
    ``d`` is ``-axis`` (``1 + axis . d < 1e-9``) the half turn about ``half_turn_axis`` (3,),
    a unit vector perpendicular to ``axis``.
    """
    d = np.asarray(directions, dtype=float)
    cross = np.cross(np.broadcast_to(np.asarray(axis, dtype=float), d.shape), d)
    sin_angle = np.sqrt(np.sum(cross * cross, axis=-1))
    cos_angle = d @ np.asarray(axis, dtype=float)
    half = 0.5 * np.arctan2(sin_angle, cos_angle)
    quat = np.empty((*d.shape[:-1], 4))
    quat[..., :3] = np.sin(half)[..., None] * cross / np.maximum(sin_angle, 1e-300)[..., None]
    quat[..., 3] = np.cos(half)
    quat[1.0 + cos_angle < 1e-9] = (*np.asarray(half_turn_axis, dtype=float), 0.0)
    return quat


#: The x and z axes: +z is turned onto a direction, half a turn about x onto -z.
_Z, _X = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])


def z_onto_quaternions(directions: np.ndarray) -> np.ndarray:
    """Quaternions ``(..., 4)`` ``(x, y, z, w)`` turning +z onto unit vectors ``(..., 3)``.

    :func:`shortest_arc_quaternions` from z; -z is half a turn about x.
    """
    return shortest_arc_quaternions(_Z, directions, _X)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (..., 3) arrays (broadcast), component by component.

    The same formula without ``np.cross``'s per-call axis handling, most of its time on the
    few hundred rows of a batch.
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


# --------------------------------------------------------------------------- axis-angle


def axis_angle_matrices(axis: np.ndarray, angle_rad: Angles) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of ``angle_rad`` (...) about unit axes (..., 3).

    Rodrigues' formula ``I + sin(a) K + (1 - cos(a)) K^2``, ``K`` the cross-product matrix of
    the axis (Pinocchio's ``exp3`` of ``axis * angle``).
    """
    angle = np.asarray(angle_rad, dtype=float)
    unit = np.asarray(axis, dtype=float)
    shape = np.broadcast_shapes(unit.shape[:-1], angle.shape)
    x, y, z = (np.broadcast_to(unit[..., i], shape) for i in range(3))
    k = np.zeros((*shape, 3, 3))
    k[..., 0, 1], k[..., 0, 2] = -z, y
    k[..., 1, 0], k[..., 1, 2] = z, -x
    k[..., 2, 0], k[..., 2, 1] = -y, x
    s = np.sin(angle)[..., None, None]
    c = np.cos(angle)[..., None, None]
    return np.asarray(np.eye(3) + s * k + (1.0 - c) * (k @ k))


def rotate_about_axis(axis: np.ndarray, angle_rad: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Vectors (M, 3) rotated about one fixed unit axis (3,) by angles (M,) rad: (M, 3).

    Rodrigues' formula on the vectors, ``v cos a + (u x v) sin a + u (u . v)(1 - cos a)``,
    without forming the matrices (:func:`axis_angle_matrices`): the inverse kinematics of the
    parallel-axes legs turns many points about one joint axis.
    """
    c, s = np.cos(angle_rad)[:, None], np.sin(angle_rad)[:, None]
    return vectors * c + np.cross(axis, vectors) * s + axis * (vectors @ axis)[:, None] * (1.0 - c)


# --------------------------------------------------------------------------- Euler angles


def zyx_rotations(yaw: Angles, pitch: Angles, roll: Angles) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` of angles (...), rad: (..., 3, 3).

    Pinocchio's ``rpy.rpyToMatrix(roll, pitch, yaw)``.
    """
    cz, sz = np.cos(yaw), np.sin(yaw)
    cy, sy = np.cos(pitch), np.sin(pitch)
    cx, sx = np.cos(roll), np.sin(roll)
    out = np.empty((*np.broadcast_shapes(np.shape(yaw), np.shape(pitch), np.shape(roll)), 3, 3))
    out[..., 0, 0] = cz * cy
    out[..., 0, 1] = cz * sy * sx - sz * cx
    out[..., 0, 2] = cz * sy * cx + sz * sx
    out[..., 1, 0] = sz * cy
    out[..., 1, 1] = sz * sy * sx + cz * cx
    out[..., 1, 2] = sz * sy * cx - cz * sx
    out[..., 2, 0] = -sy
    out[..., 2, 1] = cy * sx
    out[..., 2, 2] = cy * cx
    return out


def zyx_quaternions(yaw: Angles, pitch: Angles, roll: Angles) -> np.ndarray:
    """The unit quaternions ``(x, y, z, w)`` of :func:`zyx_rotations`, (..., 4)."""
    cz, sz = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    cy, sy = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cx, sx = np.cos(0.5 * roll), np.sin(0.5 * roll)
    return np.stack(
        [
            cz * cy * sx - sz * sy * cx,
            cz * sy * cx + sz * cy * sx,
            sz * cy * cx - cz * sy * sx,
            cz * cy * cx + sz * sy * sx,
        ],
        axis=-1,
    )


__all__ = [
    "axis_angle_matrices",
    "cross",
    "matrix_quaternions",
    "quaternion_conjugate",
    "quaternion_log",
    "quaternion_matrices",
    "quaternion_product",
    "quaternion_yaw",
    "rotate_about_axis",
    "rotate_vectors",
    "shortest_arc_quaternions",
    "wxyz_from_xyzw",
    "xyzw_from_wxyz",
    "z_onto_quaternions",
    "zyx_quaternions",
    "zyx_rotations",
]
