"""The executive's safety on whole missions of hand-written plans (``handplan.py``).

* Issue 11's site (a flat deck, a 45-degree panel, a 5 m vertical blanket; force 1 N, horizontal
  strokes) with the blanket's top strip at 9.4-9.7 m of extension. The failure of the issue is made
  on purpose: every lift-off ends as soon as the force drops below 0.95 F_d, so the pad is left
  pressing on its face with 0.8-1.2 N (what the issue saw before every later move). The executive
  frees the pad along the face normal, re-zeroes the sensor and every later stroke still runs; the
  same run with the old handling (hold still, move on) loses every later stroke -- and, with the
  drive interlock, ends where it stands instead of driving with the boom out.
* A stow blocked by a post: the rover does not drive, ``lunarsweep simulate`` exits 1.
* A wrist sensor with an offset of 1 N: zeroed in free air, the strokes run.
* A stroke whose boom passes through a low panel: ``lunarsweep simulate`` reports the collision and
  the mission tests' collision criterion fails on it.

Every mission runs the whole-body QP every 5th tick (as tests/mission/test_missions.py).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import sim.runner as runner_mod
from planner.scenario import load_scenario
from sim.commands import simulate_command
from sim.perturb import PlantPerturbation
from sim.runner import PHASES, MissionRunner
from sim.stow_guard import STOW_TOL
from sim.verdict import collision_failures, safety_failures
from tests.mission import test_missions
from tests.mission.handplan import hand_plan, write_plan

HERE = Path(__file__).resolve().parent
SITE = HERE / "scenarios" / "deck_panel_blanket.yaml"
LOW = HERE / "scenarios" / "blanket_behind_low.yaml"
WBC_EVERY = 5
#: the blanket's top strip (3 strokes, alternating), then the 45-degree panel (2 strokes)
TOP = 2.5 - 0.125
STROKES = [
    ("BLANKET", (-0.375 * (-1) ** k, TOP - 0.225 * k), (0.375 * (-1) ** k, TOP - 0.225 * k)) for k in range(3)
]
STROKES += [("P45", (-0.25, 0.25), (0.25, 0.25)), ("P45", (0.25, 0.025), (-0.25, 0.025))]
_cache: dict = {}


def drove_only_stowed(log: dict, robot) -> bool:
    """Every logged tick of a drive has the encoders at the stowed boom (within the interlock's tolerance)."""
    drive = log["phase"] == PHASES.index("drive")
    q = log["q"][drive]
    stow = np.array([0.0, 0.0, robot.extension_limits[0]])
    return bool(np.all(np.abs(q - stow) <= np.array(STOW_TOL) + 1e-6))


def _run(key: str, plan: dict, sc, *, cut_liftoff: bool = False, old_recovery: bool = False, pert=None):
    if key in _cache:
        return _cache[key]
    r = MissionRunner(plan, sc, seed=0, wbc_every=WBC_EVERY, perturbation=pert)
    if cut_liftoff:  # the lift-off ends as soon as the force is below 0.95 F_d: the pad is left pressing
        r.phase_config = replace(r.phase_config, release_fraction=0.95, liftoff_distance=1e-3)
    if old_recovery:  # what the runner did before: hold still after a stop, no check before a move

        def hold(phase):
            for _ in range(int(1.0 / r.dt)):
                r.step_boom(phase, (0.0, 0.0, 0.0))
            return True

        r._free_the_pad = hold
        r._free_before_move = lambda phase: True
    r.run()
    out = (r, r.metrics(0.0), r.log_arrays())
    _cache[key] = out
    return out


def issue_site_run(key: str, **kw):
    """The hand plan of issue 11's site (3 blanket strokes at 9.4-9.7 m, 2 on the 45-degree panel, a drive
    back) simulated once per ``key`` (``nominal``, ``issue``: lift-offs cut short, ``issue_old``: that
    and the old handling of a stopped move); ``(runner, metrics, log)``."""
    sc = load_scenario(SITE)
    return sc, *_run(key, hand_plan(sc, STROKES, drive_back=1.0), sc, **kw)


def test_the_issue_site_meets_the_mission_criteria_on_a_clear_plan():
    """Nominal: the long soft reach (9.4-9.7 m) and the 45-degree panel at 2.4 m, every stroke to its end,
    the blanket's within the force-tracking criteria of the mission tests, nothing touched, driven
    stowed."""
    sc, r, m, log = issue_site_run("nominal")
    assert [s["events"][-1]["event"] for s in m["strokes"]] == ["done"] * 5
    blanket = m["strokes"][:3]
    assert max(s["rms_force_error"] for s in blanket) <= 0.15
    assert max(s["sweep_start_peak_error"] for s in m["strokes"]) <= 1.0
    assert safety_failures(m, sc.mission.force_limit) == [] and drove_only_stowed(log, sc.robot)
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]


