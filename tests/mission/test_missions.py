"""Simulated whole missions on small scenarios: plan, then run the plan on the MuJoCo plant.

Scenarios (``tests/mission/scenarios/``): a VSAT face strip reached at ~9.7 m of extension, a
tilted row (two 30-degree panels), a drive around a keep-out to a panel 8 m beyond it and back.
Every mission runs in full (no ``max_strokes``): one or two strokes each, so CI stays short. The
whole-body QP runs every 5th control tick (100 Hz; the admittance and the plant keep 500 Hz, see
``simulate_plan(wbc_every=...)``) to fit the CI budget.

Each mission is simulated once per module (fixture) and every acceptance criterion of the issue is
its own test, so a miss names the criterion and the figure.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon

from planner.plan import plan_scenario
from planner.scenario import load_scenario, rover_footprint
from sim.perturb import PlantPerturbation
from sim.runner import simulate_plan
from sim.verdict import collision_failures, safety_failures

HERE = Path(__file__).resolve().parent
SCENARIOS = {
    name: HERE / "scenarios" / f"{name}.yaml" for name in ("vsat_strip", "tilted_row", "keepout_drive")
}
WBC_EVERY = 5
#: allowed intrusion of the executed footprint into a keep-out (path tracking error) [m]
TRACKING_TOL = 0.05
_cache: dict = {}


def _run(name: str, perturbation: PlantPerturbation | None = None, tmp_factory=None):
    key = (name, perturbation)
    if key not in _cache:
        sc = load_scenario(SCENARIOS[name])
        plan = plan_scenario(sc, seed=0)
        out = str(tmp_factory.mktemp(name)) if tmp_factory is not None else None
        m = simulate_plan(plan, sc, seed=0, perturbation=perturbation, wbc_every=WBC_EVERY, outdir=out)
        _cache[key] = (sc, plan, m, out)
    return _cache[key]


#: acceptance criteria the current stack misses, with the figures measured (strict xfail: a fix
#: turns them into failures, so this table must then shrink; ``python benchmarks/mission_figures.py``
#: prints the figures of the same runs as :func:`_run`: WBC every 5th tick, seed 0). Empty: with the
#: boom exempt from its own face over the tail of planner.solids.own_face_tail (0.17 m at the VSAT
#: strip's 55 deg, 0.14 m at the tilted row's 45 deg) every criterion is met on the three plans.
KNOWN_GAPS: dict[tuple[str, str], str] = {}


def _known_gap(request, name: str, criterion: str) -> None:
    reason = KNOWN_GAPS.get((name, criterion))
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))


@pytest.fixture(scope="module", params=list(SCENARIOS))
def mission(request, tmp_path_factory):
    return (request.param, *_run(request.param, tmp_factory=tmp_path_factory))


def test_every_stroke_ran_to_its_end(mission, request):
    name, sc, plan, m, _ = mission
    _known_gap(request, name, "ran")
    assert m["strokes_run"] == len(plan["strokes"])
    for s in m["strokes"]:
        assert s["events"][-1]["event"] == "done", s["events"][-1]
    assert m["mujoco_warnings"] == {}


def test_coverage_at_least_99_percent_of_the_plan(mission, request):
    name, _, plan, m, _ = mission
    _known_gap(request, name, "coverage")
    assert m["coverage_planned"] == pytest.approx(plan["summary"]["coverage"], abs=1e-6)
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]


def test_force_never_above_the_limit(mission):
    _, sc, _, m, _ = mission
    assert m["max_force"] < sc.mission.force_limit
    assert m["max_wrist_force"] < sc.mission.force_limit  # the wrist, every tick of every phase


def test_no_wheel_load_reaches_zero(mission):
    _, _, _, m, _ = mission
    assert not m["tipped"]
    assert m["min_wheel_load"] > 0.0 and m["wheel_off_steps"] == 0
    assert "drive" in m["min_wheel_load_by_phase"]  # driving is watched too


def test_nothing_but_the_pad_on_its_face_is_touched(mission, request):
    """The collision criterion (sim.verdict.collision_failures): no contact of the chassis, a wheel, the
    boom or the pad with any solid or the ground, but the pad on the face it cleans."""
    name, _, _, m, _ = mission
    _known_gap(request, name, "collision")
    assert collision_failures(m) == []


def test_the_safety_verdict_passes(mission, request):
    """Every safety criterion of sim.verdict, the one the campaigns apply, in every phase."""
    name, sc, _, m, _ = mission
    _known_gap(request, name, "verdict")
    assert safety_failures(m, sc.mission.force_limit) == []


def test_rms_force_error_per_stroke_at_most_0_15_N(mission, request):
    name, _, _, m, _ = mission
    _known_gap(request, name, "rms")
    worst = max(s["rms_force_error"] for s in m["strokes"])
    assert worst <= 0.15, [(s["id"], round(s["rms_force_error"], 3)) for s in m["strokes"]]


def test_sweep_start_peak_error_at_most_1_N(mission, request):
    name, _, _, m, _ = mission
    _known_gap(request, name, "peak")
    worst = max(s["sweep_start_peak_error"] for s in m["strokes"])
    assert worst <= 1.0, [(s["id"], round(s["sweep_start_peak_error"], 3)) for s in m["strokes"]]


def test_mission_time_within_10_percent_of_the_plan(mission, request):
    name, _, plan, m, _ = mission
    _known_gap(request, name, "time")
    assert m["mission_time_planned"] == pytest.approx(plan["summary"]["mission_time"], rel=1e-6)
    # the plan's time is for the plan executed: a mission that gave up strokes is not on time
    assert all(s["events"][-1]["event"] == "done" for s in m["strokes"])
    assert m["mission_time"] == pytest.approx(m["mission_time_planned"], rel=0.10)


def test_outputs_written(mission):
    *_, out = mission
    for name in ("metrics.json", "log.npz", "force.png", "coverage.png"):
        assert (Path(out) / name).stat().st_size > 0


def test_the_drive_keeps_out_of_the_keep_out(tmp_path_factory):
    sc, plan, m, out = _run("keepout_drive", tmp_factory=tmp_path_factory)
    assert plan["summary"]["drive_length"] > 15.0  # it really drove around the lander foot and back
    log = np.load(Path(out) / "log.npz")
    drive = log["phase"] == list(log["phase_names"]).index("drive")
    poses = log["base"][drive]
    assert len(poses) > 100
    # the plan's path clears the keep-out; the executed one may deviate by the path follower's
    # tracking error, which must stay below TRACKING_TOL
    keep = [Polygon(k.polygon).buffer(-TRACKING_TOL) for k in sc.site.keep_out]
    for pose in poses[::5]:
        foot = Polygon(rover_footprint(tuple(float(v) for v in pose), sc.robot))
        assert not any(foot.intersects(k) for k in keep), pose
    # arrived where the plan's stance is, and back at the start
    arrivals = [e for e in m["events"] if e["event"] == "arrived"]
    assert len(arrivals) == 2
    assert all(float(e["detail"].split("error ")[1].split(" m")[0]) < 0.1 for e in arrivals)


# ------------------------------------------------------------------ robustness (every mission)
ROBUST = {
    "stiffness_x1.5": PlantPerturbation(pitch_stiffness_scale=1.5, yaw_stiffness_scale=1.5),
    "stiffness_x0.5": PlantPerturbation(pitch_stiffness_scale=0.5, yaw_stiffness_scale=0.5),
    # the pad's contact stiffness off too (k_eq is the boom and the pad in series)
    "all_stiffnesses_x1.5": PlantPerturbation(
        pitch_stiffness_scale=1.5, yaw_stiffness_scale=1.5, pad_stiffness_scale=1.5
    ),
    "all_stiffnesses_x0.5": PlantPerturbation(
        pitch_stiffness_scale=0.5, yaw_stiffness_scale=0.5, pad_stiffness_scale=0.5
    ),
    "force_dropouts_100ms": PlantPerturbation(
        force_dropouts=tuple((t, 0.1) for t in np.arange(50.0, 120.0, 3.7).round(3))
    ),
}


#: robustness cases the current stack does not pass: (mission, case) -> figures
SOFT_DEPLOY = (  # (with the pad x0.5 too, all_stiffnesses_x0.5, the same mission passes)
    "boom x0.5: the deploy is clear now (a look at the sag on the way, planner.deploylook) and the stroke "
    "runs (coverage 100 %), but the lift-off at the top of the face ends with the pad still on it: the "
    "boom's free sag there (0.30 rad at 9.6 m and 62 deg, twice the assumed) would put the pad 1.4 m behind "
    "the face plane, the face holds it up (0.10 rad), and the lift-off's 0.1 m is counted on the model; the "
    "stow starts pressing (1.75 N), finds no clear route and goes straight, the pad slides down the face "
    "and the boom's tip touches the panel (50.9 mm). The lift-off should end on the force and the vision"
)
ROBUST_GAPS: dict[tuple[str, str], str] = {
    ("vsat_strip", "stiffness_x0.5"): SOFT_DEPLOY,
}
#: identification cases the current stack misses (none: since the look before the first deploy the
#: compliance is identified in the air, x2.03 for x2, before the pad is near the face)
IDENTIFY_GAPS: dict[tuple[str, str], str] = {}


@pytest.mark.parametrize("case", list(ROBUST))
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_robust_to_wrong_stiffness_and_force_dropouts(name, case, request):
    """The controller assumes the nominal stiffnesses; the plant's are off by +-50 %, or the force
    sensor drops out for 100 ms every 3.7 s while the pad works. The mission still finishes, upright,
    never above the force limit."""
    sc, plan, m, _ = _run(name, ROBUST[case])
    if (name, case) in ROBUST_GAPS:
        request.applymarker(pytest.mark.xfail(strict=True, reason=ROBUST_GAPS[(name, case)]))
    # the safety half of the requirement ...
    assert not m["tipped"] and m["min_wheel_load"] > 0.0
    assert m["max_force"] < sc.mission.force_limit
    assert safety_failures(m, sc.mission.force_limit) == []
    # ... and "still finish"
    assert m["strokes_run"] == len(plan["strokes"])
    assert all(s["events"][-1]["event"] == "done" for s in m["strokes"])
    assert m["coverage_achieved"] >= 0.99 * m["coverage_planned"]
    if case.startswith("force"):
        assert any(e["event"] == "hold" for e in m["events"])  # the dropouts did hit contact phases


def _identified(m: dict) -> list[float]:
    """Compliance scales the runner put to use, in order (``identify`` events)."""
    return [
        float(re.match(r"boom compliance x([0-9.]+)", e["detail"]).group(1))
        for e in m["events"]
        if e["event"] == "identify"
    ]


def test_the_nominal_boom_is_left_as_assumed(mission):
    """The looks at the sag find nothing to correct on the nominal plant (no identify event)."""
    _, _, _, m, _ = mission
    assert _identified(m) == []


@pytest.mark.parametrize("case", [c for c in ROBUST if c.startswith(("stiffness", "all_"))])
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_a_wrong_boom_stiffness_is_identified_from_the_sag(name, case, request):
    """The plant's boom springs are x0.5 or x1.5 (pad too or not): the compliance the controller puts
    to use is within 10 % of the truth. On the long booms (3-10 m, centimetres of sag) it must be
    found; on the 1.2 m boom (keep-out mission) the sag is about 2 cm against 5 mm of vision noise,
    so an estimate may stay below the bar to be used, but one that is used must be right."""
    if (name, case) in IDENTIFY_GAPS:
        request.applymarker(pytest.mark.xfail(strict=True, reason=IDENTIFY_GAPS[(name, case)]))
    pert = ROBUST[case]
    truth = 1.0 / pert.pitch_stiffness_scale
    _, plan, m, _ = _run(name, pert)
    used = _identified(m)
    if name != "keepout_drive":
        assert used, "no identify event"
    assert all(s == pytest.approx(truth, rel=0.10) for s in used), used
    bc = m["boom_compliance"]
    assert bc["looks"] >= len(plan["strokes"])  # at least one look per stroke
    assert bc["applied"] == pytest.approx(used[-1] if used else 1.0, abs=0.005)
    if name != "keepout_drive":
        assert bc["estimate"] == pytest.approx(truth, rel=0.05) and bc["sigma"] < 0.05
