"""Compiled products of the joint-torque stage: ``J^T f`` over the feet and the torque split.

Both loops run sample by sample in compiled code (numba, compiled on first use and cached on
disk):

* :func:`add_transpose_times`: the generalized force ``sum over legs of J_leg^T f_leg`` of the
  foot forces, from the nonzero columns of the foot Jacobians
  (:class:`hexdyn.dynamics.FootJacobianBlocks`);
* :func:`split_torques`: the joint torques ``M qdd + H + G - J^T f`` and their parts in the
  leg-joint rows, and the base residual in the base rows.

Both wrappers convert their inputs to C-contiguous float64 (int64 for indices) arrays, so that
each kernel has one compiled variant and computes in double precision, and check the shapes
the kernels read, and that the v indices given lie within the arrays (an index out of range
would read or write outside them).
"""

from __future__ import annotations

import numba
import numpy as np

from hexdyn._kernel_arrays import check_output
from hexdyn.errors import InputError


def _check_indices(function: str, name: str, indices: np.ndarray, low: int, high: int) -> None:
    """InputError unless every entry of the int array ``indices`` lies in ``[low, high)``.

    Args:
        function: the checking function, for the message.
        name: the name of ``indices``, for the message.
        indices: int array of any shape (a few entries: checked in O(size)).
        low: the smallest valid index.
        high: one past the largest valid index.
    """
    if indices.size and (indices.min() < low or indices.max() >= high):
        where = tuple(int(i) for i in np.argwhere((indices < low) | (indices >= high))[0])
        at = where[0] if len(where) == 1 else where
        raise InputError(
            f"{function}: {name} must lie in [{low}, {high}), v indices of the (N, {high}) "
            f"arrays, got {indices[where]} at index {at}; pass v indices of the robot's model "
            f"(nv = {high})"
        )


@numba.njit(cache=True)
def _add_transpose_times_kernel(  # pragma: no cover - compiled; tested through add_transpose_times
    blocks: np.ndarray, columns: np.ndarray, forces: np.ndarray, out: np.ndarray
) -> None:
    n, n_legs, _, n_columns = blocks.shape
    for s in range(n):
        for leg in range(n_legs):
            f0, f1, f2 = forces[s, leg, 0], forces[s, leg, 1], forces[s, leg, 2]
            for c in range(n_columns):
                iv = columns[leg, c]
                if iv < 0:
                    continue
                out[s, iv] += (blocks[s, leg, 0, c] * f0 + blocks[s, leg, 1, c] * f1) + blocks[
                    s, leg, 2, c
                ] * f2


def add_transpose_times(
    blocks: np.ndarray,
    columns: np.ndarray,
    foot_forces: np.ndarray,
    out: np.ndarray,
) -> None:
    """Add ``J_leg^T f_leg`` of every leg to a generalized force, in place.

    The inputs are converted to C-contiguous float64 (int64 for ``columns``) arrays, so that
    one compiled variant serves every caller, and their shapes and the column indices are
    checked.

    Args:
        blocks: (N, n_legs, 3, c) the Jacobian columns of each leg (m/rad or dimensionless).
        columns: (n_legs, c) int, the v index of each column, -1 for a padding column.
        foot_forces: (N, n_legs, 3) foot forces, N, world frame.
        out: (N, nv) C-contiguous float64 generalized forces, added to.

    Raises:
        InputError: the shapes do not agree, a column index is not in ``[-1, nv)``, or
            ``out`` is not a writable C-contiguous float64 array.
    """
    blocks = np.ascontiguousarray(blocks, dtype=float)
    columns = np.ascontiguousarray(columns, dtype=np.int64)
    forces = np.ascontiguousarray(foot_forces, dtype=float)
    check_output(out, "out")
    n, n_legs = blocks.shape[:2] if blocks.ndim == 4 else (-1, -1)
    if (
        blocks.ndim != 4
        or blocks.shape[2] != 3
        or columns.shape != (n_legs, blocks.shape[3])
        or forces.shape != (n, n_legs, 3)
        or out.ndim != 2
        or out.shape[0] != n
    ):
        raise InputError(
            "add_transpose_times: blocks (N, n_legs, 3, c), columns (n_legs, c), foot_forces "
            f"(N, n_legs, 3) and out (N, nv) must agree, got {blocks.shape}, {columns.shape}, "
            f"{forces.shape} and {out.shape}"
        )
    _check_indices("add_transpose_times", "columns", columns, -1, out.shape[1])
    _add_transpose_times_kernel(blocks, columns, forces, out)


