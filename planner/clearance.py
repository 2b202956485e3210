r"""One collision model of the site: the solids of ``spec/scenario.md`` and the ground, for the boom and pad.

Built once per scenario (:class:`SiteModel`) from :func:`planner.solids.site_solids`; the planner's
stroke checks (:mod:`planner.strokeclear`), its boom moves (:mod:`planner.boompath`) and the time
model all query it. The simulator builds its MuJoCo geometry from the same solids.

A query shape is the convex hull of a few points (a boom segment: 2 points; the boom over a whole
stroke: the pyramid from the pivot over the stroke; a pad: its 4 corners) swept by a sphere of
``radius`` (the boom capsule's ``boom_radius``, 0 for a pad square). :meth:`SiteModel.clear` says,
for many shapes at once, whether each keeps at least ``need`` (``mission.clearance``) from every
solid and from the ground plane ``z = 0``, and names the first solid that it does not keep clear.

Why ``coal`` and how it is used: coal (the collision library Pinocchio's ``GeometryModel`` uses; it
comes with ``pin``) computes exact distances between convex shapes (GJK, EPA for penetration),
including hulls of points swept by a sphere (``setSweptSphereRadius``): a capsule is the hull of
two points swept by its radius, the boom over a stroke the hull of five. Its Python calls cost a few
microseconds each, so most shapes are decided before coal is asked, in vectorised numpy, by two
conservative tests that can only prove clearance, never deny it:

1. bounding boxes: the shape's box grown by ``radius + need`` does not meet the solid's box
   (an STR-tree over the solids' ground boxes, then the heights);
2. a face plane of the solid with every point of the shape at least ``radius + need`` outside it
   (a separating plane: the whole swept shape is then at least ``need`` from the solid);
3. a separating axis across an edge of the shape (from its first point: the boom's fan from the
   pivot) and an edge of the solid, with a gap of at least ``radius + need`` (the boom passing
   over a panel's edge, which no face plane of the panel separates).

Only the (shape, solid) pairs that pass neither go to coal. Shapes with at most
:data:`MAX_POINTS` points are given to coal without triangles: coal's support function scans the
points of such small hulls, so no hull needs to be built.
"""

from __future__ import annotations

import copy
import math
import time

import numpy as np
import shapely

from planner.field import Scenario
from planner.solids import Solid, site_solids

#: culprit code of the ground plane ``z = 0`` (solid indices are >= 0)
GROUND = -2
#: up to this many solids, :meth:`SiteModel.near` compares boxes directly (no tree query)
FEW_SOLIDS = 48
#: culprit code of a shape that keeps clear
NONE = -1
#: largest number of points of a query shape (coal scans the points of hulls this small)
MAX_POINTS = 32
#: shapes with at most this many points get the edge-axis test (larger ones go to coal directly: the
#: test's cost grows with the points times the edges)
SAT_MAX_POINTS = 2
#: where :meth:`SiteModel.clear_fans` cuts a fan, as fractions of the way from its apex
FAN_CUTS = (0.5, 0.75)
#: distance kept beyond the clearance by default [m] (plan numbers are rounded to 1e-6 m)
SAFETY = 1e-4
#: (shape, solid) pairs per vectorised plane-test batch (memory: pairs x points x planes floats)
PLANE_BATCH = 40_000


def _coal():
    import coal

    return coal


_NO_TRIANGLES: list = []


def _no_triangles(coal):
    _NO_TRIANGLES.append(coal.StdVec_Triangle())
    return _NO_TRIANGLES[0]


def _convex(coal, points: np.ndarray, radius: float = 0.0):
    """A coal convex of at most :data:`MAX_POINTS` points (no triangles: see the module docstring)."""
    v = coal.StdVec_Vec3s()
    v.extend(list(points))
    c = coal.Convex(v, _NO_TRIANGLES[0] if _NO_TRIANGLES else _no_triangles(coal))
    if radius > 0.0:
        c.setSweptSphereRadius(float(radius))
    return c


