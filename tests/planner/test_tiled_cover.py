"""Tiled set cover: the indexed tiles and kept-up-to-date cover counts give the plain algorithm's answer."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from planner import stances
from planner.stances import (
    TILE_COST_EPS,
    TILE_GAP,
    TILE_PASSES,
    _dedupe_rows,
    _drop_redundant,
    _exact_weighted,
    _tile_rows,
    _undominated_columns,
)


def _plain_improve(a_csr, a_csc, key, tiles, chosen):
    """Reference: every tile scans all rows and rebuilds the fixed picks' cover from scratch."""
    chosen_set = set(chosen)
    for ky, kx in tiles:
        rows_t = np.flatnonzero((key[:, 0] == kx) & (key[:, 1] == ky))
        if not len(rows_t):
            continue
        touching = np.unique(a_csr[rows_t].indices)
        freed = sorted(c for c in touching.tolist() if c in chosen_set)
        if len(freed) <= 1:
            continue
        fixed = sorted(chosen_set.difference(freed))
        cover_fixed = np.zeros(a_csr.shape[0], dtype=bool)
        if fixed:
            cover_fixed[np.unique(a_csc[:, fixed].indices)] = True
        need = np.unique(a_csc[:, freed].indices)
        need = need[~cover_fixed[need]]
        if not len(need):
            chosen_set.difference_update(freed)
            continue
        sub = a_csr[need]
        cols = np.unique(sub.indices)
        sub = sub[:, cols]
        keep = _undominated_columns(sub)
        cols, sub = cols[keep], _dedupe_rows(sub[:, keep])
        pick = cols[_exact_weighted(sub, np.ones(len(cols)), TILE_GAP)]
        if len(pick) < len(freed):
            chosen_set.difference_update(freed)
            chosen_set.update(int(c) for c in pick)
    return sorted(chosen_set)


def _plain_tiled(a, positions, tile):
    a_csr, a_csc = a.tocsr(), a.tocsc()
    key = np.floor(np.asarray(positions, dtype=float) / tile).astype(np.int64)
    tiles = sorted({(int(ky), int(kx)) for kx, ky in key})
    covered = np.zeros(a.shape[0], dtype=bool)
    chosen = []
    for ky, kx in tiles:
        rows = np.flatnonzero((key[:, 0] == kx) & (key[:, 1] == ky) & ~covered)
        if not len(rows):
            continue
        sub = a_csr[rows]
        cols = np.unique(sub.indices)
        sub = sub[:, cols]
        outside = np.asarray(a_csc[:, cols][~covered].sum(axis=0)).ravel() - np.asarray(
            sub.sum(axis=0)).ravel()
        keep = _undominated_columns(sub, outside)
        cols, sub, outside = cols[keep], _dedupe_rows(sub[:, keep]), outside[keep]
        cost = np.ones(len(cols)) if TILE_COST_EPS == 0 else 1.0 - TILE_COST_EPS * outside / max(
            1.0, float(outside.max()))
        pick = cols[_exact_weighted(sub, cost, TILE_GAP)]
        chosen.extend(int(c) for c in pick)
        for c in pick:
            covered[a_csc.indices[a_csc.indptr[c]:a_csc.indptr[c + 1]]] = True
    chosen = [int(c) for c in _drop_redundant(a_csc, chosen)]
    for _ in range(TILE_PASSES):
        chosen = _plain_improve(a_csr, a_csc, key, tiles, chosen)
    return np.asarray(sorted(chosen), dtype=np.int64)


def _spatial_instance(seed, n_rows=600, n_cols=900):
    """Elements and candidates scattered on a plane; a candidate covers elements within a random radius."""
    rng = np.random.default_rng(seed)
    side = rng.uniform(30.0, 80.0)
    rows_xy = rng.uniform(-side, side, (n_rows, 2))
    cols_xy = rng.uniform(-side, side, (n_cols, 2))
    radius = rng.uniform(3.0, 9.0, n_cols)
    d = np.hypot(*(rows_xy[:, None, :] - cols_xy[None, :, :]).transpose(2, 0, 1))
    a = (d <= radius[None, :]).astype(float)
    for r in np.flatnonzero(a.sum(axis=1) == 0):
        a[r, int(np.argmin(d[r]))] = 1.0
    return sparse.csr_matrix(a), rows_xy


@pytest.mark.parametrize("seed", range(4))
def test_tiled_cover_equals_plain(seed):
    a, pos = _spatial_instance(seed)
    for tile in (12.0, 20.0):
        fast = stances._tiled(a, pos, tile)
        plain = _plain_tiled(a, pos, tile)
        np.testing.assert_array_equal(fast, plain)
        assert np.all(a[:, fast].sum(axis=1) >= 1)


def test_tile_rows_groups_rows_by_tile_in_order():
    rng = np.random.default_rng(3)
    key = rng.integers(-3, 4, (500, 2))
    tiles, groups = _tile_rows(key)
    assert tiles == sorted({(int(ky), int(kx)) for kx, ky in key})
    for (ky, kx), rows in zip(tiles, groups, strict=True):
        np.testing.assert_array_equal(rows, np.flatnonzero((key[:, 0] == kx) & (key[:, 1] == ky)))
