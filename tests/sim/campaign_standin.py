"""Deterministic stand-in for ``sim.runner.simulate_plan`` used by ``test_campaign.py``.

Its own light module (numpy only) so that the spawned pool workers that import it start fast.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np


def standin_run(plan, scenario, *, seed, perturbation, max_strokes=None, outdir=None):
    """Deterministic stand-in for ``sim.runner.simulate_plan``: a function of (seed, perturbation).

    Module level so that spawned pool workers can import it. ``plan["standin"]`` makes it kill
    its process (``crash_above`` on pitch stiffness) or raise (``raise_below`` on yaw stiffness).
    """
    opts = plan["standin"]
    k, ky = perturbation.pitch_stiffness_scale, perturbation.yaw_stiffness_scale
    if opts["crash_above"] is not None and k > opts["crash_above"]:
        os._exit(3)  # a crash in native code, as far as the pool can tell
    if opts["raise_below"] is not None and ky < opts["raise_below"]:
        raise RuntimeError("stand-in: yaw spring too soft\nsecond line")
    rng = np.random.default_rng(seed)
    if outdir is not None:  # what the simulator's log holds: wheel loads (fl, fr, rl, rr) [N]
        Path(outdir).mkdir(parents=True, exist_ok=True)
        np.savez(
            Path(outdir) / "log.npz",
            wheel_loads=np.array([[30.0, 30.0, 30.0, 30.0], [45.0, 5.0, 40.0, 10.0]]),
        )
    noise = perturbation.force_noise if perturbation.force_noise is not None else 0.05
    dropped = bool(perturbation.force_dropouts)
    return {
        "format": "lunarsweep.metrics/1",
        "rms_force_error": 0.1 + 0.3 * abs(k - 1) + noise * rng.random() + 0.05 * dropped,
        "max_force": 2.0 + 20.0 * max(0.0, 1.0 - k) + rng.random(),
        "coverage_planned": 0.9,
        "coverage_achieved": 0.9 * (0.98 if perturbation.dust_friction_scale > 1.4 else 1.0),
        "min_wheel_load": 60.0 - 10 * ky,
        "min_stability_margin": 0.3 - 0.1 * ky if plan["standin"].get("margin", True) else None,
        "tipped": False,
        "max_wrist_force": 2.5,
        "collision_count": 0,
        "aborted": None,
        "mission_time": 100.0 + 10.0 * rng.random(),
        "sim_seconds": 100.0,
        "wall_seconds": time.perf_counter(),  # differs between reruns: must not leak into results
        "strokes": [
            {
                "events": [
                    {"t": 1.0, "event": "deploy"},
                    {"t": 10.0, "event": "settle"},
                    {"t": 12.0, "event": "approach"},
                    {"t": 12.5, "event": "settle"},
                    {"t": 20.0, "event": "liftoff"},
                    {"t": 21.0, "event": "done"},
                ]
            },
            {"events": [{"t": 40.0, "event": "settle"}, {"t": 45.0, "event": "retract"}]},
        ],
    }
