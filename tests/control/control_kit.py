"""Test plant for the control package: a spring of stiffness k_eq under a velocity-commanded tip.

``x`` is the tip penetration into the face [m] (positive = pressed in), the
force is ``F = k·max(x, 0)`` plus optional noise, and the tip follows the
commanded normal velocity: the force read at tick ``k+1`` reflects the
velocity commanded at tick ``k`` (plus ``extra_delay`` ticks if asked).
"""

from __future__ import annotations

from collections import deque

import numpy as np


class SpringPlant:
    def __init__(
        self,
        k: float,
        x0: float = 0.0,
        dt: float = 0.002,
        extra_delay: int = 0,
        noise: float = 0.0,
        seed: int = 0,
        v_clip: float = np.inf,
    ) -> None:
        self.k, self.x, self.dt = k, x0, dt
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.v_clip = v_clip
        self.queue = deque([0.0] * extra_delay)

    def force(self) -> float:
        f = self.k * max(self.x, 0.0)
        return f + (self.rng.normal(0.0, self.noise) if self.noise else 0.0)

    def apply(self, v_cmd: float) -> float:
        """Move for one tick; returns the velocity actually achieved (clipped)."""
        v = float(np.clip(v_cmd, -self.v_clip, self.v_clip))
        self.queue.append(v)
        self.x += self.dt * self.queue.popleft()
        return v


def step_response(
    adm,
    k: float,
    f0: float,
    fd: float,
    duration: float,
    noise: float = 0.0,
    seed: int = 0,
    extra_delay: int = 0,
    k_scheduled: float | None = None,
):
    """Start at rest at force ``f0``, command ``fd``; returns ``(t, e)`` with ``e = fd − F`` measured."""
    plant = SpringPlant(k, x0=f0 / k, dt=adm.dt, extra_delay=extra_delay, noise=noise, seed=seed)
    n = int(round(duration / adm.dt))
    t, e = np.arange(n) * adm.dt, np.empty(n)
    for i in range(n):
        f = plant.force()
        e[i] = fd - f
        plant.apply(adm.update(f, k if k_scheduled is None else k_scheduled, fd))
    return t, e


class DelayedCamera:
    """Tip estimates at ``rate`` [Hz], each delivered ``latency`` [s] after capture, with Gaussian noise."""

    def __init__(
        self, rate: float = 10.0, latency: float = 0.05, noise: float = 0.005, seed: int = 0
    ) -> None:
        self.period, self.latency, self.noise = 1.0 / rate, latency, noise
        self.rng = np.random.default_rng(seed)
        self.next_capture = 0.0
        self.pending: deque = deque()
        self.last = None  # latest delivered (value, capture time)

    def tick(self, t: float, true_value: np.ndarray):
        """Capture if due; returns the latest delivered ``(value, capture_time)`` or ``None``."""
        if t >= self.next_capture - 1e-9:
            noisy = np.asarray(true_value, dtype=float) + self.rng.normal(
                0.0, self.noise, np.shape(true_value)
            )
            self.pending.append((t + self.latency, noisy, t))
            self.next_capture += self.period
        while self.pending and self.pending[0][0] <= t + 1e-9:
            _, value, t_cap = self.pending.popleft()
            self.last = (value, t_cap)
        return self.last
