"""Print the acceptance figures of the simulated whole missions in ``tests/mission/``.

Runs the same plans and simulations as the tests (``tests/mission/test_missions.py::_run``: WBC every
5th tick, seed 0) and prints, per mission: reach per stroke, RMS force error and sweep-start peak
error per stroke [N], achieved coverage, mission time against the plan's estimate, peak force [N],
smallest wheel load [N] and how each stroke ended. About a minute on 2 cores.

    python benchmarks/mission_figures.py
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "mission"))

import test_missions as tm  # noqa: E402

if __name__ == "__main__":
    worst = 0.0
    for name in tm.SCENARIOS:
        sc, plan, m, _ = tm._run(name)
        # an aborted stroke has no sweep, hence no force error (None): printed as nan
        rms = [float("nan") if s["rms_force_error"] is None else s["rms_force_error"] for s in m["strokes"]]
        worst = max([worst, *(v for v in rms if v == v)])
        print(
            f"{name:14s} reach_m={[round(s['q_start'][2], 2) for s in plan['strokes']]} "
            f"rms_N={[round(v, 3) for v in rms]} "
            f"peak_N={[round(s['sweep_start_peak_error'] or float('nan'), 2) for s in m['strokes']]} "
            f"coverage={m['coverage_achieved']:.3f} "
            f"time={100 * (m['mission_time'] / m['mission_time_planned'] - 1):+.1f}% "
            f"max_force_N={m['max_force']:.2f} min_wheel_N={m['min_wheel_load']:.1f} "
            f"ends={[s['events'][-1]['event'] for s in m['strokes']]}"
        )
    print(f"mission_figures worst_rms_force_error={worst:.3f}")
