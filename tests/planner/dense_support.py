"""Shared by ``test_dense_fields.py`` and ``benchmarks/dense_fields.py``: the stance oracle per face, the
clearance crossings of a plan stroke by stroke, and generated dense row layouts.

Like the checkers it wraps, it imports nothing of the planner: the oracle (``stance_oracle``) and the
clearance rules (``spec_clearance``) are the spec's, the layouts are scenario documents.
"""

from __future__ import annotations

import math

import numpy as np
from spec_checker import faces_of, resolved, sample_points
from spec_clearance import check_stroke_clearance, site_solids
from stance_oracle import face_points, free_poses, reached_clear


def oracle_fractions(doc: dict, face_ids=None, n: int = 5) -> dict[str, float]:
    """Fraction of each face's ``n x n`` sample points (``stance_oracle.face_points``) that some stance of
    the oracle's pose grid reaches and keeps clear: an upper bound on the face's plan coverage, to the
    grid's resolution. ``face_ids``: those faces only (default: every face).

    Poses whose base is horizontally farther from the face centre than the longest extension plus the
    mount's horizontal offset plus the face's half-diagonal cannot reach any point of it (the extension
    is at least the horizontal pivot-to-point distance): they are left out before the oracle runs, which
    changes its answer in nothing and its time by the site's area over the reach disc's.
    """
    robot, mission = resolved(doc)
    faces = faces_of(doc)
    solids = site_solids(doc, faces)
    g = float(doc["site"].get("gravity", 1.62))
    poses = free_poses(doc, faces, robot, mission)
    reach = robot["extension_limits"][1] + math.hypot(*robot["mount"][:2])
    out = {}
    for pid in faces if face_ids is None else face_ids:
        f = faces[pid]
        near = np.hypot(poses[:, 0] - f.c[0], poses[:, 1] - f.c[1]) <= reach + math.hypot(f.w, f.h) / 2 + 1e-9
        pts = face_points(f, n, n)
        out[pid] = float(reached_clear(f, pts, poses[near], solids, robot, mission, g).mean())
    return out


def clearance_crossings(plan: dict, doc: dict) -> list[str]:
    """Every stroke of ``plan`` whose boom or pad breaks the clearance rules (``spec_clearance``), one line
    each (``check_plan`` stops at the first; this counts them all)."""
    robot, mission = resolved(doc)
    faces = faces_of(doc)
    solids = site_solids(doc, faces)
    mx, my, mz = robot["mount"]
    pose = {s["id"]: (s["pose"]["x"], s["pose"]["y"], s["pose"]["yaw"]) for s in plan["stances"]}
    out = []
    for k in plan["strokes"]:
        x, y, yaw = pose[k["stance"]]
        c, s = math.cos(yaw), math.sin(yaw)
        pivot = np.array([x + c * mx - s * my, y + s * mx + c * my, mz])
        p0, p1 = np.asarray(k["start"], dtype=float), np.asarray(k["end"], dtype=float)
        try:
            check_stroke_clearance(k["id"], pivot, sample_points(p0, p1), faces[k["panel"]], solids, robot,
                                   mission)
        except AssertionError as exc:
            out.append(str(exc))
    return out


def row_layout(seed: int, pitch: float, tilt_deg: float, rows: int = 3, per_row: int = 4,
               azimuth_deg: float = 90.0) -> dict:
    """A scenario document: ``rows`` rows of ``per_row`` 2 m x 1 m panels tilted ``tilt_deg``, looking
    along ``azimuth_deg``, rows ``pitch`` [m] apart (centre to centre, across the rows), each row skewed
    by up to 1 deg and shifted along itself by up to 0.6 m (seeded), centres 0.6-0.9 m high; the start
    2.5 m in front of the first row's west end, on open ground (bounds 5 m around the field)."""
    rng = np.random.default_rng(seed)
    a = math.radians(azimuth_deg)
    across = np.array([math.cos(a), math.sin(a)])  # the way the faces look (horizontally)
    along = np.array([math.sin(a), -math.cos(a)])  # the rows' direction (before the skew)
    spacing = 2.2
    z = 0.6 + 0.3 * rng.random()
    row_docs, corners = [], []
    for r in range(rows):
        skew = float(rng.uniform(-1.0, 1.0))
        o = r * pitch * across + float(rng.uniform(0.0, 0.6)) * along
        direction = azimuth_deg - 90.0 + skew
        d = np.array([math.cos(math.radians(direction)), math.sin(math.radians(direction))])
        origin = [round(float(o[0]), 4), round(float(o[1]), 4), round(z, 4)]
        row_docs.append({"id": f"G{r + 1}", "origin": origin,
                         "direction_deg": round(direction, 4), "count": per_row, "spacing": spacing,
                         "width": 2.0, "height": 1.0, "azimuth_deg": round(azimuth_deg + skew, 4),
                         "tilt_deg": tilt_deg, "structure_depth": 0.3})
        corners += [o - 1.5 * across - 1.5 * d, o + 1.5 * across + (per_row * spacing + 1.5) * d]
    c = np.array(corners)
    lo, hi = c.min(axis=0) - 5.0, c.max(axis=0) + 5.0
    start = -2.5 * across - 2.0 * along
    return {
        "format": "lunarsweep.scenario/1",
        "name": f"dense-rows-{seed}",
        "description": f"{rows} rows {pitch} m apart, tilted {tilt_deg} deg (generated, seed {seed})",
        "site": {"bounds": {"x": [round(float(lo[0]), 3), round(float(hi[0]), 3)],
                            "y": [round(float(lo[1]), 3), round(float(hi[1]), 3)]},
                 "start": {"x": round(float(start[0]), 3), "y": round(float(start[1]), 3),
                           "yaw_deg": round(math.degrees(math.atan2(along[1], along[0])), 3)}},
        "rows": row_docs,
    }


def aisle_width(doc: dict) -> float:
    """The narrowest aisle [m] between the ground footprints of consecutive rows (measured along the faces'
    mean horizontal look direction), from the document's faces."""
    faces = faces_of(doc)
    a = math.radians(float(np.mean([r["azimuth_deg"] for r in doc["rows"]])))
    across = np.array([math.cos(a), math.sin(a)])
    spans = {}
    for pid, f in faces.items():
        proj = np.asarray(f.ground().exterior.coords) @ across
        row = pid.rsplit("-", 1)[0]
        lo, hi = spans.get(row, (math.inf, -math.inf))
        spans[row] = (min(lo, float(proj.min())), max(hi, float(proj.max())))
    s = sorted(spans.values())
    return min(b[0] - a_[1] for a_, b in zip(s[:-1], s[1:], strict=True))


__all__ = ["aisle_width", "clearance_crossings", "oracle_fractions", "row_layout"]
