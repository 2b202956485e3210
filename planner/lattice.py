r"""Where the rover can drive: a lattice of Reeds-Shepp motion primitives in SE(2), searched from the start.

Drivability is decided before the set cover (:mod:`planner.plan`): a candidate stance is offered to
it only when this structure holds a concrete, checked drive to it from the start. The same drive,
reversed, brings the rover back: a Reeds-Shepp car drives any path backwards at the same cost, so
"to the start" and "from the start" are the same question. And the drive planner
(:mod:`planner.drives`) falls back on it, so that a drive leg between two drivable stances always
exists.

The lattice (a Hybrid-A*-style search, deterministic):

- motion primitives: arcs of length :data:`STEP` [m] forward and backward, at the curvatures
  ``0, ±1/(3ρ), ±1/ρ`` (``ρ = robot.turning_radius``); a heading changes by ``STEP/ρ`` or a third
  of it per primitive, so a rover can follow a skewed aisle and turn round in several moves (three-point
  turns and the like come out of the search, they are not scripted);
- states are continuous ``(x, y, yaw)``; a breadth-first search from the start (vectorised, one
  wave of primitives at a time) keeps the first state to reach each bucket (a cell of
  :data:`CELL` [m] and one of :data:`HEADINGS` heading bins) and the primitive that led to it;
- a state is free when the rover footprint there keeps the clearance of
  :class:`planner.collision.FootprintChecker` (solids grown by ``mission.clearance``, flat keep-outs,
  bounds); every primitive is checked at :data:`SAMPLES` poses along it (at most 0.125 m apart, so a
  path made of primitives has the spacing ``spec/plan.md`` asks of a drive). The test is vectorised:
  the bounds corner by corner, the obstacles through a distance field of the grown obstacles (a
  raster of :data:`RASTER` [m], a lower bound on the true distance) against :data:`CIRCLES` circles
  that cover the footprint; a pose the distance field cannot clear, and cannot prove blocked (an
  obstacle closer to the base origin than half the rover width), is decided by the exact checker;
- a candidate pose is drivable when a Reeds-Shepp curve from one of the reached states near it (same
  or neighbouring cell, heading within two bins) to the pose itself is free at every sample
  (:meth:`DriveLattice.connect`); the lattice path to that state plus the curve is its drive.

What the lattice does not find is reported as not drivable (the search is complete for the
primitives and buckets it has, not for every continuous path): the plan lists what only such stances
reach in ``uncovered``, with that reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy import ndimage

from planner.collision import FootprintChecker
from wbc.params import RobotParams

#: arc length of a motion primitive [m]
STEP = 0.5
#: poses checked along each primitive (its end included), at least: at most STEP / SAMPLES apart, and
#: more on a tight turning radius so that the heading turns at most MAX_TURN between two of them
SAMPLES = 4
MAX_TURN = 0.18
#: bucket cell size [m] and heading bins
CELL = 0.5
HEADINGS = 24
#: distance-field raster [m]
RASTER = 0.05
#: circles covering the footprint along its length
CIRCLES = 4
#: arc step [m] of the junction curves to candidate poses (at most MAX_TURN * rho)
JUNCTION_STEP = 0.15
#: junction attempts per candidate (nearest reached states first)
JUNCTION_TRIES = 4


@dataclass(frozen=True)
class Junction:
    """How a pose joins the lattice: the reached state ``slot`` and the free curve (K, 3) from that
    state's pose to the pose (both ends included)."""

    slot: int
    curve: np.ndarray


