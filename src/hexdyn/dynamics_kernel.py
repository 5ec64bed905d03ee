"""Compiled dynamics of a tree of free-flyer roots and revolute joints about coordinate axes.

:func:`dynamics_terms` loops over the samples and, per sample, over the joints in Pinocchio's
order (a parent before its children): the forward kinematics (each joint's frame in the
world), then one forward and one backward pass of the recursive Newton-Euler algorithm. It
gives M(q) qdd, H(q, qd) = RNEA(q, qd, 0) - G(q), G(q), the foot positions, the centre of
mass and the linear part of the foot Jacobians in world-aligned axes. :mod:`hexdyn.dynamics`
describes the model in flat arrays and calls it; nothing here knows about Pinocchio.

Spatial vectors are ``(linear, angular)`` in world axes about a reference point, the origin of
the first joint's frame in that sample (close to the bodies, so the products stay small). In
such a fixed frame a body's acceleration is its parent's plus its joint's, ``A = A_parent +
S qdd + (V × S) qd``, and the bodies' forces add up the tree unchanged; a joint's torque is
``S · f`` of the force its subtree needs. Three force channels give the three terms: ``I A_a``
with ``A_a`` driven by qdd alone (M qdd); ``I A_b + V ×* I V`` with ``A_b`` driven by the
velocities alone (H); ``I (-g, 0)``, the gravity field taken as an acceleration of the root (G).

A free flyer's velocity and acceleration are in its own frame (Pinocchio's convention): the
world-axes ones are ``X v`` and ``X a`` (``X`` its motion transform; ``d/dt X`` adds nothing as
``V × V = 0``), and its rows are the force in its own frame, moment about its origin.
"""

from __future__ import annotations

import numba
import numpy as np

Matrix3 = tuple[float, float, float, float, float, float, float, float, float]
"""A (3, 3) matrix as the 9-tuple of its entries, row by row."""


