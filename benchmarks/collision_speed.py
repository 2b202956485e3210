"""Cost of FootprintChecker.free / free_one on a synthetic 1 000-panel field (prints figures)."""

import math
import sys
import time

import numpy as np

from planner.collision import FootprintChecker
from planner.field import Panel, Scenario, Site


def grid_field(n_rows: int = 20, n_cols: int = 50) -> Scenario:
    """Rows of 2 m x 1.6 m panels tilted 30 deg facing south, 4 m apart along y, 2.5 m along x."""
    panels = []
    for r in range(n_rows):
        for c in range(n_cols):
            panels.append(
                Panel(
                    id=f"R{r:02d}-{c:02d}",
                    center=np.array([2.5 * c, 6.0 * r, 1.0]),
                    width=2.0,
                    height=1.6,
                    azimuth=-math.pi / 2,
                    tilt=math.radians(30),
                )
            )
    site = Site(bounds=((-10.0, 2.5 * n_cols + 10), (-10.0, 6.0 * n_rows + 10)), start=(-5.0, -5.0, 0.0))
    return Scenario(name="grid", site=site, panels=tuple(panels))


if __name__ == "__main__":
    scn = grid_field()
    t = time.perf_counter()
    chk = FootprintChecker(scn)
    print(f"build: {time.perf_counter() - t:.3f} s for {len(scn.panels)} panels", file=sys.stderr)
    rng = np.random.default_rng(0)
    (x0, x1), (y0, y1) = scn.site.bounds
    poses = rng.uniform([x0, y0, -math.pi], [x1, y1, math.pi], size=(100_000, 3))
    t = time.perf_counter()
    ok = chk.free(poses)
    dt = time.perf_counter() - t
    print(
        f"free(): {len(poses)} poses in {dt:.3f} s ({dt / len(poses) * 1e6:.2f} us/pose), "
        f"{ok.mean():.2f} free"
    )
    t = time.perf_counter()
    for p in poses[:10_000]:
        chk.free_one(*p)
    dt = time.perf_counter() - t
    print(f"free_one(): {dt / 10_000 * 1e6:.2f} us/pose")
    t = time.perf_counter()
    chk.clearance(poses[:10_000])
    print(f"clearance(): {(time.perf_counter() - t) / 10_000 * 1e6:.2f} us/pose")
