"""Plant step cost against the number of collision solids around the rover (prints figures).

The plant (:class:`sim.plant.Plant`) is built with the first N solids of ``scenarios/field_1000.yaml``
(its panels with their structure and supports, :func:`planner.solids.site_solids`), the rover at the
field's start, and stepped at 2 ms with the boom sweeping (yaw, pitch and extension moving, so that
the boom cylinder is resized every step). Each size is run ``--repeats`` times, the sizes interleaved
in every round; medians. The MuJoCo midphase (a bounding-volume tree over the world's geoms) keeps the
cost nearly flat in N; the contact scan of :mod:`sim.collisions` is a fixed cost per step.

Last line: ``plant_solids_speed solids=1000 us_per_step=X ratio_to_none=Y``.

    python benchmarks/plant_solids_speed.py [--repeats 3] [--steps 5000]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.scenario import load_scenario  # noqa: E402
from planner.solids import site_solids  # noqa: E402
from sim.plant import Plant  # noqa: E402

SIZES = (0, 10, 100, 1000)


def step_cost(sc, solids, steps: int) -> float:
    """Median-free single measurement: wall time per plant step [µs] over ``steps`` steps."""
    plant = Plant(
        sc.robot, (), sc.site.gravity, base_pose=sc.site.start, q0=(0.0, 0.3, 3.0), settle=0.2, solids=solids
    )
    plant.command(0.0, 0.0, (0.05, 0.02, 0.1))
    t0 = time.perf_counter()
    for k in range(steps):
        if k % 1000 == 0:  # sweep back and forth
            sign = 1.0 if (k // 1000) % 2 == 0 else -1.0
            plant.command(0.0, 0.0, (0.05 * sign, 0.02 * sign, 0.1 * sign))
        plant.step(0.002)
    dt = time.perf_counter() - t0
    if plant.warnings():
        raise SystemExit(f"MuJoCo warnings with {len(solids)} solids: {plant.warnings()}")
    return 1e6 * dt / steps


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="rounds of every size, e.g. --repeats 5")
    ap.add_argument("--steps", type=int, default=5000, help="plant steps per measurement, e.g. --steps 20000")
    args = ap.parse_args(argv)
    sc = load_scenario(ROOT / "scenarios" / "field_1000.yaml")
    all_solids = site_solids(sc)
    # the solids nearest the start first: the first N are the rover's neighbourhood
    x0, y0 = sc.site.start[0], sc.site.start[1]
    all_solids = sorted(
        all_solids, key=lambda s: float(((s.vertices[:, :2] - (x0, y0)) ** 2).sum(axis=1).min())
    )
    cost: dict[int, list[float]] = {n: [] for n in SIZES}
    for r in range(args.repeats):
        for n in SIZES:
            cost[n].append(step_cost(sc, all_solids[:n], args.steps))
        print(
            f"round {r + 1}/{args.repeats}: " + ", ".join(f"{n}: {cost[n][-1]:.1f} us" for n in SIZES),
            file=sys.stderr,
        )
    med = {n: statistics.median(v) for n, v in cost.items()}
    for n in SIZES:
        print(f"{n:5d} solids: {med[n]:6.1f} us per plant step ({med[n] / med[0]:.2f} x none)")
    print(
        f"plant_solids_speed solids={SIZES[-1]} us_per_step={med[SIZES[-1]]:.1f} "
        f"ratio_to_none={med[SIZES[-1]] / med[0]:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
