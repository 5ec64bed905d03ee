"""The one owner of Pinocchio's scratch space: a ``pinocchio.Data`` (and a ``ModelPool``) per model.

A ``pinocchio.Data`` holds the intermediate results of Pinocchio's algorithms (placements,
spatial velocities, Jacobians); creating one costs as much as a dozen inverse-dynamics passes of
a hexapod. Every part of hexdyn that calls Pinocchio takes its ``Data`` from
:func:`pinocchio_data`: one per model and thread, made on first use and dropped with the model.
A ``Data`` whose sizes no longer match its model (frames added since) is made anew, and a
pool whose copy of the model differs from it (edited in place) is made again.

What a caller reads from the ``Data`` (``data.oMf[i]``, ``data.com[0]``) is valid until the next
Pinocchio call on the same model in the same thread: copy what must outlive it.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable
from typing import Any, TypeVar

import pinocchio as pin

_T = TypeVar("_T")
_LOCAL = threading.local()
_NONE: dict[int, tuple[weakref.ref, Any]] = {}


def _remembered(
    kind: str, model: pin.Model, make: Callable[[], _T], stale: Callable[[_T], bool]
) -> _T:
    """``make()``, kept per model, thread and ``kind`` until the model is dropped.

    A kept value for which ``stale(value)`` is true is made again.
    """
    cache: dict[int, tuple[weakref.ref, Any]] | None = getattr(_LOCAL, kind, None)
    if cache is None:
        cache = {}
        setattr(_LOCAL, kind, cache)
    key = id(model)
    entry = cache.get(key)
    if entry is not None and entry[0]() is model and not stale(entry[1]):
        kept: _T = entry[1]
        return kept
    value = make()

    def forget(_ref: weakref.ref, key: int = key, cache: dict = cache) -> None:
        cache.pop(key, None)

    cache[key] = (weakref.ref(model, forget), value)
    return value


def pinocchio_data(model: pin.Model) -> pin.Data:
    """The ``pinocchio.Data`` of ``model`` for the calling thread."""
    sizes = (model.nframes, model.njoints)  # a Data is sized for its model's frames and joints
    entry = getattr(_LOCAL, "data", _NONE).get(id(model))  # the path of every torque query
    if entry is not None and entry[0]() is model and entry[1][1] == sizes:
        kept: pin.Data = entry[1][0]
        return kept
    data: pin.Data
    data, _ = _remembered(
        "data", model, lambda: (model.createData(), sizes), lambda kept: kept[1] != sizes
    )
    return data


def model_pool(model: pin.Model) -> pin.ModelPool:
    """The one-thread ``pinocchio.ModelPool`` of ``model`` for the calling thread's batches.

    A pool holds a copy of the model: one whose copy differs from ``model`` (an inertia or a
    placement edited in place since) is made again (the comparison costs ~15 us).
    """
    return _remembered(
        "pools", model, lambda: pin.ModelPool(model, 1), lambda pool: pool.getModel(0) != model
    )


__all__ = ["model_pool", "pinocchio_data"]
