r"""Boom moves that keep the pad clear of the panels: direct, or around by a yaw detour.

The runner moves the boom along straight lines in joint space (:class:`sim.motion.JointMove`).
Such a line can sweep the pad through a face it is not meant to touch: on the benchtop, stowing
from the top of the board (pitch 1.2 rad) to the level boom at 0.3 m of extension crosses the
board's lower edge, and the deploy crosses it back. :func:`boom_waypoints` checks the pad's path
against every face near the rover and, when the line is blocked, tries detours that turn the boom
aside first (yaw at the current pitch), change pitch there and turn back, in order of the turn's
size. The same waypoints drive the runner and the planner's time model (:mod:`planner.timing`).

Clearance: the pad centre may not come within the face rectangle grown by half the pad width plus
:data:`CLEARANCE` (the region where the plant's contact law would start a contact) at a signed
distance to the face plane between ``-DEPTH`` (behind it) and :data:`CLEARANCE` (in front of it).
The boom's sag is not modelled here (it is a few centimetres where moves happen, the margin takes
it); the end points themselves are not checked: they are the plan's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from wbc.kinematics import forward
from wbc.params import RobotParams

#: extra clearance of the pad around a face's contact region [m]
CLEARANCE = 0.03
#: depth behind a face plane that counts as inside the panel [m]
DEPTH = 0.25
#: joint-space samples per radian (or metre) of the largest joint change, at least :data:`MIN_SAMPLES`
SAMPLES_PER_UNIT = 60
MIN_SAMPLES = 8
#: yaw detours tried, in this order [rad]
DETOURS = (0.5, -0.5, 1.0, -1.0, 1.5, -1.5)


def boom_reach_radius(robot: RobotParams, largest_panel: float) -> float:
    """Ground distance [m] from the base within which a panel centre can be near the pad: the
    mount offset, the longest extension and half the diagonal of a panel of ``largest_panel`` [m]
    on a side, plus the clearance."""
    return (float(np.linalg.norm(robot.mount)) + float(robot.extension_limits[1])
            + largest_panel / math.sqrt(2.0) + 0.5 * robot.pad_width + CLEARANCE)


class FaceSet:
    """The faces near one base pose, as arrays for vectorised clearance checks.

    Args:
        base_pose: ``(x, y, yaw)`` [m, m, rad].
        panels: the scenario's panels (:class:`planner.field.Panel`).
        robot: for the boom's reach and the pad width.
    """

    def __init__(self, base_pose: Sequence[float], panels, robot: RobotParams) -> None:
        self.base = np.asarray(base_pose, dtype=float)
        self.robot = robot
        panels = list(panels)
        reach = boom_reach_radius(robot, max((max(p.width, p.height) for p in panels), default=0.0))
        near = [
            p for p in panels
            if float(np.hypot(p.center[0] - self.base[0], p.center[1] - self.base[1])) <= reach
        ]
        grow = 0.5 * robot.pad_width + CLEARANCE
        self.center = np.array([p.center for p in near], dtype=float).reshape(-1, 3)
        self.n = np.array([p.normal for p in near], dtype=float).reshape(-1, 3)
        self.u = np.array([p.u for p in near], dtype=float).reshape(-1, 3)
        self.v = np.array([p.v for p in near], dtype=float).reshape(-1, 3)
        self.hw = np.array([0.5 * p.width + grow for p in near], dtype=float)
        self.hh = np.array([0.5 * p.height + grow for p in near], dtype=float)
        self.ids = [p.id for p in near]

    def blocked(self, points: np.ndarray) -> np.ndarray:
        """``(K,)`` bool: pad centre ``points`` (K, 3) in some face's keep-clear region."""
        if len(self.ids) == 0:
            return np.zeros(len(points), dtype=bool)
        d = points[:, None, :] - self.center[None, :, :]  # (K, P, 3)
        dist = np.einsum("kpi,pi->kp", d, self.n)
        inside = (np.abs(np.einsum("kpi,pi->kp", d, self.u)) <= self.hw) & (
            np.abs(np.einsum("kpi,pi->kp", d, self.v)) <= self.hh
        )
        return np.any(inside & (dist > -DEPTH) & (dist < CLEARANCE), axis=1)

    def segment_clear(
        self, q_a: Sequence[float], q_b: Sequence[float], check_start: bool = False, check_end: bool = False
    ) -> bool:
        """The straight joint-space move ``q_a → q_b`` keeps the pad clear (its end points only
        when asked: the plan's own points are where the pad is meant to be)."""
        qa, qb = np.asarray(q_a, dtype=float), np.asarray(q_b, dtype=float)
        steps = max(MIN_SAMPLES, int(np.ceil(SAMPLES_PER_UNIT * float(np.max(np.abs(qb - qa))))))
        s = np.linspace(0.0, 1.0, steps + 1)
        s = s[(0 if check_start else 1) : (len(s) if check_end else len(s) - 1)]
        q = qa[None, :] + s[:, None] * (qb - qa)[None, :]
        pts = forward(np.broadcast_to(self.base, (len(q), 3)), q, self.robot)
        return not bool(np.any(self.blocked(pts)))


def boom_waypoints(
    base_pose: Sequence[float], q_from: Sequence[float], q_to: Sequence[float], panels, robot: RobotParams
) -> list[np.ndarray]:
    """Joint waypoints from ``q_from`` to ``q_to`` (``q_to`` last, ``q_from`` not included).

    The direct line when it is clear; else the first clear detour of :data:`DETOURS`: turn by
    ``dy`` at the start pitch and extension, move pitch and extension to the target's at that
    yaw, turn back onto the target. When nothing is clear, the direct line (the runner's force
    monitor then stops the move on contact).
    """
    qa, qb = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    faces = FaceSet(base_pose, panels, robot)
    if faces.segment_clear(qa, qb):
        return [qb]
    lo, hi = float(robot.joint_lower[0]), float(robot.joint_upper[0])
    for dy in DETOURS:
        w1 = np.array([qa[0] + dy, qa[1], qa[2]])
        w2 = np.array([qb[0] + dy, qb[1], qb[2]])
        if not (lo <= w1[0] <= hi and lo <= w2[0] <= hi):
            continue
        if (
            faces.segment_clear(qa, w1, check_end=True)
            and faces.segment_clear(w1, w2)
            and faces.segment_clear(w2, qb, check_start=True)
        ):
            return [w1, w2, qb]
    return [qb]
