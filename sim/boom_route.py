r"""The executive's one call into the planner's boom routing: a clear boom move, or none.

:func:`boom_route` is the only place the mission runner asks for a boom move's waypoints (deploy,
between strokes, stow), so that the routing can be swapped in one place. It calls
:func:`planner.boompath.boom_waypoints` (the direct joint-space line when it is clear, else yaw
detours, then a seeded RRT-Connect search, all checked against the site's solids with the boom's
nominal sag by :class:`planner.boompath.MoveChecker`) and returns ``None`` when that finds no clear
route: the executive then skips the stroke instead of pushing the boom through.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.boompath import BoomPathError, boom_waypoints
from planner.timing import stow_q, stow_waypoints
from wbc.params import RobotParams


def boom_route(
    base_pose: Sequence[float], q_from: Sequence[float], q_to: Sequence[float], scenario, robot: RobotParams
) -> list[np.ndarray] | None:
    """Joint waypoints ``[yaw, pitch, ext]`` of a clear boom move ``q_from → q_to`` (``q_to`` last), or
    ``None`` when no clear route exists.

    Args:
        base_pose: odometry ``(x, y, yaw)`` [m, m, rad].
        q_from, q_to: boom joints [rad, rad, m] (the encoders' side).
        scenario: the :class:`planner.field.Scenario` (its solids; the collision model is built once).
        robot: the robot settings (unused: the scenario's robot is the one the planner routes for).
    """
    del robot
    try:
        waypoints = boom_waypoints(base_pose, q_from, q_to, scenario)
    except BoomPathError:
        return None
    return [np.asarray(w, dtype=float) for w in waypoints]


def stow_route(
    base_pose: Sequence[float], q_from: Sequence[float], scenario, robot: RobotParams
) -> tuple[list[np.ndarray], bool]:
    """Waypoints of the stow from ``q_from``: retract the extension (a long boom is not swung), then
    return yaw and pitch (:func:`planner.timing.stow_waypoints`, which routes around the solids when
    those two moves are not clear).

    Returns:
        ``(waypoints, clear)``; when no clear stow exists the two moves are taken straight (the stow
        must be tried: the rover may not drive otherwise) and ``clear`` is False.
    """
    q0 = np.asarray(q_from, dtype=float)
    try:
        return [np.asarray(w, dtype=float) for w in stow_waypoints(q0, robot, base_pose, scenario)], True
    except BoomPathError:
        stow = stow_q(robot)
        return [np.array([q0[0], q0[1], stow[2]]), stow], False


__all__ = ["boom_route", "stow_route"]
