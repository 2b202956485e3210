r"""Whole-body controller tasks: each returns its rows ``A q̇ ≈ b``; the controller stacks them.

``q̇ = [v, ω, yaw_rate, pitch_rate, ext_rate]`` (:mod:`wbc.model`). A task
gets the tick's :class:`TickContext` (kinematics already computed) and
returns ``(A, b)`` with ``A`` of shape ``(m, 5)``; the controller puts the
top task in priority 1 and the others, weighted, in priority 2
(:mod:`wbc.controller`).

Tasks:

* :class:`TipVelocityTask`: task-frame pad velocity ``[v_n, v_t, v_l]`` on a
  face frame (``v_n`` positive *toward* the face, i.e. along ``-n``, as in
  :class:`control.admittance.NormalAdmittance`);
* :class:`BaseHoldTask`: keep the base still;
* :class:`BasePathTask`: track a drive path (``[x, y, yaw]`` poses);
* :class:`BoomJointTask`: drive the boom joints to targets (deploy, stow;
  also the posture task "away from the limits" with the mid-range target).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from wbc.errors import WbcError
from wbc.kinematics import wrap_angle
from wbc.model import RobotState
from wbc.params import RobotParams


class TickContext(NamedTuple):
    """What a task may read at one tick.

    Attributes:
        state: kinematics at the actual (deflected) configuration.
        q_servo: encoder joint angles ``(yaw, pitch, ext)`` [rad, rad, m].
        base_pose: base pose estimate ``(x, y, θ)`` [m, m, rad].
        robot: robot settings.
        dt: control period [s].
    """

    state: RobotState
    q_servo: tuple[float, float, float]
    base_pose: tuple[float, float, float]
    robot: RobotParams
    dt: float


class Task(ABC):
    """A velocity task ``A q̇ ≈ b``.

    The controller caches ``AᵀA`` of secondary tasks by the identity of the
    returned ``A``: return a new array when the rows change (or the same
    constant array), never modify a returned ``A`` in place.

    Attributes:
        weight: weight inside priority 2 (ignored when the task is the top task).
        name: shown in diagnoses.
        constant: ``compute`` returns the same two arrays at every tick, whatever the context, and
            their contents never change (e.g. :class:`BaseHoldTask`): as a secondary task, the
            controller then keeps its part of the priority-2 objective without calling ``compute``
            again (a change of ``weight`` is still seen).
    """

    weight: float = 1.0
    name: str = "task"
    constant: bool = False

    @abstractmethod
    def compute(self, ctx: TickContext) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(A (m, 5), b (m,))`` at this tick."""


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(v)) if v.shape == (3,) else float("nan")
    if not (math.isfinite(n) and n > 1e-9):
        raise WbcError(f"{what} must be a finite non-zero 3-vector, got {v!r}")
    return v / n


class TipVelocityTask(Task):
    r"""Pad velocity in the face's task frame.

    Args:
        normal: the face's outward normal ``n`` (site frame).
        tangent: stroke tangent ``t`` (site frame; made orthogonal to ``n``).
        velocity: ``[v_n, v_t, v_l]`` [m/s]: ``v_n`` toward the face (along
            ``-n``), ``v_t`` along ``t``, ``v_l`` along ``l = n × t``.

    The rows are ``T J_tip`` with ``T = [-nᵀ; tᵀ; lᵀ]`` and ``J_tip`` the tip
    Jacobian at the actual configuration, deflection held (the servo-side
    motion the admittance loop commands; the springs are the admittance's).
    """

    name = "tip velocity"

    def __init__(
        self, normal: np.ndarray, tangent: np.ndarray, velocity: np.ndarray | tuple = (0.0, 0.0, 0.0)
    ):
        n = _unit(normal, "normal")
        t = np.asarray(tangent, dtype=float)
        t = _unit(t - (t @ n) * n, "tangent (not parallel to the normal)")
        self.normal = n
        self.frame = np.array([-n, t, np.cross(n, t)])  # rows: task axes in the site frame
        self.velocity = np.zeros(3)
        self.set_velocity(velocity)

    def set_velocity(self, velocity: np.ndarray | tuple) -> None:
        """New ``[v_n, v_t, v_l]`` [m/s] (called every tick by the force and tangential loops)."""
        v0, v1, v2 = velocity.tolist() if isinstance(velocity, np.ndarray) else velocity
        v0, v1, v2 = float(v0), float(v1), float(v2)
        # a finite sum has finite terms (a sum that overflows falls through to the term-wise check)
        if not math.isfinite(v0 + v1 + v2) and not all(map(math.isfinite, (v0, v1, v2))):
            raise WbcError(f"tip velocity must be finite, got {velocity!r}")
        v = self.velocity
        v[0], v[1], v[2] = v0, v1, v2

    def compute(self, ctx: TickContext) -> tuple[np.ndarray, np.ndarray]:
        # ndarray.dot: np.dot's implementation without its __array_function__ dispatch (and less than @)
        return self.frame.dot(ctx.state.tip_jacobian), self.velocity


