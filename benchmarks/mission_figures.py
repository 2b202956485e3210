"""Print the acceptance figures of the simulated whole missions in ``tests/mission/``.

Runs the same plans and simulations as the tests (``tests/mission/test_missions.py::_run`` and
``tests/mission/test_tall_face.py``: WBC every 5th tick, seed 0) and prints, per mission: reach per
stroke, RMS force error over the sweep and after initial contact (the paper's definition, settle
included) and sweep-start peak error per stroke [N], contact losses, achieved coverage, mission time
against the plan's estimate, peak contact and wrist forces [N], smallest wheel load [N], collisions and
how each stroke ended; then the executive's missions on issue 11's site
(``tests/mission/test_executive.py``: nominal; every lift-off cut short, the pad left pressing; the
same with the old handling of a stopped move). About three minutes on 2 cores.

With ``--robust`` it also runs the robustness cases of the tests (``ROBUST``: the plant's boom, or
boom and pad, stiffnesses x0.5 / x1.5 of what the controller assumes; 100 ms force dropouts) and
prints per mission and case the RMS force error and peak per stroke, the peak force, whether every
stroke finished, and the boom compliance scales the controller identified from the sag and put to
use (``identified``; the truth is 1 / the stiffness scale). About 5 minutes more.

    python benchmarks/mission_figures.py [--robust]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "mission"))

import test_executive as te  # noqa: E402
import test_missions as tm  # noqa: E402

from planner.plan import plan_scenario  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402
from sim.runner import simulate_plan  # noqa: E402
from sim.verdict import safety_failures  # noqa: E402

TALL_FACE = Path(__file__).resolve().parents[1] / "tests" / "mission" / "scenarios" / "tall_face.yaml"


def _tall_face():
    """The tall-face mission of tests/mission/test_tall_face.py (same plan and settings)."""
    sc = load_scenario(TALL_FACE)
    plan = plan_scenario(sc, seed=0)
    return sc, plan, simulate_plan(plan, sc, seed=0, wbc_every=tm.WBC_EVERY), None


if __name__ == "__main__":
    worst = 0.0
    for name in [*tm.SCENARIOS, "tall_face"]:
        sc, plan, m, _ = _tall_face() if name == "tall_face" else tm._run(name)
        # an aborted stroke has no sweep, hence no force error (None): printed as nan
        rms = [float("nan") if s["rms_force_error"] is None else s["rms_force_error"] for s in m["strokes"]]
        worst = max([worst, *(v for v in rms if v == v)])
        after = [s["rms_force_error_after_contact"] or float("nan") for s in m["strokes"]]
        print(
            f"{name:14s} reach_m={[round(s['q_start'][2], 2) for s in plan['strokes']]} "
            f"rms_N={[round(v, 3) for v in rms]} "
            f"after_contact_N={[round(a, 3) for a in after]} "
            f"losses={[s['contact_losses'] for s in m['strokes']]} "
            f"peak_N={[round(s['sweep_start_peak_error'] or float('nan'), 2) for s in m['strokes']]} "
            f"coverage={m['coverage_achieved']:.3f} "
            f"time={100 * (m['mission_time'] / m['mission_time_planned'] - 1):+.1f}% "
            f"max_force_N={m['max_force']:.2f} max_wrist_N={m['max_wrist_force']:.2f} "
            f"min_wheel_N={m['min_wheel_load']:.1f} collisions={m['collision_count']} "
            f"ends={[s['events'][-1]['event'] for s in m['strokes']]}"
        )
    # the executive's missions on issue 11's site (hand-written plan, tests/mission/test_executive.py)
    for key, kw in (("nominal", {}), ("issue", {"cut_liftoff": True}),
                    ("issue_old", {"cut_liftoff": True, "old_recovery": True})):
        sc, _, m, _ = te.issue_site_run(key, **kw)
        rms = [float("nan") if s["rms_force_error"] is None else s["rms_force_error"] for s in m["strokes"]]
        if key == "nominal":
            worst = max([worst, *(v for v in rms if v == v)])
        print(
            f"issue_site_{key:10s} rms_N={[round(v, 3) for v in rms]} "
            f"peak_N={[round(s['sweep_start_peak_error'] or float('nan'), 2) for s in m['strokes']]} "
            f"coverage={m['coverage_achieved']:.3f} max_force_N={m['max_force']:.2f} "
            f"max_wrist_N={m['max_wrist_force']:.2f} min_wheel_N={m['min_wheel_load']:.1f} "
            f"collisions={m['collision_count']} aborted={m['aborted']!r} "
            f"verdict={safety_failures(m, sc.mission.force_limit)} "
            f"ends={[s['events'][-1]['event'] for s in m['strokes']]}"
        )
    if "--robust" in sys.argv[1:]:
        for name in tm.SCENARIOS:
            for case, pert in tm.ROBUST.items():
                sc, plan, m, _ = tm._run(name, pert)
                used = tm._identified(m)
                print(
                    f"robust {name:14s} {case:22s} "
                    f"rms_N={[round(s['rms_force_error'] or float('nan'), 3) for s in m['strokes']]} "
                    f"peak_N={[round(s['max_abs_force_error'] or float('nan'), 2) for s in m['strokes']]} "
                    f"max_force_N={m['max_force']:.2f} tipped={m['tipped']} "
                    f"finished={all(s['events'][-1]['event'] == 'done' for s in m['strokes'])} "
                    f"identified={used}",
                    flush=True,
                )
    print(f"mission_figures worst_rms_force_error={worst:.3f}")
