"""Simulation speed: simulated seconds per wall second, sweeping at 500 Hz control and driving.

Runs (1) the benchtop stroke (deploy, approach, settle, sweep, lift off) through the full stack --
plant, sensors, stroke controller, whole-body QP every tick -- and reports the factor over the
contact phases only; (2) the same with the QP every 5th tick; (3) the plant alone at 500 Hz; (4) a
drive leg (pure pursuit, boom stowed). Last line: ``sim_speed realtime_factor=X`` with X the
factor during sweeps with the full stack (the design's configuration).

    python benchmarks/sim_speed.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.plan import plan_scenario  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402
from sim.plant import Plant  # noqa: E402
from sim.runner import PH, MissionRunner  # noqa: E402
from wbc.params import RobotParams  # noqa: E402

CONTACT = {PH[p] for p in ("approach", "settle", "sweep", "liftoff", "hold")}


def sweep_factor(wbc_every: int) -> tuple[float, float]:
    """``(factor over contact phases, factor over the whole run)`` of the benchtop mission."""
    sc = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    plan = plan_scenario(sc, seed=0)
    runner = MissionRunner(plan, sc, seed=0, wbc_every=wbc_every)
    step = runner._step
    wall = {"contact": 0.0, "all": 0.0}
    sim = {"contact": 0.0, "all": 0.0}
    last = [time.perf_counter()]

    def timed(phase, *a, **k):
        r = step(phase, *a, **k)
        now = time.perf_counter()
        dt_wall = now - last[0]
        last[0] = now
        wall["all"] += dt_wall
        sim["all"] += runner.dt
        if PH[phase] in CONTACT:
            wall["contact"] += dt_wall
            sim["contact"] += runner.dt
        return r

    runner._step = timed
    last[0] = time.perf_counter()
    runner.run()
    return sim["contact"] / wall["contact"], sim["all"] / wall["all"]


def plant_factor(seconds: float = 20.0) -> float:
    p = Plant(RobotParams(), (), 1.62, q0=(0.3, 0.5, 6.0))
    t0 = time.perf_counter()
    n = int(seconds / 0.002)
    for k in range(n):
        p.command(0.0, 0.0, (0.0, 0.01 * np.sin(0.01 * k), 0.0))
        p.step(0.002)
    return seconds / (time.perf_counter() - t0)


def drive_factor() -> float:
    sc = load_scenario(ROOT / "tests" / "mission" / "scenarios" / "keepout_drive.yaml")
    plan = plan_scenario(sc, seed=0)
    runner = MissionRunner(plan, sc, seed=0)
    leg = plan["drives"][0]
    t0 = time.perf_counter()
    s0 = runner.t
    runner._drive(leg)
    return (runner.t - s0) / (time.perf_counter() - t0)


def main() -> None:
    contact, whole = sweep_factor(1)
    print(f"benchtop stroke, WBC every tick: contact phases {contact:.1f}x real time, whole run {whole:.1f}x")
    contact5, whole5 = sweep_factor(5)
    print(f"benchtop stroke, WBC every 5th tick: contact phases {contact5:.1f}x, whole run {whole5:.1f}x")
    print(f"plant alone (2 ms step, one command per step): {plant_factor():.1f}x real time")
    print(f"drive leg (pure pursuit, boom stowed): {drive_factor():.1f}x real time")
    print(f"sim_speed realtime_factor={contact:.1f}")


if __name__ == "__main__":
    main()
