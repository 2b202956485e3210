"""Planning time and plan figures on generated fields of 10, 100, 1 000 and 10 000 panels.

Fields come from :func:`planner.fieldgen.benchmark_field` (the layout of
``scenarios/field_1000.yaml``: 2 m x 1 m panels tilted 30 deg in blocks of 25,
rows 5.5 m apart). For every size it prints the stance count, the set-cover
lower bound (exact optimum up to 30 panels; LP relaxation or Lagrangian bound
above) and the gap, strokes, coverage, overlap, drive length and the planning
time (wall clock of ``plan_scenario`` minus the time spent on the bound, which
a normal ``plan`` run does not compute).

Usage::

    python benchmarks/plan_scaling.py                 # 10, 100, 1000, 10000 panels
    python benchmarks/plan_scaling.py --sizes 10 100 1000
    python benchmarks/plan_scaling.py --sizes 1000 --no-bound --workers 1   # in one process

``--workers N`` (default: the usable CPUs, at most 4, as ``lunarsweep plan``) sets the processes of the
stages that split by panel, pose, leg or stance (:mod:`planner.parallel`). Below each size's line: the
worker count, the wall and CPU seconds of every stage (the CPU of this process: the workers' is not
in it; a loaded machine reads high on the wall clock, not on the CPU) and the clearance checks' share
of the planning time (the site model's queries: strokes, access moves, boom moves, envelopes; with
workers, summed over the processes). The last line is
``plan_scaling panels=1000 seconds=S clearance_share=F workers=N``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planner.fieldgen import benchmark_field  # noqa: E402
from planner.parallel import default_workers  # noqa: E402
from planner.plan import last_plan_info, plan_scenario  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000, 10000],
                    help="field sizes in panels, e.g. --sizes 10 100 1000")
    ap.add_argument("--no-bound", action="store_true", help="skip the set-cover lower bound of large fields")
    ap.add_argument("--workers", type=int, default=None,
                    help="planner processes (default: the usable CPUs, at most 4; 1: in one process)")
    args = ap.parse_args(argv)
    workers = default_workers() if args.workers is None else max(1, args.workers)
    rows = []
    share: dict[int, float] = {}
    header = (f"{'panels':>7} {'stances':>7} {'bound':>6} {'gap%':>6} {'strokes':>8} {'coverage':>9} "
              f"{'overlap':>8} {'drive_m':>9} {'seconds':>8}")
    for n in args.sizes:
        sc = benchmark_field(n)
        print(f"plan_scaling: planning {n} panels ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        plan = plan_scenario(sc, seed=0, progress=lambda m: print(f"  {m}", file=sys.stderr, flush=True),
                             with_bound=not args.no_bound, workers=workers)
        info = last_plan_info()
        seconds = time.perf_counter() - t0 - info["bound_seconds"]  # the bound is not part of planning
        s = plan["summary"]
        bound = info.get("lower_bound")
        gap = "" if bound in (None, 0) else f"{100.0 * (s['stances'] - bound) / bound:6.1f}"
        rows.append((n, seconds))
        line = (f"{n:>7} {s['stances']:>7} {'' if bound is None else f'{bound:g}':>6} {gap:>6} "
                f"{s['strokes']:>8} {100 * s['coverage']:>8.2f}% {100 * s['overlap']:>7.2f}% "
                f"{s['drive_length']:>9.1f} {seconds:>8.2f}")
        print(header if len(rows) == 1 else "", end="\n" if len(rows) == 1 else "")
        print(line, flush=True)
        wall, cpu = info["seconds"], info["cpu_seconds"]
        clear = float(info.get("clearance_seconds", 0.0))
        share[n] = clear / max(seconds, 1e-9)
        stages = ", ".join(f"{k} {wall[k]:.1f}/{cpu[k]:.1f}" for k in wall)
        print(f"{'':>7} workers {workers}, stages [s wall / cpu]: " + stages
              + f"; clearance checks {clear:.1f} s = {100 * share[n]:.0f} % of the planning time", flush=True)
    for n, seconds in rows:
        if n == 1000:
            print(f"plan_scaling panels=1000 seconds={seconds:.2f} clearance_share={share[n]:.2f} "
                  f"workers={workers}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
