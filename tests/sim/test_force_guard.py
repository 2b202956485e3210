"""sim.force_guard, sim.stow_guard, sim.verdict: the executive's guards on models written here.

``free_the_pad`` runs against a stand-in executive: the boom is rigid (the pad is the forward
kinematics of the joints it is given), a face is a plane the pad presses into with a stiffness of the
test's choosing (not the controller's), and the sensor may carry an offset. So the back-off is judged
from the physics of the stand-in, not from the code's own model of the boom.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.force_guard import (
    BUMP_SAMPLES,
    BumpDetector,
    ForceZero,
    bump_threshold,
    free_the_pad,
    release_distance,
)
from sim.sensors import Readings
from sim.stow_guard import STOW_TOL, boom_stowed
from sim.verdict import collision_failures, safety_failures
from wbc.kinematics import forward
from wbc.params import RobotParams

DT = 0.002


def _readings(t, f3, q=(0.0, 0.3, 5.0), base=(0.0, 0.0, 0.0), tip=None):
    f3 = None if f3 is None else np.asarray(f3, dtype=float)
    return Readings(
        t,
        None if f3 is None else 0.0,
        0.0,
        f3,
        None if tip is None else np.asarray(tip, dtype=float),
        t,
        tip is not None,
        np.asarray(q, float),
        np.asarray(base, float),
    )


def test_a_bump_needs_three_fresh_readings_above_the_threshold_after_the_pad_weight():
    weight_z = -0.02 * 1.62
    det = BumpDetector(0.3, weight_z)
    t = 0.0
    # the pad's own weight alone, and a push just under the threshold: never
    for _ in range(50):
        t += DT
        assert det(_readings(t, (0.0, 0.0, weight_z))) is None
        assert det(_readings(t + DT / 2, (0.29, 0.0, weight_z))) is None
    # above it: the third fresh reading trips; a repeated (stale) reading does not count
    hits = []
    for k in range(BUMP_SAMPLES + 1):
        t += DT
        r = _readings(t, (0.0, 0.31, weight_z))
        hits.append(det(r))
        assert det(r) is None or k >= BUMP_SAMPLES - 1  # the same reading again changes nothing
    assert hits[: BUMP_SAMPLES - 1] == [None] * (BUMP_SAMPLES - 1)
    assert hits[BUMP_SAMPLES - 1] == pytest.approx(0.31)
    assert det(_readings(t + DT, None)) is None  # a dropout is no reading
    assert bump_threshold(1.0, 0.05) == pytest.approx(0.3) and bump_threshold(0.5, 0.1) == pytest.approx(0.6)


def test_the_zero_comes_off_the_three_axis_and_the_normal_readings():
    z = ForceZero()
    r = Readings(1.0, 2.0, 0.0, np.array([0.1, -0.2, 2.0]), None, math.nan, False, np.zeros(3), np.zeros(3))
    assert z.correct(r, np.array([0.0, 0.0, 1.0])) is r  # nothing to take off
    z.add(np.array([0.0, 0.5, 1.0]))
    c = z.correct(r, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(c.wrist_force, [0.1, -0.7, 1.0])
    assert c.force == pytest.approx(1.0)  # 2.0 - offset . n


class StandIn:
    """A rigid boom pressing on a wall ``x = wall`` (outward normal -x) with ``k`` [N/m]; the sensor
    reads the wall's force on the pad plus ``offset``; a camera sees the pad exactly, every 0.1 s.
    ``stuck``: something holds the boom, the pad stays where it is whatever the joints do."""

    def __init__(self, robot, q, wall, k, offset=(0.0, 0.0, 0.0), stuck=False):
        self.stuck = stuck
        self.robot, self.dt, self.wall, self.k = robot, DT, wall, k
        self.offset = np.asarray(offset, dtype=float)
        self.q = np.asarray(q, dtype=float)
        self.q0 = self.q.copy()
        self.t = 0.0
        self.events: list[tuple[str, str]] = []
        self.readings = self._read()

    def pad(self):
        return forward(np.zeros(3), self.q0 if self.stuck else self.q, self.robot)

    def push(self):
        pen = self.pad()[0] - self.wall
        return np.array([-self.k * max(pen, 0.0), 0.0, 0.0])

    def _read(self):
        frame = round(self.t / DT) % 50 == 0
        f3 = self.push() + self.offset + np.array([0.0, 0.0, -0.02 * 1.62])
        return _readings(self.t, f3, q=self.q, tip=self.pad() if frame else None)

    def step_boom(self, phase, qdot):
        self.q = np.clip(
            self.q + DT * np.asarray(qdot, dtype=float), self.robot.joint_lower, self.robot.joint_upper
        )
        self.t += DT
        self.readings = self._read()
        return self.readings

    def event(self, name, detail=""):
        self.events.append((name, detail))


def _pressed(robot, k, force, offset=(0.0, 0.0, 0.0), stuck=False):
    q = np.array([0.0, 0.4, 9.0])
    wall = float(forward(np.zeros(3), q, robot)[0]) - force / k  # pressed in by F / k
    return StandIn(robot, q, wall, k, offset, stuck)


def _free(ex, robot, normal=(-1.0, 0.0, 0.0)):
    zero = ForceZero()
    ok = free_the_pad(ex, "move", zero, robot, 0.3, -0.02 * 1.62, np.asarray(normal, dtype=float))
    return ok, zero


@pytest.mark.parametrize("force", [0.9, 3.0])
def test_a_pad_pressed_by_a_soft_boom_backs_off_along_the_normal_until_free(force):
    """A 9 m boom as soft as the controller believes (k_eq from its springs): the pad backs off along the
    face normal until the wall lets go, then on in free air, and the zero stays at nothing."""
    robot = RobotParams()
    base_q = np.array([0.0, 0.4, 9.0])
    k = 1.0 / release_distance(1.0, np.array([-1.0, 0.0, 0.0]), 0.0, base_q, robot)  # [N/m]
    ex = _pressed(robot, k, force)
    ok, zero = _free(ex, robot)
    assert ok
    gap = ex.wall - ex.pad()[0]
    assert 0.05 < gap < 0.3  # off the wall by about the margin, not far beyond
    assert np.linalg.norm(ex.push()) == 0.0
    assert np.linalg.norm(zero.offset) < 0.01
    assert ex.pad()[1] == pytest.approx(0.0, abs=1e-6)  # straight back along the normal


def test_a_push_that_stays_while_backing_off_is_the_sensors_offset():
    robot = RobotParams()
    ex = _pressed(robot, 1000.0, 0.0, offset=(0.0, 0.0, 1.0))  # touching nothing; the sensor reads 1 N up
    ok, zero = _free(ex, robot)
    assert ok and any(name == "rezero" for name, _ in ex.events)
    np.testing.assert_allclose(zero.offset, (0.0, 0.0, 1.0), atol=1e-6)


def test_a_push_that_stays_because_the_boom_is_held_is_not_taken_for_an_offset():
    """The boom is held by something else (the pad does not follow the joints): the push stays as in
    the offset case, but the camera sees the pad not move: held, nothing zeroed."""
    robot = RobotParams()
    ex = _pressed(robot, 1000.0, 1.5, stuck=True)
    ok, zero = _free(ex, robot)
    assert not ok and not any(name == "rezero" for name, _ in ex.events)
    assert np.linalg.norm(zero.offset) == 0.0


def test_a_pad_held_beyond_the_longest_back_off_is_reported_held():
    """The wall is four times softer than the controller's boom: the push halves over the back-off the
    controller allows, the pad is still pressed: False (the caller gives up)."""
    robot = RobotParams()
    base_q = np.array([0.0, 0.4, 9.0])
    k = 0.25 / release_distance(1.0, np.array([-1.0, 0.0, 0.0]), 0.0, base_q, robot)
    ex = _pressed(robot, k, 3.0)
    ok, _ = _free(ex, robot)
    assert not ok and np.linalg.norm(ex.push()) > 0.3


def test_the_stowed_boom_is_read_within_the_tolerances():
    robot = RobotParams()
    lo = robot.extension_limits[0]
    ty, tp, te = STOW_TOL
    assert boom_stowed((0.0, 0.0, lo), robot)
    assert boom_stowed((ty * 0.99, -tp * 0.99, lo + te * 0.99), robot)
    for q in ((ty * 1.01, 0.0, lo), (0.0, tp * 1.01, lo), (0.0, 0.0, lo + te * 1.01), (0.0, 0.3, 9.45)):
        assert not boom_stowed(q, robot), q


def test_the_verdict_lists_each_collision_and_every_failure():
    m = {
        "tipped": False,
        "max_force": 2.0,
        "max_wrist_force": 16.3,
        "min_wheel_load": 0.0,
        "collision_count": 1,
        "aborted": None,
        "collisions": [
            {
                "t": 12.0,
                "phase": "drive",
                "stroke": None,
                "part": "boom",
                "solid": "panel A",
                "depth": 0.004,
                "force": 3.0,
            }
        ],
    }
    lines = collision_failures(m)
    assert (
        len(lines) == 1
        and "boom touched panel A" in lines[0]
        and "4.0 mm" in lines[0]
        and "drive" in lines[0]
    )
    assert safety_failures(m, 10.0) == ["wrist_force_over_limit", "wheel_load_zero", "collision"]
    assert collision_failures(m | {"collisions": [], "collision_count": 0}) == []
    with pytest.raises(KeyError):
        collision_failures({})
