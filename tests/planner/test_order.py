"""Stance ordering: permutation, quality against random / nearest neighbour / brute force, determinism."""

import itertools
import math

import numpy as np
import ompl.base as ob
import pytest

from planner.order import nearest_neighbour_order, order_stances, rs_distance, tour_length

RHO = 0.8  # [m]


def _field(n: int, seed: int, size: float = 40.0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    poses = rng.uniform([0.0, 0.0, -math.pi], [size, size, math.pi], size=(n, 3))
    return np.array([-2.0, -2.0, 0.3]), poses


def _ompl_distance(p, q, rho=RHO) -> float:
    space = ob.ReedsSheppStateSpace(rho)
    a, b = space.allocState(), space.allocState()
    for s, v in ((a, p), (b, q)):
        s.setX(float(v[0]))
        s.setY(float(v[1]))
        s.setYaw(float(v[2]))
    return space.distance(a, b)


def test_reeds_shepp_is_symmetric_and_at_least_euclidean():
    rng = np.random.default_rng(0)
    for _ in range(200):
        p, q = rng.uniform([-5, -5, -math.pi], [5, 5, math.pi], size=(2, 3))
        d = rs_distance(p, q, RHO)
        assert d == pytest.approx(_ompl_distance(q, p), abs=1e-9)
        assert d >= math.hypot(*(p[:2] - q[:2])) - 1e-12


@pytest.mark.parametrize("closed", [True, False])
def test_permutation_and_better_than_random_and_nearest_neighbour(closed):
    start, poses = _field(60, seed=1)
    order = order_stances(start, poses, RHO, return_to_start=closed, seed=0, kicks=200)
    assert sorted(order) == list(range(len(poses)))
    best = tour_length(start, poses, order, RHO, closed)
    rng = np.random.default_rng(5)
    for _ in range(100):
        assert best <= tour_length(start, poses, rng.permutation(len(poses)), RHO, closed)
    nn = nearest_neighbour_order(start, poses, RHO)
    assert sorted(nn) == list(range(len(poses)))
    assert best <= tour_length(start, poses, nn, RHO, closed) + 1e-9


def _brute_force(start, poses, closed):
    m = len(poses)
    nodes = np.vstack([start, poses])
    d = np.array(
        [[_ompl_distance(a, b) if i != j else 0.0 for j, b in enumerate(nodes)] for i, a in enumerate(nodes)]
    )
    perms = np.array(list(itertools.permutations(range(1, m + 1))))
    total = d[0, perms[:, 0]] + d[perms[:, :-1], perms[:, 1:]].sum(axis=1)
    if closed:
        total += d[perms[:, -1], 0]
    return float(total.min())


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("n", [5, 7, 8])
def test_small_instances_optimal_or_near(closed, n):
    start, poses = _field(n, seed=n, size=12.0)
    opt = _brute_force(start, poses, closed)
    exact = order_stances(start, poses, RHO, return_to_start=closed, seed=0)
    assert tour_length(start, poses, exact, RHO, closed) == pytest.approx(opt, abs=1e-9)
    # the heuristic alone (no enumeration) is within a few percent of the optimum
    heur = order_stances(start, poses, RHO, return_to_start=closed, seed=0, exact_max=0)
    assert sorted(heur) == list(range(n))
    got = tour_length(start, poses, heur, RHO, closed)
    assert opt - 1e-9 <= got <= 1.05 * opt


def test_deterministic_and_trivial_sizes():
    start, poses = _field(80, seed=9)
    a = order_stances(start, poses, RHO, return_to_start=True, seed=3, kicks=200)
    b = order_stances(start, poses.copy(), RHO, return_to_start=True, seed=3, kicks=200)
    assert a == b
    assert order_stances(start, poses[:0], RHO, True) == []
    assert order_stances(start, poses[:1], RHO, True) == [0]
    two = order_stances(start, poses[:2], RHO, False)
    assert sorted(two) == [0, 1]
    assert tour_length(start, poses[:2], two, RHO, False) <= tour_length(
        start, poses[:2], two[::-1], RHO, False
    )


def _two_lanes():
    from planner.collision import FootprintChecker
    from planner.field import KeepOut, Scenario, Site

    # two lanes (y = 1.6 and y = 5.6) split by a thin wall open at x > 41; stances staggered so that
    # zig-zagging across the wall would be short if the wall were not there
    wall = KeepOut("wall", np.array([[-5.0, 3.5], [41.0, 3.5], [41.0, 3.9], [-5.0, 3.9]]))
    site = Site(bounds=((-5.0, 50.0), (-1.0, 8.0)), start=(-3.0, 1.6, 0.0), keep_out=(wall,))
    scn = Scenario(name="lanes", site=site, panels=())
    a = [(x, 1.6, 0.0) for x in np.arange(0.0, 31.0, 10.0)]
    b = [(x, 5.6, 0.0) for x in np.arange(5.0, 36.0, 10.0)]
    return scn, FootprintChecker(scn), np.array(a + b)


def test_detour_matrix_separates_lanes():
    from planner.order import _wrapped_nodes, detour_matrix

    scn, chk, poses = _two_lanes()
    nodes = _wrapped_nodes(scn.site.start, poses)
    det = detour_matrix(chk, nodes)
    assert np.array_equal(det, det.T)
    lane = np.array([0] + [0 if y < 5 else 1 for y in poses[:, 1]])
    same = lane[:, None] == lane[None, :]
    assert (det[same] == 0.0).all()
    # across the wall, near x = 0 the way round by the gap at x > 41 is about 80 m longer
    i, j = 1, 1 + len(poses) // 2  # (0, 1.6) and (5, 5.6)
    assert det[i, j] > 60.0


@pytest.mark.parametrize("closed", [False, True])
def test_obstacle_aware_order_switches_lanes_once(closed):
    scn, chk, poses = _two_lanes()
    start = np.array(scn.site.start)
    order = order_stances(start, poses, RHO, return_to_start=closed, seed=0, checker=chk)
    assert sorted(order) == list(range(len(poses)))
    side = [0] + [int(poses[i, 1] > 5) for i in order] + ([0] if closed else [])
    crossings = sum(a != b for a, b in zip(side[:-1], side[1:], strict=True))
    assert crossings == (2 if closed else 1)
    if not closed:  # an open tour under pure Reeds-Shepp distance zig-zags through the wall
        blind = order_stances(start, poses, RHO, return_to_start=False, seed=0)
        side = [0] + [int(poses[i, 1] > 5) for i in blind]
        assert sum(a != b for a, b in zip(side[:-1], side[1:], strict=True)) > crossings
