"""The paper's benchtop experiment in the plant: extension 0.3 -> 1.0 m, upward sweep on a whiteboard."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from planner.plan import plan_scenario
from planner.scenario import load_scenario
from sim.runner import PHASES, simulate_plan

ROOT = Path(__file__).resolve().parents[2]
BENCHTOP = ROOT / "scenarios" / "benchtop.yaml"


def _scenario(tmp_path: Path, force: float | None = None, force_limit: float | None = None):
    if force is None:
        return load_scenario(BENCHTOP)
    doc = yaml.safe_load(BENCHTOP.read_text())
    doc["mission"]["force"] = force
    doc["mission"]["force_limit"] = force_limit
    path = tmp_path / f"benchtop_{force:g}N.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return load_scenario(path)


def test_benchtop_2N_matches_the_paper_or_better(tmp_path):
    sc = _scenario(tmp_path)
    plan = plan_scenario(sc, seed=0)
    assert len(plan["strokes"]) == 1
    m = simulate_plan(plan, sc, seed=0, outdir=str(tmp_path / "out"))
    s = m["strokes"][0]
    assert s["rms_force_error"] <= 0.1  # the paper reports about 0.2 N
    assert s["contact_fraction"] == 1.0
    assert m["max_force"] < sc.mission.force_limit
    assert not m["tipped"] and m["min_wheel_load"] > 0
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]
    assert m["mujoco_warnings"] == {}
    assert m["collision_count"] == 0, m["collisions"]  # the rig never touches its board but with the pad
    log = np.load(tmp_path / "out" / "log.npz")
    sweep = log["phase"] == PHASES.index("sweep")
    ext = log["q"][sweep, 2]
    assert ext.min() < 0.35 and ext.max() > 0.97  # the boom telescoped 0.3 -> 1.0 m while sweeping
    for name in ("metrics.json", "log.npz", "force.png", "coverage.png"):
        assert (tmp_path / "out" / name).stat().st_size > 0
    assert set(log.files) >= {
        "t",
        "force",
        "force_true",
        "force_desired",
        "phase",
        "phase_names",
        "stroke",
        "q",
        "qdot_cmd",
        "tip",
        "base",
        "wheel_loads",
    }


@pytest.mark.parametrize("force", [1.0, 5.0, 10.0])
def test_benchtop_tracks_1_to_10_N(tmp_path, force):
    """RMS |F - F_d| <= max(5 % of F_d, 0.1 N); the limit is raised above 10 N for the 10 N run; the boom
    never touches the board (beyond the tail exempt from its own face, planner.solids.own_face_tail)."""
    sc = _scenario(tmp_path, force, max(10.0, 1.5 * force))
    plan = plan_scenario(sc, seed=0)
    m = simulate_plan(plan, sc, seed=1)
    assert m["collision_count"] == 0, m["collisions"]
    s = m["strokes"][0]
    assert s["events"][-1]["event"] == "done"  # lifted off cleanly (not aborted)
    assert s["mean_force"] == pytest.approx(force, rel=0.05)
    assert s["rms_force_error"] <= max(0.05 * force, 0.1)
    assert m["max_force"] < sc.mission.force_limit
