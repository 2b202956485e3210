"""Cost per drive leg on a synthetic 1 000-panel field (prints figures).

20 rows x 50 panels (2 m x 1.6 m, tilt 30 deg, facing south, 6 m between
rows); stances every 5 m in the lanes south of each row, facing the row or
along the lane; ordered with :func:`planner.order.order_stances`, then every
leg planned with :func:`planner.drives.plan_drive`.

Usage: python benchmarks/drives_speed.py
"""

import math
import sys
import time

import numpy as np

from planner.collision import FootprintChecker
from planner.drives import DriveError, leg_seed, plan_drive
from planner.field import Panel, Scenario, Site
from planner.order import order_stances, tour_length


def grid_field(n_rows: int = 20, n_cols: int = 50) -> Scenario:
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
    return Scenario(name="grid", site=site, panels=tuple(panels))


def lane_stances(scn: Scenario, n_rows: int = 20, n_cols: int = 50) -> np.ndarray:
    rng = np.random.default_rng(0)
    poses = []
    for r in range(n_rows):
        for x in np.arange(0.0, 2.5 * n_cols, 5.0):
            yaw = math.pi / 2 if rng.random() < 0.5 else 0.0
            poses.append((x + rng.uniform(-0.5, 0.5), 6.0 * r - 2.9 + rng.uniform(-0.2, 0.2), yaw))
    poses = np.array(poses)
    chk = FootprintChecker(scn)
    return poses[chk.free(poses)]


if __name__ == "__main__":
    scn = grid_field()
    chk = FootprintChecker(scn)
    stances = lane_stances(scn)
    start = np.array(scn.site.start)
    t = time.perf_counter()
    order = order_stances(start, stances, scn.robot.turning_radius, return_to_start=True, seed=0, checker=chk)
    t_order = time.perf_counter() - t
    tl = tour_length(start, stances, order, scn.robot.turning_radius, True)
    print(f"{len(scn.panels)} panels, {len(stances)} stances: order {t_order:.2f} s, tour {tl:.0f} m (RS)")
    seq = [start] + [stances[i] for i in order] + [start]
    times = {"direct": [], "search": [], "failed": []}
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
        if leg % 50 == 0:
            print(f"  leg {leg}/{len(seq) - 1}", file=sys.stderr)
    t_all = time.perf_counter() - t_all
    for k, v in times.items():
        if v:
            print(f"{k:7s}: {len(v):4d} legs, mean {1e3 * np.mean(v):7.1f} ms, max {1e3 * np.max(v):7.1f} ms")
    print(f"all drives: {t_all:.2f} s, {total_len:.0f} m, {entries} path entries")
