"""Shared fixtures: the default robot is loaded once per session."""

from __future__ import annotations

import numpy as np
import pytest

from hexdyn.kinematics import leg_kinematics
from hexdyn.model import load_robot


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(scope="session")
def kinematics(robot):
    return leg_kinematics(robot)


@pytest.fixture()
def rng():
    return np.random.default_rng(42)
