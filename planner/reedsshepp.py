"""Reeds-Shepp curves of the rover (OMPL's ``ReedsSheppStateSpace``): distances and sampled poses.

:class:`RSSpace` is kept local to one drive search (OMPL objects are not shared between calls); its
:meth:`RSSpace.sample` places the cusps (motion reversals) among the samples and spaces the rest at
equal arc length, so consecutive poses never turn by more than their arc over the turning radius.
"""

from __future__ import annotations

import math

import numpy as np


def wrap(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to ``[-pi, pi)`` [rad]."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


class RSSpace:
    """A Reeds-Shepp state space and three scratch states; kept local to one plan_drive call."""

    def __init__(self, radius: float, bounds) -> None:
        import ompl.base as ob

        self.ob = ob
        self.space = ob.ReedsSheppStateSpace(float(radius))
        b = ob.RealVectorBounds(2)
        (xmin, xmax), (ymin, ymax) = bounds
        b.setLow(0, float(xmin))
        b.setHigh(0, float(xmax))
        b.setLow(1, float(ymin))
        b.setHigh(1, float(ymax))
        self.space.setBounds(b)
        self.radius = float(radius)  # [m]
        self.a, self.b, self.o = self.space.allocState(), self.space.allocState(), self.space.allocState()

    @staticmethod
    def set(state, pose) -> None:
        state.setX(float(pose[0]))
        state.setY(float(pose[1]))
        state.setYaw(float(wrap(float(pose[2]))))  # OMPL's SO(2) bounds are [-pi, pi)

    def distance(self, p, q) -> float:
        self.set(self.a, p)
        self.set(self.b, q)
        return float(self.space.distance(self.a, self.b))

    def _pose(self, t: float) -> tuple[float, float, float]:
        o = self.o
        self.space.interpolate(self.a, self.b, t, o)
        return o.getX(), o.getY(), o.getYaw()

    def _direction(self, t: float, dt: float) -> float:
        """Sign of the motion (+1 forward, -1 reverse) between t and t + dt (dt may be negative)."""
        x0, y0, yaw0 = self._pose(t)
        x1, y1, _ = self._pose(t + dt)
        return math.copysign(1.0, ((x1 - x0) * math.cos(yaw0) + (y1 - y0) * math.sin(yaw0)) * dt)

    def _cusps(self, t0: float, t1: float, d: float, depth: int = 0) -> list[float]:
        """Parameters of the cusps (motion reversals) in ``[t0, t1]`` of the current curve of length d."""
        dt = 1e-9 / max(d, 1.0)
        s0 = self._direction(t0, dt)
        s1 = self._direction(t1, -dt)
        if s0 != s1:
            lo, hi = t0, t1
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if self._direction(mid, dt) == s0:
                    lo = mid
                else:
                    hi = mid
                if (hi - lo) * d < 1e-8:  # [m] of arc
                    break
            return [0.5 * (lo + hi)]
        if depth >= 2:
            return []
        ts = np.linspace(t0, t1, 9)
        out: list[float] = []
        for a, b in zip(ts[:-1], ts[1:], strict=True):
            out += self._cusps(float(a), float(b), d, depth + 1)
        return out

    def sample(self, p, q, step: float, cusps: bool = True) -> tuple[np.ndarray, float]:
        """Poses along the Reeds-Shepp curve p -> q, at most ``step`` [m] of arc apart, and its length [m].

        With ``cusps``, the cusps (motion reversals) are sample points, and
        between them the samples are at equal arc length, so the heading change
        between consecutive entries never exceeds the arc length over the
        turning radius. The first and last rows are ``p`` and ``q`` as given.
        """
        self.set(self.a, p)
        self.set(self.b, q)
        d = float(self.space.distance(self.a, self.b))
        n = max(1, math.ceil(d / step - 1e-9))
        pts = np.array([p] + [self._pose(i / n) for i in range(1, n)] + [q], dtype=float)
        if not cusps:
            return pts, d
        # intervals whose heading change exceeds what a forward (or reverse) arc allows contain a cusp
        rho = self.radius
        dd = np.diff(pts, axis=0)
        chord = np.hypot(dd[:, 0], dd[:, 1])
        bad = np.flatnonzero(np.abs(wrap(dd[:, 2])) > chord / rho * (1.0 + 1e-3) + 1e-12)
        if not len(bad):
            return pts, d
        cusps: list[float] = []
        for k in bad:
            cusps += self._cusps(k / n, (k + 1) / n, d)
        breaks = [0.0] + sorted(c for c in cusps if 0.0 < c < 1.0) + [1.0]
        ts: list[float] = [0.0]
        for a, b in zip(breaks[:-1], breaks[1:], strict=True):
            m = max(1, math.ceil((b - a) * d / step - 1e-9))
            ts += [a + (b - a) * i / m for i in range(1, m + 1)]
        ts[-1] = 1.0
        pts = np.array([p] + [self._pose(t) for t in ts[1:-1]] + [q], dtype=float)
        return pts, d


__all__ = ["RSSpace", "wrap"]