def test_the_issue_sites_45_degree_strokes_track_within_0_15_N():
    _, _, m, _ = issue_site_run("nominal")
    assert max(s["rms_force_error"] for s in m["strokes"][3:]) <= 0.15


def test_a_pad_left_pressing_on_its_face_is_freed_and_every_later_stroke_runs():
    sc, r, m, log = issue_site_run("issue", cut_liftoff=True)
    ends = [s["events"][-1]["event"] for s in m["strokes"]]
    assert ends == ["done"] * 5, [(s["id"], s["events"][-1]) for s in m["strokes"]]
    # the issue's symptom happened (a push of ~1 N before each later move) and was resolved each time
    freed = [e for e in m["events"] if e["event"] == "backoff" and "pad freed" in e["detail"]]
    assert len(freed) >= 4, [e for e in m["events"] if e["event"] in ("bump", "backoff")]
    assert all(e["event"] != "abandon" for e in m["events"])
    # stowed, then driven to the second stance, with the boom stowed at every drive tick
    assert [e["detail"].split(",")[0] for e in m["events"] if e["event"] == "arrived"] == ["at S002"]
    assert drove_only_stowed(log, sc.robot)
    assert m["aborted"] is None
    assert safety_failures(m, sc.mission.force_limit) == []
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]


def test_without_freeing_the_pad_every_later_stroke_is_lost_and_the_rover_stays_put():
    """The same run with the old handling of a stopped move: the issue's cascade (every later move
    stopped at once by the pad still pressing, the stow too); the drive interlock then ends the
    mission where the rover stands instead of driving back with the boom out."""
    sc, r, m, log = issue_site_run("issue_old", cut_liftoff=True, old_recovery=True)
    ends = [s["events"][-1]["event"] for s in m["strokes"]]
    assert ends[0] == "done" and ends[1:] == ["abandon"] * 4, ends
    assert "stow did not finish" in (m["aborted"] or "")
    assert not np.any(log["phase"][log["t"] > 1.0] == PHASES.index("drive"))  # never left the stance
    assert "aborted" in safety_failures(m, sc.mission.force_limit)


def _post_scenario(tmp_path: Path) -> Path:
    """deck_panel_blanket.yaml with a 7 m post beside the blanket, in the pad's way if the boom swings
    toward -y at full reach."""
    doc = yaml.safe_load(SITE.read_text())
    doc["site"]["keep_out"].append(
        {"name": "post", "polygon": [[9.7, -1.5], [10.2, -1.5], [10.2, -1.1], [9.7, -1.1]], "height": 7.0}
    )
    path = tmp_path / "post.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_a_stow_blocked_by_a_post_ends_the_mission_where_the_rover_stands(tmp_path, monkeypatch, capsys):
    """After the blanket's top stroke the stow first swings the boom toward -y at full reach (a route
    chosen here to meet the post, whatever the router would do): the pad meets the post, is freed and
    tried again; after three tries the mission ends with the rover at its stance (``simulate`` exits
    1), never driving with the boom out."""
    path = _post_scenario(tmp_path)
    sc = load_scenario(path)
    plan = hand_plan(sc, STROKES[:1], drive_back=1.0)

    def swing_first(base, q, scenario, robot, q_ref=None):
        q = np.asarray(q, dtype=float)
        return [q + np.array([-0.3, 0.0, 0.0]), np.array([0.0, 0.0, robot.extension_limits[0]])], False

    monkeypatch.setattr(runner_mod, "stow_route", swing_first)
    plan_path = write_plan(plan, path, tmp_path / "plan")
    code = simulate_command(plan_path, tmp_path / "out", wbc_every=WBC_EVERY)
    assert code == 1
    assert "the mission ended early: the stow did not finish" in capsys.readouterr().err
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["strokes"][0]["events"][-1]["event"] == "done"
    stows = [e for e in m["events"] if e["event"] == "stow"]
    assert len(stows) == 3 and any(e["event"] == "mission_ended" for e in m["events"])
    assert m["collisions"] and {c["solid"] for c in m["collisions"]} == {"keep-out post"}
    log = np.load(tmp_path / "out" / "log.npz")
    assert not np.any(log["phase"][log["t"] > 1.0] == PHASES.index("drive"))
    assert np.allclose(log["base"][-1, :2], sc.site.start[:2], atol=0.05)  # where it stood
    assert {"aborted", "collision"} <= set(safety_failures(m, sc.mission.force_limit))


