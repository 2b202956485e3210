r"""Face-wide envelopes: every stroke of a face decided at once from a candidate stance.

For a (candidate, face) pair, :func:`envelope_clear` checks the hull of the pivot and the outer
strokes' ends and standoffs (it holds every stroke's boom pyramid of
:func:`planner.strokeclear.strokes_clear`) and the hull of the pivot and the standoffs (it holds
every ray-move access); :func:`above_envelope` the access from above (the boom raised over a row and
lowered onto the face). When an envelope is clear, which is the common case, every stroke of the face
is; only the pairs whose envelope is not clear are checked stroke by stroke (see
:mod:`planner.strokeclear`).
"""

from __future__ import annotations

import numpy as np

from planner.boompath import ABOVE_ANGLE, ABOVE_RESERVE, RAY_DEVIATION, SAMPLE_GAP
from planner.boomshape import air_holds
from planner.clearance import SiteModel
from planner.coverage import Lane, face_point
from planner.field import Panel, Scenario
from planner.strokeclear import ENVELOPE_ANGLE, access_radius, aim, lane_offsets, standoff
from wbc.kinematics import inverse, pivot_position

#: :func:`above_envelope`: points sampled along each edge (the pitch and extension between them are
#: bounded from the midpoints)
EDGE_SAMPLES = 4


def _rectangle_distance(p: np.ndarray, o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) distance [m] from points ``p`` (N, 3) to the rectangles ``o + s a + t b``, ``s, t`` in [0, 1]
    (``o``, ``a``, ``b`` (N, 3) or (3,), ``a`` and ``b`` orthogonal)."""
    d = p - o
    aa = np.maximum(np.sum(a * a, axis=-1), 1e-24)
    bb = np.maximum(np.sum(b * b, axis=-1), 1e-24)
    s_ = np.clip(np.sum(d * a, axis=-1) / aa, 0.0, 1.0)
    t_ = np.clip(np.sum(d * b, axis=-1) / bb, 0.0, 1.0)
    return np.linalg.norm(d - s_[..., None] * a - t_[..., None] * b, axis=-1)


def outer_ends(panel: Panel, lanes: list[Lane], axis: str) -> np.ndarray:
    """The ends (4, 3) of a face's outermost lanes (the corners of the region its strokes cover)."""
    offs = [ln.offset for ln in lanes]
    lo, hi = min(offs), max(offs)
    half = lanes[0].half_length
    return np.stack([face_point(panel, axis, o, a) for o in (lo, hi) for a in (-half, half)])


