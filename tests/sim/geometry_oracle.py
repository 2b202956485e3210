"""Distances and overlaps of simple shapes against convex polytopes, from first principles.

The independent check for the plant's collision geometry (``test_collision_geometry.py``): nothing
here calls MuJoCo, coal or the code under test. A convex polytope is given by its vertices and its
outward triangles (``planner.solids.Solid``). Closed-form point-to-triangle distance (Ericson's
Voronoi-region test), point-to-polytope distance (zero inside), segment-to-polytope distance by a
golden-section search along the segment (the distance of a moving point to a convex set is convex
in the parameter), and overlap of two convex polytopes by the separating-axis theorem.
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """Euclidean distance from point ``p`` to the triangle ``abc`` (closest-point regions)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = ab @ ap, ac @ ap
    if d1 <= 0 and d2 <= 0:
        return float(np.linalg.norm(ap))
    bp = p - b
    d3, d4 = ab @ bp, ac @ bp
    if d3 >= 0 and d4 <= d3:
        return float(np.linalg.norm(bp))
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        v = d1 / (d1 - d3)
        return float(np.linalg.norm(p - (a + v * ab)))
    cp = p - c
    d5, d6 = ab @ cp, ac @ cp
    if d6 >= 0 and d5 <= d6:
        return float(np.linalg.norm(cp))
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        w = d2 / (d2 - d6)
        return float(np.linalg.norm(p - (a + w * ac)))
    va = d3 * d6 - d5 * d4
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return float(np.linalg.norm(p - (b + w * (c - b))))
    denom = 1.0 / (va + vb + vc)
    v, w = vb * denom, vc * denom
    return float(np.linalg.norm(p - (a + ab * v + ac * w)))


class Polytope:
    """A convex polytope from vertices (V, 3) and outward triangles (F, 3)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        self.v = np.asarray(vertices, dtype=float)
        self.f = np.asarray(faces, dtype=int)
        a, b, c = self.v[self.f[:, 0]], self.v[self.f[:, 1]], self.v[self.f[:, 2]]
        n = np.cross(b - a, c - a)
        self.n = n / np.linalg.norm(n, axis=1, keepdims=True)
        self.d = np.einsum("ij,ij->i", self.n, a)

    def inside(self, p: np.ndarray) -> bool:
        return bool(np.all(self.n @ p - self.d <= 0.0))

    def distance(self, p: np.ndarray) -> float:
        """Distance from ``p`` to the polytope (0 inside)."""
        p = np.asarray(p, dtype=float)
        if self.inside(p):
            return 0.0
        return min(point_triangle_distance(p, *self.v[tri]) for tri in self.f)

    def segment_distance(self, p0: np.ndarray, p1: np.ndarray, tol: float = 1e-7) -> float:
        """Distance from the segment ``p0 p1`` to the polytope (golden-section search, convex in s)."""
        p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)

        def f(s: float) -> float:
            return self.distance(p0 + s * (p1 - p0))

        # a coarse scan first (the minimum may be flat at zero over a stretch: any zero will do)
        ss = np.linspace(0.0, 1.0, 41)
        vals = [f(s) for s in ss]
        k = int(np.argmin(vals))
        if vals[k] == 0.0:
            return 0.0
        lo, hi = ss[max(k - 1, 0)], ss[min(k + 1, len(ss) - 1)]
        g = (math.sqrt(5.0) - 1.0) / 2.0
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        fa, fb = f(a), f(b)
        while hi - lo > tol:
            if fa < fb:
                hi, b, fb = b, a, fa
                a = hi - g * (hi - lo)
                fa = f(a)
            else:
                lo, a, fa = a, b, fb
                b = lo + g * (hi - lo)
                fb = f(b)
        return min(fa, fb, vals[k])

    def edges(self) -> np.ndarray:
        """Unit directions of the polytope's edges (from its triangles; duplicates kept)."""
        out = []
        for tri in self.f:
            for i, j in ((0, 1), (1, 2), (2, 0)):
                e = self.v[tri[j]] - self.v[tri[i]]
                n = np.linalg.norm(e)
                if n > 1e-12:
                    out.append(e / n)
        return np.array(out)


def box_vertices(centre, axes: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The 8 corners of a box with centre, axes (3, 3: columns are the box axes) and half sizes."""
    out = []
    for sx, sy, sz in itertools.product((-1, 1), repeat=3):
        out.append(np.asarray(centre) + axes @ (np.array([sx, sy, sz]) * half))
    return np.array(out)


def box_polytope(centre, axes: np.ndarray, half: np.ndarray) -> Polytope:
    """A box as a :class:`Polytope` (12 outward triangles)."""
    v = box_vertices(centre, axes, half)
    from scipy.spatial import ConvexHull

    hull = ConvexHull(v)
    faces = hull.simplices.copy()
    c = v.mean(axis=0)
    a, b, cc = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, cc - a), a - c) < 0
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return Polytope(v, faces)


def separation(p: Polytope, q: Polytope) -> float:
    """Largest gap [m] along the separating-axis candidates (face normals of both, cross products of
    their edges): > 0 the polytopes are apart by at least that much along some axis, <= 0 they
    overlap (its magnitude then bounds the depth from below: the least overlap over the axes)."""
    axes = [*p.n, *q.n]
    ep, eq = _unique_dirs(p.edges()), _unique_dirs(q.edges())
    for a in ep:
        for b in eq:
            c = np.cross(a, b)
            n = np.linalg.norm(c)
            if n > 1e-9:
                axes.append(c / n)
    best = -math.inf
    for ax in axes:
        pa, qa = p.v @ ax, q.v @ ax
        gap = max(qa.min() - pa.max(), pa.min() - qa.max())
        best = max(best, gap)
    return float(best)


def _unique_dirs(d: np.ndarray) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for v in d:
        if all(abs(abs(float(v @ u)) - 1.0) > 1e-9 for u in out):
            out.append(v)
    return out
