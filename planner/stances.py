r"""Stance stage: candidate base poses around each face and a minimum set cover.

Candidates (:func:`generate_candidates`) stand in front of each face, on the
side its outward normal looks to, at several distances from the face's
ground footprint and several lateral offsets along it. The base heading
points at the face (so the push of the face on the pad acts along the
wheelbase, the longer support dimension) or is turned by
:data:`YAW_OFFSETS`. A horizontal face is approached from its four sides.
Collision checking is the caller's job.

:func:`set_cover` picks a minimum number of candidates so that every
element (a stroke, or a piece of a stroke) is covered by at least one of
them: exactly with a MILP (``scipy.optimize.milp``, HiGHS) for small
instances, otherwise greedily (largest number of newly covered elements,
ties to the lowest index) followed by removal of redundant picks, with the
LP relaxation as a lower bound. Both are deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.optimize import LinearConstraint, linprog, milp
from scipy.sparse.csgraph import connected_components

from planner.field import Panel, Scenario

#: distances of the base origin beyond the rover's clearance from the face footprint [m]
RADIAL_STEPS = (0.0, 0.6, 1.4, 2.4, 3.5, 4.7, 6.0, 7.4)
#: largest lateral spacing of candidates along a face [m]
LATERAL_STEP = 3.0
#: base heading offsets from "facing the face" [rad]: facing it, and along it (the rover in the aisle in
#: front of a row, the boom yawed sideways: in an aisle too narrow to turn in, the only way to stand)
YAW_OFFSETS = (0.0, math.radians(90.0), -math.radians(90.0))
#: second-round (dense) candidates, for faces the first round leaves partly unreached: ground directions
#: turned from the face's azimuth [rad], base heading offsets [rad], radial steps [m], lateral step [m]
DENSE_DIRECTIONS = tuple(math.radians(d) for d in (0.0, 25.0, -25.0, 50.0, -50.0, 75.0, -75.0))
DENSE_YAW_OFFSETS = tuple(math.radians(d) for d in (0.0, 30.0, -30.0, 90.0, -90.0))
DENSE_RADIAL_STEPS = tuple(0.4 * k for k in range(21))
DENSE_LATERAL_STEP = 1.5
#: distance [m] beyond ``mission.clearance`` between the nearest candidates and the face footprint
CLEARANCE = 0.01
#: faces with a tilt below this are treated as horizontal [rad]
FLAT_TILT = math.radians(1.0)
#: exact MILP on a connected component with at most this many candidate columns
EXACT_MAX_COLUMNS = 400
#: relative MIP gap of the second (preference) solve of exact covers
PREFERENCE_GAP = 1e-3
#: relative MIP gap accepted in each tile of a large field
TILE_GAP = 0.05
#: improvement passes over the tiles after the first cover (re-solve picks touching a tile)
TILE_PASSES = 1
#: weight of the "also covers rows outside the tile" tie-breaker in tiled MILPs (0: off)
TILE_COST_EPS = 0.0
#: largest set-cover matrix (non-zeros) whose LP relaxation is solved for the bound
LP_MAX_NNZ = 300_000


def _directions(panel: Panel, dense: bool = False) -> list[float]:
    """Ground headings [rad] from the face toward its candidate stances."""
    if panel.tilt < FLAT_TILT:
        n = 12 if dense else 4
        return [panel.azimuth + k * 2.0 * math.pi / n for k in range(n)]
    if dense:
        return [panel.azimuth + d for d in DENSE_DIRECTIONS]
    return [panel.azimuth]


def panel_candidates(panel: Panel, footprint: tuple[float, float], mount_x: float,
                     reach: float, dense: bool = False, clearance: float = 0.0) -> np.ndarray:
    """Candidate base poses (K, 3) in front of one face [m, m, rad].

    ``clearance``: ``mission.clearance`` [m], kept between the nearest candidates' footprint and the
    face's (plus :data:`CLEARANCE`).

    ``dense``: the second round for faces the first leaves partly unreached:
    oblique approach directions (a face seen past a neighbour, a keep-out or the
    bounds), more base headings (yaw limits) and finer radial and lateral steps
    (the narrow band of distances a nearly flat face allows).
    """
    centre = panel.center[:2]
    fp = panel.footprint
    yaw_offsets = DENSE_YAW_OFFSETS if dense else YAW_OFFSETS
    radial_steps = DENSE_RADIAL_STEPS if dense else RADIAL_STEPS
    lateral_step = DENSE_LATERAL_STEP if dense else LATERAL_STEP
    out = []
    for heading in _directions(panel, dense):
        g = np.array([math.cos(heading), math.sin(heading)])
        h = np.array([-g[1], g[0]])
        rel = fp - centre
        front = float((rel @ g).max())
        lat = rel @ h
        lo, hi = float(lat.min()), float(lat.max())
        n_lat = max(1, math.ceil((hi - lo) / lateral_step - 1e-9) + 1)
        laterals = [0.5 * (lo + hi)] if hi - lo < 1e-9 else np.linspace(lo, hi, n_lat)
        face_yaw = heading + math.pi
        for dyaw in yaw_offsets:
            # extent of the turned footprint along g, so that the nearest stance just clears the face
            depth = 0.5 * (footprint[0] * abs(math.cos(dyaw)) + footprint[1] * abs(math.sin(dyaw)))
            r0 = front + depth + clearance + CLEARANCE
            for step in radial_steps:
                r = r0 + step
                if r - front - abs(mount_x) > reach:
                    continue
                for s in laterals:
                    xy = centre + r * g + s * h
                    out.append((xy[0], xy[1], face_yaw + dyaw))
    poses = np.asarray(out, dtype=float).reshape(-1, 3)
    poses[:, 2] = (poses[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
    return poses


def generate_candidates(scenario: Scenario, panels: list[int] | None = None,
                        dense: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Candidate base poses for every face (or the faces indexed by ``panels``), de-duplicated.

    ``dense``: the second-round candidates of :func:`panel_candidates`.

    Returns:
        ``poses`` (M, 3) [m, m, rad] and ``owner`` (M,) the index of the
        panel each candidate was generated for (the first one when two
        panels generate the same pose).
    """
    robot = scenario.robot
    reach = robot.extension_limits[1]
    chunks, owners = [], []
    for k in range(len(scenario.panels)) if panels is None else panels:
        panel = scenario.panels[k]
        p = panel_candidates(panel, robot.footprint, robot.mount[0], reach, dense, scenario.mission.clearance)
        chunks.append(p)
        owners.append(np.full(len(p), k, dtype=np.int64))
    poses = np.vstack(chunks) if chunks else np.zeros((0, 3))
    owner = np.concatenate(owners) if owners else np.zeros(0, dtype=np.int64)
    key = np.round(poses * 1e4).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    first = np.sort(first)
    return poses[first], owner[first]


