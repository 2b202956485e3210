"""Drive legs: endpoints, spacing, freedom, detours, failures, determinism, curvature."""

import math

import numpy as np
import pytest
import shapely

from planner.collision import FootprintChecker
from planner.drives import DriveError, leg_seed, plan_drive, polyline_length, wrap
from planner.field import KeepOut, Panel, Scenario, Site
from wbc.params import RobotParams


def _scenario(keep_out=(), panels=(), robot=None) -> Scenario:
    site = Site(bounds=((-10.0, 15.0), (-10.0, 10.0)), start=(0.0, 0.0, 0.0), keep_out=tuple(keep_out))
    return Scenario(name="d", site=site, panels=tuple(panels), robot=robot or RobotParams())


WALL = KeepOut("wall", np.array([[2.0, -6.0], [3.0, -6.0], [3.0, 6.0], [2.0, 6.0]]))
PANEL = Panel(
    id="P",
    center=np.array([8.0, 4.0, 0.6]),
    width=3.0,
    height=1.5,
    azimuth=-math.pi / 2,
    tilt=math.radians(30),
)


def _independent_free(scn: Scenario, path: np.ndarray) -> np.ndarray:
    """Shapely re-check of every entry, not using FootprintChecker."""
    length, width = scn.robot.footprint
    obstacles = shapely.union_all(
        [shapely.Polygon(k.polygon) for k in scn.site.keep_out]
        + [shapely.Polygon(p.footprint) for p in scn.panels]
    )
    (xmin, xmax), (ymin, ymax) = scn.site.bounds
    region = shapely.box(xmin, ymin, xmax, ymax)
    out = []
    for x, y, yaw in path:
        box = shapely.affinity.rotate(
            shapely.box(-length / 2, -width / 2, length / 2, width / 2), yaw, origin=(0, 0), use_radians=True
        )
        box = shapely.affinity.translate(box, x, y)
        out.append(region.covers(box) and not box.intersects(obstacles))
    return np.array(out)


def _check_leg(scn, p0, p1, drive):
    path = drive.path
    assert path.shape[1] == 3 and len(path) >= 2
    assert path[0].tolist() == list(map(float, p0)) and path[-1].tolist() == list(map(float, p1))
    d = np.diff(path, axis=0)
    assert np.hypot(d[:, 0], d[:, 1]).max() <= 0.25
    assert np.abs(wrap(d[:, 2])).max() <= 0.2
    assert _independent_free(scn, path).all()
    assert drive.length == pytest.approx(polyline_length(path), abs=1e-12)
    # turning radius: heading change per distance travelled <= 1 / rho (chords are shorter than arcs)
    rho = scn.robot.turning_radius
    step = np.hypot(d[:, 0], d[:, 1])
    moving = step > 1e-9
    assert (np.abs(wrap(d[moving, 2])) / step[moving] <= (1.0 / rho) * 1.002).all()
    # no in-place rotation: a heading change always comes with motion
    assert (np.abs(wrap(d[~moving, 2])) < 1e-9).all()


def test_direct_leg_on_open_ground():
    scn = _scenario(panels=[PANEL])
    chk = FootprintChecker(scn)
    p0, p1 = (0.0, 0.0, 0.0), (4.0, -3.0, 2.5)
    drive = plan_drive(p0, p1, chk, scn.robot, scn.site.bounds, seed=1)
    assert drive.method == "direct"
    _check_leg(scn, p0, p1, drive)
    # the polyline length matches the Reeds-Shepp curve length (an upper bound) within the discretisation
    import ompl.base as ob

    space = ob.ReedsSheppStateSpace(scn.robot.turning_radius)
    a, b = space.allocState(), space.allocState()
    for s, p in ((a, p0), (b, p1)):
        s.setX(p[0])
        s.setY(p[1])
        s.setYaw(p[2])
    rs_len = space.distance(a, b)
    assert rs_len * (1 - 1e-3) <= drive.length <= rs_len + 1e-9


def test_detour_around_wall_and_panel():
    scn = _scenario(keep_out=[WALL], panels=[PANEL])
    chk = FootprintChecker(scn)
    p0, p1 = (0.0, 0.0, 0.0), (8.0, 1.5, math.pi)
    drive = plan_drive(p0, p1, chk, scn.robot, scn.site.bounds, seed=3)
    assert drive.method == "search"
    _check_leg(scn, p0, p1, drive)
    assert drive.length > math.hypot(8.0, 1.5) + 5.0  # it really goes around the wall


def test_unwrapped_endpoint_yaws_kept_exactly():
    scn = _scenario()
    chk = FootprintChecker(scn)
    p0, p1 = (0.0, 0.0, 7.0), (3.0, 2.0, -4.0)
    drive = plan_drive(p0, p1, chk, scn.robot, scn.site.bounds, seed=0)
    _check_leg(scn, p0, p1, drive)