@numba.njit(cache=True, inline="always")
def _cross(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float
) -> tuple[float, float, float]:
    """The cross product ``a × b`` of two 3-vectors given by their components."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@numba.njit(cache=True)
def _place_bodies(
    parent: np.ndarray,
    code: np.ndarray,
    idx_q: np.ndarray,
    placement_rotation: np.ndarray,
    placement_translation: np.ndarray,
    placement_identity: np.ndarray,
    q: np.ndarray,
    rot: np.ndarray,
    pos: np.ndarray,
) -> None:
    """Every joint's frame in the world for one configuration: ``oMi = oMparent X_place M(q)``.

    Args:
        parent: each joint's parent, -1 for the world, (nb,) int.
        code: each joint's code (axis 0, 1, 2 of a revolute joint, -1 a free flyer), (nb,).
        idx_q: each joint's first configuration index, (nb,) int.
        placement_rotation: rotation of each joint's frame in its parent's, (nb, 3, 3).
        placement_translation: its origin in the parent's frame, m, (nb, 3).
        placement_identity: whether that rotation is the identity, (nb,) bool.
        q: the configuration (nq,): a free flyer's [x, y, z (m), qx, qy, qz, qw], a revolute
            joint's angle (rad).
        rot: out, each joint frame's rotation in the world, (nb, 3, 3).
        pos: out, each joint frame's origin in the world, m, (nb, 3).
    """
    for b in range(parent.shape[0]):
        p = parent[b]
        tx = placement_translation[b, 0]
        ty = placement_translation[b, 1]
        tz = placement_translation[b, 2]
        if p < 0:
            px, py, pz = tx, ty, tz
            r = _rows(placement_rotation[b])
        else:
            a = _rows(rot[p])
            px = pos[p, 0] + a[0] * tx + a[1] * ty + a[2] * tz
            py = pos[p, 1] + a[3] * tx + a[4] * ty + a[5] * tz
            pz = pos[p, 2] + a[6] * tx + a[7] * ty + a[8] * tz
            r = a if placement_identity[b] else _product(a, _rows(placement_rotation[b]))
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
        axis = code[b]
        iq = idx_q[b]
        if axis >= 0:
            # about coordinate axis `axis`: two columns mix, the axis column stays
            cos_q, sin_q = np.cos(q[iq]), np.sin(q[iq])
            if axis == 0:  # columns 1, 2
                r01, r02 = cos_q * r01 + sin_q * r02, cos_q * r02 - sin_q * r01
                r11, r12 = cos_q * r11 + sin_q * r12, cos_q * r12 - sin_q * r11
                r21, r22 = cos_q * r21 + sin_q * r22, cos_q * r22 - sin_q * r21
            elif axis == 1:  # columns 2, 0
                r02, r00 = cos_q * r02 + sin_q * r00, cos_q * r00 - sin_q * r02
                r12, r10 = cos_q * r12 + sin_q * r10, cos_q * r10 - sin_q * r12
                r22, r20 = cos_q * r22 + sin_q * r20, cos_q * r20 - sin_q * r22
            else:  # columns 0, 1
                r00, r01 = cos_q * r00 + sin_q * r01, cos_q * r01 - sin_q * r00
                r10, r11 = cos_q * r10 + sin_q * r11, cos_q * r11 - sin_q * r10
                r20, r21 = cos_q * r20 + sin_q * r21, cos_q * r21 - sin_q * r20
        else:
            # a free flyer: translation [x, y, z] in the placed frame, then the rotation
            fx, fy, fz = q[iq], q[iq + 1], q[iq + 2]
            px += r00 * fx + r01 * fy + r02 * fz
            py += r10 * fx + r11 * fy + r12 * fz
            pz += r20 * fx + r21 * fy + r22 * fz
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = _product(
                (r00, r01, r02, r10, r11, r12, r20, r21, r22), _quaternion_rotation(q, iq + 3)
            )
        pos[b, 0], pos[b, 1], pos[b, 2] = px, py, pz
        rot[b, 0, 0], rot[b, 0, 1], rot[b, 0, 2] = r00, r01, r02
        rot[b, 1, 0], rot[b, 1, 1], rot[b, 1, 2] = r10, r11, r12
        rot[b, 2, 0], rot[b, 2, 1], rot[b, 2, 2] = r20, r21, r22


@numba.njit(cache=True, inline="always")
def _rows(matrix: np.ndarray) -> Matrix3:
    """A (3, 3) array as the 9-tuple of its entries, row by row."""
    return (
        matrix[0, 0],
        matrix[0, 1],
        matrix[0, 2],
        matrix[1, 0],
        matrix[1, 1],
        matrix[1, 2],
        matrix[2, 0],
        matrix[2, 1],
        matrix[2, 2],
    )


@numba.njit(cache=True, inline="always")
def _product(a: Matrix3, b: Matrix3) -> Matrix3:
    """The matrix product ``a b`` of two (3, 3) matrices given row by row (9-tuples)."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@numba.njit(cache=True, inline="always")
def _quaternion_rotation(q: np.ndarray, start: int) -> Matrix3:
    """The rotation of the quaternion ``q[start:start+4]`` = [x, y, z, w], row by row.

    Eigen's formula, as Pinocchio's free flyer (no normalisation).
    """
    x, y, z, w = q[start], q[start + 1], q[start + 2], q[start + 3]
    x2, y2, z2 = 2.0 * x, 2.0 * y, 2.0 * z
    return (
        1.0 - (y2 * y + z2 * z),
        x2 * y - z2 * w,
        x2 * z + y2 * w,
        x2 * y + z2 * w,
        1.0 - (x2 * x + z2 * z),
        y2 * z - x2 * w,
        x2 * z - y2 * w,
        y2 * z + x2 * w,
        1.0 - (x2 * x + y2 * y),
    )