def _edge_directions(solid: Solid) -> np.ndarray:
    """Distinct edge directions (E, 3) (unit, up to sign) of a convex piece, coplanar-triangle diagonals
    excluded (an edge counts when its two triangles lie in different planes)."""
    v, f = solid.vertices, solid.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    owner: dict[tuple[int, int], list[int]] = {}
    for t, tri in enumerate(f.tolist()):
        for i in range(3):
            key = tuple(sorted((tri[i], tri[(i + 1) % 3])))
            owner.setdefault(key, []).append(t)
    dirs = []
    for (i, j), ts in owner.items():
        if len(ts) == 2 and np.dot(n[ts[0]], n[ts[1]]) > 1.0 - 1e-9:
            continue  # a diagonal of a flat face
        d = v[j] - v[i]
        d /= np.linalg.norm(d)
        k = int(np.argmax(np.abs(d)))
        dirs.append(d if d[k] > 0 else -d)
    dirs = np.array(dirs).reshape(-1, 3)
    _, first = np.unique(np.round(dirs, 6), axis=0, return_index=True)
    return dirs[np.sort(first)]


def _planes(solid: Solid) -> tuple[np.ndarray, np.ndarray]:
    """Distinct outward face planes ``(normals (F, 3), offsets (F,))`` of a convex piece."""
    v, f = solid.vertices, solid.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    off = np.einsum("ij,ij->i", n, a)
    key = np.round(np.column_stack([n, off]), 9)
    _, first = np.unique(key, axis=0, return_index=True)
    first = np.sort(first)
    return n[first], off[first]


