"""Seeded generator of small, varied scenario documents (``spec/scenario.md``), for fuzzing the planner.

:func:`random_document` returns a plain mapping (the YAML document, degrees
and file units), :func:`write_document` writes it as YAML. Every document is
meant to be valid; the loader may still refuse one (a start pose on a panel
footprint, say): callers draw the next sub-seed then.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml


def _r(x: float, nd: int = 3) -> float:
    return round(float(x), nd)


def _keep_out(rng: np.random.Generator, centre, k: int) -> dict:
    cx, cy = centre
    kind = rng.choice(["box", "L", "star", "sliver"])
    s = rng.uniform(0.8, 3.0)
    if kind == "box":
        pts = [[-s, -s / 2], [s, -s / 2], [s, s / 2], [-s, s / 2]]
    elif kind == "L":  # non-convex
        pts = [[0, 0], [2 * s, 0], [2 * s, s / 2], [s / 2, s / 2], [s / 2, 2 * s], [0, 2 * s]]
    elif kind == "star":  # non-convex
        pts = []
        for i in range(10):
            r = s if i % 2 == 0 else 0.4 * s
            a = math.pi * i / 5
            pts.append([r * math.cos(a), r * math.sin(a)])
    else:  # a long thin wall
        pts = [[-2 * s, -0.1], [2 * s, -0.1], [2 * s, 0.1], [-2 * s, 0.1]]
    rot = rng.uniform(0, 2 * math.pi)
    c, sn = math.cos(rot), math.sin(rot)
    poly = [[_r(cx + c * x - sn * y), _r(cy + sn * x + c * y)] for x, y in pts]
    return {"name": f"ko-{k}", "polygon": poly}


def _face(rng: np.random.Generator) -> dict:
    kind = rng.choice(["vertical", "flat", "tilted", "tilted", "narrow", "tiny", "tall", "wide"])
    tilt = {"vertical": 90.0, "flat": 0.0}.get(kind, _r(rng.uniform(0, 90), 1))
    if rng.random() < 0.15:
        tilt = float(rng.choice([0.0, 90.0, 89.9, 0.1]))
    width = _r(rng.uniform(0.4, 3.0))
    height = _r(rng.uniform(0.4, 3.0))
    if kind == "narrow":
        width = _r(rng.uniform(0.05, 0.24))
    elif kind == "tiny":
        width, height = _r(rng.uniform(0.02, 0.2)), _r(rng.uniform(0.02, 0.2))
    elif kind == "tall":
        height = _r(rng.uniform(3.0, 9.0))
    elif kind == "wide":
        width = _r(rng.uniform(3.0, 8.0))
    lift = rng.choice([0.0, rng.uniform(0.0, 2.0), rng.uniform(0.0, 2.0), rng.uniform(8.0, 14.0)])
    zc = height / 2 * math.sin(math.radians(tilt)) + lift + 0.001
    return {
        "width": width,
        "height": height,
        "azimuth_deg": _r(rng.uniform(-180, 360), 1),
        "tilt_deg": tilt,
        "structure_depth": _r(rng.choice([0.0, 0.3, rng.uniform(0, 1.5)])),
        "z": _r(zc),
    }


def random_document(seed: int) -> dict:
    """One small scenario document: 1-6 panels, keep-outs, robot and mission variations."""
    rng = np.random.default_rng(seed)
    half = rng.uniform(8.0, 20.0)
    bounds = {
        "x": [_r(-half), _r(half * rng.uniform(0.8, 1.5))],
        "y": [_r(-half * rng.uniform(0.6, 1.2)), _r(half)],
    }
    doc: dict = {"format": "lunarsweep.scenario/1", "name": f"fuzz-{seed}"}
    panels, rows = [], []
    n = int(rng.integers(1, 7))
    k = 0
    while k < n:
        f = _face(rng)
        z = f.pop("z")
        if rng.random() < 0.2 and n - k >= 2:  # a row
            count = int(rng.integers(2, min(4, n - k + 1)))
            spacing = _r(max(f["width"], 0.1) + rng.uniform(0.2, 2.0))
            origin = [
                _r(rng.uniform(bounds["x"][0] + 2, bounds["x"][1] - 2)),
                _r(rng.uniform(bounds["y"][0] + 2, bounds["y"][1] - 2)),
                z,
            ]
            rows.append(
                {
                    "id": f"R{len(rows)}",
                    "origin": origin,
                    "direction_deg": _r(rng.uniform(0, 360), 1),
                    "count": count,
                    "spacing": spacing,
                    **f,
                }
            )
            k += count
        else:
            # near the bounds sometimes, else anywhere inside
            if rng.random() < 0.2:
                x = bounds["x"][int(rng.integers(0, 2))] + rng.choice([-1, 1]) * rng.uniform(0.1, 1.5)
                x = float(np.clip(x, bounds["x"][0] + 0.05, bounds["x"][1] - 0.05))
            else:
                x = rng.uniform(bounds["x"][0] + 1, bounds["x"][1] - 1)
            y = rng.uniform(bounds["y"][0] + 1, bounds["y"][1] - 1)
            panels.append({"id": f"P{k}", "center": [_r(x), _r(y), z], **f})
            k += 1
    start_yaw = _r(rng.choice([0.0, rng.uniform(-180, 180), 180.0, -90.0]), 2)
    sx = rng.uniform(bounds["x"][0] + 1.5, bounds["x"][1] - 1.5)
    sy = rng.uniform(bounds["y"][0] + 1.5, bounds["y"][1] - 1.5)
    site: dict = {"bounds": bounds, "start": {"x": _r(sx), "y": _r(sy), "yaw_deg": start_yaw}}
    if rng.random() < 0.2:
        site["gravity"] = 9.81
    kos = []
    for j in range(int(rng.choice([0, 0, 1, 2, 3]))):
        # between the start and a panel, mostly
        targets = [p["center"][:2] for p in panels] + [r["origin"][:2] for r in rows]
        tx, ty = targets[int(rng.integers(0, len(targets)))]
        t = rng.uniform(0.3, 0.7)
        kos.append(_keep_out(rng, (sx + t * (tx - sx), sy + t * (ty - sy)), j))
    if kos:
        site["keep_out"] = kos
    doc["site"] = site
    if panels:
        doc["panels"] = panels
    if rows:
        doc["rows"] = rows
    robot: dict = {}
    if rng.random() < 0.5:
        choice = rng.integers(0, 6)
        if choice == 0:
            robot["extension_limits"] = [0.3, _r(rng.uniform(3.0, 6.0))]
        elif choice == 1:
            robot["mount"] = [
                _r(rng.uniform(-0.5, 0.6)),
                _r(rng.uniform(-0.3, 0.3)),
                _r(rng.uniform(0.5, 2.5)),
            ]
        elif choice == 2:
            lim = _r(rng.uniform(30, 120), 1)
            robot["yaw_limits_deg"] = [-lim, lim]
        elif choice == 3:
            robot["pitch_limits_deg"] = [_r(rng.uniform(-60, 0), 1), _r(rng.uniform(20, 89), 1)]
        elif choice == 4:
            robot.update(
                {
                    "mass": _r(rng.uniform(20, 150)),
                    "footprint": [2.0, 1.5],
                    "wheelbase": 1.8,
                    "track": 1.3,
                    "turning_radius": _r(rng.uniform(0.3, 2.0)),
                }
            )
        else:
            robot.update(
                {
                    "wrist_alignment_deg": _r(rng.uniform(30, 85), 1),
                    "pad_width": _r(rng.uniform(0.1, 0.5)),
                    "stability_margin": _r(rng.uniform(0.0, 0.3)),
                }
            )
    if robot:
        doc["robot"] = robot
    mission: dict = {}
    if rng.random() < 0.5:
        mission["stroke_axis"] = "horizontal"
    if rng.random() < 0.6:
        mission["overlap"] = float(rng.choice([0.0, 0.45, 0.25]))
    if rng.random() < 0.3:
        mission["return_to_start"] = False
    if rng.random() < 0.2:
        mission["force"] = _r(rng.uniform(0.5, 8.0))
    if mission:
        doc["mission"] = mission
    return doc


def write_document(doc: dict, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