@numba.njit(cache=True)
def _feet_and_jacobians(
    sample: int,
    code: np.ndarray,
    foot_body: np.ndarray,
    foot_offset: np.ndarray,
    chain_body: np.ndarray,
    flyer_body: np.ndarray,
    rot: np.ndarray,
    pos: np.ndarray,
    feet: np.ndarray,
    jac_joints: np.ndarray,
    jac_base: np.ndarray,
) -> None:
    """The feet of one sample and the nonzero columns of their Jacobians (world axes).

    A revolute joint's column is ``z × (p_foot - o_joint)``; a free flyer's six are its rotation
    R (base-frame linear velocity) and ``R[:, k] × (p_foot - o_base)`` (base-frame angular
    velocity).

    Args:
        sample: the sample's index in ``feet`` and the Jacobian blocks.
        code: each joint's code, (nb,).
        foot_body: the joint each foot frame is attached to, -1 for the world, (n_legs,).
        foot_offset: the foot frame's origin in that joint's frame, m, (n_legs, 3).
        chain_body: the revolute joints of each leg's chain, -1 padding, (n_legs, n_chain).
        flyer_body: the free flyer carrying each leg, -1 for none, (n_legs,).
        rot: each joint frame's rotation in the world, (nb, 3, 3).
        pos: each joint frame's origin in the world, m, (nb, 3).
        feet: out, foot positions, m, world, (N, n_legs, 3).
        jac_joints: out, the chain columns, m/rad, (N, n_legs, 3, n_chain).
        jac_base: out, the free-flyer columns, (N, n_legs, 3, n_base), n_base = 6 or 0.
    """
    for leg in range(foot_body.shape[0]):
        fb = foot_body[leg]
        ox, oy, oz = foot_offset[leg, 0], foot_offset[leg, 1], foot_offset[leg, 2]
        if fb >= 0:
            fx = pos[fb, 0] + rot[fb, 0, 0] * ox + rot[fb, 0, 1] * oy + rot[fb, 0, 2] * oz
            fy = pos[fb, 1] + rot[fb, 1, 0] * ox + rot[fb, 1, 1] * oy + rot[fb, 1, 2] * oz
            fz = pos[fb, 2] + rot[fb, 2, 0] * ox + rot[fb, 2, 1] * oy + rot[fb, 2, 2] * oz
        else:
            fx, fy, fz = ox, oy, oz
        feet[sample, leg, 0], feet[sample, leg, 1], feet[sample, leg, 2] = fx, fy, fz
        for column in range(chain_body.shape[1]):
            b = chain_body[leg, column]
            if b < 0:
                for r in range(3):
                    jac_joints[sample, leg, r, column] = 0.0
                continue
            axis = code[b]
            cx, cy, cz = _cross(
                rot[b, 0, axis],
                rot[b, 1, axis],
                rot[b, 2, axis],
                fx - pos[b, 0],
                fy - pos[b, 1],
                fz - pos[b, 2],
            )
            jac_joints[sample, leg, 0, column] = cx
            jac_joints[sample, leg, 1, column] = cy
            jac_joints[sample, leg, 2, column] = cz
        if jac_base.shape[3] == 0:
            continue
        b = flyer_body[leg]
        if b < 0:
            for column in range(6):
                for r in range(3):
                    jac_base[sample, leg, r, column] = 0.0
            continue
        lx, ly, lz = fx - pos[b, 0], fy - pos[b, 1], fz - pos[b, 2]
        for k in range(3):
            rx, ry, rz = rot[b, 0, k], rot[b, 1, k], rot[b, 2, k]
            jac_base[sample, leg, 0, k] = rx
            jac_base[sample, leg, 1, k] = ry
            jac_base[sample, leg, 2, k] = rz
            cx, cy, cz = _cross(rx, ry, rz, lx, ly, lz)
            jac_base[sample, leg, 0, 3 + k] = cx
            jac_base[sample, leg, 1, 3 + k] = cy
            jac_base[sample, leg, 2, 3 + k] = cz


