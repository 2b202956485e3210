r"""Controller-side motion helpers of the mission runner (they see only sensor values).

* :func:`boom_jacobian`: the 3×3 Jacobian of the RRP pad point w.r.t. the boom
  joints ``[yaw, pitch, ext]`` in the site frame.
* :class:`SagModel`: the nominal static deflection of the compliant boom
  (:func:`wbc.deflection.deflect`, the robot the controller *assumes*), used
  to aim the servos so that the sagging boom puts the pad where it is wanted.
* :func:`task_to_joint_rates`: resolved-rate mapping of a site-frame pad
  velocity to boom joint rates, scaled uniformly into the rate limits.
* :class:`JointMove`: a coordinated joint move with trapezoidal speed
  profile at the joint rate limits.
* :class:`PathFollower`: pure pursuit of a plan's drive path (forward and
  reverse segments split at cusps), then a turn in place onto the final yaw.
"""

from __future__ import annotations

import math

import numpy as np

from planner.timing import boom_period  # noqa: F401  (re-exported: one model for runner and planner)
from wbc.deflection import deflect
from wbc.kinematics import wrap_angle
from wbc.params import RobotParams


def boom_jacobian(base_yaw: float, q: np.ndarray) -> np.ndarray:
    """``∂pad/∂[yaw, pitch, ext]`` (3, 3) in the site frame at boom joints ``q``."""
    psi = base_yaw + q[0]
    th, e = q[1], q[2]
    cp, sp, ct, st = math.cos(psi), math.sin(psi), math.cos(th), math.sin(th)
    return np.array(
        [
            [-e * ct * sp, -e * st * cp, ct * cp],
            [e * ct * cp, -e * st * sp, ct * sp],
            [0.0, e * ct, st],
        ]
    )


class SagModel:
    """Nominal boom deflection ``δ(q_servo, f)`` under gravity and a contact force.

    Args:
        robot: the robot the controller assumes (nominal stiffnesses).
        gravity: the site gravity the controller assumes [m/s^2].
    """

    def __init__(self, robot: RobotParams, gravity: float) -> None:
        self.robot = robot
        self.gravity = gravity
        self._warm: tuple[float, float] | None = None

    def delta(self, base_yaw: float, q: np.ndarray, force_world=None) -> np.ndarray:
        """``(δ_yaw, δ_pitch)`` [rad]; zeros when the statics do not converge."""
        f = np.zeros(3) if force_world is None else np.asarray(force_world, dtype=float)
        return np.array(self._delta_pair(base_yaw, np.asarray(q, dtype=float), f))

    def _delta_pair(self, base_yaw: float, q, f: np.ndarray) -> tuple[float, float]:
        """:meth:`delta` as two floats, from servo joints ``q`` (3 numbers) and the force array ``f``."""
        d = deflect(base_yaw, q, f, self.robot, self.gravity, delta0=self._warm)
        if not d.converged:
            self._warm = None
            return 0.0, 0.0
        self._warm = d.delta
        return d.delta

    def actual(self, base_yaw: float, q: np.ndarray, force_world=None) -> np.ndarray:
        """Deflected boom joints ``q + [δ_yaw, δ_pitch, 0]``."""
        d = self.delta(base_yaw, q, force_world)
        return np.array([q[0] + d[0], q[1] + d[1], q[2]])

    def effective_jacobian(self, base_yaw: float, q: np.ndarray, force_world=None, h: float = 1e-4):
        """``(J_eff, q_actual)``: pad velocity per servo rate, the sag's own variation included.

        ``J_eff = J(q_a) (I + ∂δ/∂q_s)`` with ``q_a = q_s + δ(q_s)``; ``∂δ/∂q_s`` by central
        differences of the statics (the sag grows with extension and changes with pitch). (Plain floats
        for the steps and the differences: the same operations as on the arrays, elementwise.)
        """
        q = np.asarray(q, dtype=float)
        f = np.zeros(3) if force_world is None else np.asarray(force_world, dtype=float)
        d0y, d0p = self._delta_pair(base_yaw, q, f)
        warm = self._warm
        q0, q1, q2 = q.tolist()
        h2 = 2 * h
        cols = []  # column j of ∂δ/∂q_s: (∂δ_yaw/∂q_j, ∂δ_pitch/∂q_j)
        for s0, s1, s2 in ((h, 0.0, 0.0), (0.0, h, 0.0), (0.0, 0.0, h)):
            self._warm = warm
            yp, pp = self._delta_pair(base_yaw, (q0 + s0, q1 + s1, q2 + s2), f)
            self._warm = warm
            ym, pm = self._delta_pair(base_yaw, (q0 - s0, q1 - s1, q2 - s2), f)
            cols.append(((yp - ym) / h2, (pp - pm) / h2))
        self._warm = warm
        q_a = np.array([q0 + d0y, q1 + d0p, q2])
        (a0, b0), (a1, b1), (a2, b2) = cols
        chain = np.array([[1.0 + a0, 0.0 + a1, 0.0 + a2], [0.0 + b0, 1.0 + b1, 0.0 + b2], [0.0, 0.0, 1.0]])
        return boom_jacobian(base_yaw, q_a) @ chain, q_a

    def servo_for(
        self, base_yaw: float, q_actual: np.ndarray, force_world=None, iters: int = 6
    ) -> np.ndarray:
        """Servo joints whose deflected boom sits at ``q_actual`` (fixed point ``q_s = q_a − δ(q_s)``)."""
        q_a = np.asarray(q_actual, dtype=float)
        q_s = q_a.copy()
        for _ in range(iters):
            d = self.delta(base_yaw, q_s, force_world)
            q_s = np.array([q_a[0] - d[0], q_a[1] - d[1], q_a[2]])
        return q_s


