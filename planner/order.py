r"""Stance ordering: a short tour from the start pose under Reeds-Shepp distance.

The rover visits every stance once, starting at ``site.start`` and, when
``mission.return_to_start``, coming back to it. Costs are Reeds-Shepp path
lengths (OMPL ``ReedsSheppStateSpace(turning_radius).distance``) [m]. They
are symmetric (a reversible car drives any path backwards at the same cost);
each pair is evaluated in a fixed order so the cost matrix is exactly
symmetric.

Up to ``exact_max`` (8) stances every order is enumerated (the optimum).
Beyond that (deterministic for a given ``seed``):

1. candidate neighbours: the ``2k`` nearest stances in the plane
   (:class:`scipy.spatial.cKDTree`; Reeds-Shepp distance is at least the
   Euclidean distance), of which the ``k`` closest under Reeds-Shepp are
   kept; Reeds-Shepp costs are computed only where a move needs them
   (cached);
2. nearest-neighbour construction along those lists;
3. local search with don't-look bits: 2-opt (both tour neighbours) and
   Or-opt (moving runs of 1–3 stances, either way round) restricted to the
   candidate lists;
4. ``kicks`` perturbations (a random local double bridge, seeded), each
   followed by local search, kept only if the tour gets shorter.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.spatial import cKDTree

_EPS = 1e-9  # [m] smallest gain that counts as an improvement


class _RSCost:
    """Cached Reeds-Shepp distances between node ``0`` (start) and nodes ``1..N`` (stances).

    With a ``detour`` matrix (N+1, N+1) [m] the cost of a pair is its
    Reeds-Shepp distance plus the detour.
    """

    def __init__(self, nodes: np.ndarray, turning_radius: float, detour: np.ndarray | None = None) -> None:
        import ompl.base as ob

        self.space = ob.ReedsSheppStateSpace(float(turning_radius))
        self.nodes = nodes
        self.detour = detour
        self.a, self.b = self.space.allocState(), self.space.allocState()
        self.cache: dict[tuple[int, int], float] = {}

    def __call__(self, i: int, j: int) -> float:
        if i == j:
            return 0.0
        key = (i, j) if i < j else (j, i)
        d = self.cache.get(key)
        if d is None:
            p, q = self.nodes[key[0]], self.nodes[key[1]]
            a, b = self.a, self.b
            a.setX(p[0])
            a.setY(p[1])
            a.setYaw(p[2])
            b.setX(q[0])
            b.setY(q[1])
            b.setYaw(q[2])
            d = float(self.space.distance(a, b))
            if self.detour is not None:
                d += float(self.detour[key[0], key[1]])
            self.cache[key] = d
        return d


def _wrapped_nodes(start_pose, poses) -> np.ndarray:
    nodes = np.vstack([np.asarray(start_pose, dtype=float).reshape(1, 3), np.asarray(poses, dtype=float)])
    nodes[:, 2] = (nodes[:, 2] + math.pi) % (2.0 * math.pi) - math.pi  # OMPL's SO(2) range
    return nodes


def _validate(start_pose, poses, turning_radius) -> np.ndarray:
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3) [x, y, yaw], got {poses.shape}")
    if not (np.isfinite(poses).all() and np.isfinite(np.asarray(start_pose, dtype=float)).all()):
        raise ValueError("stance and start poses must be finite")
    if not (math.isfinite(turning_radius) and turning_radius > 0.0):
        raise ValueError(f"turning_radius must be > 0 [m], got {turning_radius!r}")
    return poses


def rs_distance(p, q, turning_radius: float) -> float:
    """Reeds-Shepp path length [m] between two poses ``(x, y, yaw)`` (OMPL)."""
    cost = _RSCost(_wrapped_nodes(p, np.asarray(q, dtype=float).reshape(1, 3)), turning_radius)
    return cost(0, 1)


def tour_length(start_pose, poses, order, turning_radius: float, return_to_start: bool) -> float:
    """Reeds-Shepp length [m] of ``start -> poses[order[0]] -> ... (-> start)``."""
    poses = _validate(start_pose, poses, turning_radius)
    cost = _RSCost(_wrapped_nodes(start_pose, poses), turning_radius)
    seq = [0] + [int(i) + 1 for i in order]
    total = sum(cost(a, b) for a, b in zip(seq[:-1], seq[1:], strict=True))
    if return_to_start:
        total += cost(seq[-1], 0)
    return float(total)


def nearest_neighbour_order(start_pose, poses, turning_radius: float, k: int = 10) -> list[int]:
    """Greedy tour: always drive to the Reeds-Shepp-nearest unvisited stance among the candidates.

    The candidates are the ``k`` nearest stances under Reeds-Shepp among the
    ``2k`` nearest in the plane; when all of them are visited, the ``2k``
    nearest unvisited stances in the plane.
    """
    poses = _validate(start_pose, poses, turning_radius)
    nodes = _wrapped_nodes(start_pose, poses)
    cost = _RSCost(nodes, turning_radius)
    neigh = _neighbours(nodes, cost, k)
    return [i - 1 for i in _nearest_neighbour(nodes, cost, neigh, k)[1:]]


def order_stances(
    start_pose,
    poses,
    turning_radius: float,
    return_to_start: bool,
    seed: int = 0,
    *,
    k: int = 10,
    kicks: int | None = None,
    exact_max: int = 8,
    checker=None,
) -> list[int]:
    """Visiting order of the stances: a short Reeds-Shepp tour from ``start_pose``.

    Args:
        start_pose: ``site.start`` ``(x, y, yaw)`` [m, m, rad].
        poses: stance base poses (N, 3) ``[x, y, yaw]``.
        turning_radius: ``robot.turning_radius`` [m].
        return_to_start: the tour closes back at ``start_pose`` (``mission.return_to_start``).
        seed: seed of the perturbations (same inputs and seed, same order).
        k: candidate neighbours per stance.
        kicks: number of perturbation rounds; default ``min(100, 10 N)``.
        exact_max: up to this many stances the optimum is found by enumerating every order.
        checker: the scenario's :class:`planner.collision.FootprintChecker`. When given,
            the cost of a pair separated by obstacles (rows of panels, keep-outs) grows by its
            detour: ``max(0, g - 1.09 e - 2 m)`` with ``g`` the pair's distance on a 1 m
            clearance grid (:mod:`planner.geodesic`) and ``e`` the straight-line distance;
            pairs with no grid path cost 10 km more. Without it, pure Reeds-Shepp distance.

    Returns:
        Indices into ``poses``, in visiting order (a permutation of ``range(N)``).
    """
    poses = _validate(start_pose, poses, turning_radius)
    n = len(poses)
    if n <= 1:
        return list(range(n))
    nodes = _wrapped_nodes(start_pose, poses)
    detour = None if checker is None else detour_matrix(checker, nodes)
    cost = _RSCost(nodes, turning_radius, detour)
    if n <= exact_max:
        return _exact(cost, n, bool(return_to_start))
    neigh = _neighbours(nodes, cost, k)
    tour = _Tour(_nearest_neighbour(nodes, cost, neigh, k), cost, neigh, closed=bool(return_to_start))
    tour.local_search(range(n + 1))
    rng = np.random.default_rng(seed)
    kicks = min(100, 10 * n) if kicks is None else int(kicks)
    best, best_len = list(tour.t), tour.length()
    for _ in range(kicks if n >= 3 else 0):
        touched = tour.double_bridge(rng)
        tour.local_search(touched)
        length = tour.length()
        if length < best_len - _EPS:
            best, best_len = list(tour.t), length
        else:
            tour.reset(best)
    return [i - 1 for i in best[1:]]


UNREACHABLE = 1.0e4  # [m] extra cost of a pair with no path on the grid


def detour_matrix(checker, nodes: np.ndarray, resolution: float = 1.0) -> np.ndarray:
    """(M, M) detours [m] of node pairs around obstacles (see :func:`order_stances`, ``checker``)."""
    from scipy.sparse.csgraph import dijkstra

    from planner.geodesic import geodesic_grid

    grid = geodesic_grid(checker, resolution=resolution, penalty=0.0)
    m = len(nodes)
    cells = np.array([grid.node(p, search=3.0) for p in nodes])
    xy = nodes[:, :2]
    geo = np.full((m, m), np.inf)
    ok = np.flatnonzero(cells >= 0)
    uniq, inv = np.unique(cells[ok], return_inverse=True)
    for lo in range(0, len(uniq), 64):
        dist = dijkstra(grid.graph, directed=True, indices=uniq[lo : lo + 64])
        for r in range(dist.shape[0]):
            src = ok[inv == lo + r]
            geo[np.ix_(src, ok)] = dist[r, cells[ok]][None, :]
    off = np.hypot(*(grid.centres[np.maximum(cells, 0)] - xy).T)
    geo += off[:, None]
    geo += off[None, :]
    for i in range(m):  # row by row: no second (M, M) temporary
        geo[i] -= 1.09 * np.hypot(xy[i, 0] - xy[:, 0], xy[i, 1] - xy[:, 1]) + 2.0 * resolution
    detour = geo
    np.clip(detour, 0.0, None, out=detour)
    detour[~np.isfinite(detour)] = UNREACHABLE
    np.minimum(detour, detour.T, out=detour)  # exact symmetry
    np.fill_diagonal(detour, 0.0)
    return detour


def _exact(cost: _RSCost, n: int, closed: bool) -> list[int]:
    """Optimal order by enumerating all ``n!`` orders (small ``n``); ties: first in lexicographic order."""
    d = np.array([[cost(i, j) for j in range(n + 1)] for i in range(n + 1)])
    perms = np.array(list(itertools.permutations(range(1, n + 1))), dtype=np.intp)
    total = d[0, perms[:, 0]] + d[perms[:, :-1], perms[:, 1:]].sum(axis=1)
    if closed:
        total = total + d[perms[:, -1], 0]
    return [int(i) - 1 for i in perms[int(np.argmin(total))]]


def _neighbours(nodes: np.ndarray, cost: _RSCost, k: int) -> list[list[int]]:
    """For every node, up to ``k`` other nodes closest under Reeds-Shepp among its ``2k`` planar nearest."""
    m = len(nodes)
    kk = min(m, 2 * k + 1)
    _, idx = cKDTree(nodes[:, :2]).query(nodes[:, :2], k=kk)
    idx = np.asarray(idx).reshape(m, kk)
    out: list[list[int]] = []
    for i in range(m):
        cand = [int(j) for j in idx[i] if j != i and j < m]
        cand.sort(key=lambda j: (cost(i, j), j))
        out.append(cand[:k])
    # make the lists symmetric: if j is a candidate of i, i is one of j
    sets = [set(c) for c in out]
    for i in range(m):
        for j in out[i]:
            if i not in sets[j]:
                sets[j].add(i)
                out[j].append(i)
    for i in range(m):
        out[i].sort(key=lambda j: (cost(i, j), j))
    return out


def _nearest_neighbour(nodes: np.ndarray, cost: _RSCost, neigh: list[list[int]], k: int) -> list[int]:
    m = len(nodes)
    visited = np.zeros(m, dtype=bool)
    visited[0] = True
    tour, cur = [0], 0
    xy = nodes[:, :2]
    for _ in range(m - 1):
        cand = [j for j in neigh[cur] if not visited[j]]
        if not cand:
            rest = np.flatnonzero(~visited)
            d = np.hypot(*(xy[rest] - xy[cur]).T)
            take = rest[np.argsort(d, kind="stable")[: 2 * k]]
            cand = [int(j) for j in take]
        nxt = min(cand, key=lambda j: (cost(cur, j), j))
        visited[nxt] = True
        tour.append(nxt)
        cur = nxt
    return tour


class _Tour:
    """A tour over nodes ``0..N`` with node 0 fixed at position 0; open or closed."""

    def __init__(self, t: list[int], cost: _RSCost, neigh: list[list[int]], closed: bool) -> None:
        self.cost, self.neigh, self.closed = cost, neigh, closed
        self.reset(t)

    def reset(self, t: list[int]) -> None:
        self.t = list(t)
        self.n = len(self.t)
        self.pos = [0] * self.n
        for p, v in enumerate(self.t):
            self.pos[v] = p

    def length(self) -> float:
        t, c = self.t, self.cost
        total = math.fsum(c(t[i], t[i + 1]) for i in range(self.n - 1))
        return total + (c(t[-1], t[0]) if self.closed else 0.0)

    # edge (position p) -> (position p + 1); past the end: back to 0 if closed, else free
    def _succ(self, p: int) -> int:
        if p + 1 < self.n:
            return self.t[p + 1]
        return self.t[0] if self.closed else -1

    def _d(self, a: int, b: int) -> float:
        return 0.0 if a < 0 or b < 0 else self.cost(a, b)

    def _reverse(self, i: int, j: int) -> None:
        """Reverse positions i..j (1 <= i <= j)."""
        t, pos = self.t, self.pos
        t[i : j + 1] = t[i : j + 1][::-1]
        for p in range(i, j + 1):
            pos[t[p]] = p

    def _try_2opt(self, a: int) -> list[int] | None:
        """2-opt moves creating an edge (a, c), c a candidate of a. Returns the touched nodes or None."""
        pos, t = self.pos, self.t
        pa = pos[a]
        for c in self.neigh[a]:
            d_ac = self.cost(a, c)
            pc = pos[c]
            # successor variant: remove (a, succ a), (c, succ c); add (a, c), (succ a, succ c)
            sa = self._succ(pa)
            if d_ac < self._d(a, sa) - _EPS:
                i, j = (pa, pc) if pa < pc else (pc, pa)
                if j > i + 1:
                    x, y = t[i], t[j]
                    x1, y1 = t[i + 1], self._succ(j)
                    gain = self._d(x, x1) + self._d(y, y1) - self.cost(x, y) - self._d(x1, y1)
                    if gain > _EPS:
                        self._reverse(i + 1, j)
                        return [n for n in (x, y, x1, y1) if n >= 0]
            # predecessor variant: remove (pred a, a), (pred c, c); add (pred a, pred c), (a, c)
            if pa >= 1 and pc >= 1:
                qa = t[pa - 1]
                if d_ac < self.cost(qa, a) - _EPS:
                    i, j = (pa - 1, pc - 1) if pa < pc else (pc - 1, pa - 1)
                    if j > i + 1:
                        x, y = t[i], t[j]
                        x1, y1 = t[i + 1], self._succ(j)
                        gain = self._d(x, x1) + self._d(y, y1) - self.cost(x, y) - self._d(x1, y1)
                        if gain > _EPS:
                            self._reverse(i + 1, j)
                            return [n for n in (x, y, x1, y1) if n >= 0]
        return None

    def _try_oropt(self, a: int) -> list[int] | None:
        """Move a run of 1-3 nodes starting or ending at ``a`` next to a candidate of one of its ends."""
        pos, t, n = self.pos, self.t, self.n
        pa = pos[a]
        if pa == 0:
            return None
        for length in (1, 2, 3):
            for i in (pa, pa - length + 1):  # run t[i .. i+length-1] containing a at one end
                j = i + length - 1
                if i < 1 or j >= n:
                    continue
                s0, s1 = t[i], t[j]
                prev, nxt = t[i - 1], self._succ(j)
                remove_gain = self.cost(prev, s0) + self._d(s1, nxt) - self._d(prev, nxt)
                if remove_gain <= _EPS:
                    continue
                run = set(t[i : j + 1])
                for end in (s0, s1):
                    for c in self.neigh[end]:
                        if c in run or c == prev:
                            continue
                        e = self._succ(pos[c])
                        if e in run:
                            continue
                        base = self._d(c, e)
                        # insert between c and e: c -> x ... y -> e
                        for x, y in ((s0, s1), (s1, s0)):
                            add = self.cost(c, x) + self._d(y, e) - base
                            if remove_gain - add > _EPS:
                                self._move(i, j, c, reverse=(x == s1 and length > 1))
                                return [v for v in (prev, nxt, c, e, s0, s1) if v >= 0]
        return None

    def _move(self, i: int, j: int, c: int, reverse: bool) -> None:
        seg = self.t[i : j + 1]
        if reverse:
            seg = seg[::-1]
        rest = self.t[:i] + self.t[j + 1 :]
        k = rest.index(c)
        self.reset(rest[: k + 1] + seg + rest[k + 1 :])

    def local_search(self, active) -> None:
        """2-opt + Or-opt until no candidate move improves; ``active`` nodes are examined first."""
        queue = list(dict.fromkeys(int(v) for v in active))
        inq = set(queue)
        head = 0
        while head < len(queue):
            a = queue[head]
            head += 1
            inq.discard(a)
            touched = self._try_2opt(a) or self._try_oropt(a)
            if touched:
                for v in [a, *touched]:
                    if v not in inq:
                        inq.add(v)
                        queue.append(v)
            if head > 4096 and head * 2 > len(queue):
                queue, head = queue[head:], 0

    def double_bridge(self, rng: np.random.Generator) -> list[int]:
        """A random local double bridge ``A B C D -> A C B D`` within a window; returns the touched nodes."""
        n = self.n
        w = min(n - 1, 30)
        p1 = int(rng.integers(1, n - 2)) if n > 3 else 1
        p2 = min(n - 1, p1 + int(rng.integers(1, max(2, w // 3))))
        p3 = min(n, p2 + int(rng.integers(1, max(2, w // 3))))
        if not (1 <= p1 < p2 < p3 <= n):
            return []
        t = self.t
        touched = (
            [t[p - 1] for p in (p1, p2, p3)] + [t[p] for p in (p1, p2) if p < n] + ([t[p3]] if p3 < n else [])
        )
        self.reset(t[:p1] + t[p2:p3] + t[p1:p2] + t[p3:])
        return touched
