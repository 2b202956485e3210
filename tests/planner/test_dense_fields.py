"""Issue 11's dense fields, planned and checked by the spec's checkers (none of the planner's code).

For each scenario of ``tests/planner/scenarios/`` (a: ``aisle_rows``, b: ``wall_behind_row``, c:
``skewed_field``, and ``dense_block``) the plan of ``plan_scenario(seed=0)``, read back from its JSON:

* passes ``spec_checker.check_plan`` against the YAML document, whose clearance rules
  (``spec_clearance``) fail on the first crossing of the boom or the pad (the benchmark counts them
  stroke by stroke, ``dense_support.clearance_crossings``);
* covers each face to within 2 points of what the brute-force stance oracle (``stance_oracle``, 5 x 5
  points a face, 0.25 m x 16 headings of poses) finds reachable and clear, and the faces compared in
  total too. The oracle is an upper bound (it asks less than the planner must: no deflected boom, no
  servo or force-control limits, no drivability). To keep this file's time modest it runs on a
  subsample of the faces (:data:`ORACLE_STRIDE`: every k-th face of the document, spread over every
  row); ``benchmarks/dense_fields.py`` compares every face.

A property test plans seeded dense row layouts (``dense_support.row_layout``: two rows of three 2 m x 1 m
panels, rows 2.6-4.0 m apart, tilts 15-60 deg, aisles from 1.24 m, where the 1.2 m rover barely
stands, to 3.1 m; a fourth at 2.8 m and 30 deg in the xfail below) and checks every plan with
``check_plan`` (what it cannot cover must be listed with a reason). Planning the four scenarios takes
most of this file's ~2 min (skewed_field ~30 s, dense_block ~25 s). One layout where the plan falls
more than 2 points below the oracle is a known planner gap (strict xfail, figures in its reason).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from dense_support import aisle_width, oracle_fractions, row_layout
from spec_checker import check_plan, faces_of

from planner.plan import plan_scenario
from planner.planfile import dumps_plan
from planner.scenario import load_scenario

HERE = Path(__file__).resolve().parent / "scenarios"
NAMES = ["aisle_rows", "wall_behind_row", "dense_block", "skewed_field"]
#: every k-th face of the document gets the oracle here (1: all); the benchmark runs all of them
ORACLE_STRIDE = {"aisle_rows": 3, "wall_behind_row": 1, "dense_block": 7, "skewed_field": 41}
#: how far a face's plan coverage may fall below the oracle's fraction [fraction of the face]
GAP = 0.02
_cache: dict = {}


def planned(name: str) -> tuple[dict, dict, dict]:
    """``(document, plan, per-face coverage)`` of a scenario, planned once per session."""
    if name not in _cache:
        path = HERE / f"{name}.yaml"
        doc = yaml.safe_load(path.read_text())
        plan = json.loads(dumps_plan(plan_scenario(load_scenario(path), seed=0)))
        per_face = check_plan(plan, doc, allow_uncovered=True)
        _cache[name] = (doc, plan, per_face)
    return _cache[name]


@pytest.mark.parametrize("name", NAMES)
def test_plan_passes_the_spec_checker_with_no_crossing(name):
    doc, plan, per_face = planned(name)  # check_plan raised already if any rule (a crossing too) broke
    assert plan["summary"]["strokes"] > 0 and set(per_face) == set(faces_of(doc))


@pytest.mark.parametrize("name", NAMES)
def test_coverage_within_2_points_of_the_stance_oracle(name):
    doc, plan, per_face = planned(name)
    ids = list(faces_of(doc))[:: ORACLE_STRIDE[name]]
    oracle = oracle_fractions(doc, ids)
    low = {pid: (round(per_face[pid], 4), oracle[pid]) for pid in ids if per_face[pid] < oracle[pid] - GAP}
    assert not low, f"plan coverage more than {GAP:.0%} below the oracle (plan, oracle): {low}"
    total_plan = sum(per_face[p] for p in ids) / len(ids)
    total_oracle = sum(oracle.values()) / len(ids)
    assert total_plan >= total_oracle - GAP, (total_plan, total_oracle)


#: (seed, row pitch [m], tilt [deg]) of the generated layouts: narrowest aisle 1.24 m (seed 11) to 3.1 m
LAYOUTS = [(11, 2.6, 15.0), (13, 3.2, 45.0), (14, 4.0, 60.0)]


def _layout_plan(tmp_path: Path, seed: int, pitch: float, tilt: float) -> tuple[dict, dict]:
    doc = row_layout(seed, pitch, tilt, rows=2, per_row=3)
    path = tmp_path / f"rows_{seed}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return doc, json.loads(dumps_plan(plan_scenario(load_scenario(path), seed=0)))


@pytest.mark.parametrize(("seed", "pitch", "tilt"), LAYOUTS)
def test_generated_dense_rows_pass_the_spec_checker(tmp_path, seed, pitch, tilt):
    doc, plan = _layout_plan(tmp_path, seed, pitch, tilt)
    assert 1.2 <= aisle_width(doc) <= 3.2  # the rover (1.2 m wide) barely fits, up to comfortable
    per_face = check_plan(plan, doc, allow_uncovered=True)
    assert plan["strokes"] and max(per_face.values()) > 0.5


@pytest.mark.xfail(strict=True, reason=(
    "planner gap (candidate stances, planner/stances.py): on row_layout(12, 2.8 m, 30 deg, 2 x 3) face "
    "G1-02 is planned to 0.9375 (0.125 m^2 of its bottom edge 'reachable only at isolated points'), the "
    "oracle reaches 1.0; from the pose (0.11, 1.23, 0) in the same aisle the lane u = 0, v = -0.375..0.375 "
    "has no failure bit of the planner's own ReachModel.check_reference and clearance codes, while the "
    "plan's aisle stance S001 (0.61, 1.27, -0.159 rad) fails SERVO (and PITCH_MIN) on its lowest 0.2 m"))
def test_a_narrow_aisle_layout_within_2_points_of_the_oracle(tmp_path):
    doc, plan = _layout_plan(tmp_path, 12, 2.8, 30.0)
    per_face = check_plan(plan, doc, allow_uncovered=True)
    oracle = oracle_fractions(doc, ["G1-02"])
    assert per_face["G1-02"] >= oracle["G1-02"] - GAP, (per_face["G1-02"], oracle["G1-02"])
