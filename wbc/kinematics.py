r"""Closed-form kinematics of the RRP boom on a planar base.

Base pose ``(x, y, yaw)`` on flat ground (site frame, ``z`` up). The boom
pivot sits at ``robot.mount`` in the base frame. Joints ``q = [yaw, pitch,
extension]``: boom yaw relative to the base heading [rad], elevation above
horizontal [rad], pivot-to-pad distance [m]. The pad point is

.. math::
    p = p_{pivot} + e\,(\cos\theta\cos\psi,\ \cos\theta\sin\psi,\ \sin\theta),
    \qquad \psi = \text{base yaw} + q_{yaw}.

Every function takes arrays and broadcasts over leading dimensions, so the
planner can evaluate thousands of points at once.
"""

from __future__ import annotations

import numpy as np

from wbc.params import RobotParams


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Wrap angles to ``[-pi, pi)`` [rad]."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def pivot_position(base_pose: np.ndarray, robot: RobotParams) -> np.ndarray:
    """Boom pivot in the site frame [m], shape ``(..., 3)``."""
    base_pose = np.asarray(base_pose, dtype=float)
    x, y, yaw = base_pose[..., 0], base_pose[..., 1], base_pose[..., 2]
    mx, my, mz = robot.mount
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([x + c * mx - s * my, y + s * mx + c * my, np.broadcast_to(mz, x.shape)], axis=-1)


def boom_direction(base_yaw: np.ndarray, q_yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """Unit vector along the boom in the site frame, shape ``(..., 3)``."""
    psi = np.asarray(base_yaw, dtype=float) + np.asarray(q_yaw, dtype=float)
    pitch = np.asarray(pitch, dtype=float)
    cp = np.cos(pitch)
    return np.stack(np.broadcast_arrays(cp * np.cos(psi), cp * np.sin(psi), np.sin(pitch)), axis=-1)


def forward(base_pose: np.ndarray, q: np.ndarray, robot: RobotParams) -> np.ndarray:
    """Pad contact point in the site frame [m] for joints ``q = [yaw, pitch, ext]``."""
    base_pose = np.asarray(base_pose, dtype=float)
    q = np.asarray(q, dtype=float)
    d = boom_direction(base_pose[..., 2], q[..., 0], q[..., 1])
    return pivot_position(base_pose, robot) + q[..., 2:3] * d


def inverse(base_pose: np.ndarray, point: np.ndarray, robot: RobotParams) -> np.ndarray:
    """Joints ``[yaw, pitch, extension]`` that put the pad on ``point`` (site frame).

    The RRP boom has one solution with positive extension and the yaw wrapped
    to ``[-pi, pi)``; whether it lies inside the joint limits is checked by
    :func:`within_limits`. A point exactly on the pivot has no defined
    direction: yaw and pitch are returned as 0.
    """
    base_pose = np.asarray(base_pose, dtype=float)
    r = np.asarray(point, dtype=float) - pivot_position(base_pose, robot)
    horiz = np.hypot(r[..., 0], r[..., 1])
    ext = np.sqrt(horiz**2 + r[..., 2] ** 2)
    pitch = np.arctan2(r[..., 2], horiz)
    yaw = wrap_angle(np.arctan2(r[..., 1], r[..., 0]) - base_pose[..., 2])
    return np.stack(np.broadcast_arrays(yaw, pitch, ext), axis=-1)


def within_limits(q: np.ndarray, robot: RobotParams, tol: float = 1e-9) -> np.ndarray:
    """True where every joint of ``q`` lies inside its limits (inclusive, ``tol``)."""
    q = np.asarray(q, dtype=float)
    lo = np.asarray(robot.joint_lower)
    hi = np.asarray(robot.joint_upper)
    return np.all((q >= lo - tol) & (q <= hi + tol), axis=-1)


def alignment_angle(base_pose: np.ndarray, q: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Angle [rad] between the boom axis and the face's inward normal ``-n``."""
    base_pose = np.asarray(base_pose, dtype=float)
    q = np.asarray(q, dtype=float)
    d = boom_direction(base_pose[..., 2], q[..., 0], q[..., 1])
    cosang = -np.sum(d * np.asarray(normal, dtype=float), axis=-1)
    return np.arccos(np.clip(cosang, -1.0, 1.0))