def envelope_clear(
    site: SiteModel,
    scenario: Scenario,
    panel_index: int,
    lanes: list[Lane],
    poses: np.ndarray,
    offsets: np.ndarray | None = None,
):
    """Every stroke of a face at once, from each base pose (C, 3): clear and accessible at its ends?

    Two shapes per pose: the hull of the pivot and the outer lanes' ends and standoffs (swept by
    ``boom_radius``: it holds every stroke's pyramid), and the hull of the pivot and the outer
    standoffs (swept by :func:`access_radius`: it holds every stroke end's access capsule). A pose
    from which some standoff of the face could be clipped to the joint limits is not decided here:
    clipping bends the region out of these hulls. ``offsets`` (C, 2): per pose the lateral offsets of
    the first and last lane it is asked about (default: the face's outer lanes).

    Returns:
        ``(boom_ok (C,), ray_ok (C,), decided (C,), boom_blockers, access_blockers)``: where each hull is
        clear; ``decided`` where no clipping can occur, so that only the blockers (``(pose rows,
        solids)`` of each hull) can block a stroke of the face (:func:`strokes_clear`'s ``pairs``).
    """
    panel = scenario.panels[panel_index]
    r = scenario.robot
    n = len(poses)
    offsets = lane_offsets(lanes, n, offsets)
    half = lanes[0].half_length
    ends = face_point(
        panel, scenario.mission.stroke_axis, offsets[:, [0, 0, 1, 1]], np.array([-half, half, -half, half])
    )  # (n, 4, 3)
    piv = pivot_position(poses, r)
    offs = standoff(ends, panel)
    boom = np.concatenate([piv[:, None, :], ends, offs], axis=1)
    acc = np.concatenate([piv[:, None, :], offs], axis=1)
    # the standoffs' joints inside the limits, so that the runner's aim clips none: sampled on a 3 x 3 grid
    # of the outer lanes' rectangle (yaw and pitch vary slowly over a face: a small margin covers the rest),
    # the shortest extension against the pivot's exact distance to that rectangle
    grid = np.array([(a, b) for a in (0.0, 0.5, 1.0) for b in (0.0, 0.5, 1.0)])
    o0, o1, o2 = offs[:, 0], offs[:, 1], offs[:, 2]  # corners (lo, -), (lo, +), (hi, -)
    pts = o0[:, None] + grid[None, :, :1] * (o2 - o0)[:, None] + grid[None, :, 1:] * (o1 - o0)[:, None]
    q = inverse(poses[:, None, :], pts, r)
    m = ENVELOPE_ANGLE
    lo = np.asarray(r.joint_lower) + [m, m, -np.inf]
    hi = np.asarray(r.joint_upper) - [m, m, 0.0]
    decided = np.all((q >= lo) & (q <= hi), axis=(1, 2))
    decided &= _rectangle_distance(piv, o0, o1 - o0, o2 - o0) >= r.extension_limits[0]
    # the boom holds still at every standoff of the face (the pitch a margin beyond the sampled ones)
    q_hi = q.copy()
    q_hi[..., 1] += m
    decided &= np.all(air_holds(q_hi, r, float(scenario.site.gravity), reserve=m), axis=1)
    idx = np.flatnonzero(decided)
    boom_ok, ray_ok = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    empty = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
    if not len(idx):
        return boom_ok, ray_ok, decided, empty, empty
    own = np.full(len(idx), panel_index)
    ok1, _, (b_rows, b_sol) = site.clear(boom[idx], r.boom_radius, own=own, blockers=True)
    ok2, _, (a_rows, a_sol) = site.clear(acc[idx], access_radius(scenario), own=own, blockers=True)
    boom_ok[idx], ray_ok[idx] = ok1, ok2
    return boom_ok, ray_ok, decided, (idx[b_rows], b_sol), (idx[a_rows], a_sol)


