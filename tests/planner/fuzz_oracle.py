"""Brute-force reach oracle (bug hunt helper, not a test): poses from which a whole face is reachable.

For a face (spec_checker.Face) it scans base poses on a grid (0.2 m, 15 deg) and
returns the collision-free ones (shapely, inside the bounds) from which a 5 x 5
grid of face points satisfies every spec rule (joint limits, alignment, margin).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from spec_checker import boom_dir, cop_margin, rover_polygons


def whole_face_poses(face, robot, mission, g, obstacles, bounds, step=0.2, n_yaw=24, limit=50):
    su = np.linspace(-face.w / 2, face.w / 2, 5)
    sv = np.linspace(-face.h / 2, face.h / 2, 5)
    pts = np.array([face.c + a * face.u + b * face.v for a in su for b in sv])
    reach = robot["extension_limits"][1] + math.hypot(*robot["mount"][:2]) + 0.5
    xs = np.arange(face.c[0] - reach, face.c[0] + reach, step)
    ys = np.arange(face.c[1] - reach, face.c[1] + reach, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    gx, gy = gx.ravel(), gy.ravel()
    ylo, yhi = np.radians(robot["yaw_limits_deg"])
    plo, phi = np.radians(robot["pitch_limits_deg"])
    elo, ehi = robot["extension_limits"]
    amax = math.radians(robot["wrist_alignment_deg"])
    found = []
    tree = shapely.STRtree(obstacles) if obstacles else None
    (x0, x1), (y0, y1) = bounds
    for yaw in np.linspace(-math.pi, math.pi, n_yaw, endpoint=False):
        ok = np.ones(len(gx), bool)
        for p in pts:
            base = np.stack([gx, gy, np.full_like(gx, yaw)], axis=-1)
            mx, my, mz = robot["mount"]
            c, s = math.cos(yaw), math.sin(yaw)
            piv = np.stack([gx + c * mx - s * my, gy + s * mx + c * my, np.full_like(gx, mz)], -1)
            r = p - piv
            h = np.hypot(r[:, 0], r[:, 1])
            q = np.stack(
                [
                    (np.arctan2(r[:, 1], r[:, 0]) - yaw + np.pi) % (2 * np.pi) - np.pi,
                    np.arctan2(r[:, 2], h),
                    np.hypot(h, r[:, 2]),
                ],
                -1,
            )
            ok &= (q[:, 0] >= ylo) & (q[:, 0] <= yhi) & (q[:, 1] >= plo) & (q[:, 1] <= phi)
            ok &= (q[:, 2] >= elo) & (q[:, 2] <= ehi)
            d = boom_dir(yaw, q)
            ok &= np.arccos(np.clip(-(d @ face.n), -1, 1)) <= amax
            ok &= cop_margin(yaw, q, face.n, mission["force"], robot, g) >= robot["stability_margin"]
            del base
        idx = np.nonzero(ok)[0]
        if not len(idx):
            continue
        poses = np.stack([gx[idx], gy[idx], np.full(len(idx), yaw)], -1)
        corners = rover_polygons(poses, robot["footprint"])
        inb = np.all(
            (corners[..., 0] >= x0)
            & (corners[..., 0] <= x1)
            & (corners[..., 1] >= y0)
            & (corners[..., 1] <= y1),
            axis=1,
        )
        polys = shapely.polygons(corners)
        free = inb.copy()
        if tree is not None:
            hit = tree.query(polys, predicate="intersects")
            free[np.unique(hit[0])] = False
        for i in np.nonzero(free)[0]:
            found.append(tuple(poses[i]))
            if len(found) >= limit:
                return found
    return found
