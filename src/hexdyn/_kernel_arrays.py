"""Checks at the boundary of the compiled kernels, shared by their wrappers.

The kernels (:mod:`hexdyn.dynamics_kernel`, :mod:`hexdyn.force_kernel`,
:mod:`hexdyn.torque_kernel`, :mod:`hexdyn.stability_kernel`) write into arrays they are given
and index them without bounds checks; their wrappers check what they are handed.
"""

from __future__ import annotations

import numpy as np

from hexdyn.errors import InputError


def check_output(out: np.ndarray, name: str) -> None:
    """InputError unless ``out`` is a writable C-contiguous float64 array.

    Args:
        out: the array a kernel will write into.
        name: its name in the message.
    """
    if not (
        isinstance(out, np.ndarray)
        and out.dtype == np.float64
        and out.flags.c_contiguous
        and out.flags.writeable
    ):
        raise InputError(f"{name} must be a writable C-contiguous float64 array")
