"""Plans of the shipped scenarios, re-checked independently of the planner's bookkeeping.

The checker is ``tests/planner/spec_checker.py`` (the same one the fuzz tests
run), written from ``spec/plan.md`` and ``spec/scenario.md`` only: its own RRP
inverse kinematics, alignment angle and centre-of-pressure margin every 5 cm,
its own face frames and panel footprints, exact shapely coverage and doubly
covered area, and shapely for the rover footprint. It reads nothing of the
planner but the plan file and the scenario document: the shipped YAML as
written, or, for scenarios built in code, :func:`document_of` (their fields in
the file's names and units).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from spec_checker import check_plan, faces_of

from planner.fieldgen import grid_field, vsat_scenario
from planner.plan import NoPlanError, dumps_plan, last_plan_info, plan_command, plan_scenario, write_plan
from planner.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ["benchtop", "vsat_pair", "tilted_rows", "mixed_site"]  # field_1000: benchmarks/plan_scaling.py


def document_of(sc) -> dict:
    """The scenario document (``spec/scenario.md``: degrees, file key names) of a scenario built in code."""
    site = sc.site
    (xmin, xmax), (ymin, ymax) = site.bounds
    return {
        "format": "lunarsweep.scenario/1",
        "name": sc.name,
        "site": {
            "bounds": {"x": [xmin, xmax], "y": [ymin, ymax]},
            "gravity": site.gravity,
            "start": {"x": site.start[0], "y": site.start[1], "yaw_deg": math.degrees(site.start[2])},
            "keep_out": [{"name": k.name, "polygon": np.asarray(k.polygon).tolist(),
                          **({"height": k.height} if k.height > 0 else {})} for k in site.keep_out],
        },
        "panels": [
            {"id": p.id, "center": np.asarray(p.center).tolist(), "width": p.width, "height": p.height,
             "azimuth_deg": math.degrees(p.azimuth), "tilt_deg": math.degrees(p.tilt),
             "structure_depth": p.structure_depth}
            for p in sc.panels
        ],
        "robot": sc.robot.to_scenario(),
        "mission": sc.mission.to_scenario(),
    }


def check(plan: dict, sc, allow_uncovered: bool = False) -> dict[str, float]:
    """spec_checker.check_plan against the scenario's document (its YAML file when it has one)."""
    doc = yaml.safe_load(Path(sc.path).read_text()) if sc.path else document_of(sc)
    assert list(faces_of(doc)) == [p.id for p in sc.panels]
    per_face = check_plan(plan, doc, allow_uncovered=allow_uncovered)
    # Not a rule of the spec (with mission.overlap 0.45 a correct plan doubles ~0.8 of its area, o / (1 - o));
    # it holds for the overlap settings used here (<= 0.3). spec_checker bounds every face's doubly
    # covered area by what its fewest strokes need.
    assert plan["summary"]["overlap"] <= plan["mission"]["overlap"] + 0.05
    return per_face


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """Each shipped scenario planned once and written to disk (plan read back from plan.json)."""
    out = {}
    for name in SHIPPED:
        sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        plan = plan_scenario(sc, seed=0)
        info = last_plan_info()
        d = tmp_path_factory.mktemp(name)
        paths = write_plan(plan, sc, d)
        out[name] = (sc, json.loads(paths["plan"].read_text()), info, paths, plan)
    return out


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_plan_passes_independent_check(shipped, name):
    sc, plan, _info, _paths, _ = shipped[name]
    per_face = check(plan, sc)
    assert all(c >= 0.995 for c in per_face.values()), per_face
    assert plan["summary"]["coverage"] >= 0.995


