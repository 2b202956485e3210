r"""Where the boom is soft along the face normal: a gentle first touch and a pad held in place while settling.

Soft means the boom's share of the normal compliance is large against the pad's, ``G = C_nn k_ee =
k_ee / k_eq − 1`` above :attr:`SoftContact.loop_gain` (10: ``k_eq`` below about 73 N/m with the default
pad; a 5-10 m boom at 30-60° pitch on a vertical face has ``G`` of 25-160). There the normal force is
held by the boom's bending spring, which the pitch servo winds only slowly (its acceleration limit is its
torque reserve over the boom's inertia), and the first touch is dominated by the tip's own dynamics:

* **touch speed**: the impact of the tip's mass on the pad (about 2 N at 20 mm/s on a 9 m boom) pushes
  the soft boom away along its bending direction, nearly freely; the pad left the face before the servo
  had wound the spring (9 m, 45-50°: 1-9 contact losses per stroke). The last ``touch_distance`` before
  the face, by the latest vision estimate (5 mm noise: 3 cm is six of it), is covered at ``touch_speed``
  (5 mm/s), and once the pad is felt the speed ramps back up (``wind_ramp``). Until the pad is felt the
  touch speed is the pad's own (``true_touch_speed``): the servos also cancel the bending's velocity
  along the normal (the observer's deflection rates). The in-air look leaves the long boom swinging (3
  cm at 0.93 rad/s at 9.6 m) and that swing, not the servos, brought the pad in at 25 mm/s against 5-12
  commanded: 9.6 m, 50°, vertical, downward, 15 contact losses, each 0.3-0.4 s after the impact (1.6 N)
  had pushed the pad off while the wound spring still held nothing; with it, none;
* **settle hold**: while settling, the normal push, mostly extension on such a boom, slides the pad along
  the face (13 cm at 9 m and 45°, over the face's top edge at the start of a downward stroke: contact
  lost); the servos take back a drift *backward* of the start point (and sideways; a drift forward is
  where the sweep will start: pulling it back reversed the pad's friction, and the next sweep start had
  to wind twice as far, 4.5 s stuck on the VSAT strip) from the observer's pad position
  (:class:`control.boom_observer.BoomObserver`) with the gain ``hold_gain``, capped at twice the stroke
  speed. On stiff configurations the same hold only wound a stuck pad's spring (the normal force crept
  from 1 to 1.8 N over 16 s at 5 m, 0°), so it is not applied there.

The fast extension channel (:mod:`control.extension_push`) also acts while settling only where soft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from control.errors import ControlError


@dataclass(frozen=True)
class SoftContact:
    """Settings of the soft-configuration contact handling (see the module docstring).

    Attributes:
        enabled: slow touch and settle hold where soft.
        loop_gain: soft where ``k_ee / k_eq − 1`` exceeds this [1].
        touch_speed: approach speed over the last ``touch_distance`` [m/s].
        touch_distance: [m] (by the latest vision estimate of the pad's height above the face).
        hold_gain: in-plane position hold gain while settling [1/s].
        touch_mode: the slow touch only where the boom's free bending mode is also below this [rad/s]
            (a 5-10 m boom: 1-2 rad/s): the separation after an impact lasts about half its period (the
            tilted row's 3.2-3.7 m boom, 3.1 rad/s and ``G`` 16-32, never lost contact at 20 mm/s).
        wind_ramp: after the pad is first felt on the face (the release threshold), the approach speed
            ramps back from ``touch_speed`` to the approach speed over this long [s]: on the soft boom
            the force needs centimetres of wind-up to reach the contact threshold (8 cm at 9 m, 57°:
            16 s at 5 mm/s), and once the impact has died out that can go faster.
        true_touch_speed: until the pad is felt, add the bending's normal velocity (the observer's) to
            the touch speed's command, so that the pad itself comes in at ``touch_speed``.
    """

    enabled: bool = True
    loop_gain: float = 10.0
    touch_speed: float = 0.005
    touch_distance: float = 0.03
    hold_gain: float = 2.0
    wind_ramp: float = 2.0
    touch_mode: float = 2.5
    true_touch_speed: bool = True

    def __post_init__(self) -> None:
        for name in ("loop_gain", "touch_speed", "touch_distance", "hold_gain", "wind_ramp", "touch_mode"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"soft contact {name} must be finite and > 0, got {v!r}")
