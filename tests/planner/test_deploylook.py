"""The look before the first deploy (planner.deploylook), checked with the physics and the spec's solids.

Oracle, independent of the planner's sag and collision code: the lumped boom's static sag solved here
by bisection (``k delta = g A(e) cos(theta_s - delta)``, ``A = rho e^2/2 + m_t e``), the boom the
straight segment from the pivot at the sagged angles, its distance to the spec's solids rebuilt from
the scenario document (tests/planner/spec_clearance.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from spec_checker import faces_of
from spec_clearance import site_solids

from planner import timing
from planner.boompath import boom_waypoints
from planner.deploylook import SOFTEST, look_prefix
from planner.scenario import load_scenario
from wbc.kinematics import forward

ROOT = Path(__file__).resolve().parents[2]
VSAT = ROOT / "tests" / "mission" / "scenarios" / "vsat_strip.yaml"
BENCH = ROOT / "scenarios" / "benchtop.yaml"


def _sagged(q_servo, robot, g, scale):
    """Actual joints of servo joints for a boom ``scale`` times as compliant (bisection on the statics)."""
    e = q_servo[2]
    a = robot.linear_density * e * e / 2 + robot.tip_mass * e
    k = robot.pitch_stiffness / scale
    lo, hi = 0.0, math.pi / 2
    for _ in range(60):  # f(d) = k d - g A cos(theta_s - d) is increasing in d on [0, pi/2]
        d = 0.5 * (lo + hi)
        if k * d - g * a * math.cos(q_servo[1] - d) > 0:
            hi = d
        else:
            lo = d
    return np.array([q_servo[0], q_servo[1] - 0.5 * (lo + hi), e])


def _boom_gap(sc, doc, base, q_servo, scale) -> float:
    """Smallest distance [m] of the boom's axis (pivot to pad) to any solid, minus the boom radius."""
    q = _sagged(q_servo, sc.robot, sc.site.gravity, scale)
    tip = forward(base, q, sc.robot)
    piv = forward(base, np.array([q[0], q[1], 0.0]), sc.robot)
    pts = piv + np.linspace(0.0, 1.0, 200)[:, None] * (tip - piv)
    solids = site_solids(doc, faces_of(doc))
    return min(float(s.distance(pts, upto=1.0).min()) for s in solids) - sc.robot.boom_radius


def _route_samples(q0, route, step=0.01):
    out, a = [], np.asarray(q0, float)
    for b in route:
        b = np.asarray(b, float)
        n = max(2, int(np.abs(b - a).max() / step) + 1)
        out += [a + f * (b - a) for f in np.linspace(0.0, 1.0, n)]
        a = b
    return out


@pytest.fixture(scope="module")
def vsat():
    sc = load_scenario(VSAT)
    doc = yaml.safe_load(VSAT.read_text())
    base = np.array([2.4, 0.12, 0.01])  # where the plan's stance is (a few metres before the strip)
    q_to = np.array([-0.0342, 0.9625, 7.9326])  # the first stroke's standoff (servo joints)
    route = boom_waypoints(base, timing.stow_q(sc.robot), q_to, sc)
    return sc, doc, base, route


def test_the_look_is_taken_where_the_soft_boom_is_still_clear_and_the_route_is_not(vsat):
    sc, doc, base, route = vsat
    stow = timing.stow_q(sc.robot)
    prefix = look_prefix(base, stow, route, sc)
    assert prefix is not None
    c = sc.mission.clearance
    # the route as planned: clear for the nominal boom, not for one twice as compliant
    full = _route_samples(stow, route)
    assert min(_boom_gap(sc, doc, base, q, 1.0) for q in full) > 0.0
    assert min(_boom_gap(sc, doc, base, q, SOFTEST) for q in full) < c
    # up to the look: clear for both (the sampling of the checker allows half its 5 cm step)
    for q in _route_samples(stow, prefix):
        for scale in (1.0, SOFTEST):
            assert _boom_gap(sc, doc, base, q, scale) >= c - 0.025, (q, scale)
    # the look is taken high enough to see the sag: the extension is most of the target's
    assert prefix[-1][2] >= 0.5 * route[-1][2]


def test_no_look_where_the_soft_boom_follows_the_route_too():
    """The benchtop's 1 m boom: twice as compliant it sags 2 cm more; its deploy stays as planned, and
    the plan's time has no look in it."""
    sc = load_scenario(BENCH)
    base = np.zeros(3)
    q_to = np.array([0.0, 0.88, 0.2343])
    route = boom_waypoints(base, timing.stow_q(sc.robot), q_to, sc)
    assert look_prefix(base, timing.stow_q(sc.robot), route, sc) is None
