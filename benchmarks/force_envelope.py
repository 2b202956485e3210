"""Force-control envelope map: short simulated strokes over every configuration the planner can produce.

Each cell is one 0.6 m stroke (:mod:`sim.stroke_trial`: the real plant, sensors, in-air alignment with
the compliance identification, the stroke controller and the whole-body QP every 5th tick, as the
mission tests run) at a boom configuration from the rover: extension x boom pitch x face tilt x stroke
direction (slope up, slope down, horizontal) x force x the plant's boom stiffness against what the
controller assumes. Only cells the planner could assign count: every point of the stroke passes
:class:`planner.reach.ReachModel` (joint limits, wrist alignment, stability, servo range), the face is
above the ground and its footprint clear of the rover's.

Density: the full grid at 2 N and nominal stiffness; a coarser one for 1, 5, 10 N and for the boom
x0.5 and x1.5 (``--quick``: a few cells of each, a few minutes). Per cell: RMS |F - F_d| after initial
contact (settle included, the paper's definition), RMS over the sweep, the peak error at sweep start,
the first-touch peak force, contact losses, re-approaches, max force, how the stroke ended. Targets
(issue 12): no contact loss; RMS after contact <= 0.1 N up to 5 m and <= 0.15 N up to 10 m at 2 N, and
<= max(5 % F_d, 0.1 N) at the other forces; first-touch peak <= F_d + 0.5 N.

Writes ``envelope.json`` and ``envelope.png`` (``--out DIR``, default ``out/envelope``), prints one line
per axis value (cells, losses, worst and median RMS after contact, cells failing a target) and last
``force_envelope cells=N losses=L worst_rms=X``.

    python benchmarks/force_envelope.py [--quick] [--workers 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from shapely.geometry import Polygon

from control.envelope import DEFAULT_MAP, build_map, cell_proven
from control.params import MissionParams
from planner.scenario import rover_footprint
from sim.stroke_trial import DIRECTIONS, Cell, cell_plan, cell_reachable, run_cell
from wbc.params import RobotParams

GRAVITY = 1.62
FULL = {
    "extension": (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 9.6),
    "pitch": (-30, -20, -10, -5, 0, 5, 10, 15, 20, 25, 30, 40, 50, 60),
    "tilt": (15, 30, 60, 90),  # a horizontal face (0) is beyond the default wrist's 60 deg from every pitch
}
COARSE = {"extension": (2.0, 5.0, 8.0, 9.6), "pitch": (-10, 10, 25, 50), "tilt": (60, 90)}
QUICK = {"extension": (2.0, 5.0, 9.0), "pitch": (0, 10, 45), "tilt": (90,)}
QUICK_COARSE = {"extension": (5.0,), "pitch": (10, 45), "tilt": (90,)}
#: (force [N], boom stiffness scale) of the coarse variants
VARIANTS = ((1.0, 1.0), (5.0, 1.0), (10.0, 1.0), (2.0, 0.5), (2.0, 1.5))


def rms_target(force: float, extension: float) -> float:
    """RMS after contact asked of a cell [N] (issue 12)."""
    if force == 2.0:
        return 0.1 if extension <= 5.0 else 0.15
    return max(0.05 * force, 0.1)


def producible(cell: Cell, robot: RobotParams) -> bool:
    """The planner's reach model accepts every point, the face is above ground, its footprint clear of the
    rover's."""
    ok, _ = cell_reachable(cell, robot, GRAVITY)
    if not ok:
        return False
    scenario, _ = cell_plan(cell, robot, MissionParams())
    foot = Polygon(rover_footprint((0.0, 0.0, 0.0), robot)).buffer(MissionParams().clearance)
    return not foot.intersects(Polygon(scenario.panels[0].footprint))


def grid(axes: dict, force: float, scale: float) -> list[Cell]:
    return [
        Cell(e, math.radians(p), math.radians(t), d, force, scale)
        for e in axes["extension"]
        for p in axes["pitch"]
        for t in axes["tilt"]
        for d in DIRECTIONS
    ]


