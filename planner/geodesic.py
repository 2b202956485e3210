"""A coarse grid of the site for obstacle-aware distances and guide paths.

Cells of ``resolution`` [m] cover ``site.bounds``; a cell is open when the
distance from its centre to every obstacle and to the bounds edge (its
*clearance*) is at least the rover's half width: any free footprint contains
the disc of that radius around the base origin, so the base origin never
crosses a closed cell's centre. Moves go to the 8 neighbours, weighted by
their length and a penalty for clearance below ``preferred`` so that guide
paths keep to the middle of aisles.

Used by :mod:`planner.drives` (a guide path for legs whose direct
Reeds-Shepp curve collides) and :mod:`planner.order` (detour lengths of
stance pairs separated by obstacles). It is a heuristic: drive paths are
always checked with the exact footprint.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from planner.collision import FootprintChecker


class GeodesicGrid:
    """Clearance grid and its 8-connected graph.

    Args:
        checker: the scenario's footprint checker (bounds, obstacles, footprint size).
        resolution: cell size [m].
        preferred: clearance [m] below which moves cost more (default: half the
            footprint diagonal plus 0.3 m).
        penalty: cost factor at zero extra clearance: a move costs
            ``length * (1 + penalty * max(0, preferred - c) / preferred)``.
        slack: a cell is open when its clearance is at least the footprint's
            inscribed radius minus ``slack`` [m] (default a quarter cell). With
            ``slack >= resolution / sqrt(2)`` the grid is *complete*: the cells
            that any continuous motion of free poses passes through are open
            (clearance is 1-Lipschitz), so two poses in different components
            cannot be joined by any drive.
    """

    def __init__(
        self,
        checker: FootprintChecker,
        resolution: float = 0.5,
        preferred: float | None = None,
        penalty: float = 3.0,
        slack: float | None = None,
    ) -> None:
        self.res = float(resolution)  # [m]
        (xmin, xmax), (ymin, ymax) = checker.bounds
        self.x0, self.y0 = xmin, ymin
        self.nx = max(1, math.ceil((xmax - xmin) / self.res))
        self.ny = max(1, math.ceil((ymax - ymin) / self.res))
        xs = xmin + (np.arange(self.nx) + 0.5) * self.res
        ys = ymin + (np.arange(self.ny) + 0.5) * self.res
        gx, gy = np.meshgrid(xs, ys, indexing="ij")  # (nx, ny)
        self.centres = np.stack([gx.ravel(), gy.ravel()], axis=1)  # node k = ix * ny + iy
        clear = _centre_clearance(checker, self.res, self.centres)
        self.clearance = clear  # [m] per cell centre
        # inscribed radius of the (margin-grown) footprint: every free pose keeps this disc clear
        self.required = min(checker.half_width, checker.half_length)  # [m]
        self.slack = 0.25 * self.res if slack is None else float(slack)  # [m]
        self.open = clear >= self.required - self.slack
        self._labels: np.ndarray | None = None
        pref = (
            math.hypot(checker.half_length, checker.half_width) + 0.3
            if preferred is None
            else float(preferred)
        )
        factor = 1.0 + penalty * np.clip(pref - clear, 0.0, None) / pref
        #: smallest cost factor of a move: an edge costs at least this times its length (window bound)
        self._factor_min = min(1.0, float(factor.min())) if len(factor) else 1.0
        n = self.nx * self.ny
        ix, iy = np.divmod(np.arange(n), self.ny)
        rows, cols, wts = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            ok = (ix + dx < self.nx) & (iy + dy >= 0) & (iy + dy < self.ny)
            a = np.flatnonzero(ok)
            b = (ix[ok] + dx) * self.ny + iy[ok] + dy
            keep = self.open[a] & self.open[b]
            a, b = a[keep], b[keep]
            w = self.res * math.hypot(dx, dy) * 0.5 * (factor[a] + factor[b])
            rows += [a, b]
            cols += [b, a]
            wts += [w, w]
        self.graph = csr_matrix(
            (np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        )

    def node(self, xy, search: float = 2.0) -> int:
        """Index of the open cell nearest to ``xy`` within ``search`` [m], or -1."""
        x, y = float(xy[0]), float(xy[1])
        ix = min(self.nx - 1, max(0, int((x - self.x0) // self.res)))
        iy = min(self.ny - 1, max(0, int((y - self.y0) // self.res)))
        k = ix * self.ny + iy
        if self.open[k]:
            return k
        r = max(1, math.ceil(search / self.res))
        i0, i1 = max(0, ix - r), min(self.nx, ix + r + 1)
        j0, j1 = max(0, iy - r), min(self.ny, iy + r + 1)
        ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
        cand = (ii * self.ny + jj).ravel()
        cand = cand[self.open[cand]]
        if not len(cand):
            return -1
        d = np.hypot(self.centres[cand, 0] - x, self.centres[cand, 1] - y)
        best = int(np.argmin(d))
        return int(cand[best]) if d[best] <= search else -1

    def _component_labels(self) -> np.ndarray:
        """Connected-component label of every cell (-1: closed); computed once."""
        if self._labels is None:
            from scipy.sparse.csgraph import connected_components

            _, labels = connected_components(self.graph, directed=False)
            self._labels = np.where(self.open, labels, -1)
        return self._labels

    def component(self, xy) -> int:
        """Connected-component label of the open cell containing ``xy`` (-1 if that cell is closed)."""
        self._component_labels()
        ix = min(self.nx - 1, max(0, int((float(xy[0]) - self.x0) // self.res)))
        iy = min(self.ny - 1, max(0, int((float(xy[1]) - self.y0) // self.res)))
        return int(self._labels[ix * self.ny + iy])

    def distances(self, source_xy, targets_xy, limit: float = np.inf) -> np.ndarray:
        """Grid distances [m] from ``source_xy`` to ``targets_xy`` (inf: unreachable or beyond ``limit``).

        The distance runs between the nearest open cells; the offsets from
        the points to their cells are added as straight lines.
        """
        targets_xy = np.atleast_2d(np.asarray(targets_xy, dtype=float))
        s = self.node(source_xy)
        out = np.full(len(targets_xy), np.inf)
        if s < 0:
            return out
        dist = dijkstra(self.graph, directed=True, indices=s, limit=limit)
        s_off = math.hypot(*(self.centres[s] - np.asarray(source_xy[:2], dtype=float)))
        for i, t in enumerate(targets_xy):
            k = self.node(t)
            if k >= 0 and np.isfinite(dist[k]):
                out[i] = dist[k] + s_off + math.hypot(*(self.centres[k] - t[:2]))
        return out

    def path(self, a_xy, b_xy, limit: float = np.inf, window: bool = True) -> np.ndarray | None:
        """Polyline (M, 2) [m] from ``a_xy`` to ``b_xy`` through open cells, or None if there is none.

        With ``window`` the search first runs on a box of cells around the two
        ends (grown until the box provably holds a shortest path, see
        :meth:`_window_chain`), so its cost follows the leg, not the site; it
        falls back to the whole grid when the box would cover it.
        """
        s, t = self.node(a_xy), self.node(b_xy)
        if s < 0 or t < 0:
            return None
        if window and self._component_labels()[s] != self._component_labels()[t]:
            return None  # no path at all (the whole-grid search would find none either)
        chain = self._window_chain(s, t, limit) if window else _FULL
        if chain is _FULL:
            chain = self._full_chain(s, t, limit)
        if chain is None:
            return None
        cells = self.centres[chain]
        return np.vstack([np.asarray(a_xy[:2], dtype=float), cells, np.asarray(b_xy[:2], dtype=float)])

    def _full_chain(self, s: int, t: int, limit: float) -> list[int] | None:
        """Cells from ``s`` to ``t`` of a shortest path over the whole grid, or None."""
        dist, pred = dijkstra(self.graph, directed=True, indices=s, limit=limit, return_predecessors=True)
        if not np.isfinite(dist[t]):
            return None
        chain = [t]
        while chain[-1] != s:
            chain.append(int(pred[chain[-1]]))
        return chain[::-1]

    def _window_chain(self, s: int, t: int, limit: float):
        """Shortest path ``s -> t`` on a box of cells around both ends, or :data:`_FULL`.

        Every edge costs at least the distance between its cell centres times
        the smallest clearance factor (1 unless the penalty is negative), so a
        path that leaves the box through a cell beyond one of its sides costs
        at least the detour to that side (times that factor); when
        the box's shortest path is strictly cheaper than every such detour it
        is a shortest path of the whole grid. Otherwise the box doubles its
        margin; once it would cover the grid, :data:`_FULL` tells the caller
        to search the whole grid. Returns None when no path within ``limit``
        exists (proved the same way).
        """
        nx, ny, res = self.nx, self.ny, self.res
        sx, sy = divmod(s, ny)
        tx, ty = divmod(t, ny)
        span = max(abs(sx - tx), abs(sy - ty))
        pad = max(math.ceil(WINDOW_PAD / res), span // 2 + 1)
        xs = self.x0 + (sx + 0.5) * res
        ys = self.y0 + (sy + 0.5) * res
        xt = self.x0 + (tx + 0.5) * res
        yt = self.y0 + (ty + 0.5) * res
        while True:
            i0, i1 = max(0, min(sx, tx) - pad), min(nx, max(sx, tx) + pad + 1)
            j0, j1 = max(0, min(sy, ty) - pad), min(ny, max(sy, ty) + pad + 1)
            if i0 == 0 and j0 == 0 and i1 == nx and j1 == ny:
                return _FULL
            # the cheapest way out of the box and back: through the nearest cell column / row beyond a side
            exits = [np.inf]
            if i0 > 0:
                exits.append(xs + xt - 2.0 * (self.x0 + (i0 - 0.5) * res))
            if i1 < nx:
                exits.append(2.0 * (self.x0 + (i1 + 0.5) * res) - xs - xt)
            if j0 > 0:
                exits.append(ys + yt - 2.0 * (self.y0 + (j0 - 0.5) * res))
            if j1 < ny:
                exits.append(2.0 * (self.y0 + (j1 + 0.5) * res) - ys - yt)
            if self._factor_min <= 0.0:
                return _FULL  # (a negative penalty) moves may cost nothing: no bound
            exit_cost = min(exits) * self._factor_min * (1.0 - 1e-9) - 1e-9
            sub, wy = self._window_graph(i0, i1, j0, j1)
            ls = (sx - i0) * wy + (sy - j0)
            lt = (tx - i0) * wy + (ty - j0)
            dist, pred = dijkstra(sub, directed=True, indices=ls, limit=limit, return_predecessors=True)
            d = float(dist[lt])
            if math.isfinite(d) and d < exit_cost:
                chain = [lt]
                while chain[-1] != ls:
                    chain.append(int(pred[chain[-1]]))
                li = np.array(chain[::-1], dtype=np.int64)
                wx, wy_ = np.divmod(li, wy)
                return ((wx + i0) * ny + (wy_ + j0)).tolist()
            if not math.isfinite(d) and exit_cost > limit:
                return None  # any path would leave the box and cost more than the limit
            pad *= 2

    def _window_graph(self, i0: int, i1: int, j0: int, j1: int) -> tuple[csr_matrix, int]:
        """The graph restricted to cells ``ix`` in ``[i0, i1)``, ``iy`` in ``[j0, j1)``, numbered
        ``(ix - i0) * (j1 - j0) + (iy - j0)`` (the global order), and the window's ``ny``."""
        ny = self.ny
        wx, wy = i1 - i0, j1 - j0
        rows = (np.arange(i0, i1)[:, None] * ny + np.arange(j0, j1)[None, :]).ravel()
        g = self.graph
        start, stop = g.indptr[rows], g.indptr[rows + 1]
        counts = stop - start
        # gather the rows' entries in order
        offs = np.repeat(start - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
        take = np.arange(int(counts.sum()), dtype=np.int64) + offs
        cols = g.indices[take].astype(np.int64)
        data = g.data[take]
        row_local = np.repeat(np.arange(len(rows), dtype=np.int64), counts)
        cx, cy = np.divmod(cols, ny)
        inside = (cx >= i0) & (cx < i1) & (cy >= j0) & (cy < j1)
        local = (cx[inside] - i0) * wy + (cy[inside] - j0)
        n = wx * wy
        sub = csr_matrix((data[inside], (row_local[inside], local)), shape=(n, n))
        return sub, wy


#: margin of the first search window around a leg's ends [m] (it doubles until it provably suffices)
WINDOW_PAD = 6.0
#: sentinel of :meth:`GeodesicGrid._window_chain`: search the whole grid
_FULL = object()


def _centre_clearance(checker: FootprintChecker, res: float, centres: np.ndarray) -> np.ndarray:
    """Distance [m] of each cell centre to the nearest obstacle and to the (margin-shrunk) bounds; cached."""
    cache = checker.__dict__.setdefault("_centre_clearance", {})
    if res in cache:
        return cache[res]
    (xmin, xmax), (ymin, ymax) = checker.bounds
    m = checker.margin
    x, y = centres[:, 0], centres[:, 1]
    clear = np.minimum.reduce([x - xmin - m, xmax - m - x, y - ymin - m, ymax - m - y])
    if checker._tree is not None:
        pts = shapely.points(centres)
        (qi, _), dist = checker._tree.query_nearest(pts, return_distance=True, all_matches=False)
        d_obs = np.full(len(pts), np.inf)
        np.minimum.at(d_obs, qi, dist)
        clear = np.minimum(clear, d_obs)
    cache[res] = clear
    return clear


def geodesic_grid(
    checker: FootprintChecker, resolution: float = 0.5, penalty: float = 3.0, slack: float | None = None
) -> GeodesicGrid:
    """The :class:`GeodesicGrid` of a checker, built once per setting and cached on it."""
    cache = checker.__dict__.setdefault("_geodesic_grids", {})
    key = (float(resolution), float(penalty), slack)
    if key not in cache:
        cache[key] = GeodesicGrid(checker, resolution=resolution, penalty=penalty, slack=slack)
    return cache[key]


def connected(checker: FootprintChecker, a, b, resolution: float = 0.5) -> bool:
    """False only when no drive can join the free poses ``a`` and ``b`` (complete grid test).

    Poses that are not free may give either answer.
    """
    grid = geodesic_grid(
        checker, resolution=resolution, penalty=0.0, slack=resolution / math.sqrt(2.0) + 1e-9
    )
    ca, cb = grid.component(a), grid.component(b)
    return ca >= 0 and ca == cb
