"""Torque queries: one state, and a batch of 600, against the raw Pinocchio calls they need."""

from __future__ import annotations

import numpy as np
import pytest

import hexdyn
from _baselines import raw_torque_batch, raw_torque_query

SAMPLE = 150  # a state in the middle of the first half cycle: three feet down, body moving


@pytest.fixture(scope="module")
def states(robot, tripod_qp):
    return tripod_qp.q, tripod_qp.v, tripod_qp.a, tripod_qp.foot_forces


@pytest.fixture(scope="module")
def raw(robot):
    model = robot.model
    return (
        model,
        model.createData(),
        [leg.foot_frame_id for leg in robot.legs],
        (robot.idx_v_joints),
    )


def test_one_torque_query(measure, robot, states, raw):
    q, v, a, f = (x[SAMPLE] for x in states)
    tau, terms = measure(
        "joint-torques-one",
        "hexdyn.joint_torques, one state",
        lambda: hexdyn.joint_torques(robot, q, v, a, f),
        rounds=3000,
        warmup=50,
        group="torque-query",
    )
    expected = raw_torque_query(*raw, q, v, a, f)
    np.testing.assert_allclose(tau, expected["tau"], atol=1e-9)
    for key in ("M", "H", "G", "F"):
        np.testing.assert_allclose(terms[key], expected[key], atol=1e-9)


def test_one_torque_query_raw_pinocchio(measure, states, raw):
    q, v, a, f = (x[SAMPLE] for x in states)
    measure(
        "raw-torque-one",
        "baseline: raw Pinocchio calls of one torque query",
        lambda: raw_torque_query(*raw, q, v, a, f),
        rounds=3000,
        warmup=50,
        group="torque-query",
    )


def test_600_torque_queries(measure, robot, states, raw):
    q, v, a, f = states
    tau, _ = measure(
        "joint-torques-600",
        "hexdyn.joint_torques, a batch of 600 states",
        lambda: hexdyn.joint_torques(robot, q, v, a, f),
        rounds=40,
        group="torque-batch",
    )
    np.testing.assert_allclose(tau, raw_torque_batch(*raw, q, v, a, f), atol=1e-9)


def test_600_torque_queries_raw_pinocchio(measure, states, raw):
    q, v, a, f = states
    measure(
        "raw-torque-600",
        "baseline: raw Pinocchio calls, 600 states in a loop",
        lambda: raw_torque_batch(*raw, q, v, a, f),
        rounds=20,
        group="torque-batch",
    )
