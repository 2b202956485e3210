r"""The executive's one call into the planner's boom routing: a clear boom move, or none.

:func:`boom_route` is the only place the mission runner asks for a boom move's waypoints (deploy,
between strokes, stow), so that the routing can be swapped in one place. It calls
:func:`planner.boompath.boom_waypoints` (the direct joint-space line when it is clear, else yaw
detours, then a seeded RRT-Connect search, all checked against the site's solids with the boom's
nominal sag by :class:`planner.boompath.MoveChecker`) and returns ``None`` when that finds no clear
route: the executive then skips the stroke instead of pushing the boom through.

A move that starts at a face (the pad just lifted off, or resting on it) may start where the planner's
model cannot call the boom clear: the nominal sag puts the modelled pad a few millimetres behind the
face plane it is touching. Such a move first retracts the extension by :data:`BACK_OUT`: a shorter
boom lies inside the volume of the longer one along the same ray (and sags less), so the retraction
is clear whenever the boom is where it stands, and the pad leaves the face along the boom (the wrist
alignment keeps the boom within 90 deg of the face's inward normal). The rest is routed from there.

A move may name the joints the plan routed it from (``q_ref``: the servo joints of the standoff the
planner's time model starts that move at, :func:`planner.timing.stance_times`). The boom stands a few
millimetres from them (the lift-off's release, a clipped standoff, the odometry), and the router's
first clear candidate can change with that: on the benchtop the planner timed a 12.1 s stow and the
executive, 6 mm further out, took a 19.5 s one. The route from ``q_ref`` is then taken from where the
boom stands when the first leg from there is clear too (checked), so the executive runs the move the
plan timed; otherwise the boom is routed from where it stands.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from planner.boompath import BoomPathError, MoveChecker, boom_waypoints, own_panels, site_model
from planner.timing import stow_q, stow_waypoints
from wbc.params import RobotParams

#: retraction [m] that starts a move the planner's model cannot start where the boom stands
BACK_OUT = 0.15


def _backed_out(q: np.ndarray, robot: RobotParams) -> np.ndarray | None:
    """``q`` with the extension retracted by :data:`BACK_OUT` (clipped at the minimum), or None when the
    boom is already at its minimum extension."""
    lo = float(robot.extension_limits[0])
    if q[2] <= lo + 1e-6:
        return None
    return np.array([q[0], q[1], max(lo, q[2] - BACK_OUT)])


def _from_reference(base_pose, q_from: np.ndarray, q_ref, plan_from, scenario) -> list[np.ndarray] | None:
    """The route ``plan_from(q_ref)`` (planned from the reference, its end last) when the moves along it
    from ``q_from`` are clear; None without a reference, when it has no route, or when not clear."""
    if q_ref is None:
        return None
    try:
        wps = [np.asarray(w, dtype=float) for w in plan_from(q_ref)]
    except BoomPathError:
        return None
    model = site_model(scenario)
    ends = [q_from, wps[-1]]
    chk = MoveChecker(model, base_pose, own_panels(model, base_pose, ends), ends=ends)
    return wps if chk.path_clear(q_from, wps) else None


def boom_route(
    base_pose: Sequence[float], q_from: Sequence[float], q_to: Sequence[float], scenario, robot: RobotParams,
    q_ref: Sequence[float] | None = None,
) -> list[np.ndarray] | None:
    """Joint waypoints ``[yaw, pitch, ext]`` of a clear boom move ``q_from → q_to`` (``q_to`` last), or
    ``None`` when no clear route exists.

    Args:
        base_pose: odometry ``(x, y, yaw)`` [m, m, rad].
        q_from, q_to: boom joints [rad, rad, m] (the encoders' side).
        scenario: the :class:`planner.field.Scenario` (its solids; the collision model is built once).
        robot: the robot settings (its extension limits; the scenario's robot is the one routed for).
        q_ref: the servo joints the plan routed this move from (see the module's docstring), or None.
    """
    qa = np.asarray(q_from, dtype=float)
    planned = _from_reference(base_pose, qa, q_ref, lambda q: boom_waypoints(base_pose, q, q_to, scenario),
                              scenario)
    if planned is not None:
        return planned
    try:
        return [np.asarray(w, dtype=float) for w in boom_waypoints(base_pose, qa, q_to, scenario)]
    except BoomPathError:
        pass
    back = _backed_out(qa, robot)
    if back is None:
        return None
    try:
        rest = boom_waypoints(base_pose, back, q_to, scenario)
    except BoomPathError:
        return None
    return [back, *(np.asarray(w, dtype=float) for w in rest)]


def stow_route(
    base_pose: Sequence[float], q_from: Sequence[float], scenario, robot: RobotParams,
    q_ref: Sequence[float] | None = None,
) -> tuple[list[np.ndarray], bool]:
    """Waypoints of the stow from ``q_from``: retract the extension (a long boom is not swung), then
    return yaw and pitch (:func:`planner.timing.stow_waypoints`, which routes around the solids when
    those two moves are not clear).

    Returns:
        ``(waypoints, clear)``; when no clear stow exists the two moves are taken straight (the stow
        must be tried: the rover may not drive otherwise) and ``clear`` is False. ``q_ref``: as in
        :func:`boom_route`.
    """
    q0 = np.asarray(q_from, dtype=float)
    planned = _from_reference(base_pose, q0, q_ref, lambda q: stow_waypoints(q, robot, base_pose, scenario),
                              scenario)
    if planned is not None:
        return planned, True
    try:
        return [np.asarray(w, dtype=float) for w in stow_waypoints(q0, robot, base_pose, scenario)], True
    except BoomPathError:
        pass
    back = _backed_out(q0, robot)
    if back is not None:
        try:
            rest = stow_waypoints(back, robot, base_pose, scenario)
            return [back, *(np.asarray(w, dtype=float) for w in rest)], True
        except BoomPathError:
            pass
    stow = stow_q(robot)
    return [np.array([q0[0], q0[1], stow[2]]), stow], False


__all__ = ["boom_route", "stow_route"]