@numba.njit(cache=True)
def _split_kernel(  # pragma: no cover - compiled; tested through split_torques
    inertial: np.ndarray,
    nonlinear: np.ndarray,
    gravity: np.ndarray,
    contact: np.ndarray,
    joints: np.ndarray,
    base: np.ndarray,
    tau: np.ndarray,
    part_m: np.ndarray,
    part_h: np.ndarray,
    part_g: np.ndarray,
    part_f: np.ndarray,
    base_residual: np.ndarray,
) -> None:
    n = inertial.shape[0]
    for s in range(n):
        for j in range(joints.shape[0]):
            iv = joints[j]
            m = inertial[s, iv]
            h = nonlinear[s, iv]
            g = gravity[s, iv]
            f = -contact[s, iv]
            part_m[s, j] = m
            part_h[s, j] = h
            part_g[s, j] = g
            part_f[s, j] = f
            tau[s, j] = ((m + h) + g) + f
        for b in range(base.shape[0]):
            iv = base[b]
            base_residual[s, b] = ((inertial[s, iv] + nonlinear[s, iv]) + gravity[s, iv]) - contact[
                s, iv
            ]


def split_torques(
    inertial: np.ndarray,
    nonlinear: np.ndarray,
    gravity: np.ndarray,
    contact: np.ndarray,
    joints: np.ndarray,
    base: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The joint torques and their parts, and the base residual, of N states.

    Args:
        inertial: (N, nv) ``M(q) qdd``, N and N·m.
        nonlinear: (N, nv) Coriolis and centrifugal terms.
        gravity: (N, nv) gravity terms.
        contact: (N, nv) ``J^T f`` of the foot forces.
        joints: (n_joints,) int, the v index of each leg joint.
        base: (n_base,) int, the v indices of the floating base (may be empty).

    Returns:
        ``tau``, ``M``, ``H``, ``G``, ``F`` (each (N, n_joints), N·m; ``F = -J^T f``,
        ``tau = M + H + G + F``) and the base residual ``M + H + G - J^T f`` in the base rows,
        (N, n_base).

    Raises:
        InputError: the four terms are not arrays of one (N, nv) shape, or the indices are
            not 1-D or not in ``[0, nv)``.
    """
    inertial, nonlinear, gravity, contact = terms = [
        np.ascontiguousarray(x, dtype=float) for x in (inertial, nonlinear, gravity, contact)
    ]
    joints, base = rows = [np.ascontiguousarray(x, dtype=np.int64) for x in (joints, base)]
    shape = terms[0].shape
    if len(shape) != 2 or any(x.shape != shape for x in terms) or any(x.ndim != 1 for x in rows):
        raise InputError(
            "split_torques: inertial, nonlinear, gravity and contact must all be (N, nv), "
            f"joints and base 1-D, got {[x.shape for x in terms]} and {[x.shape for x in rows]}"
        )
    for name, indices in (("joints", joints), ("base", base)):
        _check_indices("split_torques", name, indices, 0, shape[1])
    n = shape[0]
    n_joints, n_base = len(joints), len(base)
    tau, part_m, part_h, part_g, part_f = (np.empty((n, n_joints)) for _ in range(5))
    base_residual = np.empty((n, n_base))
    _split_kernel(
        inertial,
        nonlinear,
        gravity,
        contact,
        joints,
        base,
        tau,
        part_m,
        part_h,
        part_g,
        part_f,
        base_residual,
    )
    return tau, part_m, part_h, part_g, part_f, base_residual


__all__ = ["add_transpose_times", "split_torques"]
