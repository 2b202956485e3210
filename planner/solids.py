r"""The solids of a site: what the rover must never touch (``spec/scenario.md``, *Solids*).

One definition, used by the planner's clearance checks and by the simulator's collision
geometry alike:

- every **panel** is the convex hull of its face's four corners, the same corners moved
  ``structure_depth`` straight back (horizontally, along :math:`-(n_x, n_y)/\|(n_x, n_y)\|`; a
  horizontal face has no such offset) and all of these points dropped to the ground
  (``z = 0``): the face, the structure behind it and the supports under it;
- every **keep-out** with ``height > 0`` is the prism over its polygon from the ground to
  ``height``; a non-convex polygon is split into convex pieces (a constrained Delaunay
  triangulation, so every piece is a triangular prism), since collision libraries work on
  convex pieces;
- the **ground** (``z = 0``) is a half-space, for the boom and the pad (not a :class:`Solid`
  here: every consumer treats it as the plane ``z = 0``).

A solid whose points span no volume (a vertical face with ``structure_depth: 0`` standing on
the ground, or a face lying on the ground) is given :data:`DEGENERATE_THICKNESS` behind its
face, so that every piece is a proper convex polytope; the face itself does not move.

Every piece is convex and is given by its vertices (the hull's) and triangles (outward,
counter-clockwise seen from outside), ready for ``coal.Convex``, a MuJoCo mesh or ``trimesh``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import ConvexHull

from planner.field import KeepOut, Panel, Scenario

#: thickness given behind the face of a solid whose points span no volume [m]
DEGENERATE_THICKNESS = 1e-3
#: horizontal-normal length below which a face counts as horizontal (no structure offset)
_HORIZONTAL = 1e-12
#: the spec's own-face exemption: the boom's last stretch before the pad that may touch its face [m]
OWN_FACE_TAIL = 0.05


@dataclass(frozen=True)
class Solid:
    """One convex piece of something the rover must not touch.

    Attributes:
        name: what it belongs to, for messages: ``"panel ID"`` or ``"keep-out NAME"``.
        kind: ``"panel"`` or ``"keep_out"``.
        index: index of the panel in ``scenario.panels`` or of the keep-out in ``site.keep_out``.
        vertices: (V, 3) hull vertices [m], site frame.
        faces: (F, 3) vertex indices of the hull's triangles, counter-clockwise seen from outside.
    """

    name: str
    kind: str
    index: int
    vertices: np.ndarray
    faces: np.ndarray

    @property
    def lower(self) -> np.ndarray:
        """(3,) lower corner of the axis-aligned bounding box [m]."""
        return self.vertices.min(axis=0)

    @property
    def upper(self) -> np.ndarray:
        """(3,) upper corner of the axis-aligned bounding box [m]."""
        return self.vertices.max(axis=0)


def panel_points(panel: Panel) -> np.ndarray:
    """The points (8 or 16, 3) whose convex hull is the panel's solid [m] (the spec's definition)."""
    pts = panel.corners
    nxy = panel.normal[:2]
    norm = float(np.hypot(nxy[0], nxy[1]))
    if norm > _HORIZONTAL and panel.structure_depth > 0.0:
        back = pts.copy()
        back[:, :2] -= panel.structure_depth * nxy / norm
        pts = np.vstack([pts, back])
    ground = pts.copy()
    ground[:, 2] = 0.0
    return np.vstack([pts, ground])


def convex_piece(points: np.ndarray, inward: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward triangles of the convex hull of ``points`` (K, 3).

    When the points span no volume they are first extruded by :data:`DEGENERATE_THICKNESS` along
    ``inward`` (a unit vector; default: the normal of their best-fit plane, pointing down when it
    is horizontal).
    """
    pts = np.unique(np.round(np.asarray(points, dtype=float), 12), axis=0)
    centred = pts - pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=True)
    flat = len(pts) < 4 or sv[min(2, len(sv) - 1)] <= 1e-9 * max(1.0, float(sv[0]))
    if flat:
        d = np.asarray(inward, dtype=float) if inward is not None else vt[-1]
        if inward is None and abs(d[2]) > 0.9 and d[2] > 0:
            d = -d
        if len(pts) < 3 or sv[1] <= 1e-9 * max(1.0, float(sv[0])):
            # a segment or a point: widen it into a thin box across the given direction too
            side = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
            side /= np.linalg.norm(side)
            pts = np.vstack([pts, pts + DEGENERATE_THICKNESS * side])
        pts = np.vstack([pts, pts + DEGENERATE_THICKNESS * d / np.linalg.norm(d)])
    hull = ConvexHull(pts)
    verts = pts[hull.vertices]
    remap = {int(v): i for i, v in enumerate(hull.vertices)}
    faces = np.array([[remap[int(i)] for i in tri] for tri in hull.simplices], dtype=np.int64)
    # orient every triangle outward (qhull's simplices are not consistently ordered)
    centre = verts.mean(axis=0)
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    normal = np.cross(b - a, c - a)
    flip = np.einsum("ij,ij->i", normal, a - centre) < 0
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return verts, faces


