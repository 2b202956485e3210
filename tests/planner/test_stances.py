"""Set cover: the MILP is optimal, heuristics cover everything and never beat a proven bound."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import sparse

from planner.fieldgen import vsat_scenario
from planner.stances import (
    _undominated_columns,
    generate_candidates,
    lagrangian_cover,
    lp_bound,
    set_cover,
)


def _instance(seed, n_rows=12, n_cols=14, density=0.25):
    rng = np.random.default_rng(seed)
    a = (rng.random((n_rows, n_cols)) < density).astype(float)
    for r in np.flatnonzero(a.sum(axis=1) == 0):
        a[r, rng.integers(n_cols)] = 1.0
    return a


def _brute_force(a):
    n = a.shape[1]
    for k in range(1, n + 1):
        for cols in itertools.combinations(range(n), k):
            if np.all(a[:, cols].sum(axis=1) >= 1):
                return k
    raise AssertionError("no cover")


def _covers(a, cols):
    return bool(np.all(a[:, list(cols)].sum(axis=1) >= 1))


@pytest.mark.parametrize("seed", range(12))
def test_exact_cover_is_the_brute_force_optimum(seed):
    a = _instance(seed)
    res = set_cover(sparse.csr_matrix(a), exact=True)
    assert _covers(a, res.chosen)
    assert res.optimal and len(res.chosen) == _brute_force(a) == res.lower_bound


@pytest.mark.parametrize("seed", range(6))
def test_heuristics_cover_and_respect_bounds(seed):
    a = _instance(50 + seed, n_rows=60, n_cols=150, density=0.05)
    opt = len(set_cover(sparse.csr_matrix(a), exact=True).chosen)
    lp = lp_bound(sparse.csr_matrix(a))
    cols, lb = lagrangian_cover(sparse.csr_matrix(a))
    assert _covers(a, cols) and lb <= lp + 1e-6 <= opt + 1e-6 and len(cols) >= opt
    pos = np.random.default_rng(seed).uniform(0, 60, size=(a.shape[0], 2))
    import planner.stances as st

    old = st.EXACT_MAX_COLUMNS
    st.EXACT_MAX_COLUMNS = 0  # force the tiled path
    try:
        tiled = set_cover(sparse.csr_matrix(a), exact=False, positions=pos, tile=20.0)
    finally:
        st.EXACT_MAX_COLUMNS = old
    assert _covers(a, tiled.chosen) and len(tiled.chosen) >= opt and not tiled.optimal
    assert tiled.lower_bound <= opt


@pytest.mark.parametrize("seed", range(6))
def test_removing_dominated_columns_keeps_the_optimum(seed):
    a = _instance(80 + seed, n_rows=10, n_cols=16, density=0.3)
    keep = _undominated_columns(sparse.csr_matrix(a))
    assert _brute_force(a[:, keep]) == _brute_force(a)


def test_candidates_stand_in_front_of_the_face_and_face_it():
    sc = vsat_scenario()
    poses, owner = generate_candidates(sc)
    panel = sc.panels[0]
    assert len(poses) > 20 and np.all(owner == 0)
    # on the outward side, the footprint keeping the clearance from the face's (the nearest rover edge
    # 0.6 m from the centre when it stands along the face, 0.8 m when it faces it)
    rel = poses[:, :2] - panel.center[:2]
    n = panel.normal[:2] / np.linalg.norm(panel.normal[:2])
    heading = np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    facing = heading @ (-n)
    half_depth = 0.5 * (1.6 * np.abs(facing) + 1.2 * np.sqrt(np.maximum(0.0, 1.0 - facing**2)))
    assert np.all(rel @ n - half_depth >= sc.mission.clearance - 1e-9)
    # facing the face, or standing along it (in an aisle, the boom yawed sideways)
    along = np.abs(facing) <= 1e-9
    assert np.all(along | (facing >= math.cos(math.radians(30)) - 1e-9))
    assert along.any() and (~along).any()