@pytest.mark.parametrize("name", SHIPPED)
def test_stance_count_is_the_set_cover_optimum(shipped, name):
    sc, plan, info, _paths, _ = shipped[name]
    assert len(sc.panels) <= 30
    assert plan["summary"]["stances"] == info["lower_bound"]  # exact MILP: optimum == proven bound
    # re-solve the same incidence here, with a MILP set up from scratch
    from scipy.optimize import LinearConstraint, milp

    a = info["cover_matrix"].tocsr()
    res = milp(np.ones(a.shape[1]), constraints=LinearConstraint(a, lb=1.0), integrality=np.ones(a.shape[1]),
               bounds=(0, 1), options={"mip_rel_gap": 0.0})
    assert res.success and round(res.fun) == plan["summary"]["stances"]


@pytest.mark.parametrize("name", SHIPPED)
def test_files_written(shipped, name):
    sc, plan, _info, paths, _ = shipped[name]
    src = Path(sc.path).read_bytes()
    assert paths["scenario"].read_bytes() == src
    assert plan["scenario"] == {"name": sc.name, "sha256": hashlib.sha256(src).hexdigest()}
    png = paths["map"].read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not [p for p in paths["plan"].parent.iterdir() if p.name.startswith(".")]  # no temp files left


def test_same_scenario_same_bytes(shipped):
    sc, _plan, _info, _paths, first = shipped["mixed_site"]
    again = plan_scenario(sc, seed=0)

    def strip(p):
        p = json.loads(json.dumps(p))
        p.pop("created_by")
        p["summary"].pop("planning_time")
        return dumps_plan(p)

    assert strip(first) == strip(again)


def test_robot_and_mission_blocks_resolved(shipped):
    sc, plan, *_ = shipped["benchtop"]
    assert plan["robot"]["mass"] == 25.0 and plan["robot"]["wrist_alignment_deg"] == 80.0
    assert plan["robot"]["yaw_limits_deg"] == [-170.0, 170.0]
    assert plan["mission"]["stroke_axis"] == "slope" and plan["mission"]["force"] == 2.0


# ----------------------------------------------------------------------------- generated cases
def test_generated_100_panel_field():
    sc = grid_field(100, per_row=25)
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check(plan, sc)
    assert min(per_face.values()) >= 0.995


def test_long_horizontal_strokes_are_split_into_reachable_pieces():
    # a 24 m wide, 2 m tall wall with horizontal strokes: no stance reaches 24 m of stroke
    from control.params import MissionParams

    sc = vsat_scenario(height=2.0, width=24.0, mission=MissionParams(stroke_axis="horizontal"))
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check(plan, sc)
    assert per_face["VSAT-1"] >= 0.995
    lengths = [np.linalg.norm(np.subtract(k["end"], k["start"])) for k in plan["strokes"]]
    assert max(lengths) < 24.0 - 1e-6 and len(plan["stances"]) >= 2


def test_unreachable_top_is_reported_with_reach_reason():
    sc = vsat_scenario(height=14.0, width=2.0)
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check(plan, sc, allow_uncovered=True)
    (u,) = plan["uncovered"]
    assert u["panel"] == "VSAT-1" and u["area"] > 0.5
    assert "top" in u["reason"] and ("reach" in u["reason"] or "alignment" in u["reason"])
    assert per_face["VSAT-1"] > 0.3


def test_blocked_face_reports_the_keep_out(tmp_path):
    from planner.field import KeepOut, Scenario, Site

    base = vsat_scenario(height=4.0, width=2.0)
    pit = KeepOut("pit", np.array([[-9.0, -9.0], [9.8, -9.0], [9.8, 9.0], [-9.0, 9.0]]))
    side = vsat_scenario(height=4.0, width=2.0).panels[0]
    site = Site(bounds=((-10.0, 14.0), (-10.0, 10.0)), start=(12.5, -8.0, math.pi / 2), keep_out=(pit,))
    panel2 = type(side)(id="EAST", center=np.array([13.0, 6.0, 1.5]), width=1.0, height=1.0,
                        azimuth=-math.pi / 2, tilt=math.pi / 2)
    sc = Scenario(name="blocked", site=site, panels=(base.panels[0], panel2), robot=base.robot)
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    check(plan, sc, allow_uncovered=True)
    unc = {u["panel"]: u for u in plan["uncovered"]}
    assert "VSAT-1" in unc and "keep-out 'pit'" in unc["VSAT-1"]["reason"]


