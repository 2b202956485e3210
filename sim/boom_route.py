r"""The executive's one call into the planner's boom routing: a clear boom move, or none.

:func:`boom_route` is the only place the mission runner asks for a boom move's waypoints (deploy,
between strokes, stow), so that the routing can be swapped in one place. It calls
:func:`planner.boompath.boom_waypoints` (today: the direct joint-space line, or a yaw detour around
the faces near the rover) and returns ``None`` when that finds no clear route: the planner returns
the direct line in that case, and this function tells the two apart by checking the direct line with
the planner's own clearance test (:meth:`planner.boompath.FaceSet.segment_clear`). The executive
then skips the stroke instead of pushing the boom through.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.boompath import FaceSet, boom_waypoints
from planner.timing import stow_q
from wbc.params import RobotParams


def boom_route(
    base_pose: Sequence[float], q_from: Sequence[float], q_to: Sequence[float], scenario, robot: RobotParams
) -> list[np.ndarray] | None:
    """Joint waypoints ``[yaw, pitch, ext]`` of a clear boom move ``q_from → q_to`` (``q_to`` last), or
    ``None`` when no clear route exists.

    Args:
        base_pose: odometry ``(x, y, yaw)`` [m, m, rad].
        q_from, q_to: boom joints [rad, rad, m].
        scenario: the :class:`planner.field.Scenario` (its panels and solids).
        robot: the robot settings.
    """
    qa, qb = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    waypoints = boom_waypoints(base_pose, qa, qb, scenario.panels, robot)
    if len(waypoints) == 1 and not FaceSet(base_pose, scenario.panels, robot).segment_clear(qa, qb):
        return None
    return [np.asarray(w, dtype=float) for w in waypoints]


def stow_route(
    base_pose: Sequence[float], q_from: Sequence[float], scenario, robot: RobotParams
) -> tuple[list[np.ndarray], bool]:
    """Waypoints of the stow from ``q_from``: retract the extension (a long boom is not swung), then
    return yaw and pitch, each leg by :func:`boom_route`.

    Returns:
        ``(waypoints, clear)``; when a leg has no clear route it is taken straight (the stow must be
        tried: the rover may not drive otherwise) and ``clear`` is False.
    """
    q0 = np.asarray(q_from, dtype=float)
    stow = stow_q(robot)
    retracted = np.array([q0[0], q0[1], stow[2]])
    out: list[np.ndarray] = []
    clear = True
    q = q0
    for target in (retracted, stow):
        legs = boom_route(base_pose, q, target, scenario, robot)
        if legs is None:
            legs, clear = [target], False
        out.extend(legs)
        q = target
    return out, clear


__all__ = ["boom_route", "stow_route"]
