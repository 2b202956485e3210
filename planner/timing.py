r"""Time model of a plan: how long strokes, transitions and drives take.

All constants sit here, in one place, so that the mission runner's phase
parameters can be aligned with them (the simulated mission time is meant to
come within 10 % of :func:`plan_times`).

Per stroke (part of ``sweep_time``):

- align: one look of :func:`align_time` (one bending period at the stroke's start extension)
  with the vision sensor before the approach (the runner's in-air alignment; corrections it
  makes when the sag model is off are not planned);
- approach: the pad starts :data:`APPROACH_STANDOFF` off the face and
  closes in along the face normal at :data:`APPROACH_SPEED` until contact;
- settle: :data:`SETTLE_TIME` dwell while the force settles on ``F_d``;
- sweep: stroke length / ``mission.sweep_speed``;
- lift-off: at :data:`LIFT_SPEED` until the pressed boom has unwound
  (:func:`release_distance`: ``F_d / k_eq`` at the stroke's end, the boom
  and the pad in series along the face normal; on a long boom reaching up at
  a vertical face this is tens of centimetres), then back to the standoff.

Between two strokes of the same stance (part of ``sweep_time``): the boom
moves from the end of one to the start of the next at the joint rate limits,
all joints together, so the slowest joint sets the cruise time
(:func:`boom_move_time`); the speed ramps up over one period of the boom's
bending mode at the start extension and down over one period at the target
extension (:func:`move_ramp_time`, the runner's :class:`sim.motion.JointMove`
profile: a ramp of one period leaves that mode at rest), plus
:data:`MOVE_OVERHEAD` for the final servo correction.

Per stance (part of ``mission_time`` only): deploy from the stowed boom
(:func:`stow_q`) to the first stroke's standoff, stow after the last one, as the
runner does: the extension retracts first (a long boom is not swung), then yaw and
pitch return (:func:`stow_waypoints`). Given the site (its collision model or the
scenario), every move, the ones between strokes included, is the clear one of
:func:`planner.boompath.boom_waypoints` between the servo joints of the standoffs
(the aim of the runner: the sagging boom's pad on the standoff point), here and in
the runner alike; without it, straight lines.

Drives: ``drive_time = Σ length / robot.max_speed``.
``mission_time = drive_time + sweep_time + Σ (deploy + stow)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from control.stiffness import rrp_tip_jacobian, task_stiffness
from wbc.kinematics import inverse
from wbc.params import RobotParams

#: distance of the pad from the face before approach and after lift-off [m]
APPROACH_STANDOFF = 0.10
#: approach speed along the face normal until contact is detected [m/s]
APPROACH_SPEED = 0.02
#: dwell in contact while the normal force settles before the sweep starts [s]
SETTLE_TIME = 2.0
#: retreat speed from the face after a stroke [m/s]
LIFT_SPEED = 0.05
#: fixed cost of each boom move: the servo error correction at its end (at most this long) [s]
MOVE_OVERHEAD = 0.2
#: bounds of a move's speed ramps [s] (one bending period, clipped)
MOVE_RAMP_LIMITS = (0.5, 8.0)
#: boom pose while driving: yaw 0, pitch 0, extension at its lower limit (filled in per robot; see stow_q)
STOW_Q = (0.0, 0.0, None)


def _stowed_inside(robot: RobotParams, yaw: float) -> bool:
    """The boom (a capsule of ``boom_radius``) and the pad square at yaw ``yaw``, pitch 0 and the
    shortest extension lie inside the footprint rectangle, seen from above."""
    e = float(robot.extension_limits[0])
    c, s = math.cos(yaw), math.sin(yaw)
    mx, my = robot.mount[0], robot.mount[1]
    h = 0.5 * robot.pad_width
    pts = [(mx + dx, my + dy) for dx, dy in ((robot.boom_radius * -s, robot.boom_radius * c),
                                             (-robot.boom_radius * -s, -robot.boom_radius * c))]
    tip = (mx + e * c, my + e * s)
    pts += [(tip[0] + k * h * -s, tip[1] + k * h * c) for k in (-1.0, 1.0)]
    hl, hw = 0.5 * robot.footprint[0], 0.5 * robot.footprint[1]
    return all(abs(x) <= hl and abs(y) <= hw for x, y in pts)


def stow_q(robot: RobotParams) -> np.ndarray:
    """The stowed boom joints ``[yaw, pitch, ext]`` [rad, rad, m] (servo side; the boom at pitch 0 sags
    a little at the shortest extension).

    Yaw 0, pitch 0, the shortest extension (:data:`STOW_Q`), when the boom and pad then lie inside the
    rover's footprint seen from above: inside it they keep the footprint's clearance from every solid
    (solids reach the ground). Otherwise, when it fits, the boom is stowed folded back (yaw as close to
    180 deg as the yaw limits allow): the benchtop rig's shortest boom reaches past the board's plane,
    under the board, where the board's supports are a solid.
    """
    e = float(robot.extension_limits[0])
    if _stowed_inside(robot, STOW_Q[0]):
        return np.array([STOW_Q[0], STOW_Q[1], e])
    lo, hi = robot.yaw_limits
    back = hi if abs(math.pi - hi) <= abs(-math.pi - lo) else lo
    if _stowed_inside(robot, back):
        return np.array([back, STOW_Q[1], e])
    return np.array([STOW_Q[0], STOW_Q[1], e])


def boom_period(robot: RobotParams, ext: float) -> float:
    """Period [s] of the boom's first bending mode at extension ``ext`` [m] (nominal lumped model).

    ``T = 2π sqrt(I / k)``, ``I = ρ e³/3 + m_tip e²`` about the pivot, ``k`` the smaller of the
    yaw and pitch stiffnesses.
    """
    inertia = robot.linear_density * ext**3 / 3.0 + robot.tip_mass * ext**2
    k = min(robot.yaw_stiffness, robot.pitch_stiffness)
    return 2.0 * math.pi * math.sqrt(inertia / k)


def move_ramp_time(robot: RobotParams, ext: float) -> float:
    """Speed ramp [s] of a boom move at extension ``ext`` [m]: one bending period, clipped to
    :data:`MOVE_RAMP_LIMITS`."""
    lo, hi = MOVE_RAMP_LIMITS
    return min(max(boom_period(robot, float(ext)), lo), hi)


def align_time(robot: RobotParams, ext: float) -> float:
    """Duration [s] of one in-air look before an approach at extension ``ext`` [m]: one bending
    period (the mean over a period cancels the boom's swing), clipped to :data:`MOVE_RAMP_LIMITS`."""
    return move_ramp_time(robot, ext)


def boom_move_time(q_from: Sequence[float], q_to: Sequence[float], robot: RobotParams) -> float:
    """Time [s] of a coordinated joint move ``q_from → q_to``.

    Cruise at the joint rate limits (slowest joint), speed ramps of :func:`move_ramp_time` at
    the start and target extensions (a trapezoid: each ramp adds half its duration; a move too
    short for a plateau lasts the two ramps, at a lower peak speed), plus :data:`MOVE_OVERHEAD`.
    A move of zero length takes :data:`MOVE_OVERHEAD`.
    """
    q0 = np.asarray(q_from, dtype=float)
    q1 = np.asarray(q_to, dtype=float)
    cruise = float(np.max(np.abs(q1 - q0) / np.asarray(robot.joint_rates, dtype=float)))
    if cruise <= 0:
        return MOVE_OVERHEAD
    ta, td = move_ramp_time(robot, q0[2]), move_ramp_time(robot, q1[2])
    # a move shorter than its two half ramps has no plateau: it lasts ta + td
    return max(cruise + 0.5 * (ta + td), ta + td) + MOVE_OVERHEAD


def path_time(q_from: Sequence[float], waypoints: Sequence[Sequence[float]], robot: RobotParams) -> float:
    """Time [s] of the boom moves ``q_from → waypoints[0] → ...`` (:func:`boom_move_time` each)."""
    t, q = 0.0, np.asarray(q_from, dtype=float)
    for w in waypoints:
        t += boom_move_time(q, w, robot)
        q = np.asarray(w, dtype=float)
    return t


def stow_waypoints(
    q_from: Sequence[float], robot: RobotParams, base_pose=None, site=None
) -> list[np.ndarray]:
    """Waypoints of the stow from ``q_from`` (servo joints): retract the extension, then return yaw and
    pitch; with ``site`` (collision model or scenario) and ``base_pose``, when those two moves are not
    clear, the clear move of :func:`planner.boompath.boom_waypoints` instead."""
    q0 = np.asarray(q_from, dtype=float)
    stow = stow_q(robot)
    two = [np.array([q0[0], q0[1], stow[2]]), stow]
    if base_pose is None or site is None:
        return two
    from planner.boompath import MoveChecker, boom_waypoints, own_panels, site_model

    model = site_model(site)
    chk = MoveChecker(model, base_pose, own_panels(model, base_pose, [q0]), ends=[q0, stow])
    if chk.path_clear(q0, two):
        return two
    return boom_waypoints(base_pose, q0, stow, model)


def deploy_waypoints(
    q_to: Sequence[float], robot: RobotParams, base_pose=None, site=None
) -> list[np.ndarray]:
    """Waypoints of the deploy from the stowed boom to ``q_to`` (servo joints; clear ones with ``site``)."""
    if base_pose is None or site is None:
        return [np.asarray(q_to, dtype=float)]
    from planner.boompath import boom_waypoints

    return boom_waypoints(base_pose, stow_q(robot), q_to, site)


def stow_time(q_from: Sequence[float], robot: RobotParams, base_pose=None, site=None) -> float:
    """Time [s] to stow from ``q_from`` along :func:`stow_waypoints`."""
    return path_time(q_from, stow_waypoints(q_from, robot, base_pose, site), robot)


def standoff_joints(base_pose: Sequence[float], point: Sequence[float], normal: Sequence[float],
                    robot: RobotParams) -> np.ndarray:
    """Rigid-boom joints [rad, rad, m] at :data:`APPROACH_STANDOFF` off the face at ``point``
    (clipped to the joint limits: the runner's aim before an approach and after a lift-off)."""
    p = np.asarray(point, dtype=float) + APPROACH_STANDOFF * np.asarray(normal, dtype=float)
    q = inverse(np.asarray(base_pose, dtype=float), p, robot)
    return np.clip(q, robot.joint_lower, robot.joint_upper)


def release_distance(base_yaw: float, q: Sequence[float], normal: Sequence[float], force: float,
                     robot: RobotParams) -> float:
    """Normal travel [m] that unloads the pad pressing with ``force`` [N] at boom joints ``q``.

    ``F / k_eq`` with ``k_eq`` the boom (yaw and pitch springs through the rigid boom's Jacobian)
    and the pad in series along the face ``normal`` (:func:`control.stiffness.task_stiffness`),
    ``base_yaw`` [rad] the stance heading.
    """
    jac = rrp_tip_jacobian(float(base_yaw) + float(q[0]), float(q[1]), float(q[2]))
    k_eq = task_stiffness(jac, robot.yaw_stiffness, robot.pitch_stiffness, np.asarray(normal, dtype=float),
                          robot.pad_stiffness)
    return float(force) / float(k_eq)


def stroke_time(length: float, speed: float, release: float = 0.0) -> float:
    """Time [s] of one stroke: approach, settle, sweep of ``length`` [m] at ``speed`` [m/s], lift-off
    (``release`` [m] of :func:`release_distance` plus the standoff)."""
    return (APPROACH_STANDOFF / APPROACH_SPEED + SETTLE_TIME + length / speed
            + (release + APPROACH_STANDOFF) / LIFT_SPEED)


def stance_times(
    strokes: Sequence[tuple], robot: RobotParams, base_pose=None, site=None, first_deploy: bool = False
) -> tuple[float, float]:
    """``(sweep, deploy_and_stow)`` times [s] of one stance.

    Args:
        strokes: in execution order, ``(length [m], speed [m/s], q_start, q_end[, release [m]
            [, standoff_start, standoff_end]])`` with ``release`` the :func:`release_distance` at
            ``q_end`` (0 when left out) and the standoffs the :func:`standoff_joints` before the
            approach and after the lift-off (``q_start``/``q_end`` when left out).
        robot: for the joint rate limits and the stowed extension.
        base_pose: the stance ``(x, y, yaw)``; with ``site``, every boom move is the clear one the
            runner makes (:func:`planner.boompath.boom_waypoints`, between the standoffs' servo joints).
        site: the collision model (:class:`planner.clearance.SiteModel`) or the scenario.
        first_deploy: this stance has the mission's first deploy: with ``site``, when a boom twice as
            compliant could not follow it clear, the look at the sag on the way
            (:func:`planner.deploylook.look_prefix`) is counted (one look, and the extra stop when
            the look is taken between two waypoints).
    """
    if not strokes:
        return 0.0, 0.0
    sweep = 0.0
    for row in strokes:
        length, speed, q0 = row[0], row[1], row[2]
        release = float(row[4]) if len(row) > 4 else 0.0
        sweep += stroke_time(length, speed, release) + align_time(robot, float(q0[2]))
    first, last = strokes[0], strokes[-1]
    q_deploy = first[5] if len(first) > 5 else first[2]
    q_stow_from = last[6] if len(last) > 6 else last[3]
    stow = stow_q(robot)
    if base_pose is None or site is None:
        for i in range(1, len(strokes)):
            sweep += boom_move_time(strokes[i - 1][3], strokes[i][2], robot)
        deploy = path_time(stow, [np.asarray(q_deploy, dtype=float)], robot)
        return sweep, deploy + stow_time(q_stow_from, robot)
    from planner.boompath import moves_waypoints, site_model
    from planner.boomshape import air_servo

    model = site_model(site)
    g = float(model.scenario.site.gravity)

    def servo(q):  # the runner's aim: the sag model's servo joints, clipped to the limits
        return np.clip(air_servo(np.asarray(q, dtype=float), robot, g), robot.joint_lower, robot.joint_upper)

    ends = [(servo(r[5] if len(r) > 5 else r[2]), servo(r[6] if len(r) > 6 else r[3])) for r in strokes]
    legs = [(stow, ends[0][0])] + [(ends[i - 1][1], ends[i][0]) for i in range(1, len(ends))]
    paths = moves_waypoints(model, base_pose, legs)
    deploy = path_time(stow, paths[0], robot)
    if first_deploy:
        from planner.deploylook import look_prefix

        prefix = look_prefix(base_pose, stow, paths[0], model.scenario)
        if prefix is not None:
            whole = np.array_equal(prefix[-1], paths[0][len(prefix) - 1])
            stops = paths[0] if whole else [prefix[-1], *paths[0]]
            deploy = path_time(stow, stops, robot) + align_time(robot, float(prefix[-1][2]))
    for (qa, _), wp in zip(legs[1:], paths[1:], strict=True):
        sweep += path_time(qa, wp, robot)
    return sweep, deploy + stow_time(ends[-1][1], robot, base_pose, model)
