"""The clearance rules of ``spec/plan.md`` and ``spec/scenario.md`` (*Solids*), checked independently.

Written from the spec only; it imports nothing of the planner. Solids are rebuilt from the scenario
document: each panel the convex hull (scipy) of its face corners, the corners moved
``structure_depth`` straight back and all of these dropped to the ground; each keep-out with a
``height`` the prism over its polygon (non-convex allowed: the distance to a prism is the planar
distance to the polygon combined with the vertical distance outside ``[0, height]``). The distance of a
point to a convex solid is exact: the largest signed distance to a facet plane where that already
decides (inside, or far enough), else the distance to the nearest hull triangle (closest point on a
triangle, Ericson).

The boom of a stroke point is the straight segment from the pivot to the point, sampled every
:data:`BOOM_STEP`; its samples must keep ``boom_radius + clearance`` from every solid but the
stroke's own panel, and from its own panel where the axis lies behind the face plane or more than
``boom_radius + clearance`` in front of it (closer to the face plane, next to the pad, is the spec's
exception, read as in the planner's README: a capsule ending on its face cannot keep a clearance from
it). The pad, a square of ``pad_width`` seated on the face at the point, sampled on a 5 x 5 grid,
must keep ``clearance`` from every solid but its own panel and from the ground. A sample grid can
miss a crossing shallower than half its step (:data:`BOOM_STEP` / 2): it never reports one that is
not there.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.spatial import ConvexHull

#: spacing of the boom samples [m]
BOOM_STEP = 0.02
#: numbers in the plan file are rounded to 1e-6: distances may fall short by this much [m]
TOL = 1e-5


class ConvexSolid:
    """A convex solid as the hull of points: facet planes and triangles."""

    def __init__(self, name: str, points: np.ndarray, panel: str | None = None, back=None):
        pts = np.unique(np.round(np.asarray(points, dtype=float), 12), axis=0)
        try:
            hull = ConvexHull(pts)
        except Exception:  # flat (a face with no depth standing on the ground): a hair of thickness behind it
            c = pts - pts.mean(axis=0)
            normal = np.linalg.svd(c)[2][-1] if back is None else -np.asarray(back, dtype=float)
            pts = np.vstack([pts, pts - 1e-6 * normal])
            hull = ConvexHull(pts)
        self.name, self.panel = name, panel
        self.eq = hull.equations  # (F, 4): n x + d <= 0 inside
        self.tri = pts[hull.simplices]  # (F, 3, 3)
        self.centre = pts.mean(axis=0)
        self.radius = float(np.linalg.norm(pts - self.centre, axis=1).max())

    def distance(self, p: np.ndarray, upto: float = math.inf) -> np.ndarray:
        """(N,) distance [m] of points (N, 3) to the solid (negative inside: minus the depth); where it is
        at least ``upto`` [m], a lower bound of it that is at least ``upto`` (enough for a check)."""
        p = np.atleast_2d(p)
        out = np.linalg.norm(p - self.centre, axis=1) - self.radius
        near = np.flatnonzero(out < upto)
        if len(near):
            plane = p[near] @ self.eq[:, :3].T + self.eq[:, 3]
            lb = plane.max(axis=1)
            out[near] = lb
            need = (lb > 0.0) & (lb < upto)
            if need.any():
                out[near[need]] = _triangles_distance(p[near[need]], self.tri)
        return out


class PrismSolid:
    """A keep-out with a height: its polygon from the ground to ``height``."""

    def __init__(self, name: str, polygon, height: float):
        self.name, self.panel = name, None
        self.poly = shapely.Polygon(polygon)
        self.height = float(height)
        b = self.poly.bounds
        self.centre = np.array([(b[0] + b[2]) / 2, (b[1] + b[3]) / 2, self.height / 2])
        self.radius = float(math.hypot(b[2] - b[0], b[3] - b[1]) / 2 + self.height / 2)

    def distance(self, p: np.ndarray, upto: float = math.inf) -> np.ndarray:
        p = np.atleast_2d(p)
        pts = shapely.points(p[:, 0], p[:, 1])
        dxy = shapely.distance(self.poly, pts)
        dz = np.maximum(np.maximum(p[:, 2] - self.height, -p[:, 2]), 0.0)
        inside_xy = dxy <= 0.0
        out = np.hypot(dxy, dz)
        deep = inside_xy & (dz <= 0.0)
        out[deep] = -1e-3  # inside (its depth does not matter here)
        return out


def _triangles_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(N,) smallest distance of points (N, 3) to triangles (T, 3, 3): closest point on each triangle."""
    a, b, c = tri[None, :, 0], tri[None, :, 1], tri[None, :, 2]
    q = p[:, None, :]
    ab, ac, ap = b - a, c - a, q - a
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    bp = q - b
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    cp = q - c
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = np.where(denom != 0, vb / denom, 0.0)
        w = np.where(denom != 0, vc / denom, 0.0)
        closest = a + v[..., None] * ab + w[..., None] * ac  # interior
        # regions (Ericson, Real-Time Collision Detection 5.1.5): applied in reverse order of the
        # sequential tests, so that the first sequential match wins
        t_ab = np.where(d1 - d3 != 0, d1 / (d1 - d3), 0.0)
        t_ac = np.where(d2 - d6 != 0, d2 / (d2 - d6), 0.0)
        t_bc = np.where((d4 - d3) + (d5 - d6) != 0, (d4 - d3) / ((d4 - d3) + (d5 - d6)), 0.0)
    cands = [
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + t_bc[..., None] * (c - b)),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + t_ac[..., None] * ac),
        ((d6 >= 0) & (d5 <= d6), np.broadcast_to(c, closest.shape)),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + t_ab[..., None] * ab),
        ((d3 >= 0) & (d4 <= d3), np.broadcast_to(b, closest.shape)),
        ((d1 <= 0) & (d2 <= 0), np.broadcast_to(a, closest.shape)),
    ]
    for mask, point in cands:
        closest = np.where(mask[..., None], point, closest)
    return np.linalg.norm(closest - q, axis=-1).min(axis=1)


