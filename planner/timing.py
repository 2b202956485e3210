r"""Time model of a plan: how long strokes, transitions and drives take.

All constants sit here, in one place, so that the mission runner's phase
parameters can be aligned with them (the simulated mission time is meant to
come within 10 % of :func:`plan_times`).

Per stroke (part of ``sweep_time``):

- approach: the pad starts :data:`APPROACH_STANDOFF` off the face and
  closes in along the face normal at :data:`APPROACH_SPEED` until contact;
- settle: :data:`SETTLE_TIME` dwell while the force settles on ``F_d``;
- sweep: stroke length / ``mission.sweep_speed``;
- lift-off: back to the standoff at :data:`LIFT_SPEED`.

Between two strokes of the same stance (part of ``sweep_time``): the boom
moves from the end of one to the start of the next at the joint rate limits,
all joints together, so the slowest joint sets the time
(:func:`boom_move_time`), plus :data:`MOVE_OVERHEAD`.

Per stance (part of ``mission_time`` only): deploy from the stowed boom
:data:`STOW_Q` to the first stroke, stow after the last one, same joint-rate
model.

Drives: ``drive_time = Σ length / robot.max_speed``.
``mission_time = drive_time + sweep_time + Σ (deploy + stow)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.params import RobotParams

#: distance of the pad from the face before approach and after lift-off [m]
APPROACH_STANDOFF = 0.10
#: approach speed along the face normal until contact is detected [m/s]
APPROACH_SPEED = 0.02
#: dwell in contact while the normal force settles before the sweep starts [s]
SETTLE_TIME = 2.0
#: retreat speed from the face after a stroke [m/s]
LIFT_SPEED = 0.05
#: fixed cost of each boom move between strokes (acceleration, settling) [s]
MOVE_OVERHEAD = 1.0
#: boom pose while driving: yaw 0, pitch 0, extension at its lower limit (filled in per robot)
STOW_Q = (0.0, 0.0, None)


def stow_q(robot: RobotParams) -> np.ndarray:
    """The stowed boom joints ``[yaw, pitch, ext]`` [rad, rad, m]."""
    return np.array([STOW_Q[0], STOW_Q[1], robot.extension_limits[0]])


def boom_move_time(q_from: Sequence[float], q_to: Sequence[float], robot: RobotParams) -> float:
    """Time [s] of a coordinated joint move at the joint rate limits (slowest joint), plus overhead."""
    dq = np.abs(np.asarray(q_to, dtype=float) - np.asarray(q_from, dtype=float))
    return float(np.max(dq / np.asarray(robot.joint_rates, dtype=float))) + MOVE_OVERHEAD


def stroke_time(length: float, speed: float) -> float:
    """Time [s] of one stroke: approach, settle, sweep of ``length`` [m] at ``speed`` [m/s], lift-off."""
    return (APPROACH_STANDOFF / APPROACH_SPEED + SETTLE_TIME + length / speed
            + APPROACH_STANDOFF / LIFT_SPEED)


def stance_times(strokes: list[tuple[float, float, Sequence[float], Sequence[float]]],
                 robot: RobotParams) -> tuple[float, float]:
    """``(sweep, deploy_and_stow)`` times [s] of one stance.

    Args:
        strokes: in execution order, ``(length [m], speed [m/s], q_start, q_end)``.
        robot: for the joint rate limits and the stowed extension.
    """
    if not strokes:
        return 0.0, 0.0
    sweep = 0.0
    for i, (length, speed, q0, _q1) in enumerate(strokes):
        sweep += stroke_time(length, speed)
        if i > 0:
            sweep += boom_move_time(strokes[i - 1][3], q0, robot)
    stow = stow_q(robot)
    deploy = boom_move_time(stow, strokes[0][2], robot) + boom_move_time(strokes[-1][3], stow, robot)
    return sweep, deploy
