r"""A fast force channel on the extension: the pad held on the face while the soft boom bends.

On a long boom reaching up at a face (5-10 m, 30-60° pitch at a vertical face) the face's normal has a
large component across the boom: the normal force is held by the boom's bending spring (``k_eq`` of
5-30 N/m), so the admittance, scheduled on it, moves the servos along the normal mostly in pitch. The
pitch servo acts through that spring, and its acceleration is limited by its torque reserve over the
boom's inertia (0.055 rad/s² at 9 m): it cannot follow anything faster than the boom's bending mode
(about 1 rad/s). At the first touch the impact (the tip's mass on the pad's 800 N/m) pushes the boom
away along its bending direction, nearly freely, and the pad leaves the face long before the pitch servo
has wound the spring (9 m, 50°: contact for 0.35 s, then lost; two to nine times per stroke).

The extension is a stiff, fast axis (its acceleration limit is 2 m/s², the tip's own mass behind it),
and the boom axis has the component ``c_u = −u·n`` along the inward normal. This channel acts on the
*changes* of the force error faster than the bending mode, through the extension alone:

.. math::  \dot e_f = \frac{\omega_f}{k_{ee}\, c_u}\ \mathrm{HP}_{\omega_h}(F_d - F)

(``HP`` a first-order high-pass at ``ω_h``; the admittance keeps the static force). Faster than the
bending mode the boom's inertia holds the bending, the pad sees the extension through ``k_ee c_u``, and
this closes a first-order force loop of bandwidth ``ω_f`` on it. Its in-plane side effect (the boom
axis is not the normal) is a small excursion along the face, zero on average, which the tangential
loop takes back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from control.errors import ControlError


@dataclass(frozen=True)
class ExtensionPushGains:
    """Settings of :class:`ExtensionPush`.

    Attributes:
        enabled: apply the channel.
        bandwidth: ``ω_f`` of the fast force loop [rad/s].
        highpass: ``ω_h`` [rad/s].
        max_speed: clamp of the extension rate [m/s].
        min_axis: the channel is off where ``c_u`` is below this [1] (the boom nearly along the face).
    """

    enabled: bool = True
    bandwidth: float = 10.0
    highpass: float = 1.0
    max_speed: float = 0.1
    min_axis: float = 0.5

    def __post_init__(self) -> None:
        for name in ("bandwidth", "highpass", "max_speed", "min_axis"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"extension push {name} must be finite and > 0, got {v!r}")


class ExtensionPush:
    """Extension rate [m/s] of the fast force channel, one call per fresh force reading.

    Args:
        dt: control tick [s].
        pad_stiffness: ``k_ee`` the controller assumes [N/m].
        gains: :class:`ExtensionPushGains`.
    """

    def __init__(self, dt: float, pad_stiffness: float, gains: ExtensionPushGains | None = None) -> None:
        if not (math.isfinite(dt) and dt > 0 and math.isfinite(pad_stiffness) and pad_stiffness > 0):
            raise ControlError(f"extension push needs dt > 0 and k_pad > 0, got {dt!r}, {pad_stiffness!r}")
        self.dt, self.k_pad = float(dt), float(pad_stiffness)
        self.gains = gains or ExtensionPushGains()
        self.reset()

    def reset(self) -> None:
        """Forget the high-pass (the next error starts it: no step)."""
        self._low: float | None = None
        self.rate = 0.0

    def update(self, force_error: float, axis_in: float) -> float:
        """This tick's extension rate [m/s].

        Args:
            force_error: ``F_d − F`` [N].
            axis_in: ``c_u = −u·n``, the boom axis along the inward normal [1].
        """
        g = self.gains
        if not g.enabled or not math.isfinite(force_error) or axis_in < g.min_axis:
            self._low = None
            self.rate = 0.0
            return 0.0
        if self._low is None:
            self._low = force_error
        self._low += (1.0 - math.exp(-self.dt * g.highpass)) * (force_error - self._low)
        v = g.bandwidth / (self.k_pad * axis_in) * (force_error - self._low)
        self.rate = min(max(v, -g.max_speed), g.max_speed)
        return self.rate