class SiteModel:
    """The site's solids and ground as one collision model (built once per scenario).

    Args:
        scenario: the validated scenario; its robot gives ``boom_radius`` and ``pad_width``,
            its mission ``clearance``.
        safety: kept beyond the clearance by default [m], so that numbers rounded for the plan file
            still keep it (the plan's own re-check uses 0).

    Attributes:
        solids: the convex pieces (:class:`planner.solids.Solid`), panels first in scenario order.
        panel_of: (S,) panel index of each piece, ``-1`` for keep-out prisms.
        clearance: ``mission.clearance`` [m].
        need: the distance :meth:`clear` keeps by default, ``clearance + safety`` [m].
        boom_radius: ``robot.boom_radius`` [m].
        pad_width: ``robot.pad_width`` [m].
    """

    def __init__(self, scenario: Scenario, safety: float = SAFETY) -> None:
        self.scenario = scenario
        self.solids: tuple[Solid, ...] = site_solids(scenario)
        self.clearance = float(scenario.mission.clearance)
        self.need = self.clearance + float(safety)
        self.boom_radius = float(scenario.robot.boom_radius)
        self.pad_width = float(scenario.robot.pad_width)
        n = len(self.solids)
        self.panel_of = np.array([s.index if s.kind == "panel" else -1 for s in self.solids], dtype=np.int64)
        self.names = tuple(s.name for s in self.solids)
        self.lower = np.array([s.lower for s in self.solids], dtype=float).reshape(n, 3)
        self.upper = np.array([s.upper for s in self.solids], dtype=float).reshape(n, 3)
        planes = [_planes(s) for s in self.solids]
        edges = [_edge_directions(s) for s in self.solids]
        e_max = max((len(e) for e in edges), default=1)
        v_max = max((len(s.vertices) for s in self.solids), default=1)
        self.edges = np.zeros((n, e_max, 3))
        self.verts = np.zeros((n, v_max, 3))
        for i, (e, sol) in enumerate(zip(edges, self.solids, strict=True)):
            self.edges[i, : len(e)], self.edges[i, len(e) :] = e, e[0]
            v = sol.vertices
            self.verts[i, : len(v)], self.verts[i, len(v) :] = v, v[0]
        f_max = max((len(p[1]) for p in planes), default=1)
        self.normals = np.zeros((n, f_max, 3))
        self.offsets = np.zeros((n, f_max))
        for i, (nn, off) in enumerate(planes):
            k = len(off)
            # pad with copies of the first plane: harmless for a maximum over planes
            self.normals[i, :k], self.offsets[i, :k] = nn, off
            self.normals[i, k:], self.offsets[i, k:] = nn[0], off[0]
        boxes = shapely.box(self.lower[:, 0], self.lower[:, 1], self.upper[:, 0], self.upper[:, 1])
        self._tree = shapely.STRtree(boxes) if n else None
        self._convex = [None] * n  # coal shapes, made when first needed
        #: counters of the queries so far (shapes, pairs after boxes, pairs after planes = coal calls,
        #: wall time in :meth:`clear` [s])
        self.stats = {"shapes": 0, "box_pairs": 0, "coal_calls": 0, "seconds": 0.0}

    # ------------------------------------------------------------------ helpers
    def with_safety(self, safety: float) -> SiteModel:
        """The same site keeping ``clearance + safety`` by default: the geometry (solids, planes, tree,
        coal shapes) is shared, not rebuilt; the counters are its own."""
        other = copy.copy(self)
        other.need = self.clearance + float(safety)
        other.stats = {"shapes": 0, "box_pairs": 0, "coal_calls": 0, "seconds": 0.0}
        return other

    def solid_convex(self, i: int):
        """The coal shape of solid ``i``."""
        c = self._convex[i]
        if c is None:
            c = _convex(_coal(), self.solids[i].vertices)
            self._convex[i] = c
        return c

    def culprit_name(self, code: int) -> str:
        """A culprit code of :meth:`clear` as words (``"panel A-02"``, ``"the ground"``)."""
        if code == GROUND:
            return "the ground"
        if code < 0:
            return "nothing"
        return self.names[int(code)]

    def near(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pairs ``(query, solid)`` whose axis-aligned boxes overlap; ``lo``/``hi`` (N, 3) [m]."""
        lo = np.atleast_2d(np.asarray(lo, dtype=float))
        hi = np.atleast_2d(np.asarray(hi, dtype=float))
        if self._tree is None or len(lo) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        if len(self.solids) <= FEW_SOLIDS:  # a direct comparison is cheaper than building query boxes
            hit = np.all((lo[:, None, :] <= self.upper[None]) & (hi[:, None, :] >= self.lower[None]), axis=2)
            qi, sj = np.nonzero(hit)
            return qi.astype(np.int64), sj.astype(np.int64)
        # no predicate: the tree's own (closed) envelope test is exactly "the boxes intersect" for boxes
        qi, sj = self._tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        keep = (lo[qi, 2] <= self.upper[sj, 2]) & (hi[qi, 2] >= self.lower[sj, 2])
        return qi[keep].astype(np.int64), sj[keep].astype(np.int64)

    # ------------------------------------------------------------------ the query
    def clear(
        self,
        shapes: np.ndarray,
        radius,
        need: float | None = None,
        own: np.ndarray | None = None,
        ground: bool = True,
        only: int | None = None,
        pairs: tuple | None = None,
        blockers: bool = False,
    ):
        """Which shapes keep ``need`` from every solid (but their own panels') and from the ground.

        Args:
            shapes: (N, K, 3) points [m]; shape ``i`` is the convex hull of ``shapes[i]`` swept
                by a sphere of ``radius[i]``. ``K <= MAX_POINTS``.
            radius: sweep radius [m], scalar or (N,).
            need: the distance to keep [m] (default :attr:`need`).
            own: (N,) or (N, m) panel indices whose solids shape ``i`` may touch (``-1``: none).
            ground: also keep ``need`` from the ground plane ``z = 0``.
            only: check against the solid of this panel only (and the ground, with ``ground``).
            pairs: ``(shape indices, solid indices)``: check only these pairs (the solids that blocked
                a larger shape holding these), instead of every solid near each shape.
            blockers: also return every (shape, solid) pair closer than ``need``.

        Returns:
            ``(ok (N,) bool, culprit (N,) int)``: the culprit is the index of the first solid
            (lowest index) closer than ``need``, :data:`GROUND`, or :data:`NONE`; with ``blockers``
            also ``(shape indices, solid indices)`` of every blocking pair.
        """
        t0 = time.perf_counter()
        try:
            return self._clear(shapes, radius, need, own, ground, only, pairs, blockers)
        finally:
            self.stats["seconds"] += time.perf_counter() - t0

    def _clear(self, shapes, radius, need, own, ground, only, pairs, blockers):
        pts = np.asarray(shapes, dtype=float)
        if pts.ndim == 2:
            pts = pts[:, None, :]
        n_shapes, k = pts.shape[:2]
        if k > MAX_POINTS:
            raise ValueError(f"a query shape has at most {MAX_POINTS} points, got {k}")
        need = self.need if need is None else float(need)
        rad = np.broadcast_to(np.asarray(radius, dtype=float), (n_shapes,))
        reach = rad + need
        culprit = np.full(n_shapes, NONE, dtype=np.int64)
        self.stats["shapes"] += n_shapes
        none = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
        if n_shapes == 0:
            return (np.ones(0, dtype=bool), culprit) + ((none,) if blockers else ())
        if ground:
            culprit[pts[:, :, 2].min(axis=1) - rad < need] = GROUND
        lo = pts.min(axis=1) - reach[:, None]
        hi = pts.max(axis=1) + reach[:, None]
        if pairs is None:
            qi, sj = self.near(lo, hi)
        else:
            qi, sj = (np.asarray(a, dtype=np.int64) for a in pairs)
        if only is not None:
            keep = self.panel_of[sj] == int(only)
            qi, sj = qi[keep], sj[keep]
        if own is not None and len(qi):
            own = np.asarray(own, dtype=np.int64).reshape(n_shapes, -1)
            mine = np.any(own[qi] == self.panel_of[sj][:, None], axis=1) & (self.panel_of[sj] >= 0)
            qi, sj = qi[~mine], sj[~mine]
        self.stats["box_pairs"] += len(qi)
        if len(qi):
            # 2. a separating face plane with every point beyond radius + need
            keep = np.zeros(len(qi), dtype=bool)
            for b0 in range(0, len(qi), PLANE_BATCH):
                sl = slice(b0, b0 + PLANE_BATCH)
                p, s = pts[qi[sl]], sj[sl]
                dist = np.einsum("pkd,pfd->pkf", p, self.normals[s]) - self.offsets[s][:, None, :]
                keep[sl] = dist.min(axis=1).max(axis=1) < reach[qi[sl]]
            qi, sj = qi[keep], sj[keep]
        if len(qi) and 1 < k <= SAT_MAX_POINTS:
            # 3. separating axes across the shape's edges from its first point and the solid's edges
            keep = np.zeros(len(qi), dtype=bool)
            for b0 in range(0, len(qi), PLANE_BATCH):
                sl = slice(b0, b0 + PLANE_BATCH)
                p, s = pts[qi[sl]], sj[sl]
                d = p[:, 1:, :] - p[:, :1, :]  # (P, K-1, 3)
                ax = np.cross(d[:, :, None, :], self.edges[s][:, None, :, :]).reshape(len(p), -1, 3)
                norm = np.linalg.norm(ax, axis=2, keepdims=True)
                ax = np.where(norm > 1e-9, ax / np.maximum(norm, 1e-300), 0.0)
                ps = np.einsum("pkd,pad->pak", p, ax)
                pv = np.einsum("pvd,pad->pav", self.verts[s], ax)
                gap = np.maximum(pv.min(axis=2) - ps.max(axis=2), ps.min(axis=2) - pv.max(axis=2))
                gap = np.where(norm[..., 0] > 1e-9, gap, -np.inf)
                keep[sl] = gap.max(axis=1) < reach[qi[sl]]
            qi, sj = qi[keep], sj[keep]
        if len(qi):
            order = np.lexsort((sj, qi))
            qi, sj = qi[order], sj[order]
            hit, culprit = self._coal_pairs(pts, rad, need, qi, sj, culprit, blockers)
            if blockers:
                return culprit == NONE, culprit, (qi[hit], sj[hit])
        return (culprit == NONE, culprit) + ((none,) if blockers else ())

    def _coal_pairs(self, pts, rad, need, qi, sj, culprit, blockers):
        """coal's distance for the pairs ``(qi, sj)`` (sorted by shape, then solid) that no prefilter
        decided: ``(hit (P,) bool, culprit)``; without ``blockers`` a shape's later solids are skipped
        once one blocks it (the culprit is the lowest-index solid)."""
        coal = _coal()
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        eye = coal.Transform3s()
        distance, clear_res = coal.distance, res.clear
        solid = self._convex
        for j in np.unique(sj).tolist():
            if solid[j] is None:
                self.solid_convex(j)
        cul = culprit.tolist()
        hit = np.zeros(len(qi), dtype=bool)
        last, shape, calls = -1, None, 0
        for m, (i, j) in enumerate(zip(qi.tolist(), sj.tolist(), strict=True)):
            if cul[i] >= 0 and not blockers:
                continue  # already blocked by a solid of lower index
            if i != last:
                # a new convex per shape (writing into one kept convex's points corrupts coal's memory)
                shape = _convex(coal, pts[i], rad[i])
                last = i
            clear_res()
            calls += 1
            if distance(shape, eye, solid[j], eye, req, res) < need:
                hit[m] = True
                if cul[i] < 0:
                    cul[i] = j
        self.stats["coal_calls"] += calls
        return hit, np.array(cul, dtype=np.int64)

    def clear_fans(
        self,
        fans: np.ndarray,
        radius,
        own: np.ndarray | None = None,
        pairs: tuple | None = None,
        cuts: tuple[float, ...] = FAN_CUTS,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`clear` for fans: shapes whose first point is an apex (the pivot) and the rest far away.

        A long fan's bounding box holds many solids it passes far from; cut into pieces between the
        fractions ``cuts`` of the way from the apex (each piece the hull of the points at its two
        cuts, which together hold the fan's hull), each piece's box holds far fewer. Same result as
        :meth:`clear` on the whole fans; ``pairs`` as there (indices of the fans).
        """
        fans = np.asarray(fans, dtype=float)
        n, k = fans.shape[:2]
        apex, far = fans[:, :1, :], fans[:, 1:, :]
        t = np.concatenate([[0.0], np.asarray(cuts, dtype=float), [1.0]])
        pieces = []
        for a, b in zip(t[:-1], t[1:], strict=True):
            lo = apex + a * (far - apex)
            hi = apex + b * (far - apex)
            pieces.append(
                np.concatenate([apex, hi], axis=1) if a == 0.0 else np.concatenate([lo, hi], axis=1)
            )
        m = len(pieces)
        width = max(p.shape[1] for p in pieces)
        stack = np.stack(
            [
                np.concatenate([p, np.repeat(p[:, -1:, :], width - p.shape[1], axis=1)], axis=1)
                for p in pieces
            ],
            axis=1,
        ).reshape(n * m, width, 3)
        rad = np.repeat(np.broadcast_to(np.asarray(radius, dtype=float), (n,)), m)
        own_rep = (
            None if own is None else np.repeat(np.asarray(own, dtype=np.int64).reshape(n, -1), m, axis=0)
        )
        sub = None
        if pairs is not None:
            rows, sol = (np.asarray(x, dtype=np.int64) for x in pairs)
            sub = ((rows[:, None] * m + np.arange(m)[None, :]).ravel(), np.repeat(sol, m))
        ok, cul = self.clear(stack, rad, own=own_rep, pairs=sub)
        ok = ok.reshape(n, m)
        cul = cul.reshape(n, m)
        first = np.argmin(ok, axis=1)
        return ok.all(axis=1), np.where(ok.all(axis=1), NONE, cul[np.arange(n), first])

    def distance(
        self, points: np.ndarray, radius: float = 0.0, own=(), ground: bool = True
    ) -> tuple[float, int]:
        """Exact clearance [m] of one shape (hull of ``points`` swept by ``radius``) and its nearest solid.

        The smallest distance to any solid not of the panels ``own`` (and to the ground), with the
        index of that solid (:data:`GROUND` for the ground, :data:`NONE` when there is nothing).
        Negative when the shape penetrates a solid. For messages and tests; slow.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        best, who = math.inf, NONE
        if ground:
            best, who = float(pts[:, 2].min() - radius), GROUND
        coal = _coal()
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        eye = coal.Transform3s()
        shape = _convex(coal, pts, radius)
        own_set = {int(o) for o in own}
        for j in range(len(self.solids)):
            if self.panel_of[j] >= 0 and int(self.panel_of[j]) in own_set:
                continue
            res.clear()
            d = float(coal.distance(shape, eye, self.solid_convex(j), eye, req, res))
            if d < best:
                best, who = d, j
        return best, who


__all__ = ["GROUND", "MAX_POINTS", "NONE", "SAFETY", "SiteModel"]
