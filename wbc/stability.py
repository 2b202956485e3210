r"""Static centre-of-pressure stability model of ``spec/plan.md``.

Gravity ``g`` acts on the rover mass at ``robot.com``, on the deployed boom
(``linear_density * extension`` at half the extension along the boom axis)
and on ``tip_mass`` at the pad; the face pushes on the pad with ``f``. On
flat ground, in the base frame:

.. math::
    c_x = \frac{g \sum m_i x_i + z_e f_x - x_e f_z}{g \sum m_i - f_z},\qquad
    c_y = \frac{g \sum m_i y_i + z_e f_y - y_e f_z}{g \sum m_i - f_z}

The margin is the signed distance from ``c`` to the nearest edge of the
support rectangle ``±wheelbase/2 × ±track/2`` (positive inside). This is
the one implementation shared by the planner, the controller and the tests;
the controller's deflected-boom model (:mod:`wbc.deflection`) may only be
more conservative.
"""

from __future__ import annotations

import numpy as np

from wbc.params import RobotParams


def _boom_points_base(q: np.ndarray, robot: RobotParams) -> tuple[np.ndarray, np.ndarray]:
    """Boom mid-point and pad point in the base frame [m], shape ``(..., 3)``."""
    q = np.asarray(q, dtype=float)
    yaw, pitch, ext = q[..., 0], q[..., 1], q[..., 2]
    cp = np.cos(pitch)
    d = np.stack([cp * np.cos(yaw), cp * np.sin(yaw), np.sin(pitch)], axis=-1)
    mount = np.asarray(robot.mount, dtype=float)
    return mount + 0.5 * ext[..., None] * d, mount + ext[..., None] * d


def total_mass(q: np.ndarray, robot: RobotParams) -> np.ndarray:
    """Rover + deployed boom + tip mass [kg]."""
    ext = np.asarray(q, dtype=float)[..., 2]
    return robot.mass + robot.linear_density * ext + robot.tip_mass


def centre_of_pressure(
    q: np.ndarray,
    force_base: np.ndarray,
    robot: RobotParams,
    gravity: float,
    pad_base: np.ndarray | None = None,
) -> np.ndarray:
    """Centre of pressure ``(c_x, c_y)`` in the base frame [m].

    Args:
        q: boom joints ``[yaw, pitch, extension]`` (..., 3).
        force_base: force of the face on the pad, base frame [N] (..., 3).
        robot: robot settings.
        gravity: [m/s^2].
        pad_base: pad point in the base frame [m]; defaults to the rigid
            forward kinematics of ``q`` (a deflected model passes its own).

    Returns ``nan`` where the contact force lifts the rover off the ground.
    """
    q = np.asarray(q, dtype=float)
    f = np.asarray(force_base, dtype=float)
    mid, pad = _boom_points_base(q, robot)
    if pad_base is not None:
        pad = np.asarray(pad_base, dtype=float)
    m_boom = robot.linear_density * q[..., 2]
    m_all = robot.mass + m_boom + robot.tip_mass
    com = np.asarray(robot.com, dtype=float)
    mx = robot.mass * com[0] + m_boom * mid[..., 0] + robot.tip_mass * pad[..., 0]
    my = robot.mass * com[1] + m_boom * mid[..., 1] + robot.tip_mass * pad[..., 1]
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    xe, ye, ze = pad[..., 0], pad[..., 1], pad[..., 2]
    den = gravity * m_all - fz
    with np.errstate(divide="ignore", invalid="ignore"):
        cx = np.where(den > 0, (gravity * mx + ze * fx - xe * fz) / den, np.nan)
        cy = np.where(den > 0, (gravity * my + ze * fy - ye * fz) / den, np.nan)
    return np.stack([cx, cy], axis=-1)


def support_margin(cop: np.ndarray, robot: RobotParams) -> np.ndarray:
    """Signed distance [m] from ``cop`` to the nearest edge of the support rectangle.

    Positive inside. Outside it is minus the Euclidean distance to the
    rectangle; ``nan`` (lift-off) maps to ``-inf``.
    """
    cop = np.asarray(cop, dtype=float)
    hx, hy = 0.5 * robot.wheelbase, 0.5 * robot.track
    dx = np.abs(cop[..., 0]) - hx
    dy = np.abs(cop[..., 1]) - hy
    inside = -np.maximum(dx, dy)
    outside = -np.hypot(np.maximum(dx, 0.0), np.maximum(dy, 0.0))
    m = np.where((dx <= 0) & (dy <= 0), inside, outside)
    return np.where(np.isnan(m), -np.inf, m)


def force_to_base(force_world: np.ndarray, base_yaw: np.ndarray) -> np.ndarray:
    """Rotate a site-frame vector into the base frame (yaw only, flat ground)."""
    f = np.asarray(force_world, dtype=float)
    c, s = np.cos(base_yaw), np.sin(base_yaw)
    return np.stack([c * f[..., 0] + s * f[..., 1], -s * f[..., 0] + c * f[..., 1], f[..., 2]], axis=-1)


def stability_margin(
    base_yaw: np.ndarray,
    q: np.ndarray,
    normal_world: np.ndarray,
    force: float,
    robot: RobotParams,
    gravity: float,
) -> np.ndarray:
    """Margin [m] of the spec's static model with the face pushing ``force * n`` on the pad.

    Args:
        base_yaw: base heading [rad].
        q: boom joints (..., 3).
        normal_world: the face's outward normal in the site frame (..., 3).
        force: contact force magnitude [N] (0 for the boom's own weight only).
    """
    f_base = force_to_base(force * np.asarray(normal_world, dtype=float), base_yaw)
    return support_margin(centre_of_pressure(q, f_base, robot, gravity), robot)