def test_a_wrist_sensor_offset_is_zeroed_in_free_air_and_the_strokes_run():
    """From the start the sensor reads 1 N more upward than it should (a knock, a drift): the first
    move stops on it, the push does not go away as the pad backs off, so it is taken as the sensor's
    offset and zeroed; both strokes of the 45-degree panel then run at the right force."""
    sc = load_scenario(SITE)
    plan = hand_plan(sc, STROKES[3:], drive_back=1.0)
    pert = PlantPerturbation(force_bias=(0.0, 0.0, 1.0))
    r, m, log = _run("bias", plan, sc, pert=pert)
    assert any(e["event"] == "rezero" for e in m["events"]), [e for e in m["events"] if e["event"] != "align"]
    assert np.allclose(r.zero.offset, (0.0, 0.0, 1.0), atol=0.05)
    ends = [s["events"][-1]["event"] for s in m["strokes"]]
    assert ends == ["done", "done"], ends
    for s in m["strokes"]:  # the true force (the plant's) is the asked one, not 1 N off
        assert s["mean_force"] == pytest.approx(sc.mission.force, abs=0.15)
    assert safety_failures(m, sc.mission.force_limit) == []
    assert drove_only_stowed(log, sc.robot)


def test_a_stroke_through_a_panel_is_reported_and_fails_the_mission_criterion(tmp_path, monkeypatch, capsys):
    """A hand-written stroke low on the blanket, behind the low panel: the boom comes down onto the low
    panel (the route here pitches up, reaches out and comes down, whatever the router would do: the
    new router would refuse the stroke). ``lunarsweep simulate`` reports the collision (event, metrics,
    count, printed, force.png) and the mission tests' criterion fails on the run."""
    sc = load_scenario(LOW)
    plan = hand_plan(sc, [("BLANKET", (-0.25, -1.5), (0.25, -1.5))])
    s = plan["strokes"][0]
    # the straight pivot-pad line of this stroke passes through the low panel (checked by hand: at the
    # low panel's plane, x = 6, the line is below its top, 2.5 m, and within its width)
    pivot = np.array([sc.site.start[0] + sc.robot.mount[0], 0.0, sc.robot.mount[2]])
    end = np.asarray(s["start"])
    at = pivot + (6.0 - pivot[0]) / (end[0] - pivot[0]) * (end - pivot)
    assert at[2] < 2.5 - 0.1 and abs(at[1]) < 0.5

    def over_the_top(base, q_from, q_to, scenario, robot, q_ref=None):
        q_to = np.asarray(q_to, dtype=float)
        return [q_to + np.array([0.0, 0.6, 0.0]), q_to]

    monkeypatch.setattr(runner_mod, "boom_route", over_the_top)
    plan_path = write_plan(plan, LOW, tmp_path / "plan")
    out = tmp_path / "out"
    simulate_command(plan_path, out, wbc_every=WBC_EVERY)
    printed = capsys.readouterr().out
    m = json.loads((out / "metrics.json").read_text())
    assert m["collision_count"] > 0 and len(m["collisions"]) == m["collision_count"]
    assert ("boom", "panel LOW") in {(c["part"], c["solid"]) for c in m["collisions"]}
    assert any(e["event"] == "collision" and "panel LOW" in e["detail"] for e in m["events"])
    assert "collision at t =" in printed and "panel LOW" in printed
    assert (out / "force.png").stat().st_size > 0
    assert collision_failures(m) and "collision" in safety_failures(m, sc.mission.force_limit)
    no_gaps = SimpleNamespace(applymarker=lambda marker: None)  # (a run with no known gap)
    with pytest.raises(AssertionError):
        test_missions.test_nothing_but_the_pad_on_its_face_is_touched(
            ("edited", sc, plan, m, str(out)), no_gaps
        )


def test_a_stroke_without_a_clear_route_is_skipped_and_the_next_one_runs(monkeypatch):
    """The router finds no clear move to the first stroke (``None``): the boom does not move, the stroke
    is skipped with an event, the next stroke runs."""
    sc = load_scenario(SITE)
    plan = hand_plan(sc, STROKES[3:], drive_back=1.0)
    real, calls = runner_mod.boom_route, []

    def none_first(*args, **kw):
        calls.append(args)
        return None if len(calls) == 1 else real(*args, **kw)

    monkeypatch.setattr(runner_mod, "boom_route", none_first)
    r = MissionRunner(plan, sc, seed=0, wbc_every=WBC_EVERY)
    r.run()
    m = r.metrics(0.0)
    assert [s["events"][-1]["event"] for s in m["strokes"]] == ["skip", "done"]
    assert m["strokes"][0]["sweep_ticks"] == 0 and m["collision_count"] == 0
    assert m["coverage_achieved"] < 0.99 * m["coverage_planned"]  # what was skipped is not cleaned
