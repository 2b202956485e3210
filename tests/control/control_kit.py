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


class FaceRig:
    """A stroke on a vertical face, a tip that moves exactly as commanded, a force sensor and a camera.

    The face is the plane ``x = face_x`` (outward normal ``−x``); the stroke runs up along ``+z``.
    ``force_script(t, f)`` may replace a reading (return ``(value, timestamp)``; ``None`` values
    model a dropout); ``face_script(t)`` may move the face (contact loss).
    """

    def __init__(
        self,
        k: float = 800.0,
        length: float = 0.3,
        standoff: float = 0.01,
        noise: float = 0.05,
        seed: int = 0,
        force_script=None,
        face_script=None,
        v_clip: float = np.inf,
    ) -> None:
        from control.params import MissionParams
        from control.stroke import Stroke

        self.k, self.noise = k, noise
        self.rng = np.random.default_rng(seed)
        self.mission = MissionParams()
        self.stroke = Stroke(
            start=[0.0, 0.0, 1.0],
            end=[0.0, 0.0, 1.0 + length],
            normal=[-1.0, 0.0, 0.0],
            speed=self.mission.sweep_speed,
            force=self.mission.force,
        )
        self.tip = np.array([-standoff, 0.0, 1.0])  # [m] site frame
        self.face_x = 0.0
        self.force_script, self.face_script = force_script, face_script
        self.camera = DelayedCamera(10.0, 0.05, 0.005, seed + 1)
        self.v_clip = v_clip
        self.dt = 1.0 / self.mission.admittance_rate

    def true_force(self) -> float:
        return self.k * max(self.tip[0] - self.face_x, 0.0)

    def run(self, ctrl, t_max: float = 30.0, k_scheduled: float | None = None):
        """Drive ``ctrl`` until it finishes; returns arrays t, true force, phase, command, tip.

        ``k_scheduled``: the ``k_eq`` handed to the controller (default the true ``k``)."""
        k_ctrl = self.k if k_scheduled is None else k_scheduled
        log = {"t": [], "f": [], "phase": [], "cmd": [], "tip": []}
        for i in range(int(t_max / self.dt)):
            t = i * self.dt
            if self.face_script is not None:
                self.face_x = self.face_script(t)
            f_true = self.true_force()
            reading = (f_true + self.rng.normal(0.0, self.noise), t)
            if self.force_script is not None:
                reading = self.force_script(t, reading)
            est = self.camera.tick(t, self.tip)
            cmd = ctrl.step(t, reading[0], reading[1], k_ctrl, *(est if est is not None else (None, None)))
            v_world = ctrl.frame.to_world(np.clip(cmd.vector, -self.v_clip, self.v_clip))
            ctrl.take_achieved(ctrl.frame.from_world(v_world))
            self.tip = self.tip + self.dt * v_world
            for key, val in zip(log, (t, f_true, cmd.phase, cmd.vector, self.tip.copy()), strict=True):
                log[key].append(val)
            if ctrl.finished:
                break
        return {key: np.array(val) for key, val in log.items()}