def cells_to_run(quick: bool, tilts: tuple | None = None) -> list[Cell]:
    robot = RobotParams()
    full, coarse = (QUICK, QUICK_COARSE) if quick else (FULL, COARSE)
    if tilts:
        full, coarse = {**full, "tilt": tilts}, {**coarse, "tilt": tilts}
    cells = grid(full, 2.0, 1.0)
    for force, scale in VARIANTS:
        cells += grid(coarse, force, scale)
    return [c for c in cells if producible(c, robot)]


def judge(r: dict) -> dict:
    """The cell's result against the targets: ``{"ok", "why"}``."""
    c = r["cell"]
    why = []
    if r["outcome"] != "done":
        why.append(f"ended {r['outcome']}")
    if r["contact_losses"]:
        why.append(f"{r['contact_losses']} contact losses")
    rms = r["rms_after_contact"]
    target = rms_target(c["force"], c["extension"])
    if rms is None or rms > target:
        why.append(f"rms {rms if rms is None else round(rms, 3)} > {target}")
    peak = r["first_touch_peak"]
    if peak is None or peak > c["force"] + 0.5:
        why.append(f"first-touch peak {peak if peak is None else round(peak, 2)} N")
    return {"ok": not why, "why": "; ".join(why), "rms_target": target}


def _run(cell: Cell) -> dict:
    r = run_cell(cell)
    r.update(judge(r))
    return r


def summary_lines(results: list[dict]) -> list[str]:
    lines = []
    for axis in ("extension", "pitch", "tilt", "direction", "force", "stiffness_scale"):
        values = sorted({r["cell"][axis] for r in results}, key=lambda v: (isinstance(v, str), v))
        parts = []
        for v in values:
            rs = [r for r in results if r["cell"][axis] == v]
            rms = [r["rms_after_contact"] if r["rms_after_contact"] is not None else math.inf for r in rs]
            losses = sum(r["contact_losses"] for r in rs)
            bad = sum(not r["ok"] for r in rs)
            parts.append(
                f"{v}: n={len(rs)} losses={losses} worst={max(rms):.3f} median={float(np.median(rms)):.3f} "
                f"fail={bad}"
            )
        lines.append(f"{axis:15s} | " + " | ".join(parts))
    return lines