def test_blocked_goal_raises():
    scn = _scenario(keep_out=[WALL])
    chk = FootprintChecker(scn)
    with pytest.raises(DriveError, match="keep-out wall"):
        plan_drive((0.0, 0.0, 0.0), (2.5, 0.0, 0.0), chk, scn.robot, scn.site.bounds, seed=0)

    # a free goal enclosed by a ring of keep-outs: proven unreachable by the complete grid, at once
    def ring(gap: float):
        west = [[6.0, -3.0], [6.5, -3.0], [6.5, -gap / 2], [6.0, -gap / 2]]
        west2 = [[6.0, gap / 2], [6.5, gap / 2], [6.5, 3.0], [6.0, 3.0]]
        return [
            KeepOut("n", np.array([[6.0, 3.0], [11.0, 3.0], [11.0, 3.5], [6.0, 3.5]])),
            KeepOut("s", np.array([[6.0, -3.5], [11.0, -3.5], [11.0, -3.0], [6.0, -3.0]])),
            KeepOut("e", np.array([[10.5, -3.0], [11.0, -3.0], [11.0, 3.0], [10.5, 3.0]])),
            KeepOut("w1", np.array(west)),
            KeepOut("w2", np.array(west2)),
        ]

    scn = _scenario(keep_out=ring(0.0))
    chk = FootprintChecker(scn)
    with pytest.raises(DriveError, match="cannot pass"):
        plan_drive((0.0, 0.0, 0.0), (8.5, 0.0, 0.0), chk, scn.robot, scn.site.bounds, seed=0)
    # a 1.0 m gap: too narrow for the 1.2 m wide rover, which only the search can find out
    scn = _scenario(keep_out=ring(1.0))
    chk = FootprintChecker(scn)
    with pytest.raises(DriveError, match="iteration cap"):
        plan_drive(
            (0.0, 0.0, 0.0), (8.5, 0.0, 0.0), chk, scn.robot, scn.site.bounds, seed=0, max_iterations=300
        )
    # 2.5 m: the rover gets in
    scn = _scenario(keep_out=ring(2.5))
    chk = FootprintChecker(scn)
    p0, p1 = (0.0, 0.0, 0.0), (8.5, 0.0, 0.0)
    _check_leg(scn, p0, p1, plan_drive(p0, p1, chk, scn.robot, scn.site.bounds, seed=0))


def test_deterministic():
    scn = _scenario(keep_out=[WALL], panels=[PANEL])
    chk = FootprintChecker(scn)
    legs = [((0.0, 0.0, 0.0), (8.0, 1.5, math.pi)), ((0.0, -2.0, 1.0), (6.0, -1.0, -1.0))]
    first = [
        plan_drive(a, b, chk, scn.robot, scn.site.bounds, seed=leg_seed(7, i))
        for i, (a, b) in enumerate(legs)
    ]
    # again, in the opposite order, with a fresh checker: byte-identical
    chk2 = FootprintChecker(scn)
    second = [
        plan_drive(a, b, chk2, scn.robot, scn.site.bounds, seed=leg_seed(7, i))
        for i, (a, b) in reversed(list(enumerate(legs)))
    ][::-1]
    for d1, d2 in zip(first, second, strict=True):
        assert d1.method == "search"
        assert d1.path.tobytes() == d2.path.tobytes()
        assert d1.length == d2.length


def test_small_turning_radius_spacing():
    scn = _scenario(keep_out=[WALL], robot=RobotParams(turning_radius=0.3))
    chk = FootprintChecker(scn)
    p0, p1 = (0.0, 0.0, 0.0), (0.0, 0.0, math.pi)
    drive = plan_drive(p0, p1, chk, scn.robot, scn.site.bounds, seed=2)
    _check_leg(scn, p0, p1, drive)


def test_leg_seed_positive_and_distinct():
    seeds = {leg_seed(s, i) for s in range(5) for i in range(200)}
    assert len(seeds) == 1000 and min(seeds) > 0 and max(seeds) < 2**31


def test_random_legs_in_a_cluttered_field():
    rng = np.random.default_rng(11)
    panels = []
    for i in range(12):
        c = rng.uniform([-8.0, -8.0, 0.0], [13.0, 8.0, 0.0])
        c[2] = 0.8
        panels.append(
            Panel(
                id=f"P{i}",
                center=c,
                width=rng.uniform(1.5, 3.5),
                height=1.2,
                azimuth=rng.uniform(-math.pi, math.pi),
                tilt=math.radians(30),
            )
        )
    scn = _scenario(keep_out=[WALL], panels=panels)
    chk = FootprintChecker(scn)
    (xmin, xmax), (ymin, ymax) = scn.site.bounds
    poses = rng.uniform([xmin, ymin, -math.pi], [xmax, ymax, math.pi], size=(400, 3))
    poses = poses[chk.free(poses)]
    methods = []
    for k in range(10):
        p0, p1 = poses[2 * k], poses[2 * k + 1]
        try:
            drive = plan_drive(p0, p1, chk, scn.robot, scn.site.bounds, seed=leg_seed(1, k))
        except DriveError:
            continue  # a pose squeezed between obstacles may be unreachable; the rest must be right
        methods.append(drive.method)
        _check_leg(scn, p0, p1, drive)
    assert len(methods) >= 8 and "search" in methods and "direct" in methods