@dataclass
class CoverResult:
    """Chosen columns of a set-cover problem.

    Attributes:
        chosen: sorted column indices.
        lower_bound: a proven lower bound on the optimum count (the optimum
            itself when ``optimal``).
        optimal: True when every component was solved exactly.
    """

    chosen: np.ndarray
    lower_bound: float
    optimal: bool


def _exact(a: sparse.csr_matrix, preference: np.ndarray | None = None) -> np.ndarray:
    """Minimum cover by MILP; among minimum covers, the one of largest total ``preference``.

    Lexicographic: the count is minimised first (unit costs, so HiGHS can use
    the integral objective), then a second MILP with the count fixed
    maximises the preference (e.g. the stability margin of each candidate).
    """
    n = a.shape[1]
    cover = LinearConstraint(a, lb=np.ones(a.shape[0]), ub=np.inf)
    res = milp(c=np.ones(n), constraints=cover, integrality=np.ones(n), bounds=(0, 1),
               options={"presolve": True, "mip_rel_gap": 0.0})
    if res.x is None:
        raise RuntimeError(f"set-cover MILP failed: {res.message}")
    pick = np.flatnonzero(res.x > 0.5)
    if preference is None or len(pick) <= 0:
        return pick
    pref = np.asarray(preference, dtype=float)
    if np.ptp(pref) <= 0:
        return pick
    count = LinearConstraint(np.ones((1, n)), lb=len(pick), ub=len(pick))
    res2 = milp(c=-(pref - pref.min()) / np.ptp(pref), constraints=[cover, count], integrality=np.ones(n),
                bounds=(0, 1), options={"presolve": True, "mip_rel_gap": PREFERENCE_GAP})
    if res2.x is None:
        return pick
    return np.flatnonzero(res2.x > 0.5)


