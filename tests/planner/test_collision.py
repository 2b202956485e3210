"""Rover footprint checker: agreement with brute-force shapely, touching, bounds."""

import math

import numpy as np
import pytest
import shapely

from planner.collision import FootprintChecker
from planner.field import KeepOut, Panel, Scenario, Site
from wbc.params import RobotParams


def random_field(seed: int, n_panels: int = 40) -> Scenario:
    """A random field: tilted panels of random azimuth and a non-convex keep-out."""
    rng = np.random.default_rng(seed)
    panels = []
    for i in range(n_panels):
        c = rng.uniform([-18, -18, 0], [18, 18, 0])
        tilt = rng.uniform(0.0, math.pi / 2)
        h = rng.uniform(1.0, 3.0)
        c[2] = 0.5 * h * math.sin(tilt) + 0.1
        panels.append(
            Panel(
                id=f"P{i}",
                center=c,
                width=rng.uniform(1.0, 4.0),
                height=h,
                azimuth=rng.uniform(-math.pi, math.pi),
                tilt=tilt,
                structure_depth=rng.uniform(0.0, 0.5),
            )
        )
    # An L-shaped (non-convex) keep-out and a triangle.
    ell = np.array([[0, 0], [6, 0], [6, 1], [1, 1], [1, 5], [0, 5]], dtype=float) + [-3.0, -2.0]
    tri = np.array([[10, -15], [14, -15], [12, -11]], dtype=float)
    site = Site(
        bounds=((-20.0, 20.0), (-20.0, 20.0)),
        start=(0.0, 0.0, 0.0),
        keep_out=(KeepOut("ell", ell), KeepOut("tri", tri)),
    )
    return Scenario(name="random", site=site, panels=tuple(panels), robot=RobotParams())


def brute_free(scn: Scenario, pose) -> bool:
    """Independent check: shapely box rotated about the base origin, one obstacle at a time."""
    length, width = scn.robot.footprint
    box = shapely.affinity.rotate(
        shapely.box(-length / 2, -width / 2, length / 2, width / 2), pose[2], origin=(0, 0), use_radians=True
    )
    box = shapely.affinity.translate(box, pose[0], pose[1])
    (xmin, xmax), (ymin, ymax) = scn.site.bounds
    bx0, by0, bx1, by1 = box.bounds
    if bx0 < xmin or bx1 > xmax or by0 < ymin or by1 > ymax:
        return False
    obstacles = [shapely.Polygon(k.polygon) for k in scn.site.keep_out]
    obstacles += [shapely.Polygon(p.footprint) for p in scn.panels]
    return not any(box.intersects(o) for o in obstacles)


def test_agrees_with_brute_force_on_random_field():
    scn = random_field(seed=3)
    chk = FootprintChecker(scn)
    rng = np.random.default_rng(7)
    poses = rng.uniform([-21, -21, -math.pi], [21, 21, math.pi], size=(1500, 3))
    got = chk.free(poses)
    want = np.array([brute_free(scn, p) for p in poses])
    np.testing.assert_array_equal(got, want)
    # both outcomes occur, so the comparison means something
    assert 100 < got.sum() < len(poses) - 100
    # the scalar path agrees too
    scalar = np.array([chk.free_one(*p) for p in poses])
    np.testing.assert_array_equal(scalar, want)


def _wall_scenario() -> Scenario:
    wall = np.array([[2.0, -5.0], [3.0, -5.0], [3.0, 5.0], [2.0, 5.0]])
    site = Site(
        bounds=((-10.0, 10.0), (-10.0, 10.0)), start=(0.0, 0.0, 0.0), keep_out=(KeepOut("wall", wall),)
    )
    # a vertical panel facing +x whose footprint is the strip x in [-6.3, -6], y in [-1, 1]
    panel = Panel(
        id="V",
        center=np.array([-6.0, 0.0, 1.0]),
        width=2.0,
        height=1.5,
        azimuth=0.0,
        tilt=math.pi / 2,
        structure_depth=0.3,
    )
    return Scenario(name="wall", site=site, panels=(panel,), robot=RobotParams())


def test_touching_vs_overlapping():
    scn = _wall_scenario()
    chk = FootprintChecker(scn)
    half = scn.robot.footprint[0] / 2  # 0.8 m along x at yaw 0
    eps = 1e-9
    # front edge at x = 2 - gap
    assert chk.free_one(2.0 - half - 1e-6, 0.0, 0.0)
    assert not chk.free_one(2.0 - half, 0.0, 0.0)  # touching counts as collision
    assert not chk.free_one(2.0 - half + 1e-6, 0.0, 0.0)
    poses = np.array([[2.0 - half - 1e-6, 0, 0], [2.0 - half + eps, 0, 0]])
    np.testing.assert_array_equal(chk.free(poses), [True, False])
    # panel footprint: back face at x = -6, the rover in front of it (x > -6)
    assert chk.free_one(-6.0 + half + 1e-6, 0.0, 0.0)
    assert not chk.free_one(-6.0 + half - 1e-6, 0.0, 0.0)
    assert chk.colliding([-6.0 + half - 1e-6, 0.0, 0.0]) == ["panel V"]
    # rotated by 90 deg the rover is only width/2 = 0.6 m deep along x
    assert chk.free_one(2.0 - 0.6 - 1e-6, 0.0, math.pi / 2)
    assert not chk.free_one(2.0 - 0.6 + 1e-6, 0.0, math.pi / 2)


def test_partly_outside_bounds():
    scn = _wall_scenario()
    chk = FootprintChecker(scn)
    half = scn.robot.footprint[0] / 2
    assert chk.free_one(-10.0 + half, 5.0, 0.0)  # edge on the boundary: inside the closed box
    assert not chk.free_one(-10.0 + half - 1e-6, 5.0, 0.0)
    # centre inside, one corner outside after rotating by 45 deg
    diag = sum(scn.robot.footprint) / 2 * math.cos(math.pi / 4)  # x half-extent at 45 deg
    assert not chk.free_one(-10.0 + diag - 0.01, 5.0, math.pi / 4)
    assert chk.free_one(-10.0 + diag + 0.01, 5.0, math.pi / 4)
    assert chk.colliding([-10.0 + diag - 0.01, 5.0, math.pi / 4]) == ["bounds"]
    assert not chk.free(np.array([[np.nan, 0.0, 0.0]]))[0]


def test_margin_and_clearance():
    scn = _wall_scenario()
    half = scn.robot.footprint[0] / 2
    exact, padded = FootprintChecker(scn), FootprintChecker(scn, margin=0.05)
    pose = np.array([[2.0 - half - 0.03, 0.0, 0.0]])
    assert exact.free(pose)[0] and not padded.free(pose)[0]
    np.testing.assert_allclose(exact.clearance(pose), [0.03], atol=1e-12)
    np.testing.assert_allclose(exact.clearance(np.array([[0.0, 9.0, 0.0]])), [0.4], atol=1e-12)  # bounds edge
    assert exact.clearance(np.array([[2.5, 0.0, 0.0]]))[0] == 0.0
    with pytest.raises(ValueError):
        FootprintChecker(scn, margin=-1.0)
