"""Brute-force reach oracle with clearance: how much of a face some stance reaches and keeps clear.

Written from the spec only (it imports nothing of the planner). For a face it samples points on a grid
over the face and base poses on a grid over the site (:data:`STEP` [m] x :data:`HEADINGS` headings),
and calls a point *reached clear* when some pose has

- its footprint inside the bounds, clear of flat keep-outs and ``mission.clearance`` from every solid's
  ground shape (``spec/scenario.md``);
- the point within the joint limits, the wrist alignment and the centre-of-pressure margin at the
  mission force (``spec/plan.md``, the spec checker's own formulas);
- the boom (pivot to point, sampled every 2 cm) and the seated pad clear of every solid as
  ``spec_clearance`` checks a stroke.

The planner asks more than this (a clear boom move to every stroke, servos inside their limits while
pressing, the margin with no force, drives to the stance): the oracle's fraction is an upper bound on
what a plan can cover. Drivability is not checked: the scenarios it is used on are open to the start.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from spec_checker import boom_dir, cop_margin, rover_polygons
from spec_clearance import footprint_clearance

#: pose grid [m] and headings
STEP = 0.25
HEADINGS = 16
#: poses tried per vectorised batch for one point
BATCH = 48


def free_poses(
    doc: dict, faces: dict, robot: dict, mission: dict, step: float = STEP, headings: int = HEADINGS
) -> np.ndarray:
    """(M, 3) base poses on a grid over the site whose footprint keeps the clearance (see module doc)."""
    b = doc["site"]["bounds"]
    xs = np.arange(b["x"][0], b["x"][1] + 1e-9, step)
    ys = np.arange(b["y"][0], b["y"][1] + 1e-9, step)
    out = []
    c = float(mission.get("clearance", 0.05))
    solids = [f.ground() for f in faces.values()]
    solids += [
        shapely.Polygon(k["polygon"])
        for k in doc["site"].get("keep_out", []) or []
        if float(k.get("height", 0.0)) > 0.0
    ]
    flat = [
        shapely.Polygon(k["polygon"])
        for k in doc["site"].get("keep_out", []) or []
        if not float(k.get("height", 0.0)) > 0.0
    ]
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    for yaw in np.arange(headings) * 2 * math.pi / headings:
        poses = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, yaw)], axis=1)
        corners = rover_polygons(poses, robot["footprint"])
        inside = np.all(
            (corners[..., 0] >= b["x"][0])
            & (corners[..., 0] <= b["x"][1])
            & (corners[..., 1] >= b["y"][0])
            & (corners[..., 1] <= b["y"][1]),
            axis=1,
        )
        poses, corners = poses[inside], corners[inside]
        d, hit = footprint_clearance(shapely.polygons(corners), solids, flat)
        out.append(poses[(d >= c) & ~hit])
    return np.vstack(out)


def face_points(face, n_u: int = 5, n_v: int = 5) -> np.ndarray:
    """(n_u * n_v, 3) points on a grid over a face, a pad half-width in from its edges."""
    margin = 0.125
    su = np.linspace(-max(face.w / 2 - margin, 0.0), max(face.w / 2 - margin, 0.0), n_u)
    sv = np.linspace(-max(face.h / 2 - margin, 0.0), max(face.h / 2 - margin, 0.0), n_v)
    return np.array([face.c + a * face.u + b * face.v for a in su for b in sv])


def _ik(poses: np.ndarray, p: np.ndarray, robot: dict) -> tuple[np.ndarray, np.ndarray]:
    """Joints (N, 3) ``[yaw, pitch, ext]`` of the RRP boom for point ``p`` from base poses (N, 3), and
    the pivots (N, 3)."""
    mx, my, mz = robot["mount"]
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    piv = np.stack([poses[:, 0] + c * mx - s * my, poses[:, 1] + s * mx + c * my, np.full(len(poses), mz)], 1)
    r = p - piv
    h = np.hypot(r[:, 0], r[:, 1])
    yaw = (np.arctan2(r[:, 1], r[:, 0]) - poses[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return np.stack([yaw, np.arctan2(r[:, 2], h), np.hypot(h, r[:, 2])], 1), piv


def _booms_clear(
    pivots: np.ndarray, p: np.ndarray, face, solids: list, robot: dict, mission: dict
) -> np.ndarray:
    """(N,) bool: the boom from each pivot (N, 3) to ``p`` keeps the clearance (as ``spec_clearance``)."""
    rb = float(robot.get("boom_radius", 0.05))
    c = float(mission.get("clearance", 0.05))
    length = float(np.linalg.norm(pivots - p, axis=1).max())
    t = np.linspace(0.0, 1.0, max(2, math.ceil(length / 0.02) + 1))
    pts = pivots[:, None, :] + t[None, :, None] * (p - pivots)[:, None, :]  # (N, B, 3)
    ok = pts[..., 2].min(axis=1) - rb >= c
    flat = pts.reshape(-1, 3)
    height = ((flat - face.c) @ face.n).reshape(pts.shape[:2])
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    for sol in solids:
        gap = np.linalg.norm(np.maximum(np.maximum(lo - sol.centre, 0.0), sol.centre - hi))
        if gap > sol.radius + rb + c:
            continue
        d = sol.distance(flat, upto=rb + c).reshape(pts.shape[:2])
        if sol.panel == face.id:
            d = np.where((height >= -1e-5) & (height <= rb + c), np.inf, d)
        ok &= d.min(axis=1) - rb >= c
    return ok


def reached_clear(
    face, points: np.ndarray, poses: np.ndarray, solids: list, robot: dict, mission: dict, g: float
) -> np.ndarray:
    """(P,) bool: each point has a pose among ``poses`` that reaches it and keeps the boom and pad clear."""
    ylo, yhi = np.radians(robot["yaw_limits_deg"])
    plo, phi = np.radians(robot["pitch_limits_deg"])
    elo, ehi = robot["extension_limits"]
    amax = math.radians(robot["wrist_alignment_deg"])
    out = np.zeros(len(points), dtype=bool)
    for i, p in enumerate(points):
        q, piv = _ik(poses, p, robot)
        ok = (q[:, 0] >= ylo) & (q[:, 0] <= yhi) & (q[:, 1] >= plo) & (q[:, 1] <= phi)
        ok &= (q[:, 2] >= elo) & (q[:, 2] <= ehi)
        ang = np.arccos(np.clip(-(boom_dir(poses[:, 2], q) @ face.n), -1, 1))
        ok &= ang <= amax
        for yaw in np.unique(poses[ok, 2]):
            sel = np.flatnonzero(ok & (poses[:, 2] == yaw))
            ok[sel] &= (
                cop_margin(yaw, q[sel], face.n, mission["force"], robot, g) >= robot["stability_margin"]
            )
        idx = np.flatnonzero(ok)
        if not len(idx) or not _pad_clear(p, face, solids, robot, mission):
            continue
        idx = idx[np.argsort(np.hypot(poses[idx, 0] - p[0], poses[idx, 1] - p[1]), kind="stable")]
        for b0 in range(0, len(idx), BATCH):
            if _booms_clear(piv[idx[b0 : b0 + BATCH]], p, face, solids, robot, mission).any():
                out[i] = True
                break
    return out


def _pad_clear(p: np.ndarray, face, solids: list, robot: dict, mission: dict) -> bool:
    """The pad seated on the face at ``p`` keeps the clearance (``spec_clearance``'s pad check)."""
    c = float(mission.get("clearance", 0.05))
    pw = float(robot["pad_width"])
    g5 = np.linspace(-pw / 2, pw / 2, 5)
    pad = p + np.array([a * face.u + b * face.v for a in g5 for b in g5])
    if pad[:, 2].min() < c:
        return False
    for sol in solids:
        if sol.panel == face.id:
            continue
        if sol.distance(pad, upto=c).min() < c:
            return False
    return True


__all__ = ["face_points", "free_poses", "reached_clear"]
