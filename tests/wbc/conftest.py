"""Shared fixtures for the wbc tests."""

import numpy as np
import pytest

from wbc.params import RobotParams

LUNAR_G = 1.62  # [m/s^2]


@pytest.fixture
def robot() -> RobotParams:
    return RobotParams()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


def random_q(rng: np.random.Generator, robot: RobotParams, n: int) -> np.ndarray:
    """Random boom joints inside the limits, shape (n, 3)."""
    lo, hi = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    return lo + (hi - lo) * rng.random((n, 3))


def random_pose(rng: np.random.Generator, n: int) -> np.ndarray:
    """Random base poses (x, y, yaw), shape (n, 3)."""
    return np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-20, 20, n), rng.uniform(-np.pi, np.pi, n)])
