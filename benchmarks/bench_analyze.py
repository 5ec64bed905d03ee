"""The whole analysis against the baselines, over the same 600 states of the paper's tripod.

hexdyn's ``analyze`` plans the motion itself (the baselines get the planned states for free),
then computes every torque term, the foot forces and the stability margins. The baselines (see
``_baselines.py``) compute the torques and their terms from ``plan_motion``'s states; the
straightforward loop solves a friction-cone QP per sample with OSQP, the bare loop is only the
Pinocchio calls of any per-sample code.
"""

from __future__ import annotations

import numpy as np
import pytest

import hexdyn
from _baselines import bare_pinocchio_loop, straightforward_analysis

MODELS = ("paper", "qp", "whole-body")
RATES = (100.0, 1000.0)  # one tripod cycle: 600 and 6,000 samples


def test_bare_pinocchio_loop(measure, robot, motion):
    rnea = measure(
        "bare-loop",
        "baseline: bare Pinocchio loop, 600 samples",
        lambda: bare_pinocchio_loop(robot, motion.q, motion.v, motion.a, motion.contact),
        rounds=40,
        group="analysis-600",
    )
    assert rnea.shape == (600, robot.model.nv)


def test_straightforward_loop(measure, robot, motion, tripod_qp):
    out = measure(
        "straightforward",
        "baseline: straightforward loop (Pinocchio + OSQP), 600",
        lambda: straightforward_analysis(robot, motion.q, motion.v, motion.a, motion.contact),
        rounds=5,
        warmup=1,
        group="analysis-600",
    )
    # the same torques as hexdyn's, to OSQP's default tolerance
    np.testing.assert_allclose(out["M"], tripod_qp.tau_terms["M"], atol=1e-9)
    np.testing.assert_allclose(out["G"], tripod_qp.tau_terms["G"], atol=1e-9)
    np.testing.assert_allclose(out["forces"], tripod_qp.foot_forces, atol=0.05)
    np.testing.assert_allclose(out["tau"], tripod_qp.tau, atol=0.05)


@pytest.mark.parametrize("rate_hz", RATES, ids=lambda r: f"{r:g}Hz")
@pytest.mark.parametrize("force_model", MODELS)
def test_analyze(measure, robot, force_model, rate_hz):
    n = round(6.0 * rate_hz)
    result = measure(
        f"analyze[{force_model}-{rate_hz:g}]",
        f"hexdyn.analyze(tripod, {force_model}), {n:,} samples",
        lambda: hexdyn.analyze(robot, "tripod", force_model=force_model, rate_hz=rate_hz),
        rounds=30 if rate_hz < 500 else 20,
        group=f"analysis-{n}",
    )
    assert result.n_samples == n
    assert np.all(result.force_status == "optimal")