def task_to_joint_rates(
    jac: np.ndarray, v_world: np.ndarray, rates: np.ndarray, damping: float = 1e-6
) -> tuple[np.ndarray, float]:
    """Joint rates realising the pad velocity ``v_world`` [m/s], scaled into ``|q̇_i| <= rates_i``.

    Uses the inverse of ``jac`` (damped near singular configurations).

    Returns:
        ``(q̇, scale)`` with ``scale <= 1`` the uniform scaling applied.
    """
    qd = _solve3(jac, v_world, damping)
    ratio = max(abs(qd[0]) / rates[0], abs(qd[1]) / rates[1], abs(qd[2]) / rates[2])
    scale = 1.0 if ratio <= 1.0 else 1.0 / ratio
    return qd * scale, scale


def inverse_jacobian(jac: np.ndarray, damping: float = 1e-6) -> np.ndarray:
    """``J⁻¹`` (3, 3), or the damped pseudo-inverse ``Jᵀ (J Jᵀ + λ I)⁻¹`` near a singularity."""
    det = float(np.linalg.det(jac))
    if abs(det) > 1e-6:
        return np.linalg.inv(jac)
    return jac.T @ np.linalg.inv(jac @ jac.T + damping * np.eye(3))


def _solve3(jac: np.ndarray, v: np.ndarray, damping: float) -> np.ndarray:
    return inverse_jacobian(jac, damping) @ v


class JointMove:
    """Coordinated move ``q0 → q1``: every joint on a trapezoid of the same duration.

    The slowest joint at its rate limit sets the cruise speed. The speed ramps
    up over ``accel_time`` and down over ``decel_time``; a ramp that lasts one
    period of the boom's bending mode leaves no residual vibration of that mode
    (the ramp's spectrum has a zero there), see :func:`boom_period`.
    """

    def __init__(
        self, t0: float, q0, q1, rates, accel_time: float = 0.5, decel_time: float | None = None
    ) -> None:
        self.t0 = float(t0)
        self.q0 = np.asarray(q0, dtype=float)
        self.dq = np.asarray(q1, dtype=float) - self.q0
        rates = np.asarray(rates, dtype=float)
        cruise = float(np.max(np.abs(self.dq) / rates))
        ta = float(accel_time)
        td = ta if decel_time is None else float(decel_time)
        if cruise <= 0:
            ta = td = 0.0
        self.ta, self.td = ta, td
        # speed profile: ramp up over ta, plateau of c, ramp down over td; its area
        # v_peak (c + (ta + td) / 2) = dq. At the rate limits the plateau is c = cruise - (ta + td) / 2;
        # a move shorter than its two half ramps has no plateau and a lower peak speed (the ramps
        # keep their durations: each of them is what leaves the bending mode at rest)
        plateau = max(cruise - 0.5 * (ta + td), 0.0)
        self.duration = ta + plateau + td if cruise > 0 else 0.0
        span = plateau + 0.5 * (ta + td)
        self.v_peak = self.dq / span if cruise > 0 else np.zeros(3)

    def rate(self, t: float) -> np.ndarray:
        """Joint rates at time ``t``."""
        tau = t - self.t0
        T, ta, td = self.duration, self.ta, self.td
        if tau <= 0 or tau >= T:
            return np.zeros(3)
        if tau < ta:
            return self.v_peak * (tau / ta)
        if tau > T - td:
            return self.v_peak * ((T - tau) / td)
        return self.v_peak

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.duration


