"""Bug hunt (not a test): plan many generated scenarios and check each with the spec checker.

    /work/venv/bin/python tests/planner/fuzz_hunt.py 0 300      # seeds [0, 300)

Prints one line per failing seed (and a tally) on stdout, progress on stderr.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
import traceback
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fuzzgen import random_document, write_document  # noqa: E402
from spec_checker import check_plan  # noqa: E402

from control.errors import InputError  # noqa: E402
from planner.plan import NoPlanError, dumps_plan, plan_scenario  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402


def run(seed: int, tmp: Path):
    doc = random_document(seed)
    path = write_document(doc, tmp / f"fuzz-{seed}.yaml")
    try:
        sc = load_scenario(path)
    except InputError as exc:
        return "refused", str(exc).splitlines()[-1][:150]
    try:
        plan = json.loads(dumps_plan(plan_scenario(sc, seed=0)))
    except NoPlanError as exc:
        return "noplan", str(exc)[:200]
    except Exception:  # noqa: BLE001
        return "CRASH", traceback.format_exc().splitlines()[-1][:300]
    try:
        per = check_plan(plan, doc)
    except AssertionError as exc:
        return "FAIL", str(exc)[:300]
    return (
        "ok",
        f"cov {plan['summary']['coverage']:.3f} unc {len(plan['uncovered'])} min {min(per.values()):.2f}",
    )


def main() -> None:
    lo, hi = int(sys.argv[1]), int(sys.argv[2])
    tally: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as d:
        for seed in range(lo, hi):
            t = time.perf_counter()
            kind, msg = run(seed, Path(d))
            tally[kind] = tally.get(kind, 0) + 1
            dt = time.perf_counter() - t
            if kind in ("CRASH", "FAIL") or "-v" in sys.argv:
                print(f"{seed:5d} {kind:7s} {dt:5.1f}s {msg}", flush=True)
            print(f"seed {seed} {kind} {dt:.1f}s", file=sys.stderr, flush=True)
    print(tally)


def oracle(seed: int) -> None:
    """Faces the plan leaves wholly uncovered although the oracle finds a free pose reaching all of them."""
    import math as _m

    import shapely as _s
    from fuzz_oracle import whole_face_poses
    from spec_checker import faces_of, resolved

    doc = random_document(seed)
    with tempfile.TemporaryDirectory() as d:
        sc = load_scenario(write_document(doc, Path(d) / "s.yaml"))
        plan = json.loads(dumps_plan(plan_scenario(sc)))
    robot, mission = resolved(doc)
    faces = faces_of(doc)
    obstacles = [_s.Polygon(k["polygon"]) for k in doc["site"].get("keep_out", [])]
    obstacles += [f.ground() for f in faces.values()]
    b = doc["site"]["bounds"]
    for u in plan["uncovered"]:
        f = faces[u["panel"]]
        if u["area"] < 0.99 * f.area:
            continue
        poses = whole_face_poses(
            f, robot, mission, doc["site"].get("gravity", 1.62), obstacles, (b["x"], b["y"]), limit=3
        )
        if poses:
            print(
                f"seed {seed} {u['panel']}: planner '{u['reason']}' but oracle pose "
                f"{[round(x, 2) for x in poses[0][:2]]}, yaw {_m.degrees(poses[0][2]):.0f}"
            )


if __name__ == "__main__":
    if "--oracle" in sys.argv:
        for _s in range(int(sys.argv[1]), int(sys.argv[2])):
            try:
                oracle(_s)
            except (InputError, NoPlanError):
                pass
    else:
        main()
