"""The runner's in-air alignment on vision: with the plant's boom half as stiff as the controller
assumes, the sag model aims the pad ~10 cm off; after the alignment the true pad sits at the
standoff point within the alignment's tolerances (plus the vision noise of the mean)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.plan import plan_scenario
from planner.scenario import load_scenario
from sim import runner as runner_mod
from sim.perturb import PlantPerturbation

SCENARIO = Path(__file__).resolve().parents[1] / "mission" / "scenarios" / "tilted_row.yaml"


def _first_stroke_alignment(scale: float):
    sc = load_scenario(SCENARIO)
    plan = plan_scenario(sc, seed=0)
    pert = PlantPerturbation(pitch_stiffness_scale=scale, yaw_stiffness_scale=scale)
    r = runner_mod.MissionRunner(plan, sc, seed=0, perturbation=pert, max_strokes=1, wbc_every=5)
    seen = {}
    align = r._align

    def spy(target, q_servo, frame):
        seen["before"] = r.plant.pad_position() - target
        ok = align(target, q_servo, frame)
        seen["after"] = r.plant.pad_position() - target
        seen["normal"] = frame.n
        seen["ok"] = ok
        return ok

    r._align = spy
    r.run()
    return seen, [e for e in r.events if e["event"] == "align"]


def test_alignment_corrects_a_sag_model_that_is_off():
    seen, events = _first_stroke_alignment(0.5)
    n = seen["normal"]
    before, after = seen["before"], seen["after"]
    assert np.linalg.norm(before) > 0.08  # the softer boom sags ~10 cm past the aim
    assert seen["ok"]
    assert any("correction" in e["detail"] or "servos" in e["detail"] for e in events)
    slack = 0.01  # the swing left and the noise of a mean of ~20 frames of 5 mm
    assert abs(float(after @ n)) <= runner_mod.ALIGN_NORMAL_TOL + slack
    assert np.linalg.norm(after - (after @ n) * n) <= runner_mod.ALIGN_PLANE_TOL + slack


def test_alignment_leaves_a_good_aim_alone():
    seen, events = _first_stroke_alignment(1.0)
    assert np.linalg.norm(seen["before"]) < runner_mod.ALIGN_PLANE_TOL
    assert events == []  # one look, on target: no correction, nothing to report
