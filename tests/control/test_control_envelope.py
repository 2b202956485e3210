"""control.envelope: a measured map as "force control proven here", and the planner's FORCE bit."""

import math

import numpy as np
import pytest

from control.envelope import MAP_FORMAT, ForceEnvelope, build_map, cell_proven, predicted_after_contact
from control.errors import ControlError
from planner.reach import FORCE, ReachModel
from wbc.params import RobotParams

EXT, PITCH, TILT = (2.0, 5.0, 8.0), (-10.0, 10.0, 25.0, 50.0), (60.0, 90.0)


def _cell(e, p, t, d, ok=True, f=2.0, s=1.0, sweep=0.05):
    return {
        "cell": {"extension": e, "pitch": p, "tilt": t, "direction": d, "force": f, "stiffness_scale": s},
        "outcome": "done", "contact_losses": 0 if ok else 2, "first_touch_peak": f + 0.1,
        "rms_sweep": sweep, "rms_after_contact": 0.2, "after_seconds": 14.0, "sweep_seconds": 12.0,
        "settle_energy": 0.2**2 * 14.0 - sweep**2 * 12.0,
    }


def _map(bad=lambda e, p, t, d: False, forces=(2.0,), missing=()):
    cells = [_cell(e, p, t, d, not bad(e, p, t, d), f) for f in forces for e in EXT for p in PITCH
             for t in TILT for d in ("up", "down", "horizontal") if (e, p, t) not in missing]
    return ForceEnvelope(build_map(cells, RobotParams().to_scenario(), 1.62, None, 0.05))


def _oracle(env_bad, e, p, t, d, missing=()):
    """Brute force: the grid values around the point on each axis, every existing one good."""
    def around(axis, v):
        lo = max([a for a in axis if a <= v], default=None)
        hi = min([a for a in axis if a >= v], default=None)
        return None if lo is None or hi is None else {lo, hi}
    sets = [around(EXT, e), around(PITCH, p), around(TILT, t)]
    if any(s is None for s in sets):
        return False
    corners = [(a, b, c) for a in sets[0] for b in sets[1] for c in sets[2] if (a, b, c) not in missing]
    return bool(corners) and not any(env_bad(a, b, c, d) for a, b, c in corners)


def test_a_point_is_proven_only_when_every_measured_cell_around_it_is():
    rng = np.random.default_rng(0)
    missing = {(8.0, 50.0, 60.0), (2.0, -10.0, 90.0)}

    def bad(e, p, t, d):  # the sprag band, upward
        return d == "up" and e >= 5.0 and -10.0 <= p <= 10.0

    env = _map(bad, missing=missing)
    for _ in range(400):
        e, p, t = rng.uniform(1.0, 9.0), rng.uniform(-20.0, 60.0), rng.uniform(50.0, 95.0)
        d = rng.choice(["up", "down", "horizontal"])
        got = bool(env.proven(e, math.radians(p), math.radians(t), d, 2.0))
        assert got == _oracle(bad, e, p, t, d, missing), (e, p, t, d)


def test_forces_between_measured_ones_need_both_and_outside_nothing_is_proven():
    env = _map(lambda e, p, t, d: False, forces=(2.0, 5.0))
    q = (5.0, math.radians(10.0), math.radians(90.0), "down")
    assert env.proven(*q, 3.0) and env.proven(*q, 5.0)
    assert not env.proven(*q, 6.0) and not env.proven(*q, 1.0)
    env = ForceEnvelope(build_map(
        [_cell(e, p, t, d, not (f == 5.0 and e == 5.0), f) for f in (2.0, 5.0) for e in EXT for p in PITCH
         for t in TILT for d in ("up", "down", "horizontal")], RobotParams().to_scenario(), 1.62, None, 0.05))
    assert env.proven(*q, 2.0) and not env.proven(*q, 3.0)


def test_cell_judgement_and_the_after_contact_prediction():
    c = _cell(5.0, 10.0, 90.0, "up")
    assert cell_proven(c)  # the sweep's 0.05 N meets 0.1 N; the RMS after contact is not asked
    assert not cell_proven(c, length=0.0)  # ... the cell's own 0.2 N after contact does not
    # a 6 m stroke dilutes the same settle: sqrt((E_s + r_s^2 T) / (T_s + T)) with T = 120 s
    want = math.sqrt((0.2**2 * 14 - 0.05**2 * 12 + 0.05**2 * 120) / (2.0 + 120.0))
    assert predicted_after_contact(c, 6.0, 0.05) == pytest.approx(want)
    assert cell_proven(c, length=6.0) == (want <= 0.1)
    c["first_touch_peak"] = 2.6
    assert not cell_proven(c)
    with pytest.raises(ControlError):
        ForceEnvelope({"format": "nope"})
    assert MAP_FORMAT.startswith("lunarsweep")


def test_the_planner_sets_the_force_bit_where_the_envelope_does_not_prove_the_point():
    robot = RobotParams()
    env = _map(lambda e, p, t, d: d == "up" and e >= 5.0 and -10.0 <= p <= 10.0)
    base = np.zeros(3)
    pivot = np.asarray(robot.mount)

    def point(e, p):
        return pivot + e * np.array([math.cos(math.radians(p)), 0.0, math.sin(math.radians(p))])

    n = np.array([-1.0, 0.0, 0.0])  # a vertical face looking back at the rover
    pts = np.array([point(6.0, 0.0), point(6.0, 30.0), point(3.0, 0.0)])
    slope = ReachModel(robot, 1.62, 2.0, envelope=env, stroke_axis="slope").check(base, pts, n)
    assert [bool(c & FORCE) for c in slope] == [True, False, True]  # 3 m is between 2 m and the bad 5 m
    horizontal = ReachModel(robot, 1.62, 2.0, envelope=env, stroke_axis="horizontal").check(base, pts, n)
    assert not any(c & FORCE for c in horizontal)
    ref = ReachModel(robot, 1.62, 2.0, envelope=env, stroke_axis="slope").check_reference(base, pts, n)
    np.testing.assert_array_equal(ref & FORCE, slope & FORCE)
    # the text names where
    text = ReachModel(robot, 1.62, 2.0, envelope=env, stroke_axis="slope").force_text(base, pts[:1], n)
    assert text == "force control not proven at 6.0 m and 0 deg pitch"
    # a robot the map was not measured with: no veto
    other = robot.replace(pitch_stiffness=400.0)
    assert not any(c & FORCE for c in ReachModel(other, 1.62, 2.0, envelope=env).check(base, pts, n))
