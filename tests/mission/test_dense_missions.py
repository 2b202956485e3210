"""Issue 11 (a) and (b) on the plant: two strokes from every aisle or gap the plan stands in, nothing touched.

``aisle_rows`` (tilted rows 3.6 m apart, cleaned from the aisles) and ``wall_behind_row`` (a tall face
behind a low row) are planned (seed 0); the plan's stances are grouped by the aisle or gap they stand
in (``subplan.stance_bands``: how many rows' ground footprints lie behind the stance, across the
rows). From each group the two consecutive strokes of one stance whose straight booms pass closest to
a solid other than their own face (``spec_clearance``'s distances: the strokes most likely to touch
a row) are kept, in a sub-plan (``subplan.sub_plan``: the plan's own drives joined through the stances
left out, so the rover drives the whole tour, aisles and all; summary recomputed) that passes the spec
checker as a plan of its own. The sub-plan is simulated once per scenario (WBC every 5th tick, as the
other mission tests) and must show zero collisions (``collision_count``), the safety verdict
(``sim.verdict.safety_failures``) clean, and every kept stroke run to its end.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from planner.plan import plan_scenario
from planner.planfile import dumps_plan
from planner.scenario import load_scenario
from sim.runner import simulate_plan
from sim.verdict import collision_failures, safety_failures
from tests.mission.subplan import stance_bands, sub_plan

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "planner"))  # the spec's checkers (imported by module name)
from spec_checker import check_plan, faces_of, resolved  # noqa: E402
from spec_clearance import site_solids  # noqa: E402

SCENARIOS = ROOT / "tests" / "planner" / "scenarios"
#: the horizontal direction across the rows of each scenario (the faces' look direction)
ACROSS = {"aisle_rows": (0.0, 1.0), "wall_behind_row": (-1.0, 0.0)}
WBC_EVERY = 5
#: distances beyond this are not resolved by :func:`boom_margins` [m]
UPTO = 1.5
_cache: dict = {}


def boom_margins(plan: dict, doc: dict) -> dict[str, float]:
    """Per stroke: the smallest distance [m] of its straight boom axis (pivot to pad, every 2 cm, at the
    stroke's ends and middle: a ranking, not a check) to a solid other than its own panel, less the
    boom radius (:data:`UPTO` when nothing is nearer than that: only the nearest matter)."""
    robot, _ = resolved(doc)
    faces = faces_of(doc)
    solids = site_solids(doc, faces)
    mx, my, mz = robot["mount"]
    pose = {s["id"]: (s["pose"]["x"], s["pose"]["y"], s["pose"]["yaw"]) for s in plan["stances"]}
    out = {}
    for k in plan["strokes"]:
        x, y, yaw = pose[k["stance"]]
        c, s = math.cos(yaw), math.sin(yaw)
        pivot = np.array([x + c * mx - s * my, y + s * mx + c * my, mz])
        a, b = np.asarray(k["start"], dtype=float), np.asarray(k["end"], dtype=float)
        pts = np.array([a, 0.5 * (a + b), b])
        n = max(2, math.ceil(float(np.linalg.norm(pts - pivot, axis=1).max()) / 0.02) + 1)
        t = np.linspace(0.0, 1.0, n)
        boom = (pivot + t[None, :, None] * (pts - pivot)[:, None, :]).reshape(-1, 3)
        lo, hi = boom.min(axis=0), boom.max(axis=0)
        d = UPTO
        for sol in solids:
            gap = np.linalg.norm(np.maximum(np.maximum(lo - sol.centre, 0.0), sol.centre - hi)) - sol.radius
            if sol.panel != k["panel"] and gap < UPTO:
                d = min(d, float(sol.distance(boom, upto=UPTO).min()))
        out[k["id"]] = d - float(robot["boom_radius"])
    return out


def choose(plan: dict, doc: dict, sc, across) -> dict[str, list[str]]:
    """Two consecutive strokes of one stance per aisle or gap (see the module doc); ``across`` as
    :data:`ACROSS`."""
    margin = boom_margins(plan, doc)
    poses = np.array([[s["pose"]["x"], s["pose"]["y"]] for s in plan["stances"]])
    bands = stance_bands(sc, poses, np.asarray(across, dtype=float))
    best: dict[int, tuple[float, str, list[str]]] = {}
    for st, band in zip(plan["stances"], bands, strict=True):
        ids = st["strokes"]
        for i in range(len(ids) - 1):
            m = min(margin[ids[i]], margin[ids[i + 1]])
            if band not in best or m < best[band][0]:
                best[band] = (m, st["id"], ids[i:i + 2])
    return {sid: pair for _m, sid, pair in best.values()}


def mission(name: str):
    """``(scenario, document, full plan, sub-plan, chosen strokes, metrics)``, simulated once per session."""
    if name not in _cache:
        path = SCENARIOS / f"{name}.yaml"
        sc, doc = load_scenario(path), yaml.safe_load(path.read_text())
        plan = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
        keep = choose(plan, doc, sc, ACROSS[name])
        sub = json.loads(json.dumps(sub_plan(plan, sc, keep)))
        m = simulate_plan(sub, sc, seed=0, wbc_every=WBC_EVERY)
        _cache[name] = (sc, doc, plan, sub, keep, m)
    return _cache[name]


@pytest.mark.parametrize("name", list(ACROSS))
def test_the_slice_is_a_valid_plan_with_two_strokes_per_aisle(name):
    sc, doc, plan, sub, keep, _m = mission(name)
    check_plan(sub, doc, allow_uncovered=True)
    poses = np.array([[s["pose"]["x"], s["pose"]["y"]] for s in plan["stances"]])
    bands = set(stance_bands(sc, poses, np.array(ACROSS[name])))
    kept = sub["stances"]
    assert len(kept) == len(bands) and all(len(s["strokes"]) == 2 for s in kept), (bands, keep)
    want = {"aisle_rows": 3, "wall_behind_row": 1}[name]  # the aisles / gaps the plan stands in today
    assert len(bands) >= want, bands


@pytest.mark.parametrize("name", ["aisle_rows", "wall_behind_row"])
def test_no_collision_and_the_safety_verdict_passes(name):
    sc, _doc, _plan, _sub, _keep, m = mission(name)
    assert m["collision_count"] == 0, collision_failures(m)
    assert safety_failures(m, sc.mission.force_limit) == []
    assert "drive" in m["min_wheel_load_by_phase"]  # the drives through the aisles were watched too
    assert m["mujoco_warnings"] == {}


@pytest.mark.parametrize("name", ["aisle_rows", "wall_behind_row"])
def test_every_kept_stroke_ran_to_its_end(name):
    _sc, _doc, _plan, sub, _keep, m = mission(name)
    assert [s["id"] for s in m["strokes"]] == [k["id"] for k in sub["strokes"]]
    ends = [(s["id"], s["events"][-1]["event"]) for s in m["strokes"]]
    assert all(e == "done" for _id, e in ends), ends
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]