@numba.njit(cache=True)
def _joint_motions(
    sample: int,
    parent: np.ndarray,
    code: np.ndarray,
    idx_v: np.ndarray,
    rot: np.ndarray,
    pos: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    with_motion: bool,
    subspace: np.ndarray,
    vel: np.ndarray,
    acc_a: np.ndarray,
    acc_b: np.ndarray,
) -> None:
    """Each revolute joint's motion subspace and, if asked, every body's velocity and accelerations.

    All spatial vectors ``(linear, angular)``, world axes, about the reference point (the
    first joint's origin): a revolute joint's ``S = (d × z, z)`` with z its world axis and d
    its origin from the reference point.

    Args:
        sample: the sample's row in ``v`` and ``a``.
        parent: each joint's parent, -1 for the world, (nb,) int.
        code: each joint's code (revolute axis 0, 1, 2; -1 a free flyer), (nb,) int.
        idx_v: each joint's first velocity index, (nb,) int.
        rot: each joint frame's rotation in the world, (nb, 3, 3).
        pos: each joint frame's origin in the world, m, (nb, 3).
        v: velocities (N, nv), rad/s and (free flyer, own frame) m/s.
        a: accelerations (N, nv), rad/s^2 and m/s^2.
        with_motion: compute ``vel``, ``acc_a`` and ``acc_b`` (else only ``subspace``).
        subspace: out, S of each revolute joint (a free flyer's row is unused), (nb, 6).
        vel: out, body velocities V, (nb, 6).
        acc_a: out, body accelerations driven by qdd alone, (nb, 6).
        acc_b: out, body accelerations driven by the velocities alone (V × S qd), (nb, 6).
    """
    ref_x, ref_y, ref_z = pos[0, 0], pos[0, 1], pos[0, 2]
    for b in range(parent.shape[0]):
        axis = code[b]
        dx, dy, dz = pos[b, 0] - ref_x, pos[b, 1] - ref_y, pos[b, 2] - ref_z
        iv = idx_v[b]
        if axis >= 0:
            zx, zy, zz = rot[b, 0, axis], rot[b, 1, axis], rot[b, 2, axis]
            sx, sy, sz = _cross(dx, dy, dz, zx, zy, zz)
            subspace[b, 0], subspace[b, 1], subspace[b, 2] = sx, sy, sz
            subspace[b, 3], subspace[b, 4], subspace[b, 5] = zx, zy, zz
            if not with_motion:
                continue
            qd, qdd = v[sample, iv], a[sample, iv]
            p = parent[b]
            for r in range(6):
                s_r = subspace[b, r]
                if p >= 0:
                    vel[b, r] = vel[p, r] + s_r * qd
                    acc_a[b, r] = acc_a[p, r] + s_r * qdd
                    acc_b[b, r] = acc_b[p, r]
                else:
                    vel[b, r] = s_r * qd
                    acc_a[b, r] = s_r * qdd
                    acc_b[b, r] = 0.0
            # (V × S) qd = (w × s_lin + v × z, w × z) qd
            vx, vy, vz = vel[b, 0], vel[b, 1], vel[b, 2]
            wx, wy, wz = vel[b, 3], vel[b, 4], vel[b, 5]
            c1x, c1y, c1z = _cross(wx, wy, wz, sx, sy, sz)
            c2x, c2y, c2z = _cross(vx, vy, vz, zx, zy, zz)
            c3x, c3y, c3z = _cross(wx, wy, wz, zx, zy, zz)
            acc_b[b, 0] += (c1x + c2x) * qd
            acc_b[b, 1] += (c1y + c2y) * qd
            acc_b[b, 2] += (c1z + c2z) * qd
            acc_b[b, 3] += c3x * qd
            acc_b[b, 4] += c3y * qd
            acc_b[b, 5] += c3z * qd
        elif with_motion:
            # a free flyer (child of the world): X v and X a of its own-frame v and a
            _free_flyer_motion(rot[b], dx, dy, dz, v[sample], iv, vel[b])
            _free_flyer_motion(rot[b], dx, dy, dz, a[sample], iv, acc_a[b])
            for r in range(6):
                acc_b[b, r] = 0.0


@numba.njit(cache=True)
def _free_flyer_motion(
    rot: np.ndarray, dx: float, dy: float, dz: float, local: np.ndarray, iv: int, out: np.ndarray
) -> None:
    """A free flyer's own-frame motion ``local[iv:iv+6]`` in world axes about the reference point.

    ``(R v + d × R w, R w)``, with R (3, 3) its rotation and d its origin from the reference
    point, m; into ``out`` (6,).
    """
    lx, ly, lz = local[iv], local[iv + 1], local[iv + 2]
    ax, ay, az = local[iv + 3], local[iv + 4], local[iv + 5]
    wx = rot[0, 0] * ax + rot[0, 1] * ay + rot[0, 2] * az
    wy = rot[1, 0] * ax + rot[1, 1] * ay + rot[1, 2] * az
    wz = rot[2, 0] * ax + rot[2, 1] * ay + rot[2, 2] * az
    cx, cy, cz = _cross(dx, dy, dz, wx, wy, wz)
    out[0] = rot[0, 0] * lx + rot[0, 1] * ly + rot[0, 2] * lz + cx
    out[1] = rot[1, 0] * lx + rot[1, 1] * ly + rot[1, 2] * lz + cy
    out[2] = rot[2, 0] * lx + rot[2, 1] * ly + rot[2, 2] * lz + cz
    out[3], out[4], out[5] = wx, wy, wz