_BASE_ROWS = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0]])
_BOOM_ROWS = np.array([[0, 0, 1.0, 0, 0], [0, 0, 0, 1.0, 0], [0, 0, 0, 0, 1.0]])
_BASE_ROWS.flags.writeable = _BOOM_ROWS.flags.writeable = False  # shared constants


class BaseHoldTask(Task):
    """Keep the base still: ``v = 0, ω = 0``."""

    name = "base hold"
    constant = True

    def __init__(self, weight: float = 1.0) -> None:
        self.weight = float(weight)
        self._b = np.zeros(2)
        self._b.flags.writeable = False  # constant (see Task.constant)

    def compute(self, ctx: TickContext) -> tuple[np.ndarray, np.ndarray]:
        return _BASE_ROWS, self._b


class BasePathTask(Task):
    r"""Track a drive path of base poses with a unicycle tracking law (Kanayama).

    The reference moves along the path's arc length at ``speed``, never more
    than ``lookahead`` ahead of the base's projection on the path. Segments
    that run against the heading (Reeds-Shepp reversals) are driven backward.
    With the error ``(e_x, e_y, e_θ)`` of the reference in the base frame:

    .. math::
        v = v_r \cos e_\theta + k_x e_x,\qquad
        \omega = \omega_r + v_r k_y e_y + |v_r| k_\theta \sin e_\theta

    Args:
        path: ``(N, 3)`` poses ``[x, y, yaw]`` [m, m, rad], N >= 1.
        speed: nominal speed [m/s] (> 0).
        lookahead: [m].
        gains: ``(k_x [1/s], k_y [1/m²], k_θ [1/m])``.
        weight: weight when used as a secondary task.
    """

    name = "base path"

    def __init__(
        self,
        path: np.ndarray,
        speed: float,
        lookahead: float = 0.3,
        gains: tuple[float, float, float] = (1.0, 4.0, 2.0),
        tolerance: tuple[float, float] = (0.02, 0.02),
        weight: float = 1.0,
    ) -> None:
        p = np.asarray(path, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 1 or not np.all(np.isfinite(p)):
            raise WbcError(f"path must be a finite (N, 3) array of [x, y, yaw] poses, got shape {p.shape}")
        if not (math.isfinite(speed) and speed > 0):
            raise WbcError(f"speed must be > 0 [m/s], got {speed!r}")
        self.path = p
        seg = np.diff(p[:, :2], axis=0)
        self._len = np.hypot(seg[:, 0], seg[:, 1])
        self._s = np.concatenate([[0.0], np.cumsum(self._len)])
        heading = np.column_stack([np.cos(p[:-1, 2]), np.sin(p[:-1, 2])])
        self._dir = np.where(np.sum(seg * heading, axis=1) < 0, -1.0, 1.0)  # +1 forward, -1 reverse
        self.length = float(self._s[-1])
        self.speed = float(speed)
        self.lookahead = float(lookahead)
        self.gains = gains
        self.tolerance = tolerance
        self.weight = float(weight)
        self.progress = 0.0  # [m] arc length of the reference
        self._b = np.zeros(2)

    def _pose_at(self, s: float) -> tuple[np.ndarray, float, int]:
        k = int(np.clip(np.searchsorted(self._s, s, side="right") - 1, 0, max(len(self._len) - 1, 0)))
        if len(self._len) == 0:
            return self.path[0], 1.0, 0
        u = 0.0 if self._len[k] == 0 else float(np.clip((s - self._s[k]) / self._len[k], 0.0, 1.0))
        a, b = self.path[k], self.path[k + 1]
        yaw = a[2] + u * float(wrap_angle(b[2] - a[2]))
        return np.array([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), yaw]), float(self._dir[k]), k

    def _project(self, pose: tuple[float, float, float]) -> float:
        """Arc length of the closest path point, searched near the current progress."""
        if len(self._len) == 0:
            return 0.0
        # forward-only window from the reference's segment: at a cusp the path runs back over itself
        k0 = min(int(np.searchsorted(self._s, self.progress, side="right") - 1), len(self._len) - 1)
        lo, hi = max(k0 - 1, 0), min(k0 + 8, len(self._len))
        if k0 > 0 and self._dir[k0] != self._dir[k0 - 1]:
            lo = k0
        a = self.path[lo:hi, :2]
        d = np.diff(self.path[lo : hi + 1, :2], axis=0)
        ll = np.maximum(np.sum(d * d, axis=1), 1e-12)
        u = np.clip(np.sum((np.array(pose[:2]) - a) * d, axis=1) / ll, 0.0, 1.0)
        dist = np.hypot(*(a + u[:, None] * d - np.array(pose[:2])).T)
        j = int(np.argmin(dist))
        return float(self._s[lo + j] + u[j] * self._len[lo + j])

    def done(self, pose: tuple[float, float, float]) -> bool:
        """At the path's end within ``tolerance`` (position [m], heading [rad])."""
        end = self.path[-1]
        return bool(
            self.progress >= self.length - 1e-9
            and math.hypot(pose[0] - end[0], pose[1] - end[1]) <= self.tolerance[0]
            and abs(float(wrap_angle(pose[2] - end[2]))) <= self.tolerance[1]
        )

    def command(self, pose: tuple[float, float, float], dt: float) -> tuple[float, float]:
        """Base ``(v, ω)`` [m/s, rad/s] for this tick; advances the reference."""
        s_proj = self._project(pose)
        self.progress = min(self.progress + self.speed * dt, s_proj + self.lookahead, self.length)
        ref, direction, k = self._pose_at(self.progress)
        remaining = self.length - self.progress
        v_r = (
            direction * self.speed * min(1.0, remaining / max(self.lookahead, 1e-9)) if remaining > 0 else 0.0
        )
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = ref[0] - pose[0], ref[1] - pose[1]
        ex, ey = c * dx + s * dy, -s * dx + c * dy
        eth = float(wrap_angle(ref[2] - pose[2]))
        kx, ky, kth = self.gains
        v = v_r * math.cos(eth) + kx * ex
        if v_r == 0.0:
            return v, kth * eth
        curv = 0.0  # [rad/m] reference heading change per metre of path
        if len(self._len) and self._len[k] > 0:
            curv = float(wrap_angle(self.path[k + 1, 2] - self.path[k, 2])) / self._len[k]
        w = abs(v_r) * curv + v_r * ky * ey + abs(v_r) * kth * math.sin(eth)
        return v, w

    def compute(self, ctx: TickContext) -> tuple[np.ndarray, np.ndarray]:
        v, w = self.command(ctx.base_pose, ctx.dt)
        r = ctx.robot
        self._b[0] = min(max(v, -r.max_speed), r.max_speed)
        self._b[1] = min(max(w, -r.max_yaw_rate), r.max_yaw_rate)
        return _BASE_ROWS, self._b


