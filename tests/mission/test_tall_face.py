"""A tall vertical face reached from about 4.5 m to 9 m of extension (issue 12), planned and simulated.

One 8 m pad-width column, swept upward from 5.3 m of extension at -5 deg of pitch (the boom near
horizontal, where friction jams a sliding pad into the face) to 9.2 m at 55 deg (a soft boom along the
normal, where the first touch bounced). Before issue 12 the same plan ran with 18 contact losses, an
RMS force error of 0.42 N over the sweep (0.75 N after contact), a 6.1 N peak and 28 % over the plan's
time. WBC every 5th tick and seed 0, like tests/mission/test_missions.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from planner.plan import plan_scenario
from planner.scenario import load_scenario
from sim.runner import simulate_plan

SCENARIO = Path(__file__).resolve().parent / "scenarios" / "tall_face.yaml"


@pytest.fixture(scope="module")
def tall():
    sc = load_scenario(SCENARIO)
    plan = plan_scenario(sc, seed=0)
    return sc, plan, simulate_plan(plan, sc, seed=0, wbc_every=5)


def test_the_plan_spans_the_mid_reach_near_horizontal_band_and_the_long_reach(tall):
    _, plan, _ = tall
    ext = [q[2] for s in plan["strokes"] for q in (s["q_start"], s["q_end"])]
    pitch = [q[1] for s in plan["strokes"] for q in (s["q_start"], s["q_end"])]
    assert min(ext) < 5.5 and max(ext) > 8.5
    assert min(pitch) < 0.0 < max(pitch)


def test_every_stroke_finishes_without_losing_contact(tall):
    _, plan, m = tall
    assert m["strokes_run"] == len(plan["strokes"])
    for s in m["strokes"]:
        assert s["events"][-1]["event"] == "done", s["events"][-1]
        assert s["contact_losses"] == 0, [e for e in s["events"] if e["event"] == "approach"]
    assert m["mujoco_warnings"] == {}


def test_coverage_at_least_99_percent_of_the_plan(tall):
    _, plan, m = tall
    assert m["coverage_planned"] == pytest.approx(plan["summary"]["coverage"], abs=1e-6)
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]


def test_force_tracking_after_contact_and_first_touch(tall):
    sc, _, m = tall
    for s in m["strokes"]:
        assert s["rms_force_error_after_contact"] <= 0.15  # issue 12: up to 10 m of extension at 2 N
        assert s["rms_force_error"] <= 0.15
        assert s["first_touch_peak_force"] <= sc.mission.force + 0.5
    assert m["max_force"] < sc.mission.force_limit
    assert not m["tipped"] and m["min_wheel_load"] > 0.0


def test_mission_time_within_10_percent_of_the_plan(tall):
    _, _, m = tall
    assert m["mission_time"] == pytest.approx(m["mission_time_planned"], rel=0.10)
