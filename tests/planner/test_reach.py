"""The fused reachability check agrees with the shared kinematics and stability functions."""

from __future__ import annotations

import numpy as np
import pytest

from planner.reach import ALIGN, EXT_MAX, ReachModel
from wbc.kinematics import alignment_angle, forward, inverse, within_limits
from wbc.params import RobotParams
from wbc.stability import stability_margin


def _random_case(rng, n):
    base = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-7, 7, n)])
    pts = np.column_stack([rng.uniform(-9, 9, n), rng.uniform(-9, 9, n), rng.uniform(0, 11, n)])
    a, t = rng.uniform(-np.pi, np.pi, n), rng.uniform(0, np.pi / 2, n)
    nrm = np.column_stack([np.cos(a) * np.sin(t), np.sin(a) * np.sin(t), np.cos(t)])
    return base, pts, nrm


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("force", [0.0, 2.0, 9.0])
def test_fast_check_equals_reference(seed, force):
    rng = np.random.default_rng(seed)
    robot = RobotParams(mass=60.0 + 40 * rng.random(), mount=(0.3, 0.1 * rng.standard_normal(), 1.5))
    model = ReachModel(robot, 1.62, force)
    base, pts, nrm = _random_case(rng, 50_000)
    c1, m1 = model.check(base, pts, nrm, with_margin=True)
    c2, m2 = model.check_reference(base, pts, nrm, with_margin=True)
    assert np.array_equal(c1, c2)
    ok = c1 == 0
    assert ok.sum() > 100  # the sample exercises reachable points too
    assert np.allclose(m1[ok], m2[ok], atol=1e-12)


def test_reachable_points_satisfy_every_constraint():
    rng = np.random.default_rng(7)
    robot = RobotParams()
    model = ReachModel(robot, 1.62, 2.0)
    base, pts, nrm = _random_case(rng, 100_000)
    ok = model.check(base, pts, nrm) == 0
    q = inverse(base[ok], pts[ok], robot)
    assert np.allclose(forward(base[ok], q, robot), pts[ok], atol=1e-9)
    assert within_limits(q, robot).all()
    assert np.all(alignment_angle(base[ok], q, nrm[ok]) <= robot.wrist_alignment)
    m = stability_margin(base[ok, 2], q, nrm[ok], 2.0, robot, 1.62)
    assert np.all(m >= robot.stability_margin)
    m0 = stability_margin(base[ok, 2], q, nrm[ok], 0.0, robot, 1.62)
    assert np.all(m0 >= robot.stability_margin)


def test_failure_bits_name_the_constraint():
    robot = RobotParams()
    model = ReachModel(robot, 1.62, 2.0)
    base = np.zeros(3)
    pivot = np.array([0.3, 0.0, 1.5])
    far = pivot + np.array([10.5, 0.0, 0.0])
    assert model.check(base, far, np.array([-1.0, 0.0, 0.0])) & EXT_MAX
    side = pivot + np.array([3.0, 0.0, 0.0])
    assert model.check(base, side, np.array([0.0, -1.0, 0.0])) & ALIGN  # face seen edge-on
    assert model.check(base, side, np.array([-1.0, 0.0, 0.0])) == 0