def site_solids(doc: dict, faces: dict) -> list:
    """The solids of the spec from a scenario document and its faces (``spec_checker.faces_of``)."""
    out: list = []
    for pid, f in faces.items():
        corners = np.array(
            [f.c + su * f.w / 2 * f.u + sv * f.h / 2 * f.v for su in (-1, 1) for sv in (-1, 1)]
        )
        pts = [corners]
        nxy = f.n[:2]
        if np.hypot(*nxy) > 1e-12:
            back = corners.copy()
            back[:, :2] -= f.depth * nxy / np.hypot(*nxy)
            pts.append(back)
        pts = np.vstack(pts)
        pts = np.vstack([pts, pts * [1.0, 1.0, 0.0]])
        out.append(ConvexSolid(f"panel {pid}", pts, panel=pid, back=-f.n))
    for k in doc["site"].get("keep_out", []) or []:
        if float(k.get("height", 0.0)) > 0.0:
            out.append(PrismSolid(f"keep-out {k['name']}", k["polygon"], float(k["height"])))
    return out


def _near(solids, lo, hi, reach):
    """Solids whose bounding sphere comes within ``reach`` of the box ``lo``-``hi``."""
    out = []
    for s in solids:
        d = np.linalg.norm(np.maximum(np.maximum(lo - s.centre, 0.0), s.centre - hi))
        if d <= s.radius + reach:
            out.append(s)
    return out


def check_stroke_clearance(
    kid: str, pivot: np.ndarray, points: np.ndarray, face, solids: list, robot: dict, mission: dict
) -> None:
    """Boom and pad of one stroke at its sample ``points`` (S, 3) from ``pivot`` (3,); raises if not clear."""
    rb = float(robot.get("boom_radius", 0.05))
    c = float(mission.get("clearance", 0.05))
    pad = float(robot["pad_width"])
    length = np.linalg.norm(points - pivot, axis=1).max()
    nb = max(2, math.ceil(length / BOOM_STEP) + 1)
    t = np.linspace(0.0, 1.0, nb)
    boom = pivot[None, None, :] + t[None, :, None] * (points[:, None, :] - pivot[None, None, :])  # (S, B, 3)
    flat = boom.reshape(-1, 3)
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    assert flat[:, 2].min() - rb >= c - TOL, (
        f"{kid}: the boom comes within {flat[:, 2].min() - rb:.4f} m of the ground"
    )
    height = (flat - face.c) @ face.n  # the axis's height over the own face plane
    for s in _near(solids, lo, hi, rb + c):
        d = s.distance(flat, upto=rb + c)
        if s.panel == face.id:
            d = np.where((height >= -TOL) & (height <= rb + c), np.inf, d)
        worst = float(d.min())
        assert worst - rb >= c - TOL, (
            f"{kid}: the boom passes {worst - rb:.4f} m from {s.name} (clearance {c} m)"
        )
    # the pad seated on the face, a 5 x 5 grid of the square
    g = np.linspace(-pad / 2, pad / 2, 5)
    sq = np.array([a * face.u + b * face.v for a in g for b in g])
    pads = (points[:, None, :] + sq[None]).reshape(-1, 3)
    assert pads[:, 2].min() >= c - TOL, f"{kid}: the pad comes within {pads[:, 2].min():.4f} m of the ground"
    for s in _near(solids, pads.min(axis=0), pads.max(axis=0), c):
        if s.panel == face.id:
            continue
        worst = float(s.distance(pads, upto=c).min())
        assert worst >= c - TOL, f"{kid}: the pad comes {worst:.4f} m from {s.name} (clearance {c} m)"


def footprint_clearance(polygons, solids_2d, flat_2d) -> tuple[np.ndarray, np.ndarray]:
    """Per footprint polygon: the distance to the nearest solid's ground shape, and whether it overlaps a
    flat keep-out (shapely)."""
    polys = np.asarray(polygons, dtype=object)
    d = np.full(len(polys), np.inf)
    if solids_2d:
        tree = shapely.STRtree(solids_2d)
        (qi, _), dist = tree.query_nearest(polys, return_distance=True, all_matches=False)
        np.minimum.at(d, qi, dist)
    hit = np.zeros(len(polys), dtype=bool)
    if flat_2d:
        a, _ = shapely.STRtree(flat_2d).query(polys, predicate="intersects")
        hit[a] = True
    return d, hit


__all__ = [
    "BOOM_STEP",
    "ConvexSolid",
    "PrismSolid",
    "check_stroke_clearance",
    "footprint_clearance",
    "site_solids",
]