def _greedy(a: sparse.csc_matrix) -> np.ndarray:
    """Greedy cover, then drop picks whose elements are all covered by other picks."""
    n_rows, n_cols = a.shape
    a_csc = a.tocsc()
    a_csr = a.tocsr()
    gain = np.diff(a_csc.indptr).astype(np.int64)
    covered = np.zeros(n_rows, dtype=bool)
    chosen: list[int] = []
    remaining = n_rows
    while remaining > 0:
        j = int(np.argmax(gain))
        if gain[j] <= 0:
            raise RuntimeError("greedy set cover: an element has no covering column")
        chosen.append(j)
        rows = a_csc.indices[a_csc.indptr[j]:a_csc.indptr[j + 1]]
        new = rows[~covered[rows]]
        covered[new] = True
        remaining -= len(new)
        for r in new:
            cols = a_csr.indices[a_csr.indptr[r]:a_csr.indptr[r + 1]]
            gain[cols] -= 1
    # redundancy removal, last picks first
    count = np.asarray(a_csc[:, chosen].sum(axis=1)).ravel()
    keep = list(chosen)
    for j in reversed(chosen):
        rows = a_csc.indices[a_csc.indptr[j]:a_csc.indptr[j + 1]]
        if np.all(count[rows] >= 2):
            count[rows] -= 1
            keep.remove(j)
    return np.asarray(sorted(keep), dtype=np.int64)


def lp_bound(a: sparse.csr_matrix) -> float:
    """Optimum of the LP relaxation (a lower bound on the set-cover optimum)."""
    n = a.shape[1]
    res = linprog(np.ones(n), A_ub=-a, b_ub=-np.ones(a.shape[0]), bounds=(0, 1), method="highs")
    if res.status != 0:
        raise RuntimeError(f"set-cover LP failed: {res.message}")
    return float(res.fun)


def _exact_weighted(a: sparse.csr_matrix, cost: np.ndarray, gap: float = 0.0) -> np.ndarray:
    n = a.shape[1]
    res = milp(c=cost, constraints=LinearConstraint(a, lb=np.ones(a.shape[0]), ub=np.inf),
               integrality=np.ones(n), bounds=(0, 1), options={"presolve": True, "mip_rel_gap": gap})
    if res.x is None:
        raise RuntimeError(f"set-cover MILP failed: {res.message}")
    return np.flatnonzero(res.x > 0.5)


def _tiled(a: sparse.csr_matrix, positions: np.ndarray, tile: float) -> np.ndarray:
    """Exact covers of spatial tiles in turn, then removal of redundant picks.

    Tiles are squares of side ``tile`` [m] over the rows' positions, taken
    row of tiles by row of tiles. Each tile's still uncovered rows are
    covered exactly (MILP over every column that covers one of them); ties
    go to columns that also cover uncovered rows outside the tile.
    """
    a_csr = a.tocsr()
    a_csc = a.tocsc()
    a_csc.sort_indices()
    n_rows = a.shape[0]
    key = np.floor(np.asarray(positions, dtype=float) / tile).astype(np.int64)
    tiles, tile_rows = _tile_rows(key)
    covered = np.zeros(n_rows, dtype=bool)
    chosen: list[int] = []
    for rows_t in tile_rows:
        rows = rows_t[~covered[rows_t]]
        if not len(rows):
            continue
        sub = a_csr[rows]
        cols = np.unique(sub.indices)
        sub = sub[:, cols]
        # how many uncovered rows elsewhere each column would also cover (tie-breaker)
        outside = _uncovered_per_column(a_csc, cols, covered) - np.asarray(sub.sum(axis=0)).ravel()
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
        chosen = _improve_tiles(a_csr, a_csc, key, tiles, chosen, tile_rows)
    return np.asarray(sorted(chosen), dtype=np.int64)


def _tile_rows(key: np.ndarray) -> tuple[list[tuple[int, int]], list[np.ndarray]]:
    """Tiles ``(ky, kx)`` in sorted order and the (ascending) rows of each, from the row tile keys (E, 2)."""
    key = np.asarray(key, dtype=np.int64).reshape(-1, 2)
    if not len(key):
        return [], []
    order = np.lexsort((np.arange(len(key)), key[:, 0], key[:, 1]))  # by ky, then kx, then row
    k = key[order]
    cut = np.flatnonzero(np.any(k[1:] != k[:-1], axis=1)) + 1
    starts = np.concatenate([[0], cut])
    tiles = [(int(k[i, 1]), int(k[i, 0])) for i in starts]
    return tiles, np.split(order, cut)


