"""Plans with one and with several worker processes are the same bytes (``planning_time`` aside).

Plans every shipped scenario (``scenarios/*.yaml``), every test scenario (``tests/planner/scenarios/``)
and the generated benchmark fields (:func:`planner.fieldgen.benchmark_field`, 100 and 1 000 panels)
with each worker count of ``--workers`` (default 1 and 2), and prints the SHA-256 of each plan's
text (:func:`planner.planfile.dumps_plan` with ``summary.planning_time`` set to 0). ``--save FILE``
writes the digests as JSON; ``--against FILE`` compares with digests saved by another checkout (e.g.
this script run in an export of ``main``, where ``plan_scenario`` may not take ``workers``: it then
plans in one process). Exit 1 when two digests of the same case differ.

Usage::

    python benchmarks/plan_identity.py                          # workers 1 and 2, all cases
    python benchmarks/plan_identity.py --sizes 100 --save a.json
    python benchmarks/plan_identity.py --workers 1 --against main_digests.json

The last line is ``plan_identity cases=C plans=P identical=yes|no``.
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.fieldgen import benchmark_field  # noqa: E402
from planner.plan import NoPlanError, plan_scenario  # noqa: E402
from planner.planfile import dumps_plan  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402


def plan_digest(scenario, workers: int) -> str:
    """SHA-256 of the plan's text with ``planning_time`` zeroed ("no plan: ..." digests for no plan)."""
    kw = {"workers": workers} if "workers" in inspect.signature(plan_scenario).parameters else {}
    try:
        plan = plan_scenario(scenario, seed=0, **kw)
    except NoPlanError as exc:
        return "no plan: " + hashlib.sha256(str(exc).encode()).hexdigest()
    plan["summary"]["planning_time"] = 0.0
    return hashlib.sha256(dumps_plan(plan).encode()).hexdigest()


def cases(sizes: list[int]) -> list[tuple[str, object]]:
    """``(name, scenario loader)`` of every case, shipped scenarios first."""
    out: list[tuple[str, object]] = []
    for folder in (ROOT / "scenarios", ROOT / "tests" / "planner" / "scenarios"):
        for path in sorted(folder.glob("*.yaml")):
            out.append((str(path.relative_to(ROOT)), lambda p=path: load_scenario(p)))
    for n in sizes:
        out.append((f"benchmark_field({n})", lambda n=n: benchmark_field(n)))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                    help="worker counts, e.g. --workers 1 2")
    ap.add_argument("--sizes", type=int, nargs="*", default=[100, 1000], help="benchmark field sizes")
    ap.add_argument("--only", nargs="*", default=None, help="case names containing any of these words")
    ap.add_argument("--save", default=None, help="write the digests (JSON) here")
    ap.add_argument("--against", default=None, help="digests (JSON) of another checkout to compare with")
    args = ap.parse_args(argv)
    digests: dict[str, dict[str, str]] = {}
    same = True
    for name, load in cases(args.sizes):
        if args.only is not None and not any(w in name for w in args.only):
            continue
        scenario = load()
        row = {}
        for w in args.workers:
            t0 = time.perf_counter()
            row[str(w)] = plan_digest(scenario, w)
            dt = time.perf_counter() - t0
            print(f"{name:<42} workers {w}: {row[str(w)][:16]}  ({dt:.1f} s)", flush=True)
        if len(set(row.values())) > 1:
            same = False
            print(f"{name}: DIFFERENT plans between worker counts", flush=True)
        digests[name] = row
    if args.against:
        ref = json.loads(Path(args.against).read_text())
        for name, row in digests.items():
            if name not in ref:
                print(f"{name}: not in {args.against}")
                continue
            theirs = set(ref[name].values())
            if len(theirs) != 1 or set(row.values()) != theirs:
                same = False
                print(f"{name}: DIFFERENT from {args.against}", flush=True)
            else:
                print(f"{name}: same as {args.against}", flush=True)
    if args.save:
        Path(args.save).write_text(json.dumps(digests, indent=1) + "\n")
    n_plans = sum(len(r) for r in digests.values())
    print(f"plan_identity cases={len(digests)} plans={n_plans} identical={'yes' if same else 'no'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
