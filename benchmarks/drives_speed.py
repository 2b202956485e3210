"""Cost per drive leg on synthetic 1 000-panel fields (prints figures).

Two fields: ``lanes`` (20 rows x 50 panels, 2 m x 1.6 m, tilt 30 deg,
facing south, 6 m between rows, 0.5 m gaps: a row is a 125 m wall) and
``fieldgen`` (:func:`planner.fieldgen.grid_field` (1000): 50 rows of 20
panels facing east, 7 m apart). Stances every few metres in the aisles,
facing the row or along the aisle. They are ordered with
:func:`planner.order.order_stances` (with and without the obstacle-aware
``checker``), then every leg is planned with :func:`planner.drives.plan_drive`.

Usage: python benchmarks/drives_speed.py [lanes|fieldgen ...]
"""

import math
import sys
import time

import numpy as np

from planner.collision import FootprintChecker
from planner.drives import DriveError, leg_seed, plan_drive
from planner.field import Panel, Scenario, Site
from planner.fieldgen import grid_field as fieldgen_grid
from planner.order import order_stances, tour_length


def lanes_field(n_rows: int = 20, n_cols: int = 50) -> tuple[Scenario, np.ndarray]:
    panels = [
        Panel(
            id=f"R{r:02d}-{c:02d}",
            center=np.array([2.5 * c, 6.0 * r, 1.0]),
            width=2.0,
            height=1.6,
            azimuth=-math.pi / 2,
            tilt=math.radians(30),
        )
        for r in range(n_rows)
        for c in range(n_cols)
    ]
    site = Site(bounds=((-10.0, 2.5 * n_cols + 10), (-10.0, 6.0 * n_rows + 10)), start=(-5.0, -5.0, 0.0))
    rng = np.random.default_rng(0)
    poses = []
    for r in range(n_rows):
        for x in np.arange(0.0, 2.5 * n_cols, 5.0):
            yaw = math.pi / 2 if rng.random() < 0.5 else 0.0
            poses.append((x + rng.uniform(-0.5, 0.5), 6.0 * r - 2.9 + rng.uniform(-0.2, 0.2), yaw))
    return Scenario(name="lanes", site=site, panels=tuple(panels)), np.array(poses)


def fieldgen_field() -> tuple[Scenario, np.ndarray]:
    scn = fieldgen_grid(1000)
    rng = np.random.default_rng(1)
    poses = [
        (7.0 * r + 2.0 + rng.uniform(-0.3, 0.3), y, rng.choice([0.0, math.pi / 2, -math.pi / 2, math.pi]))
        for r in range(50)
        for y in np.arange(0.0, 42.0, 4.4)
    ]
    return scn, np.array(poses)


def run(name: str, scn: Scenario, stances: np.ndarray, aware: bool) -> None:
    chk = FootprintChecker(scn)
    stances = stances[chk.free(stances)]
    start = np.array(scn.site.start)
    rho = scn.robot.turning_radius
    t = time.perf_counter()
    order = order_stances(start, stances, rho, return_to_start=True, seed=0, checker=chk if aware else None)
    t_order = time.perf_counter() - t
    tl = tour_length(start, stances, order, rho, True)
    seq = [start] + [stances[i] for i in order] + [start]
    times: dict[str, list[float]] = {"direct": [], "search": [], "failed": []}
    total_len, entries = 0.0, 0
    t_all = time.perf_counter()
    for leg, (a, b) in enumerate(zip(seq[:-1], seq[1:], strict=True)):
        t = time.perf_counter()
        try:
            d = plan_drive(a, b, chk, scn.robot, scn.site.bounds, seed=leg_seed(0, leg))
            times[d.method].append(time.perf_counter() - t)
            total_len += d.length
            entries += len(d.path)
        except DriveError as e:
            times["failed"].append(time.perf_counter() - t)
            print(f"leg {leg}: {e}", file=sys.stderr)
    t_all = time.perf_counter() - t_all
    print(
        f"{name} ({len(scn.panels)} panels, {len(stances)} stances, order {'with' if aware else 'without'} "
        f"checker): order {t_order:.2f} s, Reeds-Shepp tour {tl:.0f} m"
    )
    for k, v in times.items():
        if v:
            print(
                f"  {k:7s}: {len(v):4d} legs, mean {1e3 * np.mean(v):7.1f} ms, max {1e3 * np.max(v):7.1f} ms"
            )
    print(
        f"  all drives: {t_all:.2f} s (the first search leg builds the clearance grid), "
        f"{total_len:.0f} m driven, {entries} path entries"
    )


if __name__ == "__main__":
    fields = {"lanes": lanes_field, "fieldgen": fieldgen_field}
    for name in sys.argv[1:] or list(fields):
        scn, stances = fields[name]()
        for aware in (False, True):
            run(name, scn, stances, aware)