def _column_rows(a_csc: sparse.csc_matrix, cols) -> np.ndarray:
    """The row indices of the non-zeros of columns ``cols`` (concatenated, with repeats)."""
    cols = np.asarray(cols, dtype=np.int64)
    if not len(cols):
        return np.zeros(0, dtype=np.int64)
    start, stop = a_csc.indptr[cols], a_csc.indptr[cols + 1]
    counts = stop - start
    offs = np.repeat(start - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    return a_csc.indices[np.arange(int(counts.sum()), dtype=np.int64) + offs]


def _uncovered_per_column(a_csc: sparse.csc_matrix, cols: np.ndarray, covered: np.ndarray) -> np.ndarray:
    """For each column of ``cols``, how many rows it covers that ``covered`` marks False (float)."""
    counts = np.diff(a_csc.indptr)[cols]
    rows = _column_rows(a_csc, cols)
    owner = np.repeat(np.arange(len(cols)), counts)
    return np.bincount(owner, weights=(~covered[rows]).astype(float), minlength=len(cols))


def _improve_tiles(a_csr: sparse.csr_matrix, a_csc: sparse.csc_matrix, key: np.ndarray, tiles: list,
                   chosen: list[int], tile_rows: list[np.ndarray] | None = None) -> list[int]:
    """One pass of re-solving, tile by tile, the picks that touch the tile with all others fixed.

    The number of chosen columns covering every row is kept up to date, so a
    tile costs what its rows and picks touch, not the whole matrix.
    """
    if tile_rows is None:
        tiles, tile_rows = _tile_rows(key)
    chosen_set = set(chosen)
    n_rows = a_csr.shape[0]
    count = np.bincount(_column_rows(a_csc, sorted(chosen_set)), minlength=n_rows)  # picks per row
    for rows_t in tile_rows:
        if not len(rows_t):
            continue
        touching = np.unique(a_csr[rows_t].indices)
        freed = sorted(c for c in touching.tolist() if c in chosen_set)
        if len(freed) <= 1:
            continue
        freed_rows = _column_rows(a_csc, freed)
        need = np.unique(freed_rows)
        # rows the fixed picks cover: more picks cover them than the freed ones
        by_freed = np.bincount(np.searchsorted(need, freed_rows), minlength=len(need))
        need = need[count[need] - by_freed <= 0]
        if not len(need):
            chosen_set.difference_update(freed)
            np.subtract.at(count, freed_rows, 1)
            continue
        sub = a_csr[need]
        cols = np.unique(sub.indices)
        sub = sub[:, cols]
        keep = _undominated_columns(sub)
        cols, sub = cols[keep], _dedupe_rows(sub[:, keep])
        pick = cols[_exact_weighted(sub, np.ones(len(cols)), TILE_GAP)]
        if len(pick) < len(freed):
            chosen_set.difference_update(freed)
            np.subtract.at(count, freed_rows, 1)
            chosen_set.update(int(c) for c in pick)
            np.add.at(count, _column_rows(a_csc, pick), 1)
    return sorted(chosen_set)


def _undominated_columns(a: sparse.csr_matrix, score: np.ndarray | None = None) -> np.ndarray:
    """Columns not dominated by another.

    Column ``j`` is dominated by ``k`` when ``k`` covers every row ``j`` covers and
    scores at least as high (``score``: a secondary objective, larger is better),
    and is strictly better in one of the two or has a lower index. Removing
    dominated columns changes neither the set-cover optimum nor its LP relaxation.
    """
    a = sparse.csc_matrix(a, dtype=np.int32)
    a.data[:] = 1
    size = np.diff(a.indptr)
    prod = (a.T @ a).tocoo()
    j, k, v = prod.row, prod.col, prod.data
    sc = np.zeros(a.shape[1]) if score is None else np.asarray(score, dtype=float)
    dom = ((j != k) & (v == size[j]) & (sc[k] >= sc[j])
           & ((size[k] > size[j]) | (sc[k] > sc[j]) | (k < j)))
    bad = np.zeros(a.shape[1], dtype=bool)
    bad[j[dom]] = True
    return np.flatnonzero(~bad & (size > 0))


def _drop_redundant(a_csc: sparse.csc_matrix, chosen: list[int]) -> np.ndarray:
    """Remove picks whose rows are all covered by other picks (last picks first)."""
    count = np.asarray(a_csc[:, chosen].sum(axis=1)).ravel()
    keep = list(chosen)
    for j in reversed(chosen):
        rows = a_csc.indices[a_csc.indptr[j]:a_csc.indptr[j + 1]]
        if np.all(count[rows] >= 2):
            count[rows] -= 1
            keep.remove(j)
    return np.asarray(sorted(keep), dtype=np.int64)


def lagrangian_cover(a: sparse.spmatrix, iterations: int = 250, heuristic_every: int = 5
                     ) -> tuple[np.ndarray, float]:
    r"""Set cover by Lagrangian relaxation with a primal heuristic (after Beasley, 1990).

    For multipliers :math:`u \ge 0` on the rows,
    :math:`L(u) = \sum_i u_i + \sum_j \min(0, 1 - \sum_{i \in j} u_i)` is a lower
    bound on the optimum (weak duality). Subgradient steps (Held-Karp, step
    halved after 10 iterations without improvement) raise it; every
    ``heuristic_every`` iterations the columns of negative reduced cost, completed
    greedily (lowest reduced cost per newly covered row) and stripped of
    redundant columns (highest reduced cost first), give a cover. Deterministic.

    Returns:
        ``(columns, lower_bound)``: the best cover found and the best bound.
    """
    a = sparse.csr_matrix(a, dtype=float)
    a.data[:] = 1.0
    a_csc = a.tocsc()
    at = a.T.tocsr()
    n_rows, n_cols = a.shape
    col_size = np.maximum(1.0, np.diff(a_csc.indptr).astype(float))
    u = np.array([np.min(1.0 / col_size[a.indices[a.indptr[r]:a.indptr[r + 1]]]) for r in range(n_rows)])
    best_lb, best_cols = -np.inf, _greedy(a)
    lam, stall = 2.0, 0
    for it in range(iterations):
        reduced = 1.0 - at @ u
        x = reduced < 0
        value = float(u.sum() + reduced[x].sum())
        if value > best_lb + 1e-9:
            best_lb, stall = value, 0
        else:
            stall += 1
            if stall >= 10:
                lam *= 0.5
                stall = 0
        if it % heuristic_every == 0:
            cols = _complete_cover(a, a_csc, np.flatnonzero(x), reduced)
            if len(cols) < len(best_cols):
                best_cols = cols
        if math.ceil(best_lb - 1e-6) >= len(best_cols):
            break  # proven optimal
        g = 1.0 - a @ x.astype(float)
        norm = float(g @ g)
        if norm <= 0 or lam < 1e-4:
            break
        u = np.maximum(0.0, u + lam * max(len(best_cols) - value, 1e-3) / norm * g)
    return np.asarray(sorted(best_cols), dtype=np.int64), best_lb


def _complete_cover(a: sparse.csr_matrix, a_csc: sparse.csc_matrix, start: np.ndarray,
                    reduced: np.ndarray) -> np.ndarray:
    """Extend ``start`` to a cover (cheapest reduced cost per new row), then drop redundant columns."""
    n_rows = a.shape[0]
    count = np.zeros(n_rows, dtype=np.int64)
    chosen = list(int(c) for c in start)
    if chosen:
        count += np.asarray(a_csc[:, chosen].sum(axis=1)).ravel().astype(np.int64)
    for r in np.flatnonzero(count == 0):
        if count[r] > 0:
            continue
        cand = a.indices[a.indptr[r]:a.indptr[r + 1]]
        new = np.array([np.count_nonzero(count[a_csc.indices[a_csc.indptr[c]:a_csc.indptr[c + 1]]] == 0)
                        for c in cand], dtype=float)
        score = (reduced[cand] - reduced.min() + 1e-3) / np.maximum(new, 1.0)
        c = int(cand[np.lexsort((cand, score))[0]])
        chosen.append(c)
        count[a_csc.indices[a_csc.indptr[c]:a_csc.indptr[c + 1]]] += 1
    # redundancy removal: highest reduced cost first
    order = sorted(chosen, key=lambda c: (-reduced[c], c))
    keep = set(chosen)
    for c in order:
        rows = a_csc.indices[a_csc.indptr[c]:a_csc.indptr[c + 1]]
        if np.all(count[rows] >= 2):
            count[rows] -= 1
            keep.discard(c)
    return np.asarray(sorted(keep), dtype=np.int64)


def cover_lower_bound(a: sparse.spmatrix) -> float:
    """A proven lower bound on the set-cover optimum of ``a``, per connected component.

    The LP relaxation where it is small enough (:data:`LP_MAX_NNZ`), else the
    Lagrangian bound of :func:`lagrangian_cover`; each component's bound is
    rounded up (the optimum is an integer).
    """
    a = sparse.csr_matrix(a, dtype=float)
    a.data[:] = 1.0
    n_rows = a.shape[0]
    if n_rows == 0:
        return 0.0
    graph = sparse.bmat([[None, a], [a.T, None]], format="csr")
    _, label = connected_components(graph, directed=False)
    row_label, col_label = label[:n_rows], label[n_rows:]
    total = 0.0
    for comp in np.unique(row_label):
        d = _dedupe_rows(a[np.flatnonzero(row_label == comp)][:, np.flatnonzero(col_label == comp)])
        lb = lp_bound(d) if d.nnz <= LP_MAX_NNZ else lagrangian_cover(d)[1]
        total += math.ceil(lb - 1e-6)
    return float(total)


def set_cover(a: sparse.spmatrix, exact: bool, with_bound: bool = True, positions: np.ndarray | None = None,
              tile: float = 12.0, preference: np.ndarray | None = None) -> CoverResult:
    """Minimum number of columns of the 0/1 matrix ``a`` (elements x candidates) covering every row.

    Args:
        a: incidence, ``a[i, j] = 1`` when candidate ``j`` covers element ``i``;
            every row must have a 1.
        exact: solve every connected component with the MILP; otherwise only
            components with at most :data:`EXACT_MAX_COLUMNS` columns, the
            others tile by tile (``positions`` given) or greedily.
        with_bound: compute a lower bound for components not solved exactly
            (LP relaxation up to :data:`LP_MAX_NNZ` non-zeros, else Lagrangian).
        positions: (E, 2) ground position of every element [m], for tiling.
        tile: tile side [m].
        preference: per candidate, larger is better; breaks ties between minimum
            covers of components solved exactly.
    """
    a = sparse.csr_matrix(a, dtype=float)
    a.data[:] = 1.0
    n_rows, n_cols = a.shape
    if n_rows == 0:
        return CoverResult(np.zeros(0, dtype=np.int64), 0.0, True)
    if np.any(np.diff(a.indptr) == 0):
        raise ValueError("set_cover: some element has no covering candidate")
    graph = sparse.bmat([[None, a], [a.T, None]], format="csr")
    n_comp, label = connected_components(graph, directed=False)
    row_label, col_label = label[:n_rows], label[n_rows:]
    chosen: list[np.ndarray] = []
    bound = 0.0
    optimal = True
    for comp in np.unique(row_label):
        rows = np.flatnonzero(row_label == comp)
        cols = np.flatnonzero(col_label == comp)
        sub = a[rows][:, cols]
        if exact or len(cols) <= EXACT_MAX_COLUMNS:
            pref = None if preference is None else np.asarray(preference, dtype=float)[cols]
            # dominated columns change neither the minimum count nor the best preference among minima
            keep = _undominated_columns(sub, pref)
            pick = _exact(_dedupe_rows(sub[:, keep]), None if pref is None else pref[keep])
            pick = keep[pick]
            bound += len(pick)
        else:
            optimal = False
            if positions is not None:
                pick = _tiled(sub, np.asarray(positions)[rows], tile)
            else:
                pick = _greedy(_dedupe_rows(sub))
            if with_bound:
                d = _dedupe_rows(sub)
                lb = lp_bound(d) if d.nnz <= LP_MAX_NNZ else lagrangian_cover(d)[1]
                bound += math.ceil(lb - 1e-6)
        chosen.append(cols[pick])
    return CoverResult(np.sort(np.concatenate(chosen)), bound, optimal)


def _dedupe_rows(a: sparse.csr_matrix) -> sparse.csr_matrix:
    """Drop duplicate rows (identical covering sets) of a 0/1 CSR matrix."""
    a = a.tocsr()
    a.sort_indices()
    seen: dict[bytes, int] = {}
    keep = []
    for i in range(a.shape[0]):
        key = a.indices[a.indptr[i]:a.indptr[i + 1]].tobytes()
        if key not in seen:
            seen[key] = i
            keep.append(i)
    return a[keep]
