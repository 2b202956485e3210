"""planner.boompath: boom moves around every solid, checked by an independent dense sampler.

The sampler takes the boom's sag from ``wbc.deflection.deflect`` (the scalar statics, not the planner's
vectorised copy), samples each joint move every 5 mm of pad travel and each boom every 2 cm, and
measures distances to the spec's solids rebuilt by ``spec_clearance`` (scipy hulls, its own
point-to-hull distance). The own faces of a move (the faces it leaves and reaches) are exempt for the
pad and for the boom within ``boom_radius + clearance`` in front of their plane, as the README says.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from spec_checker import faces_of, resolved
from spec_clearance import site_solids

from planner import timing
from planner.boompath import RAY_DEVIATION, BoomPathError, boom_waypoints, ray_moves
from planner.boomshape import air_actual, air_servo
from planner.field import Panel, Scenario, Site
from planner.scenario import load_scenario
from wbc.deflection import deflect
from wbc.kinematics import inverse, pivot_position
from wbc.params import RobotParams

ROOT = Path(__file__).resolve().parents[2]


def _actual(base_yaw, q, robot, g):
    d = deflect(base_yaw, q, np.zeros(3), robot, g)
    assert d.converged
    return np.array([q[0] + d.delta[0], q[1] + d.delta[1], q[2]])


def _violations(doc, sc, base, q0, waypoints, own_ids, step=0.005, near=0.4):
    """Samples of the servo path ``q0 -> waypoints`` whose boom or pad comes closer than the clearance.

    The own faces are exempt only while the pad is within ``near`` of the path's first or last pad
    position (the README's rule: a move leaves and reaches its faces, it does not drag the pad across)."""
    robot, mission = resolved(doc)
    faces = faces_of(doc)
    solids = site_solids(doc, faces)
    rb, c, pw = robot["boom_radius"], mission["clearance"], robot["pad_width"]
    g = sc.site.gravity
    piv = pivot_position(np.asarray(base, float), sc.robot)

    def tip(qs):
        qa = _actual(base[2], qs, sc.robot, g)
        psi, th = base[2] + qa[0], qa[1]
        return piv + qa[2] * np.array(
            [math.cos(th) * math.cos(psi), math.cos(th) * math.sin(psi), math.sin(th)]
        )

    ends = [tip(np.asarray(q0, float)), tip(np.asarray(waypoints[-1], float))]
    bad = []
    q = np.asarray(q0, float)
    for w in waypoints:
        w = np.asarray(w, float)
        span = (max(q[2], w[2]) + pw) * (abs(w[0] - q[0]) + 2 * abs(w[1] - q[1])) + 2 * abs(w[2] - q[2])
        n = max(2, math.ceil(span / step))
        for s in np.linspace(0, 1, n + 1)[1:]:
            qs = q + s * (w - q)
            qa = _actual(base[2], qs, sc.robot, g)
            psi, th, e = base[2] + qa[0], qa[1], qa[2]
            d = np.array([math.cos(th) * math.cos(psi), math.cos(th) * math.sin(psi), math.sin(th)])
            lat = np.array([-math.sin(psi), math.cos(psi), 0.0])
            up = np.cross(d, lat)
            boom = piv + np.linspace(0, e, max(2, math.ceil(e / 0.02) + 1))[:, None] * d
            g5 = np.linspace(-pw / 2, pw / 2, 5)
            pad = piv + e * d + np.array([a * lat + b * up for a in g5 for b in g5])
            if boom[:, 2].min() - rb < c - 1e-6 or pad[:, 2].min() < c - 1e-6:
                bad.append((qs, "the ground"))
                continue
            mine = min(np.linalg.norm(pad[12] - e) for e in ends) <= near
            for sol in solids:
                db = sol.distance(boom, upto=rb + c)
                if sol.panel in own_ids and mine:
                    f = faces[sol.panel]
                    h = (boom - f.c) @ f.n
                    db = np.where((h >= 0) & (h <= rb + c), np.inf, db)
                    dp = np.inf
                else:
                    dp = sol.distance(pad, upto=c).min()
                if db.min() - rb < c - 1e-6 or dp < c - 1e-6:
                    bad.append((qs, sol.name))
                    break
        q = w
    return bad


def _benchtop():
    path = ROOT / "scenarios" / "benchtop.yaml"
    return yaml.safe_load(path.read_text()), load_scenario(path)


def test_air_sag_is_the_statics_of_wbc_deflection():
    sc = load_scenario(ROOT / "scenarios" / "vsat_pair.yaml")
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = np.array([rng.uniform(-2, 2), rng.uniform(-0.5, 1.3), rng.uniform(0.3, 10.0)])
        want = _actual(0.3, q, sc.robot, sc.site.gravity)
        got = air_actual(q[None], sc.robot, sc.site.gravity)[0]
        assert np.allclose(got, want, atol=1e-9)
        # and the closed-form servo of an actual pose sags back onto it
        back = _actual(0.3, air_servo(want[None], sc.robot, sc.site.gravity)[0], sc.robot, sc.site.gravity)
        assert np.allclose(back, want, atol=1e-9)


def test_ray_move_keeps_the_pad_on_its_ray():
    sc = load_scenario(ROOT / "scenarios" / "vsat_pair.yaml")
    r, g = sc.robot, sc.site.gravity
    for pitch in (-0.4, 0.0, 0.7, 1.25):
        q_to = air_servo(np.array([[0.2, pitch, 9.6]]), r, g)[0]
        wp = ray_moves(timing.stow_q(r), q_to, r, g, via_stow=True)
        q = np.asarray(wp[0], float)  # the boom turned at its shortest extension onto the ray
        worst = 0.0
        for w in wp[1:]:  # after the turn at the shortest extension: the extension along the ray
            for s in np.linspace(0, 1, 41):
                qa = _actual(0.0, q + s * (w - q), r, g)
                worst = max(worst, abs(math.sin(qa[1] - pitch)) * qa[2])
            q = w
        assert worst <= RAY_DEVIATION + 1e-9, (pitch, worst)


def test_benchtop_deploy_and_stow_go_around_the_board():
    doc, sc = _benchtop()
    base = np.array(sc.site.start)
    r = sc.robot
    top = inverse(base, sc.panels[0].center + np.array([-0.1, 0.0, 0.35]), r)
    top = np.clip(air_servo(top[None], r, sc.site.gravity)[0], r.joint_lower, r.joint_upper)
    stow = timing.stow_q(r)
    for q0, q1 in ((stow, top), (top, stow)):
        wp = boom_waypoints(base, q0, q1, sc)
        assert np.allclose(wp[-1], q1)
        assert not _violations(doc, sc, base, q0, wp, {"whiteboard"})


def _row_scenario():
    """A low tilted row between the rover and a tall vertical blanket."""
    row = [
        Panel(
            id=f"R-{k}",
            center=np.array([4.0, -3.3 + 2.2 * k, 0.6]),
            width=2.0,
            height=1.0,
            azimuth=math.pi,
            tilt=math.radians(30.0),
        )
        for k in range(4)
    ]
    wall = Panel(
        id="W",
        center=np.array([7.0, 0.0, 3.5]),
        width=6.0,
        height=6.0,
        azimuth=math.pi,
        tilt=math.pi / 2,
        structure_depth=0.3,
    )
    site = Site(bounds=((-6.0, 12.0), (-8.0, 8.0)), start=(0.0, 0.0, 0.0))
    sc = Scenario(name="row-wall", site=site, panels=tuple(row) + (wall,), robot=RobotParams())
    from test_plans import document_of

    return document_of(sc), sc


def test_move_from_the_row_to_the_wall_goes_around_the_row():
    doc, sc = _row_scenario()
    r, g = sc.robot, sc.site.gravity
    base = np.array([0.0, 0.0, 0.0])
    near = inverse(base, np.array([4.0 - 0.5, -0.05, 0.9]), r)  # over the row's face, near the rover
    far = inverse(base, np.array([7.0 - 0.1, 0.0, 1.6]), r)  # the wall's foot, behind the row
    q0, q1 = (np.clip(air_servo(q[None], r, g)[0], r.joint_lower, r.joint_upper) for q in (near, far))
    own = {"R-1", "R-2", "W"}
    assert _violations(doc, sc, base, q0, [q1], own), "the direct move should cross the row"
    wp = boom_waypoints(base, q0, q1, sc)
    assert len(wp) > 1
    assert not _violations(doc, sc, base, q0, wp, own)


def test_no_clear_move_is_an_error_not_the_blocked_line():
    doc, sc = _row_scenario()
    r, g = sc.robot, sc.site.gravity
    base = np.array([0.0, 0.0, 0.0])
    inside = inverse(base, np.array([7.1, 0.0, 3.0]), r)  # behind the wall's face: inside its structure
    q1 = np.clip(air_servo(inside[None], r, g)[0], r.joint_lower, r.joint_upper)
    with pytest.raises(BoomPathError, match="no clear boom move"):
        boom_waypoints(base, timing.stow_q(r), q1, sc)
