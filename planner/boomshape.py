r"""Where the compliant boom and its pad actually are, in the air and on a face (vectorised).

The boom's compliance is lumped at the pivot (:mod:`wbc.deflection`): the encoders read the servo
angles, the boom itself is a straight line from the pivot to the pad at the deflected angles. In
the air (no contact force) only gravity loads it, and only about the pitch axis: with
:math:`A(e) = \rho e^2/2 + m_t e` the statics :math:`k_\theta\,\delta = -g A(e) \cos(\theta_s + \delta)`
give the sag :math:`\delta < 0` of the pitch, the yaw does not deflect. So

- the servo pitch that holds the boom at an actual pitch :math:`\theta` is, in closed form,
  :math:`\theta_s = \theta + g A(e) \cos\theta / k_\theta` (:func:`air_servo`, what the runner's
  aim computes with its sag model);
- the actual pitch of servo pitch :math:`\theta_s` solves the statics by Newton's method
  (:func:`air_actual`, vectorised; the same equation as :func:`wbc.deflection.deflect` at zero force).

On a face the pad sits where the plan puts it (the stroke point): the deflected boom is the straight
segment from the pivot to it, whatever the force. The pad is a square of ``pad_width``: on a face it
is seated in the face plane, its sides along the face's ``u`` and ``v`` (:func:`seated_pad`); in the
air it is held square to the boom at the tip, its sides along the boom's horizontal lateral and its
"up" direction, as the plant's pad box is (:func:`air_pad`).
"""

from __future__ import annotations

import numpy as np

from wbc.kinematics import pivot_position
from wbc.params import RobotParams

#: Newton iterations of :func:`air_actual` (quadratic convergence: 8 are far more than enough)
NEWTON_ITERATIONS = 8
#: :func:`air_holds` asks the pitch spring for this fraction of its stiffness against the gravity slope
HOLD_SPARE = 0.75
#: the sag is bounded by this [rad] (:data:`wbc.deflection.MAX_DEFLECTION`: beyond, the boom has collapsed)
MAX_SAG = 0.785


def _moment(robot: RobotParams, ext):
    """:math:`A(e) = \\rho e^2 / 2 + m_t e` [kg m]."""
    ext = np.asarray(ext, dtype=float)
    return 0.5 * robot.linear_density * ext * ext + robot.tip_mass * ext


def air_servo(q_actual: np.ndarray, robot: RobotParams, gravity: float) -> np.ndarray:
    """Servo joints (..., 3) that hold the boom, in the air, at actual joints ``q_actual`` (..., 3)."""
    q = np.array(q_actual, dtype=float)
    q[..., 1] = q[..., 1] + gravity * _moment(robot, q[..., 2]) * np.cos(q[..., 1]) / robot.pitch_stiffness
    return q


def air_actual(q_servo: np.ndarray, robot: RobotParams, gravity: float) -> np.ndarray:
    """Actual boom joints (..., 3) of servo joints ``q_servo`` (..., 3), in the air (gravity sag)."""
    q = np.array(q_servo, dtype=float)
    th_s = q[..., 1]
    ga = gravity * _moment(robot, q[..., 2])
    k = robot.pitch_stiffness
    d = -ga * np.cos(th_s) / k  # first guess: the sag at the servo angle
    for _ in range(NEWTON_ITERATIONS):
        th = th_s + d
        f = k * d + ga * np.cos(th)
        df = k - ga * np.sin(th)
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.clip(d - f / df, -MAX_SAG, MAX_SAG)  # a boom too soft for its weight folds: bounded
    q[..., 1] = th_s + d
    return q


def air_holds(q_actual: np.ndarray, robot: RobotParams, gravity: float, reserve: float = 0.0,
              slack: float = 0.01) -> np.ndarray:
    r"""(...,) bool: the servos can hold the boom still in the air at actual joints ``q_actual`` (..., 3).

    The equilibrium is stable (the pitch spring is stiffer than the gravity torque's slope,
    :math:`k_\theta > g A(e) \sin\theta` with a quarter to spare) and its servo pitch
    (:func:`air_servo`) is inside the pitch limits, ``reserve`` [rad] inside them; a servo clipped at
    a limit (as the runner clips its aim) by so little that the pad stays within ``slack`` [m] of
    where it is meant to be counts as inside. A boom too long or too soft for its weight at that pitch
    (Earth gravity and a 10 m boom) fails.
    """
    q = np.asarray(q_actual, dtype=float)
    ga = gravity * _moment(robot, q[..., 2])
    stable = robot.pitch_stiffness * HOLD_SPARE > ga * np.maximum(np.sin(q[..., 1]), 0.0)
    servo = q[..., 1] + ga * np.cos(q[..., 1]) / robot.pitch_stiffness
    lo, hi = robot.pitch_limits
    give = slack / np.maximum(q[..., 2], 1e-6)
    return stable & (servo >= lo + reserve - give) & (servo <= hi - reserve + give)


def boom_axes(base_yaw, q: np.ndarray):
    """Unit vectors (..., 3): along the boom, its horizontal lateral (left), its "up" (along x up)."""
    q = np.asarray(q, dtype=float)
    psi = np.asarray(base_yaw, dtype=float) + q[..., 0]
    th = q[..., 1]
    cp, sp, ct, st = np.cos(psi), np.sin(psi), np.cos(th), np.sin(th)
    along = np.stack([ct * cp, ct * sp, st], axis=-1)
    lateral = np.stack([-sp, cp, np.zeros_like(sp)], axis=-1)
    up = np.stack([-st * cp, -st * sp, ct], axis=-1)
    return along, lateral, up


def boom_points(base: np.ndarray, q_actual: np.ndarray, robot: RobotParams):
    """Pivot and pad centre (..., 3) [m] of base poses ``(x, y, yaw)`` and actual joints."""
    base = np.asarray(base, dtype=float)
    q = np.asarray(q_actual, dtype=float)
    along, _, _ = boom_axes(base[..., 2], q)
    piv = pivot_position(base, robot)
    piv = np.broadcast_to(piv, np.broadcast_shapes(piv.shape, along.shape))
    return piv, piv + q[..., 2:3] * along


def air_pad(base: np.ndarray, q_actual: np.ndarray, robot: RobotParams) -> np.ndarray:
    """Corners (..., 4, 3) [m] of the pad square held square to the boom at the tip, in the air."""
    base = np.asarray(base, dtype=float)
    q = np.asarray(q_actual, dtype=float)
    _, tip = boom_points(base, q, robot)
    _, lat, up = boom_axes(base[..., 2], q)
    h = 0.5 * robot.pad_width
    signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    return (tip[..., None, :] + h * signs[:, 0, None] * lat[..., None, :]
            + h * signs[:, 1, None] * up[..., None, :])


def seated_pad(points: np.ndarray, u: np.ndarray, v: np.ndarray, pad_width: float) -> np.ndarray:
    """Corners (..., 4, 3) [m] of the pad seated on a face at ``points`` (..., 3), sides along u, v."""
    h = 0.5 * float(pad_width)
    p = np.asarray(points, dtype=float)
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    return p[..., None, :] + h * (signs[:, 0, None] * u + signs[:, 1, None] * v)


__all__ = ["air_actual", "air_holds", "air_pad", "air_servo", "boom_axes", "boom_points", "seated_pad"]
