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
    order = order_stances(start, poses, RHO, return_to_start=closed, seed=0)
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
