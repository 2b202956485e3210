"""Wall time of a Monte Carlo campaign for 1, 2 and 8 runs on the local process pool.

Each campaign is the test campaign of ``tests/sim/test_campaign.py`` (nine varied plant
parameters, a 50 % chance of a 100 ms force dropout) on the one-stroke plan of
``tests/sim/scenarios/campaign_tiny.yaml``, by default. The nominal reference run that
every campaign starts with is made once up front (its time is printed) and shared, so
the figures are the pool start-up plus the runs themselves. ``speedup`` is
``Σ run time / T(8)``: the 8 runs' own wall times (each measured in its worker) summed, over the
wall time of the 8-run campaign, pool start-up included (at most the number of cores). The
earlier ``8 T(1) / T(8)`` counted the pool start-up eight times and read above the core count
once the runs got shorter than the start-up.

Run: ``python benchmarks/campaign_scaling.py [--scenario FILE] [--max-strokes K] [--workers W]``.
The last line is ``campaign_scaling runs=8 seconds=S speedup=X``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from planner.plan import plan_scenario  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402
from sim.campaign import run_campaign  # noqa: E402
from sim.campaign_spec import parse_campaign  # noqa: E402

#: the campaign tests' small campaign (max_strokes is set from the command line)
CAMPAIGN = (ROOT / "tests" / "sim" / "scenarios" / "campaign_small.yaml").read_text()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "tests/sim/scenarios/campaign_tiny.yaml"))
    ap.add_argument("--max-strokes", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None, help="pool size (default os.cpu_count())")
    args = ap.parse_args()
    workers = args.workers or os.cpu_count() or 1
    scenario = load_scenario(args.scenario)
    plan = plan_scenario(scenario, 0)
    campaign = parse_campaign(CAMPAIGN, "<benchmark>").replace(max_strokes=args.max_strokes)
    print(
        f"campaign_scaling: {Path(args.scenario).name}, {len(plan['strokes'])} planned stroke(s), "
        f"max_strokes {args.max_strokes}, workers {workers}, cpu_count {os.cpu_count()}",
        file=sys.stderr,
    )
    tmp = Path(tempfile.mkdtemp(prefix="campaign_scaling_"))
    try:
        t0 = time.perf_counter()
        run_campaign(plan, scenario, campaign, tmp / "ref", runs=1, workers=1, progress=False)
        print(f"reference run + 1 run, one worker: {time.perf_counter() - t0:.2f} s")
        times, busy = {}, {}
        for n in (1, 2, 8):
            d = tmp / f"runs{n}"
            d.mkdir()
            shutil.copy(tmp / "ref" / "campaign.json", d / "campaign.json")  # share the reference run
            t0 = time.perf_counter()
            res = run_campaign(
                plan, scenario, campaign, d, runs=n, workers=workers, resume=True, progress=False
            )
            times[n] = time.perf_counter() - t0
            rw = res.summary["timing"]["run_wall_seconds"]
            busy[n] = n * rw["mean"]
            print(
                f"runs={n} seconds={times[n]:.2f} per_run_mean={rw['mean']:.2f} s "
                f"success={res.summary['success']['count']}/{n} errors={res.summary['errors']}"
            )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    speedup = busy[8] / times[8]
    print(f"campaign_scaling runs=8 seconds={times[8]:.2f} speedup={speedup:.2f}")


if __name__ == "__main__":
    main()