class PathFollower:
    """Pure pursuit along a pose path (K, 3) with reverse segments, then a final turn in place.

    Args:
        path: ``[x, y, yaw]`` rows [m, m, rad] (the plan's drive ``path``).
        max_speed: [m/s].
        max_yaw_rate: [rad/s].
        lookahead: pure pursuit look-ahead distance [m].
    """

    def __init__(self, path, max_speed: float, max_yaw_rate: float, lookahead: float = 0.3) -> None:
        p = np.asarray(path, dtype=float).reshape(-1, 3)
        self.path = p
        self.v_max, self.w_max, self.look = max_speed, max_yaw_rate, lookahead
        # motion direction of each step: +1 forward, -1 reverse
        segs: list[tuple[int, int, float]] = []
        if len(p) >= 2:
            d = np.diff(p[:, :2], axis=0)
            head = np.stack([np.cos(p[:-1, 2]), np.sin(p[:-1, 2])], axis=1)
            sgn = np.where(np.einsum("ij,ij->i", d, head) >= 0, 1.0, -1.0)
            moving = np.hypot(d[:, 0], d[:, 1]) > 1e-9
            start = 0
            for i in range(1, len(sgn)):
                if sgn[i] != sgn[i - 1]:
                    segs.append((start, i, float(sgn[i - 1])))
                    start = i
            segs.append((start, len(sgn), float(sgn[-1])))
            segs = [s for s in segs if np.any(moving[s[0] : s[1]])] or segs
        self.segments = segs  # (first index, last index (point), direction)
        self.k = 0
        self.final_yaw = float(p[-1, 2])
        self.turning = not segs

    def command(self, pose: np.ndarray) -> tuple[float, float, bool]:
        """``(v, ω, done)`` for the current base pose estimate."""
        x, y, yaw = (float(v) for v in pose)
        while self.k < len(self.segments):
            i0, i1, sgn = self.segments[self.k]
            pts = self.path[i0 : i1 + 1, :2]
            end = pts[-1]
            dist_end = math.hypot(end[0] - x, end[1] - y)
            # progress: segment end reached when we are close and past it along the motion direction
            hd = np.array([math.cos(yaw), math.sin(yaw)]) * sgn
            if dist_end < 0.03 or (dist_end < 0.15 and (end - (x, y)) @ hd < 0):
                self.k += 1
                continue
            # nearest point then look-ahead target
            dd = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
            j = int(np.argmin(dd))
            tgt = end
            acc = 0.0
            for m in range(j, len(pts) - 1):
                acc += float(np.hypot(*(pts[m + 1] - pts[m])))
                if acc >= self.look:
                    tgt = pts[m + 1]
                    break
            dx, dy = tgt[0] - x, tgt[1] - y
            # target in the (signed) vehicle frame
            c, s = math.cos(yaw), math.sin(yaw)
            lx, ly = c * dx + s * dy, -s * dx + c * dy
            ld2 = max(lx * lx + ly * ly, 1e-6)
            curv = 2.0 * ly / ld2  # [1/m] curvature of the arc through the target
            v = sgn * min(self.v_max, max(0.05, dist_end))  # slow down into the segment end
            v = sgn * min(abs(v), self.v_max)
            w = v * curv
            if abs(w) > self.w_max:
                v *= self.w_max / abs(w)
                w = math.copysign(self.w_max, w)
            return v, w, False
        err = float(wrap_angle(self.final_yaw - yaw))
        if abs(err) < 0.01:
            return 0.0, 0.0, True
        w = max(-self.w_max, min(self.w_max, 2.0 * err))
        return 0.0, w, False
