"""Clearance grid: the windowed shortest path is the whole-grid shortest path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from planner.collision import FootprintChecker
from planner.field import KeepOut, Panel, Scenario, Site
from planner.fieldgen import benchmark_field
from planner.geodesic import GeodesicGrid
from wbc.params import RobotParams


def _cluttered(seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    panels = []
    for i in range(40):
        c = np.array([rng.uniform(-55.0, 55.0), rng.uniform(-35.0, 35.0), 0.8])
        panels.append(Panel(id=f"P{i}", center=c, width=rng.uniform(1.5, 6.0), height=1.2,
                            azimuth=rng.uniform(-math.pi, math.pi), tilt=math.radians(30)))
    walls = []
    for i in range(6):
        x, y = rng.uniform(-50.0, 50.0), rng.uniform(-30.0, 30.0)
        w, h = (rng.uniform(0.5, 1.5), rng.uniform(5.0, 25.0))[:: 1 if i % 2 else -1]
        walls.append(KeepOut(f"w{i}", np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])))
    # a closed box: poses inside it are walled off from the rest
    walls.append(KeepOut("box", np.array([[20.0, 20.0], [32.0, 20.0], [32.0, 32.0], [20.0, 32.0],
                                          [20.0, 21.0], [31.0, 21.0], [31.0, 31.0], [21.0, 31.0],
                                          [21.0, 21.0], [20.0, 21.0]])))
    site = Site(bounds=((-60.0, 60.0), (-40.0, 40.0)), start=(0.0, 0.0, 0.0), keep_out=tuple(walls))
    return Scenario(name=f"geo-{seed}", site=site, panels=tuple(panels), robot=RobotParams())


def _chain_cost(grid: GeodesicGrid, poly: np.ndarray) -> float:
    cells = poly[1:-1]
    ix = np.floor((cells[:, 0] - grid.x0) / grid.res).astype(int)
    iy = np.floor((cells[:, 1] - grid.y0) / grid.res).astype(int)
    k = ix * grid.ny + iy
    g = grid.graph.tocsr()
    return float(sum(g[a, b] for a, b in zip(k[:-1], k[1:], strict=True)))


@pytest.mark.parametrize(("seed", "penalty"), [(0, 3.0), (1, 3.0), (2, 0.0), (3, -0.5)])
def test_window_path_equals_whole_grid_path(seed, penalty):
    scn = _cluttered(seed)
    grid = GeodesicGrid(FootprintChecker(scn), penalty=penalty)
    rng = np.random.default_rng(100 + seed)
    found = 0
    for k in range(60):
        a = rng.uniform([-60.0, -40.0], [60.0, 40.0])
        r = (5.0, 20.0, 80.0)[k % 3]
        b = a + rng.uniform(-r, r, 2)
        if k % 10 == 0:
            b = np.array([26.0, 26.0])  # inside the closed box: no path from outside
        fast = grid.path(a, b)
        plain = grid.path(a, b, window=False)
        assert (fast is None) == (plain is None)
        if plain is None:
            continue
        found += 1
        np.testing.assert_array_equal(fast, plain)
        s = grid.node(a)
        dist = dijkstra(grid.graph, directed=True, indices=s)
        assert _chain_cost(grid, fast) == pytest.approx(dist[grid.node(b)], rel=1e-12, abs=1e-9)
        # a limit below the path's cost finds nothing, one above it the same path
        cost = _chain_cost(grid, fast)
        if cost > 1.0:
            assert grid.path(a, b, limit=0.5 * cost) is None
            np.testing.assert_array_equal(grid.path(a, b, limit=cost + 1.0), plain)
    assert found >= 25


def test_window_path_on_a_benchmark_field():
    grid = GeodesicGrid(FootprintChecker(benchmark_field(400)))
    rng = np.random.default_rng(5)
    x0, y0 = grid.x0, grid.y0
    x1, y1 = x0 + grid.nx * grid.res, y0 + grid.ny * grid.res
    same = 0
    for _ in range(40):
        a = rng.uniform([x0, y0], [x1, y1])
        b = a + rng.uniform(-12.0, 12.0, 2)
        fast, plain = grid.path(a, b), grid.path(a, b, window=False)
        assert (fast is None) == (plain is None)
        if plain is not None:
            np.testing.assert_array_equal(fast, plain)
            same += 1
    assert same >= 20
