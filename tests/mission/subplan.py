"""A valid plan made of a few strokes of a planned one, for simulating a slice of a large plan.

:func:`sub_plan` keeps the chosen stances (in the plan's order) with the chosen strokes of each (in
the stance's order) and chains the plan's own drive legs between the kept stances: the leg from a
kept stance to the next kept one is the plan's legs through the stances left out, joined end to end
(each piece already kept the footprint's clearance, so their concatenation does; the rover passes
the left-out stances without stopping). The summary, the stances' ``min_stability_margin`` and
``uncovered`` are recomputed for the strokes kept, so the result passes the spec checker as a plan
of its own (``tests/planner/spec_checker.check_plan`` with ``allow_uncovered=True``); the boom moves
between the kept strokes are planned again with the planner's clear-move search
(:func:`planner.timing.stance_times` on the collision model), which raises when one has no clear
route, so a slice never asks the executive for a move the planner would refuse.

:func:`stance_bands` sorts stances into the aisles or gaps they stand in, from the scenario's
panel ground footprints only (the spec's geometry, not the planner's choices).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import shapely

from planner.clearance import SiteModel
from planner.coverage import coverage_areas
from planner.reach import ReachModel
from planner.timing import release_distance, stance_times, standoff_joints

#: the reason given for what the slice leaves out (the full plan covers it)
LEFT_OUT = "left out of this slice of the plan (the full plan covers it)"


def _legs_between(drives: list[dict], seq: list[str]) -> list[dict]:
    """The plan's chained legs joined into legs between consecutive entries of ``seq`` (a subsequence
    of the plan's chain ``start, S001, ..., start``)."""
    chain = [drives[0]["from"]] + [d["to"] for d in drives]
    out, pos = [], 0
    for a, b in zip(seq[:-1], seq[1:], strict=True):
        i = chain.index(a, pos)
        j = chain.index(b, i + 1)
        pieces = drives[i:j]
        path = list(pieces[0]["path"])
        for d in pieces[1:]:
            p = d["path"]
            assert np.allclose(p[0][:2], path[-1][:2], atol=1e-9), "drive legs do not chain"
            # the same pose: a heading label a whole turn apart is the one the next leg carries on with
            path[-1] = p[0]
            path.extend(p[1:])
        arr = np.asarray(path, dtype=float)
        length = float(np.hypot(*np.diff(arr[:, :2], axis=0).T).sum()) if len(arr) > 1 else 0.0
        out.append({"from": a, "to": b, "length": round(length, 6), "path": path})
        pos = j
    return out


def _stroke_rect(panel, s: dict, pad: float) -> tuple[float, float, float, float]:
    """``(u0, u1, v0, v1)`` of a stroke's pad rectangle in face coordinates (as the runner's
    ``planned_coverage``)."""
    a, b = panel.to_face(np.asarray(s["start"])), panel.to_face(np.asarray(s["end"]))
    if abs(a[0] - b[0]) <= abs(a[1] - b[1]):  # along v
        c = 0.5 * (a[0] + b[0])
        return (c - pad / 2, c + pad / 2, min(a[1], b[1]), max(a[1], b[1]))
    c = 0.5 * (a[1] + b[1])
    return (min(a[0], b[0]), max(a[0], b[0]), c - pad / 2, c + pad / 2)