class BoomJointTask(Task):
    """Drive the boom joints (servo side) toward targets: ``q̇_j = gain · (q_target − q)`` (rate-clipped).

    Args:
        target: ``[yaw, pitch, ext]`` [rad, rad, m]; ``None`` = the middle of
            each joint range (the posture task "away from the limits").
        gain: [1/s].
        weight: weight when used as a secondary task.
    """

    name = "boom joints"

    def __init__(self, target: np.ndarray | None = None, gain: float = 1.0, weight: float = 1.0) -> None:
        self.target = None if target is None else np.asarray(target, dtype=float).copy()
        if self.target is not None and (self.target.shape != (3,) or not np.all(np.isfinite(self.target))):
            raise WbcError(f"boom target must be 3 finite numbers [yaw, pitch, ext], got {target!r}")
        self._target = None if self.target is None else self.target.tolist()
        self.gain = float(gain)
        self.weight = float(weight)
        self._b = np.zeros(3)
        self._mid: list[float] = []
        self._rates: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._limits_of: RobotParams | None = None

    def error(self, q_servo: tuple[float, float, float], robot: RobotParams) -> list[float]:
        """``target − q`` [rad, rad, m]."""
        if self.target is None:
            if robot is not self._limits_of:
                self._cache_limits(robot)
            t = self._mid
        else:
            t = self._target
        return [t[0] - q_servo[0], t[1] - q_servo[1], t[2] - q_servo[2]]

    def _cache_limits(self, robot: RobotParams) -> None:
        """The middle of each joint range and the joint rates of ``robot`` (frozen), kept with it."""
        lo, hi = robot.joint_lower, robot.joint_upper
        self._mid = [0.5 * (lo[j] + hi[j]) for j in range(3)]
        self._rates = robot.joint_rates
        self._limits_of = robot

    def done(self, q_servo: tuple[float, float, float], robot: RobotParams, tol: float = 1e-3) -> bool:
        """Every joint within ``tol`` of its target."""
        return max(abs(e) for e in self.error(q_servo, robot)) <= tol

    def compute(self, ctx: TickContext) -> tuple[np.ndarray, np.ndarray]:
        r = ctx.robot
        if r is not self._limits_of:
            self._cache_limits(r)
        e0, e1, e2 = self.error(ctx.q_servo, r)
        r0, r1, r2 = self._rates
        k = self.gain
        # min(max(k e, -rate), rate), written out
        v0, v1, v2 = k * e0, k * e1, k * e2
        v0 = -r0 if v0 < -r0 else v0
        v1 = -r1 if v1 < -r1 else v1
        v2 = -r2 if v2 < -r2 else v2
        self._b[:] = (r0 if v0 > r0 else v0, r1 if v1 > r1 else v1, r2 if v2 > r2 else v2)
        return _BOOM_ROWS, self._b


class BoomPostureTask(BoomJointTask):
    """Secondary posture task: boom joints toward mid-range (away from the limits), small weight."""

    name = "boom posture"

    def __init__(self, weight: float = 1e-2, gain: float = 0.5) -> None:
        super().__init__(None, gain=gain, weight=weight)