class DriveLattice:
    """The reachable part of SE(2) from a start pose, for one scenario's footprint checker.

    Args:
        checker: the footprint checker with the clearance (and the start's relief) of the plan.
        robot: for the footprint and the turning radius.
        start: the start pose ``(x, y, yaw)``.
    """

    def __init__(self, checker: FootprintChecker, robot: RobotParams, start) -> None:
        self.checker = checker
        self.robot = robot
        self.start = np.asarray(start, dtype=float).reshape(3)
        (self.xmin, xmax), (self.ymin, ymax) = checker.bounds
        self.nx = max(1, math.ceil((xmax - self.xmin) / CELL))
        self.ny = max(1, math.ceil((ymax - self.ymin) / CELL))
        self.rho = float(robot.turning_radius)
        self._raster(checker)
        self._primitives()
        self.exact_checks = 0
        self._search()

    # ------------------------------------------------------------------ free poses
    def _raster(self, checker: FootprintChecker) -> None:
        """Distance field [m] of the (grown) obstacles on a raster (lower bound after ``- RASTER*sqrt 2``)."""
        (x0, x1), (y0, y1) = checker.bounds
        g = RASTER
        self.gx0, self.gy0 = x0 - g, y0 - g
        mx = int(math.ceil((x1 - x0) / g)) + 3
        my = int(math.ceil((y1 - y0) / g)) + 3
        occ = np.zeros((mx, my), dtype=bool)
        reach = g / math.sqrt(2.0)
        for geom in checker.obstacles:
            bx0, by0, bx1, by1 = geom.bounds
            i0 = max(0, int((bx0 - reach - self.gx0) / g))
            i1 = min(mx, int((bx1 + reach - self.gx0) / g) + 2)
            j0 = max(0, int((by0 - reach - self.gy0) / g))
            j1 = min(my, int((by1 + reach - self.gy0) / g) + 2)
            if i1 <= i0 or j1 <= j0:
                continue
            ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1), indexing="ij")
            cx = self.gx0 + (ii + 0.5) * g
            cy = self.gy0 + (jj + 0.5) * g
            hit = shapely.dwithin(geom, shapely.points(cx.ravel(), cy.ravel()), reach)
            occ[ii.ravel()[hit], jj.ravel()[hit]] = True
        if occ.any():
            self.field = ndimage.distance_transform_edt(~occ, sampling=g)
        else:
            self.field = np.full(occ.shape, np.inf)
        self.field_slack = g * math.sqrt(2.0)  # lower bound: field - slack; upper bound: field + slack
        length, width = (float(v) for v in self.robot.footprint)
        m = checker.margin
        self.half_length, self.half_width = 0.5 * length + m, 0.5 * width + m
        k = CIRCLES
        self.circle_x = -self.half_length + self.half_length / k * (2 * np.arange(k) + 1)
        self.circle_r = math.hypot(self.half_length / k, self.half_width)
        span = max(0.0, self.half_length - self.half_width)
        self.inner_x = np.linspace(-span, span, 3)

    def _field_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        i = np.clip(((x - self.gx0) / RASTER).astype(np.int64), 0, self.field.shape[0] - 1)
        j = np.clip(((y - self.gy0) / RASTER).astype(np.int64), 0, self.field.shape[1] - 1)
        return self.field[i, j]

    def free(self, poses: np.ndarray) -> np.ndarray:
        """(N,) bool: the footprint at ``poses`` (N, 3) is free (vectorised; exact where in doubt)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
        c, s = np.cos(th), np.sin(th)
        hl, hw = self.half_length, self.half_width
        (xmin, xmax), (ymin, ymax) = self.checker.bounds
        m = self.checker.margin
        ex = hl * np.abs(c) + hw * np.abs(s)
        ey = hl * np.abs(s) + hw * np.abs(c)
        inside = (x - ex >= xmin + m) & (x + ex <= xmax - m) & (y - ey >= ymin + m) & (y + ey <= ymax - m)
        sure = inside.copy()
        for a in self.circle_x:
            sure &= self._field_at(x + a * c, y + a * s) - self.field_slack > self.circle_r
        # the footprint holds the discs of half its width centred on its axis: an obstacle nearer than
        # that to any of those centres is inside it
        blocked = ~inside
        for a in self.inner_x:
            blocked |= self._field_at(x + a * c, y + a * s) + self.field_slack < self.half_width
        relief = self.checker.relief
        if relief is not None:
            rx, ry, radius, _ = relief
            blocked &= ~(inside & (np.hypot(x - rx, y - ry) <= radius))
        out = sure.copy()
        doubt = np.flatnonzero(~sure & ~blocked)
        if len(doubt):
            self.exact_checks += len(doubt)
            out[doubt] = self.checker.free(poses[doubt])
        return out

    # ------------------------------------------------------------------ primitives
    def _primitives(self) -> None:
        """Sample offsets (P, SAMPLES, 3) in the primitive's start frame, end last."""
        rho = self.rho
        curv = (0.0, 1.0 / (3.0 * rho), -1.0 / (3.0 * rho), 1.0 / rho, -1.0 / rho)
        self.samples = max(SAMPLES, math.ceil(STEP / (MAX_TURN * rho)))
        offs = []
        for d in (1.0, -1.0):
            for k in curv:
                s = d * STEP * np.arange(1, self.samples + 1) / self.samples
                if k == 0.0:
                    offs.append(np.stack([s, np.zeros_like(s), np.zeros_like(s)], axis=1))
                else:
                    th = k * s
                    offs.append(np.stack([np.sin(th) / k, (1.0 - np.cos(th)) / k, th], axis=1))
        self.prims = np.array(offs)  # (P, SAMPLES, 3)

    def _apply(self, states: np.ndarray, prim: np.ndarray | None = None) -> np.ndarray:
        """Sample poses (N, P, SAMPLES, 3) of every primitive (or ``prim`` (N,): one each) from (N, 3)."""
        x, y, th = states[:, 0], states[:, 1], states[:, 2]
        c, s = np.cos(th), np.sin(th)
        off = self.prims[None] if prim is None else self.prims[prim][:, None]  # (1|N, P|1, S, 3)
        c, s = c[:, None, None], s[:, None, None]
        px = x[:, None, None] + c * off[..., 0] - s * off[..., 1]
        py = y[:, None, None] + s * off[..., 0] + c * off[..., 1]
        pt = th[:, None, None] + off[..., 2]
        return np.stack([px, py, pt], axis=-1)

    def bucket(self, poses: np.ndarray) -> np.ndarray:
        """(N,) bucket index of poses (N, 3); -1 outside the grid."""
        poses = np.atleast_2d(poses)
        ix = np.floor((poses[:, 0] - self.xmin) / CELL).astype(np.int64)
        iy = np.floor((poses[:, 1] - self.ymin) / CELL).astype(np.int64)
        ih = (
            np.floor(np.mod(poses[:, 2], 2.0 * math.pi) / (2.0 * math.pi) * HEADINGS).astype(np.int64)
            % HEADINGS
        )
        ok = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        return np.where(ok, (ix * self.ny + iy) * HEADINGS + ih, -1)

    # ------------------------------------------------------------------ search
    def _search(self) -> None:
        n_buckets = self.nx * self.ny * HEADINGS
        self.slot = np.full(n_buckets, -1, dtype=np.int64)
        states, parents, prims = [self.start[None]], [np.array([-1])], [np.array([-1])]
        b0 = self.bucket(self.start[None])[0]
        self.start_ok = bool(self.free(self.start[None])[0])
        n = 1
        if b0 >= 0:
            self.slot[b0] = 0
        frontier = self.start[None] if (self.start_ok and b0 >= 0) else np.zeros((0, 3))
        front_slots = np.array([0]) if len(frontier) else np.zeros(0, dtype=np.int64)
        n_prim = len(self.prims)
        while len(frontier):
            smp = self._apply(frontier)  # (F, P, S, 3)
            ends = smp[:, :, -1, :].reshape(-1, 3)
            b = self.bucket(ends)
            cand = np.flatnonzero(b >= 0)
            cand = cand[self.slot[b[cand]] < 0]
            # first occurrence of each new bucket (generation order: frontier order, then primitive)
            _, first = np.unique(b[cand], return_index=True)
            cand = cand[np.sort(first)]
            if not len(cand):
                break
            f_idx, p_idx = np.divmod(cand, n_prim)
            ok = self.free(smp[f_idx, p_idx].reshape(-1, 3)).reshape(len(cand), self.samples).all(axis=1)
            cand, f_idx, p_idx = cand[ok], f_idx[ok], p_idx[ok]
            new = ends[cand]
            new_slots = n + np.arange(len(cand))
            self.slot[b[cand]] = new_slots
            states.append(new)
            parents.append(front_slots[f_idx])
            prims.append(p_idx)
            n += len(cand)
            frontier, front_slots = new, new_slots
        self.states = np.vstack(states)
        self.parent = np.concatenate(parents)
        self.prim = np.concatenate(prims)
        self.reached = n if self.start_ok else 0

    # ------------------------------------------------------------------ queries
    def path_to(self, slot: int) -> np.ndarray:
        """Poses (K, 3) of the lattice path from the start to reached state ``slot`` (the start first)."""
        chain = []
        while slot > 0:
            chain.append(slot)
            slot = int(self.parent[slot])
        if not chain:
            return self.start[None].copy()
        down = np.array(chain[::-1], dtype=np.int64)
        smp = self._apply(self.states[self.parent[down]], self.prim[down])[:, 0]  # (K, SAMPLES, 3)
        return np.vstack([self.start[None], smp.reshape(-1, 3)])

    def near_slots(self, pose: np.ndarray) -> np.ndarray:
        """Reached states near ``pose`` (3×3 cells, heading within two bins), nearest first."""
        ix = int(math.floor((pose[0] - self.xmin) / CELL))
        iy = int(math.floor((pose[1] - self.ymin) / CELL))
        ih = int(math.floor(np.mod(pose[2], 2 * math.pi) / (2 * math.pi) * HEADINGS)) % HEADINGS
        out = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                cx, cy = ix + dx, iy + dy
                if not (0 <= cx < self.nx and 0 <= cy < self.ny):
                    continue
                for dh in (-2, -1, 0, 1, 2):
                    s = self.slot[(cx * self.ny + cy) * HEADINGS + (ih + dh) % HEADINGS]
                    if s >= 0 and s < len(self.states):
                        out.append(int(s))
        if not out:
            return np.zeros(0, dtype=np.int64)
        st = self.states[out]
        dth = np.abs((st[:, 2] - pose[2] + math.pi) % (2 * math.pi) - math.pi)
        d = np.hypot(st[:, 0] - pose[0], st[:, 1] - pose[1]) + self.rho * dth
        order = np.lexsort((np.array(out), d))
        return np.array(out)[order]

    def near_slots_many(self, poses: np.ndarray, count: int) -> list[np.ndarray]:
        """:meth:`near_slots` of many poses (N, 3) at once, the first ``count`` of each."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        n = len(poses)
        if not n:
            return []
        ix = np.floor((poses[:, 0] - self.xmin) / CELL).astype(np.int64)
        iy = np.floor((poses[:, 1] - self.ymin) / CELL).astype(np.int64)
        ih = np.floor(np.mod(poses[:, 2], 2 * math.pi) / (2 * math.pi) * HEADINGS).astype(np.int64) % HEADINGS
        off = np.array([(dx, dy, dh) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dh in (-2, -1, 0, 1, 2)])
        cx, cy = ix[:, None] + off[None, :, 0], iy[:, None] + off[None, :, 1]
        inside = (cx >= 0) & (cx < self.nx) & (cy >= 0) & (cy < self.ny)
        b = (cx * self.ny + cy) * HEADINGS + (ih[:, None] + off[None, :, 2]) % HEADINGS
        slot = np.where(inside, self.slot[np.where(inside, b, 0)], -1)
        ok = (slot >= 0) & (slot < len(self.states))
        st = self.states[np.where(ok, slot, 0)]  # (N, 45, 3)
        dth = np.abs((st[..., 2] - poses[:, None, 2] + math.pi) % (2 * math.pi) - math.pi)
        d = np.hypot(st[..., 0] - poses[:, None, 0], st[..., 1] - poses[:, None, 1]) + self.rho * dth
        d = np.where(ok, d, np.inf)
        order = np.lexsort((np.where(ok, slot, np.iinfo(np.int64).max), d), axis=-1)
        srt = np.take_along_axis(np.where(ok, slot, -1), order, axis=1)[:, :count]
        n_ok = np.minimum(ok.sum(axis=1), count)
        return [srt[i, : n_ok[i]].copy() for i in range(n)]

    def connect(self, poses: np.ndarray) -> list[Junction | None]:
        """How each pose (N, 3) joins the lattice, or None where no junction was found.

        A junction is a free Reeds-Shepp curve (OMPL), sampled every :data:`JUNCTION_STEP`, from a
        reached state near the pose (nearest first, :data:`JUNCTION_TRIES` of them) to the pose.
        """
        from planner.reedsshepp import RSSpace

        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        rs = RSSpace(self.rho, self.checker.bounds)
        out: list[Junction | None] = [None] * len(poses)
        if not self.reached:
            return out
        free_pose = self.free(poses)
        near = self.near_slots_many(poses, JUNCTION_TRIES)
        tries = [near[i] if free_pose[i] else np.zeros(0, dtype=np.int64) for i in range(len(poses))]
        for attempt in range(JUNCTION_TRIES):
            todo = [i for i in range(len(poses)) if out[i] is None and attempt < len(tries[i])]
            if not todo:
                break
            curves = []
            for i in todo:
                a = self.states[tries[i][attempt]]
                curve = rs.sample(a, poses[i], min(JUNCTION_STEP, MAX_TURN * self.rho), cusps=False)[0]
                curve[0], curve[-1] = a, poses[i]
                curves.append(curve)
            counts = [len(c) for c in curves]
            ok = self.free(np.vstack(curves))
            pos = 0
            for i, c, k in zip(todo, curves, counts, strict=True):
                if ok[pos : pos + k].all():
                    out[i] = Junction(int(tries[i][attempt]), c)
                pos += k
        return out

    def start_junction(self) -> Junction:
        """The start pose's own junction (the search's root)."""
        return Junction(0, self.start[None].copy())

    def leg(self, a: Junction, b: Junction) -> np.ndarray:
        """Poses (K, 3) of a drive from junction ``a``'s pose to junction ``b``'s: back along ``a``'s curve,
        along the search tree, out along ``b``'s curve. Every piece was checked.

        The junction curves are sampled again with their cusps among the samples (so that no two
        entries imply a turn tighter than the turning radius) where that sampling is free too.
        """
        mid = tree_path(self, a.slot, b.slot)
        return np.vstack([self._with_cusps(a)[::-1], mid[1:], self._with_cusps(b)[1:]])

    def _with_cusps(self, j: Junction) -> np.ndarray:
        if len(j.curve) <= 2:
            return j.curve
        from planner.reedsshepp import RSSpace

        rs = RSSpace(self.rho, self.checker.bounds)
        pts = rs.sample(j.curve[0], j.curve[-1], min(JUNCTION_STEP, MAX_TURN * self.rho))[0]
        pts[0], pts[-1] = j.curve[0], j.curve[-1]
        return pts if self.free(pts).all() else j.curve


def tree_path(lattice: DriveLattice, a_slot: int, b_slot: int) -> np.ndarray:
    """Poses from reached state ``a_slot`` to ``b_slot`` along the search tree (up to their common
    ancestor, backwards, then down): every piece is a checked primitive, driven one way or the other."""
    up_a, s = [], a_slot
    while s >= 0:
        up_a.append(s)
        s = int(lattice.parent[s]) if s > 0 else -1
    up_b, s = [], b_slot
    while s >= 0:
        up_b.append(s)
        s = int(lattice.parent[s]) if s > 0 else -1
    common = set(up_a) & set(up_b)
    lca = next(s for s in up_a if s in common)
    pa = lattice.path_to(a_slot)[::-1]
    pb = lattice.path_to(b_slot)
    depth = len(up_a) - 1 - up_a.index(lca)  # the lca's index in path_to(a) is its depth
    # path_to lists the start, then the samples of each primitive: the lca state sits at depth * samples
    cut = depth * lattice.samples
    down = pa[: len(pa) - cut]  # from a back to the lca (inclusive)
    rest = pb[cut + 1 :]
    return np.vstack([down, rest])


__all__ = ["CELL", "HEADINGS", "DriveLattice", "Junction", "STEP", "tree_path"]
