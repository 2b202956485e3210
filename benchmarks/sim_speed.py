"""Simulation speed: simulated seconds per wall second, sweeping at 500 Hz control and driving.

Runs (1) the benchtop stroke (deploy, approach, settle, sweep, lift off) through the full stack --
plant, sensors, stroke controller, whole-body QP every tick -- and reports the factor over the
contact phases only; (2) the same with the QP every 5th tick; (3) the plant alone at 500 Hz; (4) a
drive leg (pure pursuit, boom stowed). Each is run ``--repeats`` times, the four interleaved in
every round so that they share the machine's background load alike; the figures are the medians,
and the peers are also given as ratios to the main figure. The CPU share (this process's CPU time
over its wall time in the full-stack runs) tells how much the machine's load took: at 100 % the
wall figures are what the code costs. A machine yardstick (a fixed pure-Python workload, timed in every
round) is printed too: the same code's factor differs about 2x between the machines of this workplace
(22.7x on 2026-12-12, 11.2x on 2026-12-17), and the yardstick tells which kind of minute it was.

Last line: ``sim_speed realtime_factor=X`` with X the median factor during sweeps with the full
stack (the design's configuration).

    python benchmarks/sim_speed.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import statistics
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


def sweep_factor(wbc_every: int) -> tuple[float, float, float]:
    """``(factor over contact phases, factor over the whole run, CPU share)`` of the benchtop mission.

    The wall time of a control tick is the time from the end of the previous tick's ``_step`` to
    the end of its own (controller, QP, plant, sensors, bookkeeping); the hook only stores the
    time stamp and the phase, the sums are taken after the run.
    """
    sc = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    plan = plan_scenario(sc, seed=0)
    runner = MissionRunner(plan, sc, seed=0, wbc_every=wbc_every)
    step = runner._step
    stamps: list[float] = []
    phases: list[str] = []
    clock, stamp, phase_of = time.perf_counter, stamps.append, phases.append

    def timed(phase, *a, **k):
        r = step(phase, *a, **k)
        stamp(clock())
        phase_of(phase)
        return r

    runner._step = timed
    cpu0 = time.process_time()
    t0 = clock()
    runner.run()
    cpu_share = (time.process_time() - cpu0) / (clock() - t0)
    wall_all = stamps[-1] - t0
    ticks = np.diff(np.array([t0, *stamps]))
    in_contact = np.array([PH[p] in CONTACT for p in phases])
    wall_contact = float(ticks[in_contact].sum())
    dt = runner.dt
    return dt * int(in_contact.sum()) / wall_contact, dt * len(ticks) / wall_all, cpu_share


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


def machine_reference() -> float:
    """Wall time [ms] of a fixed workload shaped like the control tick's Python (float arithmetic,
    tuple unpacking, a call, a 3-vector numpy product per iteration): not a figure of this project, a
    yardstick of the machine, so that factors read on different machines (or minutes) can be compared.
    """
    a = np.array([0.3, -0.2, 0.9])
    m = np.eye(3)

    def f(x: float, y: float) -> tuple[float, float]:
        return x * 0.999 + y * 1e-3, y * 0.998 - x * 1e-3

    t0 = time.perf_counter()
    x, y = 1.0, 0.0
    for _ in range(20_000):
        for _ in range(10):
            x, y = f(x, y)
            x, y = math.sqrt(x * x + y * y) or 1.0, y
        a = m @ a
    return 1e3 * (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="rounds of the four runs, e.g. 5 (median taken)")
    args = ap.parse_args(argv)
    n = max(1, args.repeats)
    full, every5, plant, drive, ref = [], [], [], [], []
    for k in range(n):
        print(f"round {k + 1}/{n}", file=sys.stderr, flush=True)
        full.append(sweep_factor(1))
        every5.append(sweep_factor(5))
        plant.append(plant_factor())
        drive.append(drive_factor())
        ref.append(machine_reference())
    med = statistics.median
    contact, whole, cpu = (med(r[i] for r in full) for i in range(3))
    contact5, whole5 = (med(r[i] for r in every5) for i in range(2))
    plant_x, drive_x = med(plant), med(drive)
    runs = ", ".join(f"{r[0]:.1f}" for r in full)
    print(
        f"benchtop stroke, WBC every tick: contact phases {contact:.1f}x real time (runs: {runs}), "
        f"whole run {whole:.1f}x; CPU share {100 * cpu:.0f} %"
    )
    print(
        f"benchtop stroke, WBC every 5th tick: contact phases {contact5:.1f}x, whole run {whole5:.1f}x "
        f"({contact5 / contact:.2f} x full)"
    )
    print(f"plant alone (2 ms steps, a command each): {plant_x:.1f}x ({plant_x / contact:.1f} x full)")
    print(f"drive leg (pure pursuit, boom stowed): {drive_x:.1f}x real time ({drive_x / contact:.2f} x full)")
    print(f"full-stack control tick at 500 Hz: {2e3 / contact:.0f} us wall (median of {n})")
    print(f"machine yardstick (fixed Python workload, not the project's code): {med(ref):.0f} ms")
    print(f"sim_speed realtime_factor={contact:.1f}")


if __name__ == "__main__":
    main()
