"""Issue 11's dense fields end to end: plan, the spec's clearance check, the stance oracle on every face,
and for (a) ``aisle_rows`` and (b) ``wall_behind_row`` the simulated slice of two strokes per aisle or gap.

Per scenario it prints stances, strokes, planning time, coverage, the clearance crossings the spec
checker finds (stroke by stroke, ``dense_support.clearance_crossings``; ``check_plan`` must pass too),
and every face's plan coverage against the oracle's reachable-clear fraction (the largest shortfall
of the plan below the oracle: ``min_coverage_gap`` is the worst scenario's, negative when the plan is
below); for (a)/(b) the slice's collision count and RMS force error (``tests/mission/
test_dense_missions.py`` chooses the same strokes). The last line is the headline.

Run: ``python benchmarks/dense_fields.py [--no-sim] [--only NAME ...]`` (all four scenarios, ~15 min
with the simulations on a shared 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "planner"))

import yaml  # noqa: E402
from dense_support import clearance_crossings, oracle_fractions  # noqa: E402
from spec_checker import check_plan  # noqa: E402

from planner.plan import plan_scenario  # noqa: E402
from planner.planfile import dumps_plan  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402

NAMES = ["aisle_rows", "wall_behind_row", "dense_block", "skewed_field"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-sim", action="store_true", help="skip the simulated slices of (a) and (b)")
    ap.add_argument("--only", nargs="*", default=NAMES, help="scenarios (default: all four)")
    args = ap.parse_args()
    crossings_total, collisions_total, worst_gap = 0, 0, float("inf")
    for name in args.only:
        path = ROOT / "tests" / "planner" / "scenarios" / f"{name}.yaml"
        sc, doc = load_scenario(path), yaml.safe_load(path.read_text())
        t0 = time.perf_counter()
        plan = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
        t_plan = time.perf_counter() - t0
        try:
            per_face = check_plan(plan, doc, allow_uncovered=True)
            verdict = "passes"
        except AssertionError as exc:
            per_face, verdict = None, f"FAILS: {exc}"
        crossings = clearance_crossings(plan, doc)
        crossings_total += len(crossings)
        s = plan["summary"]
        print(f"{name}: {s['panels']} panels, {s['stances']} stances, {s['strokes']} strokes, coverage "
              f"{s['coverage']:.4f}, planning {t_plan:.1f} s; check_plan {verdict}; clearance crossings "
              f"{len(crossings)}", flush=True)
        for line in crossings[:5]:
            print(f"    {line}")
        for u in plan["uncovered"]:
            print(f"    uncovered {u['panel']} {u['area']:.4f} m^2: {u['reason']}")
        if per_face is not None:
            t0 = time.perf_counter()
            oracle = oracle_fractions(doc)
            gaps = {pid: per_face[pid] - oracle[pid] for pid in oracle}
            worst = min(gaps, key=gaps.get)
            total_plan = sum(per_face.values()) / len(per_face)
            total_oracle = sum(oracle.values()) / len(oracle)
            worst_gap = min(worst_gap, gaps[worst])
            below = sum(1 for g in gaps.values() if g < -0.02)
            print(f"    oracle ({len(oracle)} faces, {time.perf_counter() - t0:.0f} s): mean plan "
                  f"{total_plan:.4f} vs oracle {total_oracle:.4f}; worst face {worst} plan "
                  f"{per_face[worst]:.4f} vs oracle {oracle[worst]:.4f} ({100 * gaps[worst]:+.2f} points); "
                  f"faces > 2 points below: {below}", flush=True)
        if not args.no_sim and name in ("aisle_rows", "wall_behind_row"):
            from sim.runner import simulate_plan
            from tests.mission.subplan import sub_plan
            from tests.mission.test_dense_missions import ACROSS, WBC_EVERY, choose

            keep = choose(plan, doc, sc, ACROSS[name])
            sub = json.loads(json.dumps(sub_plan(plan, sc, keep)))
            t0 = time.perf_counter()
            m = simulate_plan(sub, sc, seed=0, wbc_every=WBC_EVERY)
            collisions_total += int(m["collision_count"])
            ends = [x["events"][-1]["event"] for x in m["strokes"]]
            rms = [round(x["rms_force_error"], 3) for x in m["strokes"] if x["rms_force_error"] is not None]
            print(f"    simulated {sum(len(v) for v in keep.values())} strokes from stances {sorted(keep)} "
                  f"({time.perf_counter() - t0:.0f} s wall, {m['sim_seconds']:.0f} s simulated): collisions "
                  f"{m['collision_count']}, stroke ends {ends}, RMS force error per stroke {rms} N "
                  f"(pooled {m['rms_force_error']:.3f} N), max wrist force {m['max_wrist_force']:.2f} N",
                  flush=True)
    print(f"dense_fields scenarios={len(args.only)} crossings={crossings_total} "
          f"min_coverage_gap={worst_gap:+.4f} collisions={collisions_total}")


if __name__ == "__main__":
    main()