@numba.njit(cache=True, inline="always")
def _inertia_times(
    mass: float,
    c: tuple[float, float, float],
    inertia: tuple[float, float, float, float, float, float],
    motion: np.ndarray,
) -> tuple[float, float, float, float, float, float]:
    """A body's spatial inertia times a spatial motion (6,): ``(f, n)``, N and N m.

    The inertia is the body's mass, kg, its centre of mass c from the reference point, m, and
    its rotational inertia about c in world axes, kg m^2, as ``(xx, xy, xz, yy, yz, zz)``:
    ``f = m (v + w × c)``, ``n = I_c w + c × f``.
    """
    i_xx, i_xy, i_xz, i_yy, i_yz, i_zz = inertia
    wx, wy, wz = motion[3], motion[4], motion[5]
    tx, ty, tz = _cross(wx, wy, wz, c[0], c[1], c[2])
    fx = mass * (motion[0] + tx)
    fy = mass * (motion[1] + ty)
    fz = mass * (motion[2] + tz)
    nx, ny, nz = _cross(c[0], c[1], c[2], fx, fy, fz)
    return (
        fx,
        fy,
        fz,
        nx + i_xx * wx + i_xy * wy + i_xz * wz,
        ny + i_xy * wx + i_yy * wy + i_yz * wz,
        nz + i_xz * wx + i_yz * wy + i_zz * wz,
    )