def heat_map(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = [r for r in results if r["cell"]["force"] == 2.0 and r["cell"]["stiffness_scale"] == 1.0]
    tilts = sorted({r["cell"]["tilt"] for r in base}, reverse=True)
    exts = sorted({r["cell"]["extension"] for r in base})
    pitches = sorted({r["cell"]["pitch"] for r in base})
    fig, axes = plt.subplots(len(DIRECTIONS), max(len(tilts), 1), figsize=(4 * max(len(tilts), 1), 10),
                             squeeze=False)
    for i, d in enumerate(DIRECTIONS):
        for j, t in enumerate(tilts):
            ax = axes[i][j]
            z = np.full((len(pitches), len(exts)), np.nan)
            for r in base:
                c = r["cell"]
                if c["direction"] == d and c["tilt"] == t:
                    v = r["rms_after_contact"]
                    z[pitches.index(c["pitch"]), exts.index(c["extension"])] = np.inf if v is None else v
                    if r["contact_losses"] or r["outcome"] != "done":
                        ax.plot(exts.index(c["extension"]), pitches.index(c["pitch"]), "kx", ms=6)
            im = ax.imshow(
                np.minimum(z, 1.0), origin="lower", aspect="auto", vmin=0.0, vmax=0.3, cmap="viridis"
            )
            ax.set_xticks(range(len(exts)), [f"{e:g}" for e in exts], fontsize=7)
            ax.set_yticks(range(len(pitches)), [f"{p:g}" for p in pitches], fontsize=7)
            ax.set_title(f"{d}, tilt {t:g} deg", fontsize=9)
            ax.set_xlabel("extension [m]", fontsize=8)
            ax.set_ylabel("pitch [deg]", fontsize=8)
    fig.colorbar(im, ax=axes, shrink=0.6, label="RMS |F - F_d| after contact [N] (x: contact lost)")
    fig.suptitle("force envelope at 2 N, nominal boom stiffness")
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a few cells of each kind (a few minutes)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes, e.g. --workers 2")
    ap.add_argument("--out", default="out/envelope", help="output directory, e.g. --out /tmp/env")
    ap.add_argument("--write-model", action="store_true",
                    help=f"also write the planner's map {DEFAULT_MAP.name} into control/ from these cells")
    ap.add_argument("--from-json", metavar="FILE", nargs="+", default=None,
                    help="summarise earlier runs (cells merged), e.g. --from-json out/a.json out/b.json")
    ap.add_argument("--tilt", type=float, nargs="+", default=None,
                    help="only these face tilts [deg] (a partial map to merge), e.g. --tilt 15")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.from_json:
        results, wall, quick = [], 0.0, False
        for f in args.from_json:
            try:
                doc = json.loads(Path(f).read_text())
                results += doc["cells"]
            except (OSError, ValueError, KeyError) as exc:
                print(f"{f}: not an envelope.json ({exc})", file=sys.stderr)
                return 2
            wall += float(doc.get("wall_seconds", 0.0))
            quick |= bool(doc.get("quick", False))
        return report(results, out, wall, args.write_model, quick)
    cells = cells_to_run(args.quick, tuple(args.tilt) if args.tilt else None)
    print(f"force_envelope: {len(cells)} producible cells, {args.workers} workers", file=sys.stderr)
    t0 = time.perf_counter()
    results = []
    with Pool(args.workers) as pool:
        for k, r in enumerate(pool.imap_unordered(_run, cells, chunksize=1)):
            results.append(r)
            if (k + 1) % 10 == 0:
                elapsed = time.perf_counter() - t0
                print(f"  {k + 1}/{len(cells)} cells, {elapsed:.0f} s", file=sys.stderr, flush=True)
    key = lambda r: tuple(str(r["cell"][k]) for k in ("force", "stiffness_scale", "direction", "tilt"))  # noqa: E731
    results.sort(key=lambda r: (key(r), r["cell"]["extension"], r["cell"]["pitch"]))
    wall = time.perf_counter() - t0
    return report(results, out, wall, args.write_model, args.quick)


def report(results: list[dict], out: Path, wall: float, write_model: bool, quick: bool) -> int:
    """Write envelope.json and the heat map, print the summary (and write the planner's map)."""
    for r in results:
        r.update(judge(r))
    doc = {
        "format": "lunarsweep.force_envelope/1",
        "quick": quick,
        "robot": RobotParams().to_scenario(),
        "mission": MissionParams().to_scenario(),
        "gravity": GRAVITY,
        "wall_seconds": wall,
        "cells": results,
    }
    (out / "envelope.json").write_text(json.dumps(doc, indent=1, default=float))
    heat_map(results, out / "envelope.png")
    for line in summary_lines(results):
        print(line)
    failing = [r for r in results if not r["ok"]]
    for r in failing[:40]:
        c = r["cell"]
        print(f"fail e={c['extension']} pitch={c['pitch']} tilt={c['tilt']} {c['direction']} F={c['force']} "
              f"k={c['stiffness_scale']}: {r['why']}")
    rms = [r["rms_after_contact"] if r["rms_after_contact"] is not None else math.inf for r in results]
    losses = sum(r["contact_losses"] for r in results)
    print(f"cells failing a target: {len(failing)} of {len(results)}; wall {wall:.0f} s")
    held = [r for r in results if cell_proven(r)]
    print(f"cells where force control holds (finished, no loss, first-touch peak, sweep RMS): {len(held)}")
    if write_model:
        model = build_map(results, RobotParams().to_scenario(), GRAVITY, None, MissionParams().sweep_speed)
        DEFAULT_MAP.write_text(json.dumps(model, indent=None, separators=(",", ":")) + "\n")
        print(f"wrote {DEFAULT_MAP}")
    print(f"force_envelope cells={len(results)} losses={losses} worst_rms={max(rms):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