def panel_solid(panel: Panel, index: int) -> Solid:
    """The solid of one panel (face, structure and supports)."""
    verts, faces = convex_piece(panel_points(panel), inward=-panel.normal)
    return Solid(f"panel {panel.id}", "panel", index, verts, faces)


def keep_out_solids(keep_out: KeepOut, index: int) -> list[Solid]:
    """The convex prisms of one keep-out with a height (none when it is flat)."""
    if not keep_out.height > 0.0:
        return []
    poly = shapely.Polygon(np.asarray(keep_out.polygon, dtype=float))
    if poly.equals(poly.convex_hull):
        parts = [np.asarray(poly.exterior.coords)[:-1]]
    else:
        tris = shapely.get_parts(shapely.constrained_delaunay_triangles(poly))
        parts = [np.asarray(t.exterior.coords)[:-1] for t in tris if t.area > 0.0]
    out = []
    h = float(keep_out.height)
    for xy in parts:
        floor, roof = np.zeros(len(xy)), np.full(len(xy), h)
        pts = np.vstack([np.column_stack([xy, floor]), np.column_stack([xy, roof])])
        verts, faces = convex_piece(pts)
        out.append(Solid(f"keep-out {keep_out.name}", "keep_out", index, verts, faces))
    return out


def site_solids(scenario: Scenario) -> tuple[Solid, ...]:
    """Every solid of the site: the panels (in scenario order), then the keep-outs with a height."""
    out: list[Solid] = [panel_solid(p, k) for k, p in enumerate(scenario.panels)]
    for k, ko in enumerate(scenario.site.keep_out):
        out.extend(keep_out_solids(ko, k))
    return tuple(out)


def own_face_tail(cos_beta, boom_radius: float, clearance: float):
    r"""Length [m] of the boom's last stretch before the pad that is exempt from its own face.

    ``spec/plan.md`` exempts "the stroke's own face within the last 0.05 m before the pad". Taken
    literally that exempts too little for any boom: a capsule of ``boom_radius`` whose axis leaves the
    pad at ``β`` from the face's inward normal keeps ``clearance`` from the face plane only where the
    axis is ``boom_radius + clearance`` in front of it, i.e. beyond :math:`(r + c)/\cos β` of the pad
    (0.10 m straight on, 0.20 m at 60 deg with the defaults), so every stroke would fail. lunarsweep
    reads the exemption as that stretch, and never shorter than the spec's 0.05 m:

    .. math:: L = \max\left(0.05,\ \frac{r + c}{\cos β}\right)

    Everything of the boom beyond ``L`` keeps ``clearance`` from its own panel too (the whole panel
    solid lies behind its face plane, so that holds by construction there), and the whole boom keeps
    it from every other solid and the ground. ``cos β`` is clipped at 0.05 (87 deg; the wrist seats
    only below ``wrist_alignment``, 60 deg by default).

    Args:
        cos_beta: cosine of the angle between the boom axis (pivot -> pad) and the face's inward
            normal (scalar or array).
        boom_radius: ``robot.boom_radius`` [m].
        clearance: ``mission.clearance`` [m].
    """
    c = np.clip(np.asarray(cos_beta, dtype=float), 0.05, 1.0)
    return np.maximum(OWN_FACE_TAIL, (float(boom_radius) + float(clearance)) / c)


def solid_volume(solid: Solid) -> float:
    """Volume [m^3] of a piece (divergence theorem over its outward triangles)."""
    v, f = solid.vertices, solid.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def point_depth(solid: Solid, points: np.ndarray) -> np.ndarray:
    """(N,) signed distance [m] of ``points`` (N, 3) to the piece's nearest face plane, taken as the
    largest plane distance: ``< 0`` inside (depth), ``> 0`` outside (a lower bound on the distance)."""
    v, f = solid.vertices, solid.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    d = np.einsum("ij,ij->i", n, a)
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    return (pts @ n.T - d).max(axis=1)


__all__ = [
    "DEGENERATE_THICKNESS",
    "OWN_FACE_TAIL",
    "Solid",
    "convex_piece",
    "keep_out_solids",
    "own_face_tail",
    "panel_points",
    "panel_solid",
    "point_depth",
    "site_solids",
    "solid_volume",
]
