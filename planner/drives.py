r"""Drive legs between stances: Reeds-Shepp paths that keep the rover footprint free.

A leg is planned in OMPL's Reeds-Shepp state space (``robot.turning_radius``),
with :class:`planner.collision.FootprintChecker` deciding what is free:

1. the direct Reeds-Shepp curve between the two poses is sampled and checked
   in one vectorised call (most legs on open ground need nothing else);
2. otherwise a guide path is taken from the clearance grid of
   :mod:`planner.geodesic` (Dijkstra through cells whose centre is at least
   half the rover width from every obstacle, preferring the middle of
   aisles); poses every ~1.6 m along it, headed along the path (or all
   reversed, whichever leaves fewer blocked pieces), are joined by
   Reeds-Shepp curves, and each blocked piece is re-planned by RRT-Connect
   (OMPL RNG seeded per piece from ``seed``, the checker as validity checker,
   stopped on the first exact solution or after ``max_iterations``; OMPL's
   ``reduceVertices`` with a fixed step count) in a box around it, then in
   the whole site;
   Before that, a complete clearance grid (:func:`planner.geodesic.connected`)
   proves some legs impossible (the goal is walled in): those raise
   :class:`DriveError` at once;
3. with no guide path at all (a passage too narrow for the guide grid),
   RRT-Connect over the whole site decides, and raises :class:`DriveError`
   when it finds nothing;
4. a deterministic shortcut replaces runs of waypoints by single
   Reeds-Shepp curves where those are free (exponential + binary search
   along the chain, repeated while it gets shorter).

The result is sampled along each Reeds-Shepp curve at equal arc length, at
most ``step`` apart (default ``min(0.1, 0.1 * turning_radius)`` [m], so
consecutive entries are at most 0.1 m and 0.1 rad apart, half the limits of
``spec/plan.md``), and every entry is re-checked with the checker.
``DrivePath.length`` is the polyline length of the ``(x, y)`` entries, which a
checker can recompute; with this sampling it is within
:math:`(\Delta s/\rho)^2/24` (relative, :math:`<5\cdot10^{-4}`) of the
Reeds-Shepp curve length.

Headings: the interior entries are continuous (unwrapped from the first
entry); the last entry is the goal pose as given, so the last heading step
may differ by a multiple of 2 pi: compare headings wrapped, as the spec does.

Determinism: the same inputs and ``seed`` give byte-identical paths (the
search uses no time limit unless it runs out of iterations, which fails the
leg; RNG seeds come from ``seed``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control.errors import LunarsweepError
from planner.collision import FootprintChecker
from planner.reedsshepp import RSSpace, wrap
from wbc.params import RobotParams

MAX_STEP = 0.25  # [m] spec limit between consecutive entries
MAX_TURN = 0.2  # [rad] spec limit between consecutive entries
COARSE_STEP = 0.3  # [m] arc step of the quick rejection pass before a curve is checked at full resolution
GUIDED_ITERATIONS = 3000  # RRT-Connect iterations of a guided repair when a lattice fallback stands by


class DriveError(LunarsweepError):
    """No collision-free drive path exists (or none was found) between two poses."""


@dataclass(frozen=True)
class DrivePath:
    """One drive leg.

    Attributes:
        path: base poses (K, 3) ``[x, y, yaw]`` [m, m, rad]; the first and last
            rows equal the requested endpoint poses exactly.
        length: polyline length of ``path[:, :2]`` [m].
        method: ``"direct"`` (one Reeds-Shepp curve) or ``"search"`` (RRT-Connect + shortcut).
        waypoints: poses (M, 3) joined by single Reeds-Shepp curves (M = 2 for ``"direct"``).
    """

    path: np.ndarray
    length: float
    method: str
    waypoints: np.ndarray


def polyline_length(path: np.ndarray) -> float:
    """Length [m] of the ``(x, y)`` polyline of a pose sequence (K, 3)."""
    d = np.diff(np.asarray(path, dtype=float)[:, :2], axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def leg_seed(seed: int, leg: int) -> int:
    """A positive 31-bit RNG seed for leg ``leg`` derived from the global ``seed`` (OMPL refuses 0)."""
    h = (int(seed) * 0x9E3779B1 + (int(leg) + 1) * 0x85EBCA77) & 0xFFFFFFFF
    h ^= h >> 15
    h = (h * 0x2C1B3C6D) & 0xFFFFFFFF
    h ^= h >> 12
    return int(h % 0x7FFFFFFE) + 1


def _free_curve(rs: RSSpace, checker: FootprintChecker, p, q, step: float) -> np.ndarray | None:
    """The Reeds-Shepp curve p -> q sampled at ``step`` if it is free there, else None.

    A coarse pass (no cusp refinement) rejects most blocked curves early.
    """
    if step < COARSE_STEP and not checker.free(rs.sample(p, q, COARSE_STEP, cusps=False)[0]).all():
        return None
    pts = rs.sample(p, q, step)[0]
    return pts if checker.free(pts).all() else None


def _curve_free(rs: RSSpace, checker: FootprintChecker, p, q, step: float) -> bool:
    """The curve p -> q is free at samples ``step`` apart (no cusp refinement: a search's test; the
    chain it builds is sampled and checked again in full)."""
    if step < COARSE_STEP and not checker.free(rs.sample(p, q, COARSE_STEP, cusps=False)[0]).all():
        return False
    return bool(checker.free(rs.sample(p, q, step, cusps=False)[0]).all())


def _chain(rs: RSSpace, waypoints: np.ndarray, step: float) -> np.ndarray:
    """Poses along the Reeds-Shepp curves joining ``waypoints``, at most ``step`` of arc apart, the
    cusps among them (:meth:`RSSpace.sample`)."""
    parts = [rs.sample(waypoints[i], waypoints[i + 1], step)[0] for i in range(len(waypoints) - 1)]
    return np.vstack([parts[0]] + [p[1:] for p in parts[1:]])


def _check_spacing(path: np.ndarray) -> None:
    d = np.diff(path, axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    dyaw = np.abs(wrap(d[:, 2]))
    if len(d) and (ds.max() > MAX_STEP or dyaw.max() > MAX_TURN):
        raise DriveError(
            f"internal error: drive path spacing {ds.max():.3f} m / {dyaw.max():.3f} rad exceeds "
            f"{MAX_STEP} m / {MAX_TURN} rad"
        )


def plan_drive(
    from_pose,
    to_pose,
    checker: FootprintChecker,
    robot: RobotParams,
    bounds,
    seed: int,
    *,
    step: float | None = None,
    max_iterations: int = 20_000,
    resolution: float = 0.04,
    time_limit: float = 30.0,
    fallback: np.ndarray | None = None,
) -> DrivePath:
    """Plan one collision-free Reeds-Shepp drive from ``from_pose`` to ``to_pose``.

    Args:
        from_pose: start base pose ``(x, y, yaw)`` [m, m, rad].
        to_pose: goal base pose ``(x, y, yaw)`` [m, m, rad].
        checker: footprint checker of the scenario (bounds, keep-outs, panel footprints).
        robot: robot parameters (``turning_radius`` [m]).
        bounds: ``((xmin, xmax), (ymin, ymax))`` [m], the sampling region of the search
            (``site.bounds``).
        seed: RNG seed of this leg (e.g. :func:`leg_seed` of the plan seed and the leg index).
        step: largest arc length between output entries [m]; default
            ``min(0.1, 0.1 * turning_radius)``; at most ``min(0.25, 0.2 * turning_radius)``.
        max_iterations: RRT-Connect iteration cap; reaching it raises :class:`DriveError`.
        resolution: motion validation resolution of the search [m] along the curve.
        time_limit: wall-clock safety cap of one search [s]; a search that hits it
            raises :class:`DriveError` (set it so it never binds, for determinism).
        fallback: a known free drive (K, 3) from ``from_pose`` to ``to_pose`` (the drive lattice's,
            :meth:`planner.lattice.DriveLattice.leg`, entries at most 0.25 m / 0.2 rad apart). When the
            direct curve is blocked, it is shortened (:func:`shortcut_path`) and returned: no search,
            no failure.

    Returns:
        The :class:`DrivePath`.

    Raises:
        DriveError: an endpoint is not free, or no path was found.
    """
    p0 = np.array(from_pose, dtype=float).reshape(3)
    p1 = np.array(to_pose, dtype=float).reshape(3)
    r = float(robot.turning_radius)
    if not (np.isfinite(p0).all() and np.isfinite(p1).all()):
        raise DriveError(f"drive endpoints must be finite, got {p0.tolist()} -> {p1.tolist()}")
    ds_max = min(MAX_STEP, MAX_TURN * r)
    step = min(0.1, 0.1 * r) if step is None else float(step)
    if not (0.0 < step <= ds_max + 1e-12):
        raise ValueError(f"step must be in (0, {ds_max:.4g}] m for turning radius {r} m, got {step}")
    for name, p in (("start", p0), ("goal", p1)):
        if not checker.free(p[None])[0]:
            raise DriveError(
                f"drive {name} pose (x={p[0]:.3f} m, y={p[1]:.3f} m, yaw={p[2]:.3f} rad) is not free: "
                f"the rover footprint collides with {', '.join(checker.colliding(p))}"
            )
    rs = RSSpace(r, bounds)
    if np.array_equal(p0, p1):
        path = np.vstack([p0, p1])
        return DrivePath(path=path, length=0.0, method="direct", waypoints=path.copy())
    # 1. direct Reeds-Shepp curve
    path = _free_curve(rs, checker, p0, p1, step)
    if path is not None:
        return _finish(path, np.vstack([p0, p1]), "direct")
    if fallback is not None:
        # the clearance-grid guide first (short paths through the aisles), with local repairs only;
        # whatever it does not finish, the drive lattice's path (known free) does
        ctx = _SearchContext(rs, checker, r, bounds, seed, GUIDED_ITERATIONS, resolution, time_limit)
        try:
            waypoints = _guided(ctx, p0, p1, step, whole_site=False)
        except DriveError:
            waypoints = None
        if waypoints is not None:
            waypoints = _shortcut(rs, waypoints, checker, step)
            path = _chain(rs, waypoints, step)
            path[0], path[-1] = p0, p1
            if checker.free(path).all():
                return _finish(path, waypoints, "search")
        path = shortcut_path(rs, np.asarray(fallback, dtype=float), checker)
        path[0], path[-1] = p0, p1
        bad = np.flatnonzero(~checker.free(path))
        if len(bad):
            at = path[int(bad[0])].tolist()
            raise DriveError(f"internal error: the drive lattice's path collides at {at}")
        return _finish(path, path[[0, -1]], "lattice")
    # 2. follow a guide path on the clearance grid, repairing blocked pieces with RRT-Connect
    from planner.geodesic import connected

    if not connected(checker, p0, p1):
        raise DriveError(
            f"no drive can reach (x={p1[0]:.2f} m, y={p1[1]:.2f} m) from (x={p0[0]:.2f} m, y={p0[1]:.2f} m): "
            "the two poses are in regions separated by obstacles or the bounds that the rover "
            f"(footprint {2 * checker.half_length:.2f} m x {2 * checker.half_width:.2f} m) cannot pass; "
            "widen the gap or move the pose"
        )
    ctx = _SearchContext(rs, checker, r, bounds, seed, max_iterations, resolution, time_limit)
    waypoints = _guided(ctx, p0, p1, step)
    if waypoints is None:
        # 3. no guide: RRT-Connect over the whole site (raises DriveError when it fails)
        waypoints = ctx.rrt(p0, p1, bounds, leg=0)
    waypoints = _shortcut(rs, waypoints, checker, step)
    path = _chain(rs, waypoints, step)
    path[0], path[-1] = p0, p1
    bad = np.flatnonzero(~checker.free(path))
    if len(bad):
        i = int(bad[0])
        raise DriveError(
            f"drive {p0.tolist()} -> {p1.tolist()}: the searched path collides at entry {i} "
            f"{path[i].tolist()} with {', '.join(checker.colliding(path[i]))}; retry with a finer "
            f"resolution (now {resolution} m)"
        )
    return _finish(path, waypoints, "search")


def _finish(path: np.ndarray, waypoints: np.ndarray, method: str) -> DrivePath:
    """Unwrap the interior headings (continuous from the first entry), check the spacing, measure."""
    if len(path) > 2:
        yaw = path[0, 2] + np.concatenate([[0.0], np.cumsum(wrap(np.diff(path[:-1, 2])))])
        path[:-1, 2] = yaw
    _check_spacing(path)
    return DrivePath(path=path, length=polyline_length(path), method=method, waypoints=waypoints)


@dataclass
class _SearchContext:
    rs: RSSpace
    checker: FootprintChecker
    radius: float
    bounds: tuple
    seed: int
    max_iterations: int
    resolution: float
    time_limit: float

    def rrt(self, p0, p1, bounds, leg: int) -> np.ndarray:
        return _search(
            self.rs,
            p0,
            p1,
            self.checker,
            self.radius,
            leg_seed(self.seed, leg),
            self.max_iterations,
            self.resolution,
            self.time_limit,
            bounds,
        )


def _guide_waypoints(poly: np.ndarray, p0: np.ndarray, p1: np.ndarray, spacing: float, reverse: bool):
    """Poses every ``spacing`` [m] along a smoothed guide polyline, headed along it (or against it)."""
    pts = poly.copy()
    if len(pts) > 4:  # moving average of the grid staircase, endpoints kept
        k = 2
        sm = pts.copy()
        for i in range(1, len(pts) - 1):
            lo, hi = max(0, i - k), min(len(pts), i + k + 1)
            sm[i] = pts[lo:hi].mean(axis=0)
        pts = sm
    seg = np.hypot(*np.diff(pts, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    m = max(1, round(total / spacing))
    si = np.linspace(0.0, total, m + 1)
    xy = np.stack([np.interp(si, s, pts[:, 0]), np.interp(si, s, pts[:, 1])], axis=1)
    if len(xy) < 3:
        return np.vstack([p0, p1])
    d = xy[2:] - xy[:-2]
    yaw = np.arctan2(d[:, 1], d[:, 0]) + (math.pi if reverse else 0.0)
    mid = np.column_stack([xy[1:-1], wrap(yaw)])
    return np.vstack([p0, mid, p1])


def _guided(ctx: _SearchContext, p0: np.ndarray, p1: np.ndarray, step: float, whole_site: bool = True
            ) -> np.ndarray | None:
    """Waypoints along the clearance-grid guide path joined by free Reeds-Shepp curves, or None.

    A blocked piece is repaired by RRT-Connect in a box around it, then (``whole_site``) in the whole site.
    """
    from planner.geodesic import geodesic_grid

    rs, checker = ctx.rs, ctx.checker
    poly = geodesic_grid(checker).path(p0, p1)
    if poly is None:
        return None
    best = None
    for reverse in (False, True):
        wp = _guide_waypoints(poly, p0, p1, spacing=max(1.5, 2.0 * ctx.radius), reverse=reverse)
        ok = [_curve_free(rs, checker, wp[i], wp[i + 1], step) for i in range(len(wp) - 1)]
        key = (ok.count(False), _chain_length(rs, wp))
        if best is None or key < best[0]:
            best = (key, wp, ok)
    _, wp, ok = best
    if all(ok):
        return wp
    # repair each blocked piece (merged runs of blocked curves) with a local RRT-Connect
    out = [wp[0]]
    i, n = 0, len(wp)
    (xmin, xmax), (ymin, ymax) = ctx.bounds
    while i < n - 1:
        if ok[i]:
            out.append(wp[i + 1])
            i += 1
            continue
        j = i
        while j < n - 1 and not ok[j]:
            j += 1
        a, b = wp[i], wp[j]
        # both ends must be free poses; guide waypoints need not be
        while not checker.free(a[None])[0] and i > 0:
            i -= 1
            a = wp[i]
            del out[-1]
        while not checker.free(b[None])[0] and j < n - 1:
            j += 1
            b = wp[j]
        pad = 6.0  # [m]
        box = (
            (max(xmin, min(a[0], b[0]) - pad), min(xmax, max(a[0], b[0]) + pad)),
            (max(ymin, min(a[1], b[1]) - pad), min(ymax, max(a[1], b[1]) + pad)),
        )
        try:
            piece = ctx.rrt(a, b, box, leg=i + 1)
        except DriveError:
            if not whole_site:
                raise
            piece = ctx.rrt(a, b, ctx.bounds, leg=i + 1)
        out += list(piece[1:])
        i = j
    return np.array(out)


def _search(rs, p0, p1, checker, r, seed, max_iterations, resolution, time_limit, bounds) -> np.ndarray:
    """Seeded RRT-Connect in the Reeds-Shepp space over ``bounds``, then OMPL reduceVertices (fixed steps)."""
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) if int(seed) > 0 else 1)
    rs = RSSpace(rs.radius, bounds)
    ob = rs.ob
    space = rs.space
    si = ob.SpaceInformation(space)
    free_one = checker.free_one
    si.setStateValidityChecker(lambda s: free_one(s.getX(), s.getY(), s.getYaw()))
    space.setup()
    space.setLongestValidSegmentFraction(min(1.0, resolution / space.getMaximumExtent()))
    si.setup()
    pdef = ob.ProblemDefinition(si)
    start, goal = space.allocState(), space.allocState()
    rs.set(start, p0)
    rs.set(goal, p1)
    pdef.setStartAndGoalStates(start, goal, 1e-9)
    planner = og.RRTConnect(si)
    planner.setRange(max(4.0 * r, 2.0))  # [m]
    planner.setProblemDefinition(pdef)
    planner.setup()
    count = [0]

    def stop() -> bool:
        count[0] += 1
        return count[0] > max_iterations

    ptc = ob.plannerOrTerminationCondition(
        ob.PlannerTerminationCondition(stop), ob.timedPlannerTerminationCondition(float(time_limit))
    )
    planner.solve(ptc)
    if not pdef.hasExactSolution():
        reason = "iteration cap" if count[0] > max_iterations else f"time limit {time_limit} s"
        raise DriveError(
            f"no collision-free drive found from (x={p0[0]:.2f}, y={p0[1]:.2f}, yaw={p0[2]:.2f}) to "
            f"(x={p1[0]:.2f}, y={p1[1]:.2f}, yaw={p1[2]:.2f}) within the {reason} "
            f"({max_iterations} RRT-Connect iterations, turning radius {r} m): the goal may be enclosed "
            "by obstacles or reachable only through gaps narrower than the rover footprint"
        )
    path = pdef.getSolutionPath()
    simplifier = og.PathSimplifier(si)
    simplifier.reduceVertices(path, 200, 50, 0.33)
    simplifier.collapseCloseVertices(path, 100, 30)
    n = path.getStateCount()
    pts = np.array(
        [[path.getState(i).getX(), path.getState(i).getY(), path.getState(i).getYaw()] for i in range(n)]
    )
    pts[0], pts[-1] = p0, p1
    return pts


def _shortcut(
    rs: RSSpace,
    waypoints: np.ndarray,
    checker: FootprintChecker,
    step: float,
    spacing: float = 0.5,
    passes: int = 3,
) -> np.ndarray:
    """Deterministic shortcutting of a free chain of Reeds-Shepp curves.

    Each pass places waypoints every ``spacing`` [m] along the current chain
    and walks it: from the current waypoint, jump to the goal if a single
    free Reeds-Shepp curve reaches it, else to the farthest waypoint found by
    an exponential then binary search over free single curves. Stops when a
    pass no longer shortens the chain.
    """

    def free(i: int, j: int) -> bool:
        return _curve_free(rs, checker, dense[i], dense[j], step)

    best = waypoints
    best_len = _chain_length(rs, best)
    for _ in range(passes):
        dense = _chain(rs, best, spacing)
        out = [dense[0]]
        i, n = 0, len(dense)
        while i < n - 1:
            if free(i, n - 1):
                j = n - 1
            else:
                good, span = i + 1, 2
                while i + span < n - 1 and free(i, i + span):
                    good, span = i + span, 2 * span
                bad = min(i + span, n - 1)
                while bad - good > 1:
                    mid = (good + bad) // 2
                    if free(i, mid):
                        good = mid
                    else:
                        bad = mid
                j = good
            out.append(dense[j])
            i = j
        cand = np.array(out)
        cand_len = _chain_length(rs, cand)
        if cand_len >= best_len - 1e-6:
            break
        best, best_len = cand, cand_len
    return best


def shortcut_path(rs: RSSpace, poses: np.ndarray, checker: FootprintChecker, step: float | None = None
                  ) -> np.ndarray:
    """A free pose path (K, 3) shortened by single Reeds-Shepp curves where those are free.

    Greedy and deterministic: from the current entry, the farthest later entry that one free curve
    reaches (exponential then binary search over the entries; curves sampled every ``step`` [m] without
    cusp refinement, which keeps the spec's spacing: the heading turns at most ``step / radius``);
    where none does, the path's own next entry. The first and last entries are kept.
    """
    n = len(poses)
    if n <= 2:
        return poses.copy()
    step = min(0.15, 0.9 * MAX_TURN * rs.radius) if step is None else float(step)

    def curve(i: int, j: int) -> np.ndarray | None:
        pts = rs.sample(poses[i], poses[j], step, cusps=False)[0]
        return pts if checker.free(pts).all() else None

    def final(i: int, j: int) -> np.ndarray | None:  # the accepted curve, its cusps among the samples
        pts = rs.sample(poses[i], poses[j], step)[0]
        return pts if checker.free(pts).all() else None

    out = [poses[:1]]
    i = 0
    while i < n - 1:
        best_j, best = i + 1, None
        span = 2
        last_ok = None
        while i + span < n:
            c = curve(i, i + span)
            if c is None:
                break
            last_ok, best_j, best = i + span, i + span, c
            span *= 2
        hi = min(i + span, n - 1)
        lo = best_j
        if last_ok is not None and hi > lo:
            c = curve(i, hi)
            if c is not None:
                lo, best = hi, c
            else:
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    c = curve(i, mid)
                    if c is not None:
                        lo, best = mid, c
                    else:
                        hi = mid
            best_j = lo
        if best is not None and best_j > i + 1:
            best = final(i, best_j)
        if best is None or best_j == i + 1:
            out.append(poses[i + 1:i + 2])
            i += 1
        else:
            out.append(best[1:])
            i = best_j
    return np.vstack(out)


def _chain_length(rs: RSSpace, waypoints: np.ndarray) -> float:
    return float(sum(rs.distance(waypoints[i], waypoints[i + 1]) for i in range(len(waypoints) - 1)))
