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
from typing import Any

import pinocchio as pin

_LOCAL = threading.local()


def _kept(kind: str, model: pin.Model) -> Any:
    """What was kept for ``model`` under ``kind`` in the calling thread, or None."""
    cache: dict[int, tuple[weakref.ref, Any]] | None = getattr(_LOCAL, kind, None)
    entry = None if cache is None else cache.get(id(model))
    return entry[1] if entry is not None and entry[0]() is model else None


def _keep(kind: str, model: pin.Model, value: Any) -> None:
    """Keep ``value`` for ``model`` under ``kind`` in the calling thread, until it is dropped."""
    cache: dict[int, tuple[weakref.ref, Any]] | None = getattr(_LOCAL, kind, None)
    if cache is None:
        cache = {}
        setattr(_LOCAL, kind, cache)
    key = id(model)

    def forget(_ref: weakref.ref, key: int = key, cache: dict = cache) -> None:
        cache.pop(key, None)

    cache[key] = (weakref.ref(model, forget), value)


def pinocchio_data(model: pin.Model) -> pin.Data:
    """The ``pinocchio.Data`` of ``model`` for the calling thread."""
    sizes = (model.nframes, model.njoints)  # a Data is sized for its model's frames and joints
    kept = _kept("data", model)
    if kept is not None and kept[1] == sizes:
        data: pin.Data = kept[0]
        return data
    data = model.createData()
    _keep("data", model, (data, sizes))
    return data


def model_pool(model: pin.Model) -> pin.ModelPool:
    """The one-thread ``pinocchio.ModelPool`` of ``model`` for the calling thread's batches.

    A pool holds a copy of the model: one whose copy differs from ``model`` (an inertia or a
    placement edited in place since) is made again (the comparison costs ~15 us).
    """
    pool: pin.ModelPool | None = _kept("pools", model)
    if pool is None or pool.getModel(0) != model:
        pool = pin.ModelPool(model, 1)
        _keep("pools", model, pool)
    return pool


__all__ = ["model_pool", "pinocchio_data"]