@numba.njit(cache=True, inline="always")
def _rotated_inertia(
    rot: np.ndarray, inertia: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """``R I R^T`` of a symmetric (3, 3) inertia, as ``(xx, xy, xz, yy, yz, zz)``, kg m^2."""
    # m = I R^T, column by column (the rows of R)
    m00 = inertia[0, 0] * rot[0, 0] + inertia[0, 1] * rot[0, 1] + inertia[0, 2] * rot[0, 2]
    m10 = inertia[1, 0] * rot[0, 0] + inertia[1, 1] * rot[0, 1] + inertia[1, 2] * rot[0, 2]
    m20 = inertia[2, 0] * rot[0, 0] + inertia[2, 1] * rot[0, 1] + inertia[2, 2] * rot[0, 2]
    m01 = inertia[0, 0] * rot[1, 0] + inertia[0, 1] * rot[1, 1] + inertia[0, 2] * rot[1, 2]
    m11 = inertia[1, 0] * rot[1, 0] + inertia[1, 1] * rot[1, 1] + inertia[1, 2] * rot[1, 2]
    m21 = inertia[2, 0] * rot[1, 0] + inertia[2, 1] * rot[1, 1] + inertia[2, 2] * rot[1, 2]
    m02 = inertia[0, 0] * rot[2, 0] + inertia[0, 1] * rot[2, 1] + inertia[0, 2] * rot[2, 2]
    m12 = inertia[1, 0] * rot[2, 0] + inertia[1, 1] * rot[2, 1] + inertia[1, 2] * rot[2, 2]
    m22 = inertia[2, 0] * rot[2, 0] + inertia[2, 1] * rot[2, 1] + inertia[2, 2] * rot[2, 2]
    return (
        rot[0, 0] * m00 + rot[0, 1] * m10 + rot[0, 2] * m20,
        rot[0, 0] * m01 + rot[0, 1] * m11 + rot[0, 2] * m21,
        rot[0, 0] * m02 + rot[0, 1] * m12 + rot[0, 2] * m22,
        rot[1, 0] * m01 + rot[1, 1] * m11 + rot[1, 2] * m21,
        rot[1, 0] * m02 + rot[1, 1] * m12 + rot[1, 2] * m22,
        rot[2, 0] * m02 + rot[2, 1] * m12 + rot[2, 2] * m22,
    )


@numba.njit(cache=True)
def _body_forces(
    mass: np.ndarray,
    lever: np.ndarray,
    inertia_com: np.ndarray,
    gravity_world: np.ndarray,
    rot: np.ndarray,
    pos: np.ndarray,
    with_motion: bool,
    vel: np.ndarray,
    acc_a: np.ndarray,
    acc_b: np.ndarray,
    force_a: np.ndarray,
    force_b: np.ndarray,
    force_g: np.ndarray,
    com: np.ndarray,
) -> None:
    """Each body's forces of the three channels, and the centre of mass of the bodies.

    Args:
        mass: body masses, kg, (nb,).
        lever: each body's centre of mass in its joint's frame, m, (nb, 3).
        inertia_com: its rotational inertia about that point, joint frame, kg m^2, (nb, 3, 3).
        gravity_world: gravity, m/s^2, world, (3,).
        rot: each joint frame's rotation in the world, (nb, 3, 3).
        pos: each joint frame's origin in the world, m, (nb, 3).
        with_motion: compute ``force_a`` and ``force_b`` (else only ``force_g``).
        vel: body velocities (:func:`_joint_motions`), (nb, 6).
        acc_a: body accelerations driven by qdd alone, (nb, 6).
        acc_b: body accelerations driven by the velocities alone, (nb, 6).
        force_a: out, ``I A_a`` (N, N m about the reference point, world axes), (nb, 6).
        force_b: out, ``I A_b + V ×* I V``, (nb, 6).
        force_g: out, ``I (-g, 0)``, (nb, 6).
        com: out, the centre of mass, m, world, (3,).
    """
    ref_x, ref_y, ref_z = pos[0, 0], pos[0, 1], pos[0, 2]
    gx, gy, gz = gravity_world[0], gravity_world[1], gravity_world[2]
    total, com_x, com_y, com_z = 0.0, 0.0, 0.0, 0.0
    for b in range(mass.shape[0]):
        m = mass[b]
        lx, ly, lz = lever[b, 0], lever[b, 1], lever[b, 2]
        cwx = pos[b, 0] + rot[b, 0, 0] * lx + rot[b, 0, 1] * ly + rot[b, 0, 2] * lz
        cwy = pos[b, 1] + rot[b, 1, 0] * lx + rot[b, 1, 1] * ly + rot[b, 1, 2] * lz
        cwz = pos[b, 2] + rot[b, 2, 0] * lx + rot[b, 2, 1] * ly + rot[b, 2, 2] * lz
        total += m
        com_x += m * cwx
        com_y += m * cwy
        com_z += m * cwz
        c = (cwx - ref_x, cwy - ref_y, cwz - ref_z)
        fx, fy, fz = -m * gx, -m * gy, -m * gz
        nx, ny, nz = _cross(c[0], c[1], c[2], fx, fy, fz)
        force_g[b, 0], force_g[b, 1], force_g[b, 2] = fx, fy, fz
        force_g[b, 3], force_g[b, 4], force_g[b, 5] = nx, ny, nz
        if not with_motion:
            continue
        inertia = _rotated_inertia(rot[b], inertia_com[b])
        f = _inertia_times(m, c, inertia, acc_a[b])
        for r in range(6):
            force_a[b, r] = f[r]
        hx, hy, hz, kx, ky, kz = _inertia_times(m, c, inertia, vel[b])
        f = _inertia_times(m, c, inertia, acc_b[b])
        # plus V ×* h, h = I V: (w × h_lin, v × h_lin + w × h_ang)
        vx, vy, vz = vel[b, 0], vel[b, 1], vel[b, 2]
        wx, wy, wz = vel[b, 3], vel[b, 4], vel[b, 5]
        c1x, c1y, c1z = _cross(wx, wy, wz, hx, hy, hz)
        c2x, c2y, c2z = _cross(vx, vy, vz, hx, hy, hz)
        c3x, c3y, c3z = _cross(wx, wy, wz, kx, ky, kz)
        force_b[b, 0] = f[0] + c1x
        force_b[b, 1] = f[1] + c1y
        force_b[b, 2] = f[2] + c1z
        force_b[b, 3] = f[3] + c2x + c3x
        force_b[b, 4] = f[4] + c2y + c3y
        force_b[b, 5] = f[5] + c2z + c3z
    com[0], com[1], com[2] = com_x / total, com_y / total, com_z / total


@numba.njit(cache=True)
def _joint_rows(
    sample: int,
    parent: np.ndarray,
    code: np.ndarray,
    idx_v: np.ndarray,
    rot: np.ndarray,
    pos: np.ndarray,
    subspace: np.ndarray,
    with_motion: bool,
    force_a: np.ndarray,
    force_b: np.ndarray,
    force_g: np.ndarray,
    inertial: np.ndarray,
    nonlinear: np.ndarray,
    gravity: np.ndarray,
    rnea: np.ndarray,
) -> None:
    """The backward pass: subtree forces, projected on each joint, into the sample's rows.

    The forces (nb, 6) are summed into the parents in place. A revolute joint's row is
    ``S · f``; a free flyer's six are the force in its own frame and the moment about its
    origin, ``R^T f`` and ``R^T (n - d × f)``.

    Args:
        sample: the sample's row in the outputs.
        parent: each joint's parent, -1 for the world, (nb,) int.
        code: each joint's code (revolute axis 0, 1, 2; -1 a free flyer), (nb,) int.
        idx_v: each joint's first velocity index, (nb,) int.
        rot: each joint frame's rotation in the world, (nb, 3, 3).
        pos: each joint frame's origin in the world, m, (nb, 3).
        subspace: each revolute joint's S, (nb, 6).
        with_motion: fill ``inertial``, ``nonlinear`` and ``rnea`` too (else only ``gravity``).
        force_a: the bodies' forces driven by qdd alone (:func:`_body_forces`), (nb, 6).
        force_b: those driven by the velocities alone, (nb, 6).
        force_g: those of gravity, (nb, 6).
        inertial: out, M qdd, (N, nv).
        nonlinear: out, H, (N, nv).
        gravity: out, G, (N, nv).
        rnea: out, M qdd + H + G, (N, nv).
    """
    ref_x, ref_y, ref_z = pos[0, 0], pos[0, 1], pos[0, 2]
    for b in range(parent.shape[0] - 1, -1, -1):
        iv = idx_v[b]
        if code[b] >= 0:
            tg = 0.0
            for r in range(6):
                tg += subspace[b, r] * force_g[b, r]
            gravity[sample, iv] = tg
            if with_motion:
                ta, tb = 0.0, 0.0
                for r in range(6):
                    ta += subspace[b, r] * force_a[b, r]
                    tb += subspace[b, r] * force_b[b, r]
                inertial[sample, iv] = ta
                nonlinear[sample, iv] = tb
                rnea[sample, iv] = ta + tb + tg
        else:
            d = (pos[b, 0] - ref_x, pos[b, 1] - ref_y, pos[b, 2] - ref_z)
            _free_flyer_rows(rot[b], d, force_g[b], gravity[sample], iv)
            if with_motion:
                _free_flyer_rows(rot[b], d, force_a[b], inertial[sample], iv)
                _free_flyer_rows(rot[b], d, force_b[b], nonlinear[sample], iv)
                for r in range(6):
                    rnea[sample, iv + r] = (
                        inertial[sample, iv + r]
                        + nonlinear[sample, iv + r]
                        + gravity[sample, iv + r]
                    )
        p = parent[b]
        if p >= 0:
            for r in range(6):
                force_g[p, r] += force_g[b, r]
            if with_motion:
                for r in range(6):
                    force_a[p, r] += force_a[b, r]
                    force_b[p, r] += force_b[b, r]


@numba.njit(cache=True)
def _free_flyer_rows(
    rot: np.ndarray,
    d: tuple[float, float, float],
    force: np.ndarray,
    out: np.ndarray,
    iv: int,
) -> None:
    """A world-axes force (6,) as a free flyer's rows ``out[iv:iv+6]``: own frame, its origin.

    ``R^T f`` and ``R^T (n - d × f)``, R (3, 3) the free flyer's rotation and d its origin
    from the reference point, m.
    """
    fx, fy, fz = force[0], force[1], force[2]
    cx, cy, cz = _cross(d[0], d[1], d[2], fx, fy, fz)
    nx, ny, nz = force[3] - cx, force[4] - cy, force[5] - cz
    for k in range(3):
        out[iv + k] = rot[0, k] * fx + rot[1, k] * fy + rot[2, k] * fz
        out[iv + 3 + k] = rot[0, k] * nx + rot[1, k] * ny + rot[2, k] * nz


@numba.njit(cache=True)
def dynamics_terms(
    parent: np.ndarray,
    code: np.ndarray,
    idx_q: np.ndarray,
    idx_v: np.ndarray,
    placement_rotation: np.ndarray,
    placement_translation: np.ndarray,
    placement_identity: np.ndarray,
    mass: np.ndarray,
    lever: np.ndarray,
    inertia_com: np.ndarray,
    gravity_world: np.ndarray,
    foot_body: np.ndarray,
    foot_offset: np.ndarray,
    chain_body: np.ndarray,
    flyer_body: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    with_motion: bool,
    inertial: np.ndarray,
    nonlinear: np.ndarray,
    gravity: np.ndarray,
    rnea: np.ndarray,
    feet: np.ndarray,
    com: np.ndarray,
    jac_joints: np.ndarray,
    jac_base: np.ndarray,
) -> None:
    """The dynamics terms and foot kinematics of N samples, into preallocated arrays.

    The tree: nb joints in Pinocchio's order (the world excluded), each with its parent, a
    code (axis 0, 1 or 2 of a revolute joint, -1 for a free flyer whose parent is
    the world), its placement in the parent's frame and its body's inertia.

    Args:
        parent: each joint's parent, -1 for the world, (nb,) int.
        code: each joint's code, (nb,) int.
        idx_q: each joint's first configuration index, (nb,) int.
        idx_v: each joint's first velocity index, (nb,) int.
        placement_rotation: rotation of each joint's frame in its parent's, (nb, 3, 3).
        placement_translation: its origin in the parent's frame, m, (nb, 3).
        placement_identity: whether that rotation is the identity, (nb,) bool.
        mass: body masses, kg, (nb,).
        lever: each body's centre of mass in its joint's frame, m, (nb, 3).
        inertia_com: its rotational inertia about that point, joint frame, kg m^2, (nb, 3, 3).
        gravity_world: gravity, m/s^2, world, (3,).
        foot_body: the joint each foot frame is attached to, -1 for the world, (n_legs,) int.
        foot_offset: the foot frame's origin in that joint's frame, m, (n_legs, 3).
        chain_body: the revolute joints of each leg's chain in block-column order, -1 padding,
            (n_legs, n_chain) int.
        flyer_body: the free flyer carrying each leg, -1 for none, (n_legs,) int.
        q: configurations (N, nq).
        v: velocities (N, nv), a free flyer's in its own frame.
        a: accelerations (N, nv).
        with_motion: compute M qdd, H and the sum too; else only G and the kinematics
            (``v``, ``a``, ``inertial``, ``nonlinear`` and ``rnea`` are not read or written).
        inertial: out, M qdd, (N, nv).
        nonlinear: out, H, (N, nv).
        gravity: out, G, (N, nv).
        rnea: out, M qdd + H + G, (N, nv).
        feet: out, foot positions, m, world, (N, n_legs, 3).
        com: out, centre of mass of the bodies, m, world, (N, 3).
        jac_joints: out, the foot Jacobians' chain columns, world axes, m/rad,
            (N, n_legs, 3, n_chain).
        jac_base: out, their free-flyer columns, (N, n_legs, 3, n_base), n_base = 6 or 0.
    """
    nb = parent.shape[0]
    rot = np.empty((nb, 3, 3))
    pos = np.empty((nb, 3))
    subspace = np.empty((nb, 6))
    vel = np.empty((nb, 6))
    acc_a = np.empty((nb, 6))
    acc_b = np.empty((nb, 6))
    force_a = np.empty((nb, 6))
    force_b = np.empty((nb, 6))
    force_g = np.empty((nb, 6))
    for sample in range(q.shape[0]):
        _place_bodies(
            parent,
            code,
            idx_q,
            placement_rotation,
            placement_translation,
            placement_identity,
            q[sample],
            rot,
            pos,
        )
        _feet_and_jacobians(
            sample,
            code,
            foot_body,
            foot_offset,
            chain_body,
            flyer_body,
            rot,
            pos,
            feet,
            jac_joints,
            jac_base,
        )
        _joint_motions(
            sample, parent, code, idx_v, rot, pos, v, a, with_motion, subspace, vel, acc_a, acc_b
        )
        _body_forces(
            mass,
            lever,
            inertia_com,
            gravity_world,
            rot,
            pos,
            with_motion,
            vel,
            acc_a,
            acc_b,
            force_a,
            force_b,
            force_g,
            com[sample],
        )
        _joint_rows(
            sample,
            parent,
            code,
            idx_v,
            rot,
            pos,
            subspace,
            with_motion,
            force_a,
            force_b,
            force_g,
            inertial,
            nonlinear,
            gravity,
            rnea,
        )


__all__ = ["dynamics_terms"]
