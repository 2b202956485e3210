"""Generated scenarios (tests/planner/fuzzgen.py), planned and re-checked by the spec checker.

The generator covers what scenario.md allows: horizontal, vertical and tilted
faces at any azimuth, narrow and tiny faces, faces out of reach or behind
keep-outs (non-convex too), panels near the bounds, rows in any direction,
slope and horizontal strokes, overlap 0 to 0.45, no return to the start,
short booms, moved mounts, yaw and pitch limits, heavier or lighter rovers,
Earth gravity, start headings. ``tests/planner/spec_checker.py`` knows the
plan only through the spec. More seeds: ``python tests/planner/fuzz_hunt.py 0 500``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from fuzz_oracle import whole_face_poses
from fuzzgen import random_document, write_document
from spec_checker import check_plan, faces_of, resolved

from control.errors import InputError
from planner.cli import main
from planner.plan import NoPlanError, dumps_plan, plan_scenario
from planner.scenario import load_scenario

#: seeds whose documents the loader accepts and that plan (checked when the list was made)
SEEDS = [0, 2, 5, 7, 8, 10, 13, 14, 17, 19, 20, 23, 26, 27, 115]
#: seeds that planned before the clearance rules and no longer can, with what blocks every face: a face
#: inside another panel's supports (6), a face lying within the clearance of the ground (22)
NO_PLAN_SEEDS = {6: "pad would touch", 22: "the ground"}


def _load(seed, tmp_path):
    doc = random_document(seed)
    return doc, load_scenario(write_document(doc, tmp_path / f"fuzz-{seed}.yaml"))


@pytest.mark.parametrize("seed", SEEDS)
def test_generated_scenario_plan_meets_the_spec(seed, tmp_path):
    doc, sc = _load(seed, tmp_path)
    plan = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
    check_plan(plan, doc)
    again = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
    for p in (plan, again):
        p.pop("created_by")
        p["summary"].pop("planning_time")
    assert dumps_plan(plan) == dumps_plan(again), "same scenario, same seed: different plans"


@pytest.mark.parametrize("seed", sorted(NO_PLAN_SEEDS))
def test_scenarios_the_clearance_rules_rule_out_say_why(seed, tmp_path):
    _doc, sc = _load(seed, tmp_path)
    with pytest.raises(NoPlanError, match=NO_PLAN_SEEDS[seed]):
        plan_scenario(sc, seed=0)


@pytest.mark.parametrize("seed", [5, 27])
def test_faces_reachable_only_obliquely_are_covered(seed, tmp_path):
    # seed 5: a tiny, nearly flat face behind its row neighbours (they block every stance straight in front);
    # seed 27: a face next to the bounds. Brute force finds collision-free poses reaching them.
    doc, sc = _load(seed, tmp_path)
    plan = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
    robot, mission = resolved(doc)
    faces = faces_of(doc)
    obstacles = [shapely.Polygon(k["polygon"]) for k in doc["site"].get("keep_out", [])]
    obstacles += [f.ground() for f in faces.values()]
    b = doc["site"]["bounds"]
    for u in plan["uncovered"]:
        f = faces[u["panel"]]
        if u["area"] >= 0.99 * f.area:
            assert not whole_face_poses(
                f, robot, mission, doc["site"].get("gravity", 1.62), obstacles, (b["x"], b["y"]), limit=1
            ), f"{u['panel']}: {u['reason']}"


@pytest.mark.parametrize("seed", [8, 12])
def test_cli_exit_codes_on_generated_scenarios(seed, tmp_path, capsys):
    doc = random_document(seed)
    path = write_document(doc, tmp_path / "s.yaml")
    try:
        plan_scenario(load_scenario(path))
        want = 0
    except NoPlanError:
        want = 1
    except InputError:
        want = 2
    assert main(["plan", str(path), "-o", str(tmp_path / "out")]) == want
    if want == 0:
        check_plan(json.loads((tmp_path / "out" / "plan.json").read_text()), doc)
    elif want == 1:
        assert "no stroke can be reached" in capsys.readouterr().err


def test_spec_checker_catches_a_broken_plan(tmp_path):
    doc, sc = _load(8, tmp_path)
    plan = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
    check_plan(plan, doc)
    bad = json.loads(json.dumps(plan))
    bad["strokes"][0]["q_start"][2] += 0.01
    with pytest.raises(AssertionError, match="q_start"):
        check_plan(bad, doc)
    bad = json.loads(json.dumps(plan))
    bad["drives"][0]["path"][1][2] += 0.3
    with pytest.raises(AssertionError):
        check_plan(bad, doc)
    bad = json.loads(json.dumps(plan))
    bad["stances"][0]["min_stability_margin"] += 0.01
    with pytest.raises(AssertionError, match="min_stability_margin"):
        check_plan(bad, doc)
    bad = json.loads(json.dumps(plan))
    bad["stances"][0]["min_stability_margin"] += 0.01
    bad["summary"]["min_stability_margin"] = min(s["min_stability_margin"] for s in bad["stances"])
    with pytest.raises(AssertionError, match="recomputed"):
        check_plan(bad, doc)
    bad = {k: v for k, v in reversed(plan.items())}
    with pytest.raises(AssertionError, match="top-level keys"):
        check_plan(bad, doc)
    # every stroke of a face twice (new ids, listed by their stances): the whole face doubly covered
    bad = json.loads(json.dumps(plan))
    stance_of = {s["id"]: s for s in bad["stances"]}
    for i, k in enumerate([k for k in bad["strokes"] if k["panel"] == bad["strokes"][0]["panel"]]):
        bad["strokes"].append(dict(k, id=f"K9{i:03d}"))
        stance_of[k["stance"]]["strokes"].append(f"K9{i:03d}")
    with pytest.raises(AssertionError, match="doubly covered"):
        check_plan(bad, doc)
    # a slope stroke turned 1 cm across its axis (still on the face)
    bad = json.loads(json.dumps(plan))
    face = faces_of(doc)[bad["strokes"][0]["panel"]]
    k = bad["strokes"][0]
    k["end"] = (np.asarray(k["end"]) - 0.01 * np.sign(face.uv(k["end"])[0] or 1.0) * face.u).tolist()
    with pytest.raises(AssertionError, match="across the stroke axis"):
        check_plan(bad, doc)
