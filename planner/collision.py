"""Rover footprint collision checking against the site.

The rover footprint is the rectangle ``robot.footprint = [length, width]``
centred on the base origin and rotated by the base yaw. A pose is *free* when

- all four footprint corners lie inside ``site.bounds`` (closed box), and
- the footprint (a closed set) intersects no keep-out polygon and no panel
  ground footprint (:attr:`planner.field.Panel.footprint`).

Touching counts as a collision (closed sets on both sides), so a pose this
module calls free is free under any reading of "overlaps". An optional
``margin`` [m] grows the rectangle by ``margin`` on every side and shrinks the
bounds by the same amount, for checkers that recompute corners with other
rounding.

``solid_clearance`` [m] is the distance the footprint keeps from the solids
(``spec/scenario.md``, *Solids*: panel footprints and keep-outs with a height;
the rover's box stands on the ground and every solid reaches the ground, so
their distance is the distance of their ground shapes): those obstacles are
grown by it (a mitred offset, which contains the exact round one), flat
keep-outs are not (the footprint may not overlap them), nor are the bounds.

``relief`` lets the start pose be closer than ``solid_clearance`` to a solid
(the rover stands where it stands): within ``relief = (x, y, radius,
clearance)`` of the start the footprint keeps only ``clearance`` (the start's
own distance to the nearest solid) from the solids.

The obstacles live in a shapely :class:`~shapely.STRtree`; queries are
vectorised over poses (GEOS does the work), so the cost per pose does not
grow with the number of panels.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from planner.field import Scenario

# Corner signs in the base frame, counter-clockwise: (+x+y) (-x+y) (-x-y) (+x-y).
_CORNER_SIGNS = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])


class FootprintChecker:
    """Vectorised rover-footprint validity checks for one scenario.

    Args:
        scenario: the site (bounds, keep-outs), its panels and the robot
            (``robot.footprint`` = ``(length, width)`` [m]).
        margin: extra clearance [m] on every side of the footprint, also kept
            from the bounds. ``0`` checks the exact footprint.
    """

    def __init__(self, scenario: Scenario, margin: float = 0.0, solid_clearance: float = 0.0,
                 relief: tuple[float, float, float, float] | None = None) -> None:
        if not (math.isfinite(margin) and margin >= 0.0):
            raise ValueError(f"margin must be a finite number >= 0 [m], got {margin!r}")
        if not (math.isfinite(solid_clearance) and solid_clearance >= 0.0):
            raise ValueError(f"solid_clearance must be a finite number >= 0 [m], got {solid_clearance!r}")
        self.solid_clearance = float(solid_clearance)  # [m]
        #: ``(x, y, radius, inner checker)`` of the start's relief, or None
        self.relief: tuple[float, float, float, FootprintChecker] | None = None
        if relief is not None:
            rx, ry, radius, near = (float(v) for v in relief)
            self.relief = (rx, ry, radius, FootprintChecker(scenario, margin, min(near, solid_clearance)))
        length, width = (float(v) for v in scenario.robot.footprint)
        self.margin = float(margin)  # [m]
        self.half_length = 0.5 * length + self.margin  # [m]
        self.half_width = 0.5 * width + self.margin  # [m]
        (xmin, xmax), (ymin, ymax) = scenario.site.bounds
        self.bounds = ((float(xmin), float(xmax)), (float(ymin), float(ymax)))  # [m]
        names: list[str] = []
        geoms: list[shapely.Geometry] = []
        grow = self.solid_clearance

        def grown(g):
            return g if grow <= 0.0 else g.buffer(grow, join_style="mitre", mitre_limit=10.0)

        for k in scenario.site.keep_out:
            g = shapely.make_valid(shapely.Polygon(np.asarray(k.polygon, dtype=float)))
            geoms.append(grown(g) if k.height > 0.0 else g)
            names.append(f"keep-out {k.name}")
        for p in scenario.panels:
            fp = np.asarray(p.footprint, dtype=float)
            if len(fp) >= 3:
                g = shapely.Polygon(fp)
            elif len(fp) == 2:
                g = shapely.LineString(fp)
            else:
                g = shapely.Point(fp[0])
            geoms.append(grown(g))
            names.append(f"panel {p.id}")
        self.obstacle_names: tuple[str, ...] = tuple(names)
        self.obstacles = np.array(geoms, dtype=object)
        shapely.prepare(self.obstacles)
        self._tree = shapely.STRtree(self.obstacles) if geoms else None
        self._build_grid(geoms)

    def _build_grid(self, geoms: list) -> None:
        """Convex pieces of every obstacle in a uniform grid hash, for the scalar :meth:`free_one`."""
        pieces = []
        for g in geoms:
            if isinstance(g, shapely.Polygon) and len(g.interiors) == 0 and shapely.equals(g, g.convex_hull):
                parts = [g]
            elif isinstance(g, (shapely.Polygon, shapely.MultiPolygon)):
                parts = list(shapely.get_parts(shapely.constrained_delaunay_triangles(g)))
            else:  # degenerate (segment or point) panel footprint, or odd make_valid output
                parts = [p for p in shapely.get_parts(g) if not p.is_empty]
            for part in parts:
                if isinstance(part, shapely.Polygon):
                    pts = np.asarray(part.exterior.coords)[:-1]
                else:
                    pts = np.asarray(part.coords)
                pts = [(float(x), float(y)) for x, y in pts]
                normals = []
                k = len(pts)
                for i in range(k if k > 2 else k - 1):
                    (ax, ay), (bx, by) = pts[i], pts[(i + 1) % k]
                    nx, ny = by - ay, ax - bx
                    norm = math.hypot(nx, ny)
                    if norm > 0.0:
                        nx, ny = nx / norm, ny / norm
                        proj = [px * nx + py * ny for px, py in pts]
                        normals.append((nx, ny, min(proj), max(proj)))
                xs, ys = [p[0] for p in pts], [p[1] for p in pts]
                pieces.append((tuple(pts), tuple(normals), (min(xs), min(ys), max(xs), max(ys))))
        self._pieces = pieces
        self._cell = max(2.0, 2.0 * math.hypot(self.half_length, self.half_width))  # [m]
        grid: dict[tuple[int, int], list[int]] = {}
        cell = self._cell
        for i, (_, _, (x0, y0, x1, y1)) in enumerate(pieces):
            for ix in range(math.floor(x0 / cell), math.floor(x1 / cell) + 1):
                for iy in range(math.floor(y0 / cell), math.floor(y1 / cell) + 1):
                    grid.setdefault((ix, iy), []).append(i)
        self._grid = {k: tuple(v) for k, v in grid.items()}

    # ------------------------------------------------------------------ geometry
    def corners(self, poses: np.ndarray) -> np.ndarray:
        """Footprint corners (N, 4, 2) [m] of base poses (N, 3) ``[x, y, yaw]``, counter-clockwise."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        lx = _CORNER_SIGNS[:, 0] * self.half_length  # (4,)
        ly = _CORNER_SIGNS[:, 1] * self.half_width
        x = poses[:, 0:1] + c[:, None] * lx - s[:, None] * ly
        y = poses[:, 1:2] + s[:, None] * lx + c[:, None] * ly
        return np.stack([x, y], axis=-1)

    def footprints(self, poses: np.ndarray) -> np.ndarray:
        """Shapely polygons (N,) of the (margin-grown) footprints."""
        return shapely.polygons(self.corners(poses))

    # ------------------------------------------------------------------ checks
    def in_bounds(self, poses: np.ndarray) -> np.ndarray:
        """(N,) bool: all four corners inside ``site.bounds`` (closed box, shrunk by ``margin``)."""
        cr = self.corners(poses)
        (xmin, xmax), (ymin, ymax) = self.bounds
        m = self.margin
        x, y = cr[..., 0], cr[..., 1]
        inside = (x >= xmin + m) & (x <= xmax - m) & (y >= ymin + m) & (y <= ymax - m)
        return inside.all(axis=1)

    def hits(self, poses: np.ndarray) -> np.ndarray:
        """(N,) bool: the footprint intersects (or touches) at least one obstacle."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        out = np.zeros(len(poses), dtype=bool)
        if self._tree is None or len(poses) == 0:
            return out
        pairs = self._tree.query(self.footprints(poses), predicate="intersects")
        out[pairs[0]] = True
        return out

    def free(self, poses: np.ndarray) -> np.ndarray:
        """(N,) bool: footprint inside the bounds and clear of every keep-out and panel footprint.

        Args:
            poses: base poses (N, 3) ``[x, y, yaw]`` [m, m, rad]; non-finite poses are not free.
        """
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        if poses.ndim != 2 or poses.shape[1] != 3:
            raise ValueError(f"poses must have shape (N, 3) [x, y, yaw], got {poses.shape}")
        ok = np.isfinite(poses).all(axis=1)
        ok &= self.in_bounds(np.where(ok[:, None], poses, 0.0))
        idx = np.flatnonzero(ok)
        if len(idx):
            ok[idx] = ~self.hits(poses[idx])
        if self.relief is not None:
            rx, ry, radius, inner = self.relief
            near = np.flatnonzero(~ok & (np.hypot(poses[:, 0] - rx, poses[:, 1] - ry) <= radius))
            if len(near):
                ok[near] = inner.free(poses[near])
        return ok

    def free_one(self, x: float, y: float, yaw: float) -> bool:
        """Scalar :meth:`free` for one pose (used as an OMPL validity checker).

        Pure Python: a grid hash of convex obstacle pieces and a separating-axis
        test (touching counts as a collision), a few microseconds per call.
        """
        if self._free_one(x, y, yaw):
            return True
        if self.relief is not None:
            rx, ry, radius, inner = self.relief
            return math.hypot(x - rx, y - ry) <= radius and inner.free_one(x, y, yaw)
        return False

    def _free_one(self, x: float, y: float, yaw: float) -> bool:
        c, s = math.cos(yaw), math.sin(yaw)
        hl, hw = self.half_length, self.half_width
        (xmin, xmax), (ymin, ymax) = self.bounds
        m = self.margin
        ex = hl * abs(c) + hw * abs(s)  # half extents of the footprint's bounding box
        ey = hl * abs(s) + hw * abs(c)
        if not (xmin + m <= x - ex and x + ex <= xmax - m and ymin + m <= y - ey and y + ey <= ymax - m):
            return False  # also catches NaN
        cell = self._cell
        grid = self._grid
        seen: set[int] = set()
        for ix in range(math.floor((x - ex) / cell), math.floor((x + ex) / cell) + 1):
            for iy in range(math.floor((y - ey) / cell), math.floor((y + ey) / cell) + 1):
                for i in grid.get((ix, iy), ()):
                    if i in seen:
                        continue
                    seen.add(i)
                    pts, normals, (bx0, by0, bx1, by1) = self._pieces[i]
                    if bx1 < x - ex or bx0 > x + ex or by1 < y - ey or by0 > y + ey:
                        continue
                    if _overlaps(x, y, c, s, hl, hw, pts, normals):
                        return False
        return True

    def colliding(self, pose: np.ndarray) -> list[str]:
        """Names of what one pose collides with (``"bounds"``, ``"keep-out NAME"``, ``"panel ID"``)."""
        pose = np.asarray(pose, dtype=float).reshape(1, 3)
        out = [] if self.in_bounds(pose)[0] else ["bounds"]
        if self._tree is not None:
            hit = self._tree.query(self.footprints(pose)[0], predicate="intersects")
            out += [self.obstacle_names[i] for i in sorted(int(h) for h in hit)]
        return out

    def clearance(self, poses: np.ndarray) -> np.ndarray:
        """(N,) distance [m] from the (margin-grown) footprint to the nearest obstacle or bounds edge.

        ``0`` for poses that are not free. Obstacles farther than the bounds
        edge do not matter: the result is the minimum of both distances.
        """
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        ok = self.free(poses)
        out = np.zeros(len(poses))
        idx = np.flatnonzero(ok)
        if not len(idx):
            return out
        cr = self.corners(poses[idx])
        (xmin, xmax), (ymin, ymax) = self.bounds
        m = self.margin
        d_bounds = np.minimum.reduce(
            [
                cr[..., 0].min(axis=1) - (xmin + m),
                (xmax - m) - cr[..., 0].max(axis=1),
                cr[..., 1].min(axis=1) - (ymin + m),
                (ymax - m) - cr[..., 1].max(axis=1),
            ]
        )
        d = d_bounds
        if self._tree is not None:
            geoms = shapely.polygons(cr)
            (qi, _), dist = self._tree.query_nearest(geoms, return_distance=True, all_matches=False)
            d_obs = np.full(len(idx), np.inf)
            np.minimum.at(d_obs, qi, dist)
            d = np.minimum(d_bounds, d_obs)
        out[idx] = d
        return out


#: radius [m] around the start within which the start's relief applies, in footprint lengths plus turning
#: circles: room to drive out (see :func:`plan_checker`)
RELIEF_FOOTPRINTS, RELIEF_TURNS = 1.0, 2.0


def plan_checker(scenario: Scenario) -> FootprintChecker:
    """The planner's footprint checker: ``mission.clearance`` kept from the solids (``spec/scenario.md``).

    When the start pose itself is closer than that to a solid (it is never touching one: the loader
    refuses that), the rover may drive out: within ``RELIEF_FOOTPRINTS`` footprint lengths plus
    ``RELIEF_TURNS`` turning radii of the start, the footprint keeps only the start's own distance
    to the solids (every other rule holds everywhere).
    """
    c = float(scenario.mission.clearance)
    full = FootprintChecker(scenario, solid_clearance=c)
    start = np.asarray(scenario.site.start, dtype=float)
    if full.free(start[None])[0] or c <= 0.0:
        return full
    exact = FootprintChecker(scenario)
    fp = exact.footprints(start[None])[0]
    solids = [g for g, k in zip(exact.obstacles, _solid_flags(scenario), strict=True) if k]
    d = min((float(shapely.distance(fp, g)) for g in solids), default=c)
    r = scenario.robot
    radius = RELIEF_FOOTPRINTS * max(r.footprint) + RELIEF_TURNS * r.turning_radius
    return FootprintChecker(scenario, solid_clearance=c, relief=(start[0], start[1], radius, 0.999 * d))


def _solid_flags(scenario: Scenario) -> list[bool]:
    """Per obstacle of a :class:`FootprintChecker` (keep-outs, then panels): is it a solid?"""
    return [k.height > 0.0 for k in scenario.site.keep_out] + [True] * len(scenario.panels)


def _overlaps(x, y, c, s, hl, hw, pts, normals) -> bool:
    """Separating-axis test: closed rectangle (centre, axes ``(c, s)``, half sizes) vs closed convex piece."""
    # the rectangle's own axes
    pa = [(px - x) * c + (py - y) * s for px, py in pts]
    if min(pa) > hl or max(pa) < -hl:
        return False
    pb = [(py - y) * c - (px - x) * s for px, py in pts]
    if min(pb) > hw or max(pb) < -hw:
        return False
    # the piece's edge normals
    for nx, ny, lo, hi in normals:
        centre = x * nx + y * ny
        radius = hl * abs(c * nx + s * ny) + hw * abs(c * ny - s * nx)
        if centre + radius < lo or centre - radius > hi:
            return False
    return True
