"""Typed, resolved scenario objects: the site, its panels and keep-outs.

Built by :func:`planner.scenario.load_scenario`; every other stage takes
these objects, never raw YAML. Site frame: ``x`` east, ``y`` north, ``z``
up, metres; angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from control.params import MissionParams
from wbc.params import RobotParams


@dataclass(frozen=True)
class KeepOut:
    """A ground region the rover footprint may not enter.

    With ``height > 0`` it is also a solid prism from the ground up to ``height``
    that the boom and pad must clear (a lander); ``0`` is flat (a crater, a cable).
    """

    name: str
    polygon: np.ndarray  # (N, 2) [m], simple, counter-clockwise
    height: float = 0.0  # [m]


@dataclass(frozen=True)
class Panel:
    r"""One flat rectangular face to be cleaned.

    Face frame with ``a`` = azimuth, ``t`` = tilt (``spec/scenario.md``):
    ``n = (cos a sin t, sin a sin t, cos t)``, ``u = (-sin a, cos a, 0)``,
    ``v = n x u``; corners ``center ± (w/2) u ± (h/2) v``.
    """

    id: str
    center: np.ndarray  # (3,) [m]
    width: float  # [m] along u
    height: float  # [m] along v
    azimuth: float  # [rad]
    tilt: float  # [rad]
    structure_depth: float = 0.3  # [m]

    @cached_property
    def normal(self) -> np.ndarray:
        """Outward normal ``n`` (unit, site frame)."""
        a, t = self.azimuth, self.tilt
        return np.array([np.cos(a) * np.sin(t), np.sin(a) * np.sin(t), np.cos(t)])

    @cached_property
    def u(self) -> np.ndarray:
        """Horizontal edge direction (unit)."""
        a = self.azimuth
        return np.array([-np.sin(a), np.cos(a), 0.0])

    @cached_property
    def v(self) -> np.ndarray:
        """Up-slope edge direction ``n x u`` (unit)."""
        return np.cross(self.normal, self.u)

    @cached_property
    def corners(self) -> np.ndarray:
        """The four corners (4, 3) [m], in order (-u-v, +u-v, +u+v, -u+v)."""
        hu, hv = 0.5 * self.width * self.u, 0.5 * self.height * self.v
        c = self.center
        return np.array([c - hu - hv, c + hu - hv, c + hu + hv, c - hu + hv])

    @property
    def area(self) -> float:
        """Face area [m^2]."""
        return self.width * self.height

    @cached_property
    def footprint(self) -> np.ndarray:
        """Ground footprint polygon (K, 2), counter-clockwise convex hull [m].

        The corners projected on the ground together with the same points
        moved by ``structure_depth`` along ``-(n_x, n_y)/|(n_x, n_y)|`` (no
        shift for a horizontal face).
        """
        pts = self.corners[:, :2]
        nxy = self.normal[:2]
        norm = float(np.hypot(nxy[0], nxy[1]))
        if norm > 1e-12:
            back = pts - self.structure_depth * nxy / norm
            pts = np.vstack([pts, back])
        return convex_hull(pts)

    def to_face(self, points: np.ndarray) -> np.ndarray:
        """Site points (..., 3) -> face coordinates ``(s_u, s_v)`` relative to the centre."""
        d = np.asarray(points, dtype=float) - self.center
        return np.stack([d @ self.u, d @ self.v], axis=-1)

    def from_face(self, su: np.ndarray, sv: np.ndarray) -> np.ndarray:
        """Face coordinates -> site points (..., 3)."""
        su = np.asarray(su, dtype=float)[..., None]
        sv = np.asarray(sv, dtype=float)[..., None]
        return self.center + su * self.u + sv * self.v


@dataclass(frozen=True)
class Site:
    """Drivable region, gravity, start pose and keep-outs."""

    bounds: tuple[tuple[float, float], tuple[float, float]]  # ((xmin, xmax), (ymin, ymax)) [m]
    start: tuple[float, float, float]  # (x, y, yaw) [m, m, rad]
    gravity: float = 1.62  # [m/s^2]
    keep_out: tuple[KeepOut, ...] = ()


@dataclass(frozen=True)
class Scenario:
    """A validated scenario with defaults filled in and rows expanded."""

    name: str
    site: Site
    panels: tuple[Panel, ...]
    robot: RobotParams = field(default_factory=RobotParams)
    mission: MissionParams = field(default_factory=MissionParams)
    description: str = ""
    path: str = ""  # file it was loaded from ("" when built in code)
    sha256: str = ""  # hex digest of the file's bytes

    @property
    def face_area(self) -> float:
        """Total face area [m^2]."""
        return float(sum(p.area for p in self.panels))

    def panel(self, panel_id: str) -> Panel:
        for p in self.panels:
            if p.id == panel_id:
                return p
        raise KeyError(f"no panel {panel_id!r}; panels are {[p.id for p in self.panels]}")


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in np.asarray(points)[:, :2]})
    if len(pts) <= 2:
        return np.array(pts, dtype=float)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)
