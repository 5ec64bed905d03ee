"""The one owner of Pinocchio's scratch space follows its model when the model changes."""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin

import hexdyn
from hexdyn.dynamics import BATCH_MIN_SAMPLES, rnea_rows
from hexdyn.model.scratch import model_pool, pinocchio_data


def _states(model: pin.Model, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    q = np.array(
        [pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq)) for _ in range(n)]
    )
    return q, rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv))


def test_one_data_per_model_and_thread():
    model = hexdyn.load_robot().model
    assert pinocchio_data(model) is pinocchio_data(model)
    assert model_pool(model) is model_pool(model)


def test_batch_follows_a_model_edited_in_place():
    model = pin.Model(hexdyn.load_robot().model)
    q, v, a = _states(model, BATCH_MIN_SAMPLES + 4)
    rnea_rows(model, q, v, a)  # the pool now holds a copy of the model as it was
    model.inertias[2] = pin.Inertia(2.0, np.array([0.01, 0.02, 0.0]), np.diag([1e-3, 2e-3, 3e-3]))
    expected = np.array(
        [pin.rnea(model, model.createData(), *s) for s in zip(q, v, a, strict=True)]
    )
    np.testing.assert_allclose(rnea_rows(model, q, v, a), expected, rtol=0, atol=1e-12)


def test_data_is_remade_when_frames_are_added():
    model = pin.Model(hexdyn.load_robot().model)
    before = pinocchio_data(model)
    model.addFrame(pin.Frame("probe", 2, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    after = pinocchio_data(model)
    assert len(after.oMf) == model.nframes == len(before.oMf) + 1
    pin.framesForwardKinematics(model, after, pin.neutral(model))  # sized for every frame


def test_each_thread_has_its_own_data():
    model = hexdyn.load_robot().model
    mine = pinocchio_data(model)
    seen = []
    worker = threading.Thread(target=lambda: seen.append(pinocchio_data(model)))
    worker.start()
    worker.join()
    assert seen and seen[0] is not mine
    assert pinocchio_data(model) is mine