def test_nothing_reachable_is_no_plan():
    sc = vsat_scenario(height=4.0, width=2.0)
    from planner.field import KeepOut, Scenario, Site

    pit = KeepOut("pit", np.array([[-9.0, -9.0], [9.8, -9.0], [9.8, 9.0], [-9.0, 9.0]]))
    site = Site(bounds=((-10.0, 14.0), (-10.0, 10.0)), start=(12.5, -9.0, math.pi / 2), keep_out=(pit,))
    with pytest.raises(NoPlanError, match="pit"):
        plan_scenario(Scenario(name="blocked", site=site, panels=sc.panels, robot=sc.robot))


# ----------------------------------------------------------------------------- CLI entry point
def test_plan_command_exit_codes(tmp_path, capsys):
    assert plan_command(ROOT / "scenarios" / "vsat_pair.yaml", tmp_path / "ok") == 0
    assert (tmp_path / "ok" / "plan.json").is_file() and (tmp_path / "ok" / "plan.png").is_file()
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: lunarsweep.scenario/1\nname: x\n")
    assert plan_command(bad, tmp_path / "bad") == 2
    assert not (tmp_path / "bad" / "plan.json").exists()
    text = (ROOT / "scenarios" / "vsat_pair.yaml").read_text()
    # a boom of 0.5 m: the nearest collision-free stance puts the pivot 0.55 m from the faces
    nope = tmp_path / "nope.yaml"
    nope.write_text(text.replace("panels:", "robot:\n  extension_limits: [0.3, 0.5]\npanels:", 1))
    assert plan_command(nope, tmp_path / "nope") == 1
    err = capsys.readouterr().err
    assert "no plan" in err and "reach" in err


def test_walled_in_start_is_no_plan():
    from planner.field import KeepOut, Scenario, Site

    def box(x0, y0, x1, y1, name):
        return KeepOut(name, np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))

    base = vsat_scenario(height=4.0, width=2.0)
    ring = (box(-8, -3, -2, -2.5, "s"), box(-8, 2.5, -2, 3, "n"), box(-8, -3, -7.5, 3, "w"),
            box(-2.5, -3, -2, 3, "e"))
    site = Site(bounds=((-10.0, 14.0), (-10.0, 10.0)), start=(-5.0, 0.0, 0.0), keep_out=ring)
    with pytest.raises(NoPlanError, match="start pose .* cannot reach any stance"):
        plan_scenario(Scenario(name="ring", site=site, panels=base.panels, robot=base.robot))


@pytest.mark.parametrize("mission", [{"return_to_start": False, "overlap": 0.0},
                                     {"stroke_axis": "horizontal", "overlap": 0.3}])
def test_mixed_faces_and_mission_settings(mission):
    from control.params import MissionParams
    from planner.field import Panel, Scenario, Site

    panels = (Panel("FLAT", np.array([5.0, 0.0, 0.5]), 2.0, 1.0, 0.0, 0.0),  # horizontal: wrist cannot seat
              Panel("T60", np.array([5.0, 6.0, 1.2]), 2.0, 1.5, math.radians(45), math.radians(60)),
              Panel("NARROW", np.array([-4.0, 6.0, 2.0]), 0.2, 2.0, math.radians(-90), math.radians(90)))
    site = Site(bounds=((-10.0, 14.0), (-10.0, 14.0)), start=(0.0, -5.0, math.radians(180)))
    sc = Scenario(name="edge", site=site, panels=panels, mission=MissionParams(**mission))
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check(plan, sc, allow_uncovered=True)
    assert per_face["T60"] >= 0.995 and per_face["NARROW"] >= 0.995
    (u,) = plan["uncovered"]
    assert u["panel"] == "FLAT" and u["area"] == pytest.approx(2.0)
    assert "alignment" in u["reason"] or "pitch" in u["reason"]
