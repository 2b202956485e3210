r"""The drive interlock: the rover drives only with its boom stowed, as the encoders read it.

``spec/plan.md``: "The boom is stowed while driving, inside the footprint's height." The executive
checks it from the servo encoders before every drive leg and at every tick of the drive
(:func:`boom_stowed`); a stow that cannot finish (:data:`STOW_ATTEMPTS` tries, each after the pad was
freed and the sensor re-zeroed) ends the mission where the rover stands, never a drive.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.timing import stow_q
from wbc.params import RobotParams

#: the stowed pose's tolerances on the encoders: yaw and pitch [rad], extension [m]
STOW_TOL = (0.02, 0.02, 0.01)
#: tries of the stow (each after freeing the pad) before the mission ends
STOW_ATTEMPTS = 3


def boom_stowed(q: Sequence[float], robot: RobotParams) -> bool:
    """The encoders ``[yaw, pitch, ext]`` read the stowed boom (within :data:`STOW_TOL`)."""
    d = np.abs(np.asarray(q, dtype=float) - stow_q(robot))
    return bool(d[0] <= STOW_TOL[0] and d[1] <= STOW_TOL[1] and d[2] <= STOW_TOL[2])


def stow_error(q: Sequence[float], robot: RobotParams) -> str:
    """How far the encoders are from the stowed boom, for messages."""
    d = np.asarray(q, dtype=float) - stow_q(robot)
    return f"yaw {d[0]:+.3f} rad, pitch {d[1]:+.3f} rad, extension {d[2]:+.3f} m from stowed"


__all__ = ["STOW_ATTEMPTS", "STOW_TOL", "boom_stowed", "stow_error"]
