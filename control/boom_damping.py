r"""Active damping of the boom's bending modes through its servos.

The servo of each bending axis drives the boom through its lumped spring ``k``; the boom (inertia
``I`` about the pivot) swings against it at ``ω_b = √(k/I)`` (0.9 rad/s at 10 m, 2 rad/s at 5 m,
9 rad/s at 1.2 m with the default robot) with only its structural damping. With the servo moved by
``u`` on top of the command ``θ_c``,

.. math::  \dot u = 2\zeta_a\omega_b\,\left(\delta - \frac{\tau}{k}\right) - \frac{\omega_b}{n_{leak}}\,u

(``δ − τ/k`` the dynamic deflection: the spring's deflection less its static share for the measured
contact and gravity torques ``τ``, i.e. ``−(I φ̈ + c δ̇)/k``, from
:class:`control.boom_observer.BoomObserver`), the free boom ``I φ̈ = −k(φ − θ_c − u) − …`` becomes
``I s² + (c + 2ζ_a ω_b I) s + k``: the damping ratio ``ζ_a`` is added, whatever drives the swing
(stick-slip, the sweep's ramps, the first touch, the vision loop). In slow contact the deflection is
static (``δ = τ/k``) and the term is zero: it does not fight the admittance's motion. (Two other
choices were measured and dropped: a high-pass of the boom's rate, and the boom's rate relative to the
commanded servo rate; both resisted the admittance's motion in contact, where the pad holds the tip:
on the 1.2 m boom, whose mode sits at 9 rad/s, the RMS rose from 0.10 to 0.21 and 0.18 N.) The leak
bounds the offset a model error's bias would wind up; a low-pass of ``lp_time`` keeps the force
sensor's noise (through ``τ``) out of the servo rates.

In contact the pad adds stiffness along the face normal, so the boom's modes there are faster; the
same ``k G`` is then a smaller fraction of their critical damping, never a negative one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from control.errors import ControlError


@dataclass(frozen=True)
class DampingGains:
    """Settings of :class:`BoomDamping`.

    Attributes:
        enabled: apply the damping.
        zeta: damping ratio added to the free bending mode ``ζ_a`` [1].
        lp_time: low-pass time constant on the boom rate [s].
        max_rate: clamp of the servo rate offset per axis [rad/s].
        leak_periods: the offset leaks back to zero with the time constant ``leak_periods / ω_b`` [1]
            (a model error biases ``δ − τ/k``; the leak bounds the offset it winds to
            ``2 ζ_a leak_periods`` times that bias).
    """

    enabled: bool = True
    zeta: float = 0.5
    lp_time: float = 0.03
    max_rate: float = 0.05
    leak_periods: float = 3.0

    def __post_init__(self) -> None:
        for name in ("zeta", "lp_time", "max_rate", "leak_periods"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"boom damping {name} must be finite and > 0, got {v!r}")


class BoomDamping:
    """Servo rate offsets ``(u̇_yaw, u̇_pitch)`` [rad/s] that damp the bending modes.

    Args:
        gains: :class:`DampingGains`.
    """

    def __init__(self, gains: DampingGains | None = None) -> None:
        self.gains = gains or DampingGains()
        self.reset()

    def reset(self) -> None:
        """Forget the filter and the offset (the next call starts them)."""
        self._lp: list[float] | None = None  # [rad] low-passed dynamic deflection
        self.offset = [0.0, 0.0]  # [rad] u

    def update(self, dt: float, dynamic_deflection, omega) -> tuple[float, float]:
        """This tick's servo rate offsets [rad/s].

        Args:
            dt: tick [s].
            dynamic_deflection: ``δ − τ/k`` per axis [rad] (:meth:`BoomObserver.dynamic_deflection`).
            omega: the free bending frequencies ``(ω_yaw, ω_pitch)`` [rad/s].
        """
        g = self.gains
        if not g.enabled or not dt > 0:
            return 0.0, 0.0
        d0, d1 = float(dynamic_deflection[0]), float(dynamic_deflection[1])
        if self._lp is None:
            self._lp = [d0, d1]
        a = 1.0 - math.exp(-dt / g.lp_time)
        out = []
        for i, d in enumerate((d0, d1)):
            self._lp[i] += a * (d - self._lp[i])
            w = float(omega[i])
            rate = 2.0 * g.zeta * w * self._lp[i] - self.offset[i] * w / g.leak_periods
            rate = min(max(rate, -g.max_rate), g.max_rate)
            self.offset[i] += rate * dt
            out.append(rate)
        return out[0], out[1]
