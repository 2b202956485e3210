r"""Clear strokes: which (candidate stance, stroke) pairs keep the boom and pad clear of every solid.

A stroke is *clear* from a stance (``spec/plan.md``) when at every point of it the deflected boom
(the lumped-compliance boom is the straight segment from the pivot to the pad on the face, see
:mod:`planner.boomshape`) as a capsule of ``boom_radius``, and the pad seated on the face, keep
``mission.clearance`` from every solid (``spec/scenario.md``, *Solids*) and the ground, except the
stroke's own panel; and it is *accessible* when a clear boom move joins it to the stowed boom. The
checks here are those of whole regions, so that no sample spacing enters:

- **boom over a stroke**: the union of the boom segments from the pivot ``P`` to the points of a
  straight stroke ``T0 → T1`` is the triangle ``P T0 T1``; with the approach and the lift-off (the
  pad moves along the face normal between the face and the standoff ``S = T + s n``,
  :data:`planner.timing.APPROACH_STANDOFF`) the boom stays in the pyramid ``P; T0 T1 S1 S0``, which
  is checked as one shape, swept by ``boom_radius``;
- **pad**: the seated pad square swept along the stroke and out to the standoff is a box in the face
  frame that does not depend on the stance (:func:`lane_pad_cells`);
- **access**: the executor's guaranteed way to a stroke end from stowed (and back) is the
  *ray move* of :func:`planner.boompath.ray_moves`: turn at the shortest extension, then extend
  along the ray from the pivot to the standoff (and its reverse for the stow). The boom and the pad
  then stay within :func:`access_radius` of the segment ``P S``, which is checked as a capsule, and
  the turn at the shortest extension within a ball around the pivot (:func:`swing_clear`);
- **own panel**: the stroke's own panel is exempt for the pad, and for the boom where its axis lies
  within ``boom_radius + clearance`` in front of the face plane. The whole panel solid lies behind
  its face plane, and the boom of a stroke lies in front of it (the pivot is in front: the wrist
  alignment is below 90 deg, and so is every standoff point), so a boom point more than
  ``boom_radius + clearance`` in front of the plane keeps the clearance from the panel by
  construction and the own panel needs no query here.

For a (candidate, face) pair a single *envelope* (:mod:`planner.faceenvelope`: the hull of the pivot
and the outer strokes' ends and standoffs, and the hull of the pivot and the standoffs for the access)
decides every stroke of the face at once when it is clear, which is the common case; only the pairs
whose envelope is not clear are checked stroke by stroke (:func:`strokes_clear`), and the
strokes that fail there cell by cell (:func:`cells_clear`).
"""

from __future__ import annotations

import numpy as np

from planner import timing
from planner.boompath import ABOVE_ANGLE, ABOVE_RESERVE, RAY_DEVIATION, SAMPLE_GAP
from planner.boomshape import air_holds
from planner.clearance import NONE, SiteModel
from planner.coverage import Lane, face_point
from planner.field import Panel, Scenario
from wbc.kinematics import forward, inverse, pivot_position

#: angular margin [rad] inside the joint limits within which a face's standoffs (sampled on a grid)
#: count as never clipped by the runner's aim
ENVELOPE_ANGLE = 0.01


def access_radius(scenario: Scenario) -> float:
    """Radius [m] of the capsule around the segment pivot -> standoff that holds a ray move's boom
    and pad (the pad's half diagonal or the boom radius, the ray move's deviation from its ray and
    half the move checker's sample gap)."""
    r = scenario.robot
    return max(r.boom_radius, r.pad_width / np.sqrt(2.0)) + RAY_DEVIATION + 0.5 * SAMPLE_GAP


def axes(panel: Panel, stroke_axis: str) -> tuple[np.ndarray, np.ndarray]:
    """``(along, lateral)`` unit vectors of strokes on a face."""
    return (panel.v, panel.u) if stroke_axis == "slope" else (panel.u, panel.v)


def standoff(points: np.ndarray, panel: Panel) -> np.ndarray:
    """Standoff points (..., 3) [m] in front of face points: where approaches start and lift-offs end."""
    return np.asarray(points, dtype=float) + timing.APPROACH_STANDOFF * panel.normal


