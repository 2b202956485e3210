r"""A stuck pad's wind-up without a push: the servos' normal motion corrected by the boom's bending rate.

While the pad sticks at the start of a sweep (or anywhere its speed drops to zero), the servos wind the
boom up along the stroke until the friction lets go. The whole-body controller maps the tangential
command through the rigid Jacobian (the deflection held), which assumes the tip moves with the servos:
to move a *free* tip along the face with the boom pitched at it, it adds extension. With the tip
pinned the pitch rotation goes into the spring instead, and that extension pushes (or pulls) the pad
along the normal at ``k_ee`` per metre: at 5 m reach and 10° pitch the force fell from 2 N to 1.25 N
for the 2.3 s of winding (RMS 0.31 N over the stroke; 2 m and 0°: a 1.2 N dip).

Correction: the tip's actual velocity is the servos' plus the bending's, ``J_c δ̇`` (the observer's
deflection rates, :class:`control.boom_observer.BoomObserver`). Adding ``β n·(J_c δ̇)`` to the commanded
normal velocity (toward the face) makes the servos cancel the bending's normal motion; with the tip
pinned, ``δ̇`` is minus the winding, so the extension the rigid map added is taken back: the wind-up
becomes a pure rotation.

Only while stuck: with the pad sliding the bending also answers the normal force itself (its share
``C_nn`` of the compliance, which ``k_eq`` already models), and cancelling that is a positive loop of
gain ``G = C_nn k_ee`` (13-95 on the long booms; even where ``G <= 1``, on the benchtop's short boom,
it doubled the sweep's RMS, 0.064 -> 0.096-0.25 N). Stuck, the pinned tip's bending does not follow the
normal force, and ``β = min(1, loop_gain / G)`` keeps the correction small where the boom is soft along
the normal (high pitch at a vertical face, where the push is not the error that counts; measured: a full
``β`` there raised the RMS at 5 m, 45° from 0.09 to 0.20 N).

Stuck means the observer's in-plane pad speed, low-passed, below a fraction of the stroke speed (with
hysteresis); the sweep starts stuck.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from control.boom_observer import BoomObserver
from control.errors import ControlError


@dataclass(frozen=True)
class StickGains:
    """Settings of :class:`StickCompensation`.

    Attributes:
        enabled: apply the correction.
        speed_fraction: stuck below this fraction of the stroke speed [1] ...
        min_speed: ... or below this speed, whichever is larger [m/s];
        hysteresis: sliding again above ``hysteresis`` times the threshold [1].
        filter_time: low-pass time constant of the pad speed [s].
        loop_gain: ``β = min(1, loop_gain / G)`` with ``G = C_nn k_ee`` [1].
        min_compliance: off where the boom's compliance along the stroke ``C_tt`` is below this [m/N]:
            there the wind-up is under a millimetre (the benchtop's 0.3-1 m boom, 0.0003 m/N) and the
            correction only passes the observer's rate noise to a stiff contact (RMS 0.064 -> 0.094 N,
            peaks of 3.3 N at 2 N).
    """

    enabled: bool = True
    speed_fraction: float = 0.3
    min_speed: float = 0.005
    hysteresis: float = 1.5
    filter_time: float = 0.03
    loop_gain: float = 6.0
    min_compliance: float = 0.0025

    def __post_init__(self) -> None:
        for name in ("speed_fraction", "min_speed", "filter_time", "loop_gain", "min_compliance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"stick compensation {name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.hysteresis) and self.hysteresis >= 1.0):
            raise ControlError(f"stick compensation hysteresis must be >= 1, got {self.hysteresis!r}")


class StickCompensation:
    """Normal feedforward [m/s] (toward the face) that turns a stuck pad's wind-up into a pure rotation.

    Args:
        dt: control tick [s].
        stroke_speed: the stroke's speed [m/s].
        pad_stiffness: ``k_ee`` the controller assumes [N/m].
        gains: :class:`StickGains`.
    """

    def __init__(
        self, dt: float, stroke_speed: float, pad_stiffness: float, gains: StickGains | None = None
    ) -> None:
        for name, v in (("dt", dt), ("stroke_speed", stroke_speed), ("pad_stiffness", pad_stiffness)):
            if not (math.isfinite(v) and v > 0):
                raise ControlError(f"stick compensation {name} must be finite and > 0, got {v!r}")
        self.gains = gains or StickGains()
        self.dt, self.k_pad = float(dt), float(pad_stiffness)
        self.threshold = max(self.gains.speed_fraction * stroke_speed, self.gains.min_speed)  # [m/s]
        self._a = 1.0 - math.exp(-self.dt / self.gains.filter_time)
        self.speed = 0.0  # [m/s] low-passed in-plane pad speed
        self.stuck = True

    def update(self, boom: BoomObserver, normal, tangent, k_eq: float) -> float:
        """This tick's feedforward [m/s], ``0`` while the pad slides.

        Args:
            boom: the observer (updated this tick).
            normal: the face's outward normal (3,).
            tangent: the stroke tangent (3,).
            k_eq: the task-space normal stiffness the admittance is scheduled on [N/m].
        """
        g = self.gains
        vx, vy, vz = boom.tip_velocity()
        nx, ny, nz = normal
        vn = vx * nx + vy * ny + vz * nz
        v = math.sqrt(max(vx * vx + vy * vy + vz * vz - vn * vn, 0.0))
        self.speed += self._a * (v - self.speed)
        if self.stuck and self.speed > g.hysteresis * self.threshold:
            self.stuck = False
        elif not self.stuck and self.speed < self.threshold:
            self.stuck = True
        if not g.enabled:
            return 0.0
        (a0, a1, a2), (b0, b1, b2) = boom.jacobian()
        loop = max(self.k_pad / k_eq - 1.0, 0.0)  # G = C_nn k_ee
        if not self.stuck:
            return 0.0
        tx, ty, tz = tangent
        ga, gb = a0 * tx + a1 * ty + a2 * tz, b0 * tx + b1 * ty + b2 * tz
        if ga * ga / boom.k[0] + gb * gb / boom.k[1] < g.min_compliance:  # C_tt
            return 0.0
        beta = min(1.0, g.loop_gain / loop) if loop > 0 else 1.0
        ry, rp = boom.rate
        return beta * ((ry * a0 + rp * b0) * nx + (ry * a1 + rp * b1) * ny + (ry * a2 + rp * b2) * nz)