def above_envelope(
    site: SiteModel,
    scenario: Scenario,
    panel_index: int,
    lanes: list[Lane],
    poses: np.ndarray,
    offsets: np.ndarray | None = None,
):
    """The access from above to every stroke end of a face at once, from each base pose (C, 3).

    The stroke ends lie on two edges of the face's lane rectangle. Along each edge the aimed
    standoffs' joints are sampled at :data:`EDGE_SAMPLES` points (the yaw is monotone along a
    straight edge; the pitch and the extension between samples are bounded from the midpoints), and
    the regions of :func:`above_shapes` over the whole edge are held by three hulls of columns of
    points, one column per sample, scaled out by the cosines of the half yaw and pitch steps so that
    they circumscribe the spherical patches between them: the boom's wedge from the pivot (swept by
    the boom radius and the ray deviation), the band of the pad's arcs (inner points at the shortest
    extension), and the fan of the raised rays (both swept by :func:`access_radius`). ``offsets``
    as :func:`envelope_clear`'s.

    Returns:
        ``(ok (C,), decided (C,), blockers)``: ``decided`` where no standoff is clipped (else the
        strokes decide), ``blockers`` ``(pose rows, solids)`` of every failing hull.
    """
    panel = scenario.panels[panel_index]
    r = scenario.robot
    axis = scenario.mission.stroke_axis
    n = len(poses)
    offsets = lane_offsets(lanes, n, offsets)
    half = lanes[0].half_length
    piv = pivot_position(poses, r)
    ok = np.ones(n, dtype=bool)
    decided = np.ones(n, dtype=bool)
    rows_all, sol_all = [], []
    boom_r = r.boom_radius + RAY_DEVIATION + 0.5 * SAMPLE_GAP
    acc_r = access_radius(scenario)
    top_limit = r.pitch_limits[1] - ABOVE_RESERVE
    for end in (-half, half):
        f = np.linspace(0.0, 1.0, 2 * EDGE_SAMPLES - 1)  # the samples and the midpoints between
        fine = offsets[:, :1] + f[None] * (offsets[:, 1:] - offsets[:, :1])  # (C, 2E-1)
        pts = face_point(panel, axis, fine, np.full(fine.shape, end))
        s, clipped = aim(poses[:, None, :], pts, panel, r)  # (C, 2E-1, 3)
        decided &= ~clipped.any(axis=1)
        q_all = inverse(poses[:, None, :], s, r)
        q, q_mid = q_all[:, ::2], q_all[:, 1::2]
        psi = poses[:, 2:3] + q[..., 0]
        psi = psi[:, :1] + np.angle(np.exp(1j * (psi - psi[:, :1])))  # unwrapped about the first
        # how far pitch and extension stray from the chords between samples (pitch either way; the
        # extension, convex along a straight edge, only inward)
        m_th = np.abs(q_mid[..., 1] - 0.5 * (q[:, :-1, 1] + q[:, 1:, 1])).max(axis=1, initial=0.0) + 1e-4
        m_e = (
            np.maximum(0.5 * (q[:, :-1, 2] + q[:, 1:, 2]) - q_mid[..., 2], 0.0).max(axis=1, initial=0.0)
            + 1e-3
        )
        th = q[..., 1]
        t_lo = th - m_th[:, None]
        t_top = np.maximum(np.minimum(th + ABOVE_ANGLE, top_limit), th) + m_th[:, None]
        e = q[..., 2]
        for f in np.linspace(0.0, 1.0, 5):  # the boom holds still at every pitch it passes (margins added)
            qq = q.copy()
            qq[..., 1] = t_lo + f * (t_top - t_lo)
            qq[..., 2] = e + m_e[:, None]
            decided &= np.all(air_holds(qq, r, float(scenario.site.gravity), reserve=1e-3), axis=1)
        # circumscribe: half the yaw step between samples and half the pitch step of each column
        half_psi = 0.5 * np.abs(np.diff(psi, axis=1)).max(axis=1, initial=0.0)  # (C,)

        def column(t0, t1, n_t, radius, scale=True, psi=psi, half_psi=half_psi):
            ts = t0[..., None] + np.linspace(0.0, 1.0, n_t) * (t1 - t0)[..., None]  # (C, E, n_t)
            ps = np.broadcast_to(psi[..., None], ts.shape)
            f = 1.0
            if scale:
                step = 0.5 * (t1 - t0)[..., None] / max(1, n_t - 1)
                f = (1.0 + 1e-3) / (np.cos(half_psi)[:, None, None] * np.cos(step)) * np.ones_like(ts)
            d = np.stack([np.cos(ts) * np.cos(ps), np.cos(ts) * np.sin(ps), np.sin(ts)], axis=-1)
            return (piv[:, None, None, :] + (radius[..., None] * f)[..., None] * d).reshape(n, -1, 3)

        wedge = np.concatenate([piv[:, None, :], column(t_lo, t_top, 4, e)], axis=1)
        band = np.concatenate(
            [
                column(t_lo, t_top, 3, np.maximum(e - m_e[:, None], 0.0), scale=False),
                column(t_lo, t_top, 3, e),
            ],
            axis=1,
        )
        raised = np.concatenate([piv[:, None, :], column(t_top - 2.0 * m_th[:, None], t_top, 2, e)], axis=1)
        idx = np.flatnonzero(decided)  # every hull of every decided pose: its blockers restrict the strokes
        for shape, radius in ((wedge, boom_r), (band, acc_r), (raised, acc_r)):
            if not len(idx):
                break
            good, _, (rows, sol) = site.clear(
                shape[idx], radius, own=np.full(len(idx), panel_index), blockers=True
            )
            ok[idx[~good]] = False
            rows_all.append(idx[rows])
            sol_all.append(sol)
    ok &= decided
    cat = np.concatenate
    blockers = (
        cat(rows_all) if rows_all else np.zeros(0, dtype=np.int64),
        cat(sol_all) if sol_all else np.zeros(0, dtype=np.int64),
    )
    return ok, decided, blockers


__all__ = ["EDGE_SAMPLES", "above_envelope", "envelope_clear", "outer_ends"]