def aim(poses: np.ndarray, points: np.ndarray, panel: Panel, robot) -> tuple[np.ndarray, np.ndarray]:
    """Where the runner puts the pad before an approach and after a lift-off, from base ``poses``.

    The standoff of each face point with its joints clipped to the limits, as the runner's aim clips
    them (the benchtop board stands closer to the pivot than the shortest boom; its top needs more
    pitch than the limit at the standoff).

    Returns:
        ``(points (..., 3) [m], clipped (...,) bool)``.
    """
    s = standoff(points, panel)
    q = inverse(np.asarray(poses, dtype=float), s, robot)
    lo, hi = np.asarray(robot.joint_lower, dtype=float), np.asarray(robot.joint_upper, dtype=float)
    qc = np.clip(q, lo, hi)
    clipped = np.any(qc != q, axis=-1)
    return forward(np.asarray(poses, dtype=float), qc, robot), clipped


def swing_clear(site: SiteModel, scenario: Scenario, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M,) bool: the turn of the boom at its shortest extension is clear at base poses (M, 3).

    The boom and pad then stay in a ball around the pivot of the shortest extension plus the access
    radius (which holds the pad and the move checker's sample gap). Returns ``(ok, culprit)``.
    """
    piv = pivot_position(np.asarray(poses, dtype=float).reshape(-1, 3), scenario.robot)
    radius = scenario.robot.extension_limits[0] + access_radius(scenario)
    return site.clear(piv[:, None, :], radius)


def swing_paths_clear(
    site: SiteModel, scenario: Scenario, pose: np.ndarray, panel_index: int, points: np.ndarray
) -> np.ndarray:
    """(N,) bool: from base ``pose`` (3,), the turn at the shortest extension from stowed onto the ray to
    the standoff of each face point (N, 3) is clear, checked as the joint move it is.

    For the candidates whose ball of :func:`swing_clear` is not clear (a solid near the pivot, as the
    benchtop board); the panel ``panel_index`` is the move's own.
    """
    from planner.boompath import MoveChecker, UnresolvedMove
    from planner.boomshape import air_servo

    r = scenario.robot
    e_min = float(r.extension_limits[0])
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    s, _ = aim(
        np.broadcast_to(np.asarray(pose, dtype=float), pts.shape), pts, scenario.panels[panel_index], r
    )
    q = inverse(np.asarray(pose, dtype=float), s, r)
    q[:, 2] = e_min
    stub = np.clip(air_servo(q, r, float(scenario.site.gravity)), r.joint_lower, r.joint_upper)
    stow = timing.stow_q(r)
    chk = MoveChecker(site, pose, [panel_index])
    rows, ends, ranges, n = [], [], [], 0
    inside = np.all(
        (stub >= np.asarray(r.joint_lower) - 1e-9) & (stub <= np.asarray(r.joint_upper) + 1e-9), axis=1
    )
    tips = chk.tips(np.vstack([stow[None], stub]))
    resolved = np.ones(len(stub), dtype=bool)
    for i, q_stub in enumerate(stub):
        try:
            smp = chk.samples(stow, q_stub)[1:]
        except UnresolvedMove:
            smp, resolved[i] = np.zeros((0, 3)), False
        rows.append(smp)
        ends.append(np.broadcast_to(tips[[0, i + 1]], (len(smp), 2, 3)))
        ranges.append((n, n + len(smp)))
        n += len(smp)
    ok_all, _ = chk.configs_clear(np.vstack(rows), ends=np.concatenate(ends))
    return np.array([bool(ok_all[a:b].all()) for a, b in ranges]) & inside & resolved


def lane_pad_cells(
    site: SiteModel, scenario: Scenario, lanes: list[Lane], params: list[np.ndarray]
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per lane, which cells (between consecutive samples) the seated pad keeps clear.

    The pad square centred on the stroke, swept over a cell and out along the face normal to the
    standoff, against every solid but its own panel's and the ground. Whole lanes are checked as one
    box first; the cells of the others one by one.

    Returns:
        ``(ok, culprit)``: per lane, (S-1,) bool and (S-1,) culprit codes (:meth:`SiteModel.clear`).
    """
    axis = scenario.mission.stroke_axis
    h = 0.5 * scenario.robot.pad_width
    s_off = timing.APPROACH_STANDOFF

    def boxes(panel: Panel, offset: float, a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
        along, lateral = axes(panel, axis)
        c0 = face_point(panel, axis, offset, a0)  # (N, 3)
        c1 = face_point(panel, axis, offset, a1)
        corners = []
        for c, sgn in ((c0, -1.0), (c1, 1.0)):
            for lat in (-h, h):
                base = c + sgn * h * along + lat * lateral
                corners += [base, base + s_off * panel.normal]
        return np.stack(corners, axis=1)  # (N, 8, 3)

    whole_shapes = (
        np.stack(
            [
                boxes(scenario.panels[ln.panel], ln.offset, p[:1], p[-1:])[0]
                for ln, p in zip(lanes, params, strict=True)
            ]
        )
        if lanes
        else np.zeros((0, 8, 3))
    )
    own = np.array([ln.panel for ln in lanes], dtype=np.int64)
    ok_whole, cul_whole = site.clear(whole_shapes, 0.0, own=own)
    ok_out, cul_out = [], []
    for i, (ln, p) in enumerate(zip(lanes, params, strict=True)):
        if ok_whole[i]:
            ok_out.append(np.ones(len(p) - 1, dtype=bool))
            cul_out.append(np.full(len(p) - 1, NONE, dtype=np.int64))
            continue
        shapes = boxes(scenario.panels[ln.panel], ln.offset, p[:-1], p[1:])
        ok, cul = site.clear(shapes, 0.0, own=np.full(len(shapes), ln.panel))
        ok_out.append(ok)
        cul_out.append(cul)
    return ok_out, cul_out


def strokes_clear(
    site: SiteModel,
    scenario: Scenario,
    panel_index: int,
    poses: np.ndarray,
    t0: np.ndarray,
    t1: np.ndarray,
    boom_pairs: tuple | None = None,
    access_pairs: tuple | None = None,
    above_pairs: tuple | None = None,
    boom_known: np.ndarray | None = None,
    access_known: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) bool: the stroke ``t0 -> t1`` (N, 3) is clear from base pose (N, 3), its ends accessible.

    Boom pyramid ``P; T0 T1 S1 S0`` swept by ``boom_radius``, then the access capsules ``P S0`` and
    ``P S1``. A stroke whose standoffs the runner would clip to the joint limits anywhere along it
    is not decided here (``False``): :func:`cells_clear` does that cell by cell. ``boom_pairs``,
    ``access_pairs`` and ``above_pairs`` (``(rows, solids)``) restrict the solids checked, as the
    envelopes' blockers may; ``boom_known`` and ``access_known`` (N,) mark the rows an envelope has
    proven clear already (those checks are skipped). Returns ``(ok, culprit)``.
    """
    panel = scenario.panels[panel_index]
    r = scenario.robot
    n = len(poses)
    piv = pivot_position(poses, r)
    s0, c0 = aim(poses, t0, panel, r)
    s1, c1 = aim(poses, t1, panel, r)
    mid = 0.5 * (t0 + t1)
    _, cm = aim(poses, mid, panel, r)
    own = np.full(n, panel_index)
    pyr = np.stack([piv, t0, t1, s1, s0], axis=1)
    ok, cul = site.clear(pyr, r.boom_radius, own=own, pairs=boom_pairs)
    ok &= ~(c0 | c1 | cm) & (
        _segment_distance(piv, standoff(t0, panel), standoff(t1, panel))
        >= r.extension_limits[0] + ENVELOPE_ANGLE
    )
    for t in (t0, t1):
        idx = np.flatnonzero(ok if access_known is None else ok & ~access_known)
        if not len(idx):
            continue
        ok_a, cul_a = access_clear(
            site,
            scenario,
            panel_index,
            poses[idx],
            t[idx],
            pairs=_subset(access_pairs, idx, n),
            above_pairs=_subset(above_pairs, idx, n),
        )
        ok[idx] = ok_a
        cul[idx] = cul_a
    return ok, cul


def lane_offsets(lanes: list[Lane], n: int, offsets: np.ndarray | None) -> np.ndarray:
    """(n, 2) lateral offsets of the first and last lane per pose (default: the outer lanes of ``lanes``)."""
    if offsets is not None:
        return np.asarray(offsets, dtype=float).reshape(n, 2)
    offs = [ln.offset for ln in lanes]
    return np.broadcast_to(np.array([min(offs), max(offs)]), (n, 2))


def _subset(pairs: tuple | None, rows: np.ndarray, n: int) -> tuple | None:
    """``(rows, solids)`` pairs re-indexed to the subset ``rows`` of ``n`` rows (None stays None)."""
    if pairs is None:
        return None
    where = np.full(n, -1, dtype=np.int64)
    where[rows] = np.arange(len(rows))
    r, sol = (np.asarray(x, dtype=np.int64) for x in pairs)
    m = where[r] >= 0
    return where[r[m]], sol[m]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) distance [m] from points ``p`` to segments ``a b`` (N, 3 each)."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-24), 0, 1)
    return np.linalg.norm(a + t[:, None] * ab - p, axis=1)


def above_shapes(poses: np.ndarray, aimed: np.ndarray, robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The regions an access from above sweeps to the aimed standoffs ``aimed`` (N, 3) from base ``poses``.

    The boom extends along the ray :func:`planner.boompath.above_pitch` higher, then comes down at the
    standoff's extension, in the boom's vertical plane. Returns ``(sector (N, 7, 3), arc (N, 6, 3), ray
    (N, 2, 3))``: the pivot with a polygon circumscribing the arc (the boom), that polygon alone (the
    pad coming down), the pivot and the raised standoff (the boom and pad extending).
    """
    q = inverse(poses, aimed, robot)
    piv = pivot_position(poses, robot)
    top = np.minimum(q[:, 1] + ABOVE_ANGLE, robot.pitch_limits[1] - ABOVE_RESERVE)
    top = np.maximum(top, q[:, 1])
    psi = poses[:, 2] + q[:, 0]
    e = q[:, 2]
    step = (top - q[:, 1]) / 4.0
    arc = []
    angles = (
        [(q[:, 1], e)] + [(q[:, 1] + step * (j + 0.5), e / np.cos(0.5 * step)) for j in range(4)] + [(top, e)]
    )
    for th, rad in angles:
        d = np.stack([np.cos(th) * np.cos(psi), np.cos(th) * np.sin(psi), np.sin(th)], axis=1)
        arc.append(piv + rad[:, None] * d)
    arc = np.stack(arc, axis=1)
    return (np.concatenate([piv[:, None, :], arc], axis=1), arc, np.stack([piv, arc[:, -1]], axis=1))


def access_clear(
    site: SiteModel,
    scenario: Scenario,
    panel_index: int,
    poses: np.ndarray,
    points: np.ndarray,
    pairs: tuple | None = None,
    above_pairs: tuple | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) bool: a clear access move from stowed reaches the aimed standoff of face ``points`` (N, 3)
    from base ``poses`` (N, 3), and leaves it the reverse way.

    The ray move (the capsule of :func:`access_radius` from the pivot to the standoff; ``pairs``
    restricts its solids, as :func:`envelope_clear`'s blockers may), else the access from above
    (:func:`above_shapes` swept by the same radius; only where the turn at the shortest extension is
    clear in every direction, :func:`swing_clear`; ``above_pairs`` restricts its solids, as
    :func:`above_envelope`'s blockers may). Returns ``(ok, culprit)`` (the ray's culprit where neither
    is clear).
    """
    panel = scenario.panels[panel_index]
    r = scenario.robot
    g = float(scenario.site.gravity)
    piv = pivot_position(poses, r)
    s, _ = aim(poses, points, panel, r)
    own = np.full(len(poses), panel_index)
    q = inverse(poses, s, r)
    ok, cul = site.clear(np.stack([piv, s], axis=1), access_radius(scenario), own=own, pairs=pairs)
    ok &= air_holds(q, r, g)  # the boom holds still along the ray (the hold only gets easier when shorter)
    rest = np.flatnonzero(~ok)
    if len(rest):
        rest = rest[swing_clear(site, scenario, poses[rest])[0]]
    if len(rest):
        # from above: the boom holds at every pitch it passes at the standoff's extension
        top = np.minimum(q[rest, 1] + ABOVE_ANGLE, r.pitch_limits[1] - ABOVE_RESERVE)
        holds = np.ones(len(rest), dtype=bool)
        for f in np.linspace(0.0, 1.0, 5):
            qq = q[rest].copy()
            qq[:, 1] = q[rest, 1] + f * (np.maximum(top, q[rest, 1]) - q[rest, 1])
            holds &= air_holds(qq, r, g)
        rest = rest[holds]
    if len(rest):
        sector, arc, ray = above_shapes(poses[rest], s[rest], r)
        boom_r = r.boom_radius + RAY_DEVIATION + 0.5 * SAMPLE_GAP
        ok_a = np.ones(len(rest), dtype=bool)
        sub = _subset(above_pairs, rest, len(poses))
        for shape, radius in (
            (sector, boom_r),
            (arc, access_radius(scenario)),
            (ray, access_radius(scenario)),
        ):
            idx = np.flatnonzero(ok_a)
            if len(idx):
                ok_a[idx] = site.clear(
                    shape[idx], radius, own=own[rest][idx], pairs=_subset(sub, idx, len(rest))
                )[0]
        ok[rest] = ok_a
    return ok, np.where(ok, NONE, cul)


def points_accessible(
    site: SiteModel, scenario: Scenario, panel_index: int, poses: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) bool: an access move from stowed reaches the aimed standoff of ``points`` (N, 3) from base
    ``poses`` (N, 3) (:func:`access_clear`)."""
    return access_clear(site, scenario, panel_index, poses, points)


def cells_clear(
    site: SiteModel,
    scenario: Scenario,
    panel_index: int,
    poses: np.ndarray,
    points: np.ndarray,
    cells: np.ndarray,
) -> np.ndarray:
    """Clearance of candidates along one lane, cell by cell (for lanes that are not clear whole).

    Args:
        poses: (R, 3) the candidates' base poses [m, m, rad].
        points: (S, 3) the lane's sample points [m].
        cells: (R, S-1) the cells to check (reached by the candidate); the others stay False.

    Returns:
        (R, S-1) bool: the cell's boom pyramid (pivot, the cell's ends, their aimed standoffs) is clear
        and both its ends are accessible (:func:`access_clear`).
    """
    panel = scenario.panels[panel_index]
    r = scenario.robot
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    cells = np.asarray(cells, dtype=bool).reshape(len(poses), len(points) - 1)
    out = np.zeros_like(cells)
    ri, ci = np.nonzero(cells)
    if not len(ri):
        return out
    # access at every sample point next to a cell to check, once per (candidate, point)
    need = np.zeros((len(poses), len(points)), dtype=bool)
    need[ri, ci] = need[ri, ci + 1] = True
    pr, pp = np.nonzero(need)
    p_ok = np.zeros_like(need)
    p_ok[pr, pp] = access_clear(site, scenario, panel_index, poses[pr], points[pp])[0]
    keep = p_ok[ri, ci] & p_ok[ri, ci + 1]
    ri, ci = ri[keep], ci[keep]
    if not len(ri):
        return out
    piv = pivot_position(poses[ri], r)
    s0, _ = aim(poses[ri], points[ci], panel, r)
    s1, _ = aim(poses[ri], points[ci + 1], panel, r)
    pyr = np.stack([piv, points[ci], points[ci + 1], s1, s0], axis=1)
    ok, _ = site.clear(pyr, r.boom_radius, own=np.full(len(ri), panel_index))
    out[ri[ok], ci[ok]] = True
    return out


__all__ = [
    "ENVELOPE_ANGLE",
    "above_shapes",
    "access_clear",
    "access_radius",
    "aim",
    "cells_clear",
    "lane_offsets",
    "lane_pad_cells",
    "points_accessible",
    "standoff",
    "strokes_clear",
    "swing_clear",
    "swing_paths_clear",
]