def sub_plan(plan: dict, scenario, keep: dict[str, list[str]]) -> dict:
    """The plan of the strokes ``keep[stance_id]`` (a list of that stance's stroke ids) only.

    Raises:
        planner.boompath.BoomPathError: a boom move between kept strokes has no clear route.
    """
    robot, mission = scenario.robot, scenario.mission
    out = copy.deepcopy(plan)
    strokes = {k["id"]: k for k in plan["strokes"]}
    stances = []
    for st in plan["stances"]:
        if st["id"] not in keep:
            continue
        ids = [k for k in st["strokes"] if k in keep[st["id"]]]
        assert ids and len(ids) == len(keep[st["id"]]), f"{st['id']}: {keep[st['id']]} not all its strokes"
        stances.append({**copy.deepcopy(st), "strokes": ids})
    kept = [strokes[k] for st in stances for k in st["strokes"]]
    seq = ["start"] + [st["id"] for st in stances] + (["start"] if mission.return_to_start else [])
    drives = _legs_between(plan["drives"], seq)
    # margins (the planner's own reference check at 1 cm, as it verifies its plans), times, coverage
    reach = ReachModel(robot, scenario.site.gravity, mission.force, safety=0.0)
    site = SiteModel(scenario, safety=0.0)
    sweep = deploy = 0.0
    for st in stances:
        pose = np.array([st["pose"]["x"], st["pose"]["y"], st["pose"]["yaw"]])
        rows, worst = [], math.inf
        for kid in st["strokes"]:
            k = strokes[kid]
            panel = scenario.panel(k["panel"])
            a, b = np.asarray(k["start"], dtype=float), np.asarray(k["end"], dtype=float)
            n = max(1, math.ceil(float(np.linalg.norm(b - a)) / 0.01))
            pts = a + np.linspace(0.0, 1.0, n + 1)[:, None] * (b - a)
            normals = np.broadcast_to(panel.normal, pts.shape)
            _code, m = reach.check_reference(pose, pts, normals, with_margin=True)
            worst = min(worst, float(np.min(m)))
            rows.append((float(np.linalg.norm(b - a)), float(k["speed"]), k["q_start"], k["q_end"],
                         release_distance(pose[2], k["q_end"], panel.normal, float(k["force"]), robot),
                         standoff_joints(pose, a, panel.normal, robot),
                         standoff_joints(pose, b, panel.normal, robot)))
        st["min_stability_margin"] = round(worst, 6)
        s_t, d_t = stance_times(rows, robot, pose, site)
        sweep, deploy = sweep + s_t, deploy + d_t
    rects: dict[str, list] = {}
    for k in kept:
        rects.setdefault(k["panel"], []).append(_stroke_rect(scenario.panel(k["panel"]), k, robot.pad_width))
    face_area = covered = twice = 0.0
    uncovered = []
    for p in scenario.panels:
        cov, two = coverage_areas(p, rects.get(p.id, []))
        face_area, covered, twice = face_area + p.area, covered + cov, twice + two
        if p.area - cov > 1e-3 * p.area:
            uncovered.append({"panel": p.id, "area": round(p.area - cov, 6), "reason": LEFT_OUT})
    drive_len = sum(d["length"] for d in drives)
    drive_time = drive_len / robot.max_speed
    summary = dict(out["summary"])
    summary.update(
        covered_area=round(covered, 6), coverage=round(covered / face_area, 6),
        overlap=round(twice / face_area, 6), stances=len(stances), strokes=len(kept),
        drive_length=round(drive_len, 6), drive_time=round(drive_time, 6),
        sweep_time=round(sweep, 6), mission_time=round(drive_time + sweep + deploy, 6),
        min_stability_margin=min(st["min_stability_margin"] for st in stances),
    )
    out.update(stances=stances, strokes=copy.deepcopy(kept), drives=drives, uncovered=uncovered,
               summary=summary)
    return out


def stance_bands(scenario, poses: np.ndarray, axis: np.ndarray) -> list[int]:
    """For each base pose ``(x, y, ...)``: how many rows' ground footprints lie wholly behind it along the
    horizontal unit ``axis`` (across the rows): stances with the same number stand in the same aisle or
    gap (0: in front of every row; ``len(rows)``: beyond the last). A row is the set of panels whose
    footprints' projections on ``axis`` overlap; the rover's footprint is not needed (a stance stands
    in an aisle, never on a row)."""
    axis = np.asarray(axis, dtype=float)[:2] / np.linalg.norm(np.asarray(axis, dtype=float)[:2])
    spans = []
    for p in scenario.panels:
        ground = shapely.MultiPoint([tuple(c[:2]) for c in _corners(p)]).convex_hull
        proj = np.asarray(ground.exterior.coords) @ axis
        spans.append((float(proj.min()), float(proj.max())))
    spans.sort()
    rows: list[list[float]] = []
    for lo, hi in spans:
        if rows and lo <= rows[-1][1]:
            rows[-1][1] = max(rows[-1][1], hi)
        else:
            rows.append([lo, hi])
    out = []
    for pose in np.atleast_2d(poses):
        s = float(np.asarray(pose[:2]) @ axis)
        out.append(sum(1 for _lo, hi in rows if hi < s))
    return out


def _corners(panel) -> list[np.ndarray]:
    """The face corners and the same corners ``structure_depth`` straight back (the ground shape's points)."""
    pts = [panel.center + su * panel.width / 2 * panel.u + sv * panel.height / 2 * panel.v
           for su in (-1, 1) for sv in (-1, 1)]
    nxy = np.asarray(panel.normal[:2], dtype=float)
    if np.hypot(*nxy) > 1e-12:
        back = -nxy / np.hypot(*nxy) * panel.structure_depth
        pts += [p + np.array([back[0], back[1], 0.0]) for p in pts]
    return pts


__all__ = ["LEFT_OUT", "stance_bands", "sub_plan"]
