"""planner.timing: the lift-off release distance against an independent lumped-spring model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner import timing
from wbc.params import RobotParams


def _pad(base_yaw: float, q) -> np.ndarray:
    psi, th, e = base_yaw + q[0], q[1], q[2]
    return e * np.array([math.cos(th) * math.cos(psi), math.cos(th) * math.sin(psi), math.sin(th)])


def test_release_distance_is_the_normal_deflection_of_springs_in_series():
    """Push the pad with F n: the yaw and pitch springs turn by K^-1 J^T F n (J by finite differences
    of the forward map), the pad compresses by F / k_pad; the normal travel is what unloads it."""
    robot = RobotParams()
    rng = np.random.default_rng(7)
    for _ in range(40):
        yaw = rng.uniform(-math.pi, math.pi)
        q = np.array([rng.uniform(-1.0, 1.0), rng.uniform(-0.3, 1.2), rng.uniform(0.5, 10.0)])
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        force = rng.uniform(0.5, 10.0)
        h = 1e-6
        jac = np.stack([(_pad(yaw, q + h * np.eye(3)[j]) - _pad(yaw, q - h * np.eye(3)[j])) / (2 * h)
                        for j in range(2)], axis=1)
        turn = (jac.T @ (force * n)) / np.array([robot.yaw_stiffness, robot.pitch_stiffness])
        travel = float(n @ (jac @ turn)) + force / robot.pad_stiffness
        assert timing.release_distance(yaw, q, n, force, robot) == pytest.approx(travel, rel=1e-6)


def test_a_boom_pushing_along_its_axis_releases_only_the_pad():
    robot = RobotParams()
    q = [0.3, 0.4, 6.0]
    axis = _pad(0.2, q) / 6.0
    assert timing.release_distance(0.2, q, axis, 2.0, robot) == pytest.approx(2.0 / robot.pad_stiffness)


def test_the_lift_off_of_a_stroke_includes_its_release():
    robot = RobotParams()
    q0, q1 = [0.0, 0.9, 8.0], [0.0, 1.0, 9.5]
    base = timing.stance_times([(2.0, 0.05, q0, q1)], robot)[0]
    with_release = timing.stance_times([(2.0, 0.05, q0, q1, 0.4)], robot)[0]
    assert with_release - base == pytest.approx(0.4 / timing.LIFT_SPEED)
