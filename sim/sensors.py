r"""What the controller is allowed to see of the plant.

* **Force** (:class:`ForceSensor`): the wrist sensor's compressive force along
  the pad axis, sampled at every control tick (``mission.admittance_rate``,
  500 Hz by default), plus Gaussian noise ``robot.force_noise`` [N] and a
  perturbation's offset (``force_bias``). During a perturbation's force
  dropout it delivers nothing (``None``).
* **Vision** (:class:`VisionSensor`): the pad position estimate, one frame
  every ``1/mission.tangential_rate`` seconds, captured at the frame time,
  delivered ``robot.vision_latency`` later, with isotropic Gaussian noise
  ``robot.vision_noise`` [m] per axis.
* **Encoders**: the servo-side boom joints ``[yaw, pitch, ext]`` (not the
  deflected boom), exact.
* **Odometry**: the planar base pose ``(x, y, yaw)`` of the drive joints
  (the plant's wheels do not slip, so wheel odometry equals the drive's true
  planar pose; the base tilt is not observed).

The controller never reads the plant state directly; the runner hands it
a :class:`Readings` built here.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np

from sim.perturb import PlantPerturbation
from sim.plant import Plant

#: normal draws per block of the force noise (3 per reading)
_NOISE_BLOCK = 512
_new = tuple.__new__  # _new(Readings, values) = Readings(*values), without namedtuple's Python-level __new__


class Readings(NamedTuple):
    """One control tick's sensor values (immutable; a named tuple: made at every control tick).

    Attributes:
        t: mission time [s].
        force: compressive normal force [N] or ``None`` (dropout).
        force_age: time since the last force reading that arrived [s].
        wrist_force: the 6-axis sensor's force, rotated to the site frame and signed as the force
            of the face on the pad (3,) [N] (noise on every axis), or ``None`` (dropout).
        tip: latest delivered vision estimate of the pad position (3,) [m], or ``None`` before the first
            (read-only: the readings of the ticks until the next frame share it).
        tip_time: capture time of ``tip`` [s] (``nan`` before the first).
        tip_fresh: a new vision frame arrived this tick.
        q: servo-side boom joints ``[yaw, pitch, ext]`` [rad, rad, m].
        base: odometry ``(x, y, yaw)`` [m, m, rad].
    """

    t: float
    force: float | None
    force_age: float
    wrist_force: np.ndarray | None
    tip: np.ndarray | None
    tip_time: float
    tip_fresh: bool
    q: np.ndarray
    base: np.ndarray


class ForceSensor:
    """Noisy wrist force along the pad axis, with dropouts."""

    def __init__(self, noise: float, rng: np.random.Generator, perturbation: PlantPerturbation) -> None:
        self.noise = float(noise)
        self.rng = rng
        self.pert = perturbation
        self.last_time = -math.inf
        self._dropouts = bool(perturbation.force_dropouts)  # (frozen: the check is skipped without any)
        self._bias = tuple(perturbation.force_bias) if any(perturbation.force_bias) else None
        self._bias_from = float(perturbation.force_bias_from)
        # standard normals drawn in blocks: the same stream as one ``standard_normal(3)`` per reading
        self._buf: list[float] = []
        self._k = 0

    def _noise3(self) -> tuple[float, float, float]:
        k = self._k
        if k + 3 > len(self._buf):
            self._buf = self.rng.standard_normal(3 * _NOISE_BLOCK).tolist()
            k = 0
        b = self._buf
        self._k = k + 3
        s = self.noise
        return s * b[k], s * b[k + 1], s * b[k + 2]

    def read(self, plant: Plant, t: float) -> tuple[float | None, float, np.ndarray | None]:
        """``(normal reading or None, age of the last reading [s], 3-D reading or None)`` at ``t``."""
        if self._dropouts and self.pert.in_dropout(t):
            return None, t - self.last_time, None
        self.last_time = t
        ex, ey, ez = self._noise3()
        if self._bias is not None and t >= self._bias_from:  # a sensor offset (the reading's sign)
            bx, by, bz = self._bias
            ex, ey, ez = ex + bx, ey + by, ez + bz
        wx, wy, wz, fn, nx, ny, nz = plant.wrist_readout()
        f3 = np.array([ex - wx, ey - wy, ez - wz])
        return fn + (ex * nx + ey * ny + ez * nz), 0.0, f3


class VisionSensor:
    """Pad position frames at ``rate`` [Hz], delivered ``latency`` [s] after capture."""

    def __init__(self, rate: float, noise: float, latency: float, rng: np.random.Generator) -> None:
        self.period = 1.0 / float(rate)
        self.noise = float(noise)
        self.latency = float(latency)
        self.rng = rng
        self.next_capture = 0.0
        self.pending: deque[tuple[float, np.ndarray]] = deque()
        self.tip: np.ndarray | None = None
        self.tip_time = math.nan

    def read(self, plant: Plant, t: float) -> tuple[np.ndarray | None, float, bool]:
        """Capture a frame when due, deliver frames whose latency has passed."""
        eps = 1e-9
        while t + eps >= self.next_capture:
            est = plant.pad_position() + self.noise * self.rng.standard_normal(3)
            self.pending.append((t, est))
            self.next_capture += self.period
        fresh = False
        while self.pending and t + eps >= self.pending[0][0] + self.latency:
            self.tip_time, self.tip = self.pending.popleft()
            self.tip.flags.writeable = False  # handed out as is until the next frame
            fresh = True
        return self.tip, self.tip_time, fresh


class SensorSuite:
    """All the plant's sensors, seeded.

    Args:
        plant: the plant (its perturbed robot gives the noise and latency).
        tangential_rate: vision frame rate [Hz].
        seed: seeds every noise source.
    """

    def __init__(self, plant: Plant, tangential_rate: float, seed: int = 0) -> None:
        ss = np.random.SeedSequence(int(seed))
        rf, rv = (np.random.default_rng(s) for s in ss.spawn(2))
        r = plant.robot
        self.plant = plant
        self.force = ForceSensor(r.force_noise, rf, plant.pert)
        self.vision = VisionSensor(tangential_rate, r.vision_noise, r.vision_latency, rv)

    def read(self, t: float) -> Readings:
        """Every sensor at mission time ``t`` [s]."""
        p = self.plant
        f, age, f3 = self.force.read(p, t)
        tip, tip_t, fresh = self.vision.read(p, t)
        # t, force, force_age, wrist_force, tip, tip_time, tip_fresh, q, base; tuple.__new__ makes the same
        # named tuple without the Python-level __new__ of namedtuple (half the cost; every tick)
        return _new(Readings, (t, f, age, f3, tip, tip_t, fresh, p.servo_q(), p.base_pose()))
