"""Force-error step response of the normal admittance on a spring: configured vs measured ω_n, η.

Plant: the tip follows the commanded normal velocity (the force read at tick
k+1 reflects the velocity commanded at tick k), ``F = k_eq · max(x, 0)``, gains
scheduled on the true ``k_eq``. Each run starts at rest pressing with 1.5 N and
asks for 2 N (0.5 N step); ω_n and η are measured from the force error by a
second-order least-squares fit (and, when underdamped, by log decrement).

Run: ``python benchmarks/admittance_step.py``. The last line is
``admittance_step worst_rel_error=E`` (worst |measured/configured − 1| over the
noise-free table). The rows with force noise (σ = 0.05 N, the robot default,
on the full 0 → 2 N settle) show the spread of the same measurement on noisy
data; they are not part of the worst-case figure.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from control.admittance import METHODS, NormalAdmittance, closed_loop_poles, equivalent_continuous
from control.identify import fit_second_order, log_decrement
from control.params import MissionParams
from control.stroke import Stroke
from control.stroke_controller import StrokeController

STIFFNESSES = (10.0, 30.0, 100.0, 300.0, 1000.0, 2000.0)  # [N/m]
F0, FD, DURATION = 1.5, 2.0, 4.0  # [N], [N], [s]


def step_response(adm: NormalAdmittance, k: float, noise: float = 0.0, seed: int = 0, f0: float = F0):
    rng = np.random.default_rng(seed)
    x = f0 / k  # [m] penetration
    n = int(round(DURATION / adm.dt))
    t, e = np.arange(n) * adm.dt, np.empty(n)
    for i in range(n):
        f = k * max(x, 0.0) + (rng.normal(0.0, noise) if noise else 0.0)
        e[i] = FD - f
        x += adm.dt * adm.update(f, k, FD)
    return t, e


def measure(method: str, eta: float, k: float, noise: float = 0.0):
    mission = MissionParams(damping_ratio=eta)
    adm = NormalAdmittance(mission, v_max=1.0, method=method)  # clamp out of the way
    if noise:  # the whole 0 -> 2 N settle after contact, a different noise draw per k
        t, e = step_response(adm, k, noise, seed=int(k), f0=0.0)
    else:
        t, e = step_response(adm, k)
    fit = fit_second_order(t, e)
    ld = log_decrement(t, e) if eta < 1.0 and noise == 0.0 else (np.nan, np.nan)
    return mission, fit, ld


def main() -> None:
    worst = 0.0
    print(
        f"{'method':6} {'k_eq':>7} {'noise':>5} | {'w_n cfg':>7} {'w_n fit':>8} {'w_n ld':>7} | "
        f"{'eta cfg':>7} {'eta fit':>8} {'eta ld':>7} | {'worst rel':>9}"
    )
    for noise in (0.0, 0.05):
        for method in METHODS:
            for eta in (1.0, 0.5):
                for k in STIFFNESSES:
                    m, fit, (w_ld, eta_ld) = measure(method, eta, k, noise)
                    errs = [fit.omega / m.natural_frequency - 1, fit.eta / eta - 1]
                    if np.isfinite(w_ld):
                        errs += [w_ld / m.natural_frequency - 1, eta_ld / eta - 1]
                    rel = max(abs(x) for x in errs)
                    if noise == 0.0:
                        worst = max(worst, rel)
                    print(
                        f"{method:6} {k:7.0f} {noise:5.2f} | {m.natural_frequency:7.3f} {fit.omega:8.4f} "
                        f"{w_ld:7.4f} | {eta:7.3f} {fit.eta:8.4f} {eta_ld:7.4f} | {rel:9.2%}",
                        flush=True,
                    )
            print(f"admittance_step: noise {noise} {method} done", file=sys.stderr, flush=True)

    m = MissionParams()
    dt = 1.0 / m.admittance_rate
    print(
        f"\ndiscrete closed-loop poles at {m.admittance_rate:.0f} Hz, w_n = {m.natural_frequency} rad/s "
        "(independent of k_eq when the schedule uses the true k_eq):"
    )
    for method in METHODS:
        for eta in (1.0, 0.5):
            p = closed_loop_poles(m.natural_frequency, eta, dt, method)
            w, z = equivalent_continuous(p, dt)
            mags = np.round(np.abs(p), 6).tolist()
            print(f"  {method:5} eta={eta}: |z| = {mags}  ->  w_n={w:.4f}, eta={z:.4f}")
    print("stability limits (eta = 1):")
    for method in METHODS:
        w = 1.0
        while np.max(np.abs(closed_loop_poles(w * 1.01, 1.0, dt, method))) < 1:
            w *= 1.01
        print(f"  {method:5}: stable up to w_n*dt = {w * dt:.3f} (w_n = {w:.0f} rad/s at {1 / dt:.0f} Hz)")
    for d in (0, 1, 2):
        r = 1.0
        while np.max(np.abs(closed_loop_poles(m.natural_frequency, 1.0, dt, "euler", r * 1.02, d))) < 1:
            r *= 1.02
        print(
            f"  euler, {d} extra delay tick(s): stable for plant stiffness up to {r:.0f} x the scheduled k_eq"
        )

    stroke = Stroke([0, 0, 1.0], [0, 0, 2.0], [-1.0, 0, 0], m.sweep_speed, m.force)
    ctrl = StrokeController(stroke, m)
    times = []
    for i in range(5000):
        t0 = time.perf_counter()
        ctrl.step(i * dt, 2.0, i * dt, 800.0, np.array([0.0, 0.0, 1.0 + 0.001 * i]), i * dt - 0.05)
        times.append(time.perf_counter() - t0)
    times = np.array(times) * 1e6
    print(f"\nStrokeController.step: median {np.median(times):.1f} us, p99 {np.percentile(times, 99):.1f} us")
    print(f"admittance_step worst_rel_error={worst:.4f}")


if __name__ == "__main__":
    main()
