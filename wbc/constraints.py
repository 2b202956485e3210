r"""Hard constraints of the whole-body QP: each fills its rows; the controller stacks them.

* :class:`VelocityLimits`: ``|v| ≤ max_speed``, ``|ω| ≤ max_yaw_rate`` and the
  boom joint rates (bounds);
* :class:`JointPositionLimits`: the boom joint position limits as velocity
  bounds, ``gain · (q_lo − q)/dt ≤ q̇ ≤ gain · (q_hi − q)/dt`` (servo side;
  a joint already beyond its limit must come back, at most at its rate);
* no sideways base velocity: structural, ``q̇`` has no lateral component (a
  differential drive), see :mod:`wbc.model`;
* :class:`StabilityConstraint`: the centre of pressure of gravity plus the
  measured contact force, with the deflected boom (:mod:`wbc.cop`), stays
  ``robot.stability_margin`` inside the support rectangle after the step:
  ``a_kᵀ (c_B + dt J_cop q̇) ≤ h_k − margin`` for the four edges. When the
  margin is already violated (e.g. the force jumped), the row only forbids
  making it worse (``q̇ = 0`` stays feasible).
"""

from __future__ import annotations

import numpy as np

from wbc.cop import CopLinearisation
from wbc.params import RobotParams

#: names of the four stability rows, in order (base frame: x forward, y left)
EDGE_NAMES = ("front edge", "rear edge", "left edge", "right edge")  # rows +c_x, -c_x, +c_y, -c_y
#: names of the 5 velocity bounds, in order
BOUND_NAMES = ("base speed", "base yaw rate", "boom yaw", "boom pitch", "boom extension")


class VelocityLimits:
    """Speed limits of the base and the boom joints (bounds on ``q̇``)."""

    name = "speed limits"

    def __init__(self, robot: RobotParams) -> None:
        self.upper = np.array([robot.max_speed, robot.max_yaw_rate, *robot.joint_rates])
        self.lower = -self.upper
        self.upper_list, self.lower_list = self.upper.tolist(), self.lower.tolist()


class JointPositionLimits:
    """Boom joint position limits as velocity bounds.

    Args:
        robot: limits ``joint_lower`` / ``joint_upper``.
        dt: control period [s].
        gain: fraction of the distance to the limit that may be covered in one
            tick (0 < gain ≤ 1; Pink's convention, 0.5 by default).
    """

    name = "joint position limits"

    def __init__(self, robot: RobotParams, dt: float, gain: float = 0.5) -> None:
        self.lo = robot.joint_lower
        self.hi = robot.joint_upper
        self.rates = robot.joint_rates
        self.k = gain / dt  # [1/s]

    def fill(
        self, q_servo: tuple[float, float, float], lb: np.ndarray, ub: np.ndarray, speed: VelocityLimits
    ) -> tuple[list[float], list[float]]:
        """Write ``lb``, ``ub`` (5,): the speed limits, intersected with the boom position bounds.

        Returns:
            ``(lb, ub)`` as lists (what was written).
        """
        k = self.k
        lo_b, hi_b = speed.lower_list, speed.upper_list
        (l0, l1, l2), (u0, u1, u2), (r0, r1, r2) = self.lo, self.hi, self.rates
        q0, q1, q2 = q_servo
        # min(k (lo - q), rate) (beyond the limit: come back, at most at the rate), then the speed limit
        a0, a1, a2 = k * (l0 - q0), k * (l1 - q1), k * (l2 - q2)
        a0, a1, a2 = r0 if a0 > r0 else a0, r1 if a1 > r1 else a1, r2 if a2 > r2 else a2
        s0, s1, s2 = lo_b[2], lo_b[3], lo_b[4]
        lo_out = [lo_b[0], lo_b[1], a0 if a0 > s0 else s0, a1 if a1 > s1 else s1, a2 if a2 > s2 else s2]
        # max(k (hi - q), -rate), then the speed limit
        a0, a1, a2 = k * (u0 - q0), k * (u1 - q1), k * (u2 - q2)
        a0, a1, a2 = -r0 if a0 < -r0 else a0, -r1 if a1 < -r1 else a1, -r2 if a2 < -r2 else a2
        s0, s1, s2 = hi_b[2], hi_b[3], hi_b[4]
        hi_out = [hi_b[0], hi_b[1], a0 if a0 < s0 else s0, a1 if a1 < s1 else s1, a2 if a2 < s2 else s2]
        lb[:] = lo_out
        ub[:] = hi_out
        return lo_out, hi_out


class StabilityConstraint:
    """Centre of pressure ``margin`` inside the support rectangle after the step (4 rows).

    Args:
        robot: ``wheelbase``, ``track``, ``stability_margin``.
        dt: control period [s].
        margin: [m]; default ``robot.stability_margin``.
    """

    name = "stability"

    def __init__(self, robot: RobotParams, dt: float, margin: float | None = None) -> None:
        self.margin = robot.stability_margin if margin is None else float(margin)
        self.hx = 0.5 * robot.wheelbase - self.margin  # [m]
        self.hy = 0.5 * robot.track - self.margin
        self.dt = dt
        self.violated = False
        self._g = self._g_flat = None  # the last G written and its flat view (None: not contiguous)

    def slack(self, cop: np.ndarray | tuple) -> tuple[float, float, float, float]:
        """Distance of ``cop`` to each margin line [m], positive inside (order of :data:`EDGE_NAMES`)."""
        cx, cy = float(cop[0]), float(cop[1])
        return self.hx - cx, self.hx + cx, self.hy - cy, self.hy + cy

    def fill(self, lin: CopLinearisation, G: np.ndarray, h: np.ndarray) -> tuple[float, float, float, float]:  # noqa: N803 - QP notation
        """Rows ``G q̇ ≤ h`` (G: (4, 5), h: (4,)), written in place.

        Returns:
            :meth:`slack` of the linearisation's CoP now (before the clip at zero that ``h`` gets).
        """
        dt = self.dt
        (a0, a1, a2, a3, a4), (b0, b1, b2, b3, b4) = lin.rows
        a0, a1, a2, a3, a4 = dt * a0, dt * a1, dt * a2, dt * a3, dt * a4
        b0, b1, b2, b3, b4 = dt * b0, dt * b1, dt * b2, dt * b3, dt * b4
        rows = (a0, a1, a2, a3, a4, -a0, -a1, -a2, -a3, -a4, b0, b1, b2, b3, b4, -b0, -b1, -b2, -b3, -b4)
        if G is not self._g:  # (the controller passes the same arrays every tick: the view is kept)
            self._g, self._g_flat = G, (G.reshape(-1) if G.flags.c_contiguous else None)
        if self._g_flat is not None:  # one flat write (cheaper than the nested one)
            self._g_flat[:] = rows
        else:
            G[:] = (rows[0:5], rows[5:10], rows[10:15], rows[15:20])
        cx, cy = lin.cop
        s = s0, s1, s2, s3 = self.hx - cx, self.hx + cx, self.hy - cy, self.hy + cy  # self.slack(lin.cop)
        self.violated = s0 < 0.0 or s1 < 0.0 or s2 < 0.0 or s3 < 0.0
        # violated now: forbid only making it worse
        h[:] = (
            s0 if s0 > 0.0 else 0.0,
            s1 if s1 > 0.0 else 0.0,
            s2 if s2 > 0.0 else 0.0,
            s3 if s3 > 0.0 else 0.0,
        )
        return s
