"""Which candidate stance reaches which stroke, in whole or in part, clear of every solid.

For every face, the candidates whose boom pivot lies within reach of the
face are evaluated on every sample point (at most
:data:`planner.coverage.SAMPLE_STEP` apart) of every lane of the face with
:class:`planner.reach.ReachModel`, then for clearance (:mod:`planner.strokeclear`:
the boom over the stroke, the pad, the ray move from stowed to both ends). A
lane reached and clear at every sample point is reached *whole*; for a lane
that no candidate reaches whole, the per-cell masks (a cell: the piece between
two consecutive samples, reached and accessible at both, its boom and pad
clear) of the candidates that reach part of it are kept so that the lane can
be split into reachable pieces.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial as partial_fn
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from planner.clearance import SiteModel
from planner.coverage import Lane, face_point, sample_params
from planner.faceenvelope import above_envelope, envelope_clear
from planner.field import Scenario
from planner.parallel import ordered_map
from planner.reach import ReachModel
from planner.strokeclear import (
    cells_clear,
    lane_pad_cells,
    strokes_clear,
    swing_clear,
    swing_paths_clear,
)
from wbc.kinematics import pivot_position

#: largest number of point evaluations per vectorised batch
BATCH_POINTS = 400_000
#: fields with fewer panels are evaluated in process (forking costs more than it saves)
REACH_MIN_PANELS = 50


@dataclass
class ReachTable:
    """Reachability of lanes from candidates.

    Attributes:
        params: per lane, the along-axis sample coordinates (S,) [m].
        whole_cand, whole_lane, whole_margin: one entry per (candidate, lane)
            pair reached whole and clear, with the smallest margin at the mission
            force over the lane's samples [m].
        partial: lane -> (candidate indices (n,), usable cells (n, S-1))
            for lanes that no candidate reaches whole.
        near: panel -> indices of the candidates evaluated for it.
        pad_ok: per lane, (S-1,) cells where the seated pad keeps clear (any stance).
        swing_ok: (M,) candidates where the boom can turn at its shortest extension.
        reach_whole: how many (candidate, lane) pairs the reach alone gave whole
            (before clearance), for the figures.
    """

    params: list[np.ndarray]
    whole_cand: np.ndarray
    whole_lane: np.ndarray
    whole_margin: np.ndarray
    partial: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    near: dict[int, np.ndarray] = field(default_factory=dict)
    pad_ok: list[np.ndarray] = field(default_factory=list)
    swing_ok: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    reach_whole: int = 0


def lane_points(scenario: Scenario, lane: Lane, params: np.ndarray) -> np.ndarray:
    """Site points (S, 3) of a lane at along-axis coordinates ``params``."""
    panel = scenario.panels[lane.panel]
    return face_point(panel, scenario.mission.stroke_axis, lane.offset, params)


def candidates_near(scenario: Scenario, poses: np.ndarray) -> dict[int, np.ndarray]:
    """For every panel, the candidates whose pivot may reach some point of its face (sorted)."""
    robot = scenario.robot
    reach = robot.extension_limits[1]
    out: dict[int, np.ndarray] = {}
    if len(poses) == 0:
        return {k: np.zeros(0, dtype=np.int64) for k in range(len(scenario.panels))}
    pivots = pivot_position(poses, robot)[:, :2]
    tree = cKDTree(pivots)
    for k, panel in enumerate(scenario.panels):
        corners = panel.corners[:, :2]
        radius = reach + float(np.max(np.linalg.norm(corners - panel.center[:2], axis=1)))
        idx = np.asarray(tree.query_ball_point(panel.center[:2], radius), dtype=np.int64)
        out[k] = np.sort(idx)
    return out


def _expand(row_owner: np.ndarray, blockers: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, solids)`` pairs: every row ``m`` gets the solids that blocked its owner ``row_owner[m]``."""
    owners, solids = blockers
    if not len(owners):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    order = np.argsort(owners, kind="stable")
    owners, solids = owners[order], solids[order]
    start = np.searchsorted(owners, row_owner, side="left")
    stop = np.searchsorted(owners, row_owner, side="right")
    counts = stop - start
    rows = np.repeat(np.arange(len(row_owner)), counts)
    offs = np.repeat(start - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    return rows, solids[np.arange(int(counts.sum())) + offs]


def build_reach_table(
    scenario: Scenario,
    lanes: list[Lane],
    poses: np.ndarray,
    model: ReachModel,
    progress: Callable[[str], None] | None = None,
    site: SiteModel | None = None,
    workers: int | None = 1,
) -> ReachTable:
    """Evaluate every lane against the candidates near its face.

    Args:
        scenario: the scenario.
        lanes: every lane of every face (:func:`planner.coverage.face_lanes`).
        poses: collision-free candidate base poses (M, 3).
        model: the reachability model.
        progress: called with a one-line status now and then.
        site: the collision model (built here when not given).
        workers: processes evaluating the panels (:func:`planner.parallel.ordered_map`; 1: in process).
    """
    site = SiteModel(scenario) if site is None else site
    params = [sample_params(-ln.half_length, ln.half_length) for ln in lanes]
    near = candidates_near(scenario, poses)
    pad_ok, _ = lane_pad_cells(site, scenario, lanes, params)
    swing_ok = swing_clear(site, scenario, poses)[0] if len(poses) else np.zeros(0, dtype=bool)
    by_panel: dict[int, list[int]] = {}
    for i, ln in enumerate(lanes):
        by_panel.setdefault(ln.panel, []).append(i)
    ctx = _Context(scenario, lanes, poses, model, site, params, near, pad_ok, swing_ok, by_panel)
    n_panels = len(scenario.panels)
    report_every = max(1, n_panels // 10)

    def report(k: int) -> None:
        if progress is not None and n_panels >= 50 and k % report_every == 0:
            progress(f"reachability: panel {k + 1}/{n_panels}")

    rows = ordered_map(partial_fn(_panel_rows, ctx), range(n_panels), workers, min_items=REACH_MIN_PANELS,
                       stats=site.stats, on_result=report)
    rows = [r for r in rows if r is not None]
    w_cand = [r.cand for r in rows]
    w_lane = [r.lane for r in rows]
    w_margin = [r.margin for r in rows]
    partial: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for r in rows:
        partial.update(r.partial)
    reach_whole = sum(r.reach_whole for r in rows)
    cat = np.concatenate
    return ReachTable(
        params=params,
        whole_cand=cat(w_cand) if w_cand else np.zeros(0, dtype=np.int64),
        whole_lane=cat(w_lane) if w_lane else np.zeros(0, dtype=np.int64),
        whole_margin=cat(w_margin) if w_margin else np.zeros(0),
        partial=partial,
        near=near,
        pad_ok=pad_ok,
        swing_ok=swing_ok,
        reach_whole=reach_whole,
    )


class _PanelRows(NamedTuple):
    """What one panel adds to the table: its whole pairs, its lanes' partial masks, a count."""

    cand: np.ndarray
    lane: np.ndarray
    margin: np.ndarray
    partial: dict[int, tuple[np.ndarray, np.ndarray]]
    reach_whole: int


@dataclass
class _Context:
    """Everything the per-panel evaluation reads (inherited by forked workers, never pickled)."""

    scenario: Scenario
    lanes: list[Lane]
    poses: np.ndarray
    model: ReachModel
    site: SiteModel
    params: list[np.ndarray]
    near: dict[int, np.ndarray]
    pad_ok: list[np.ndarray]
    swing_ok: np.ndarray
    by_panel: dict[int, list[int]]


def _panel_rows(c: _Context, k: int) -> _PanelRows | None:
    """Evaluate the lanes of panel ``k`` (None: it has none): pass 1 on the lane ends, pass 2 on every
    sample of the surviving pairs with their clearance, pass 3 (cells) on lanes nobody reaches whole."""
    scenario, lanes, poses, model, site = c.scenario, c.lanes, c.poses, c.model, c.site
    params, pad_ok, swing_ok = c.params, c.pad_ok, c.swing_ok
    panel = scenario.panels[k]
    lane_ids = c.by_panel.get(k, [])
    cands = c.near[k]
    partial: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    if not lane_ids:
        return None
    s = params[lane_ids[0]]
    pts = np.stack([lane_points(scenario, lanes[i], s) for i in lane_ids])  # (L, S, 3)
    if len(cands) == 0:
        for i in lane_ids:
            partial[i] = (np.zeros(0, dtype=np.int64), np.zeros((0, len(s) - 1), dtype=bool))
        return _PanelRows(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), partial, 0)
    n_l, n_s = pts.shape[:2]
    lane_arr = np.asarray(lane_ids, dtype=np.int64)
    # pass 1: the lane ends (and middle) decide most pairs cheaply
    probe = pts[:, [0, n_s // 2, n_s - 1], :]  # (L, 3, 3)
    code = model.check(poses[cands][:, None, None, :], probe[None], panel.normal)
    maybe = np.all(code == 0, axis=2)  # (C, L)
    ci, li = np.nonzero(maybe)
    # pass 2: every sample of the surviving (candidate, lane) pairs
    block = max(1, BATCH_POINTS // n_s)
    keep = np.zeros(len(ci), dtype=bool)
    mmin = np.full(len(ci), -np.inf)
    for b0 in range(0, len(ci), block):
        sl = slice(b0, b0 + block)
        code, m = model.check(
            poses[cands[ci[sl]]][:, None, :], pts[li[sl]], panel.normal, with_margin=True
        )
        keep[sl] = np.all(code == 0, axis=1)
        mmin[sl] = m.min(axis=1)
    reach_whole = int(keep.sum())
    # clearance of the pairs reached whole: the turn at the shortest extension, the pad along the
    # lane, then the face's envelope from each candidate, the lane's own pyramid where that fails
    pad_whole = np.array([bool(pad_ok[i].all()) for i in lane_ids])
    keep &= pad_whole[li]
    for c in np.unique(cands[ci[keep & ~swing_ok[cands[ci]]]]).tolist():
        rows = np.flatnonzero(keep & (cands[ci] == c))
        ends = np.concatenate([pts[li[rows], 0], pts[li[rows], -1]])
        ok = swing_paths_clear(site, scenario, poses[c], k, ends)
        keep[rows] = ok[: len(rows)] & ok[len(rows) :]
    idx = np.flatnonzero(keep)
    if len(idx):
        uc, inv = np.unique(ci[idx], return_inverse=True)
        # the envelopes of each candidate over the lanes it reaches whole (from its first to its last:
        # an envelope over lanes it cannot reach is wider than need be, and may not be decided)
        n_u = len(uc)
        above_dec = np.zeros(n_u, dtype=bool)
        blk = {"b": ([], []), "a": ([], []), "up": ([], [])}
        first = np.full(n_u, n_l, dtype=np.int64)
        last = np.full(n_u, -1, dtype=np.int64)
        np.minimum.at(first, inv, li[idx])
        np.maximum.at(last, inv, li[idx])
        lane_offs = np.array([lanes[i].offset for i in lane_ids])
        offsets = np.column_stack([lane_offs[first], lane_offs[last]])
        face_lanes_k = [lanes[i] for i in lane_ids]
        b_ok, r_ok, dec, b_blk, a_blk = envelope_clear(
            site, scenario, k, face_lanes_k, poses[cands[uc]], offsets
        )
        boom_ok, decided, acc_ok = b_ok, dec, r_ok.copy()
        for key, (rows, sol) in (("b", b_blk), ("a", a_blk)):
            blk[key][0].append(rows)
            blk[key][1].append(sol)
        # where the ray access fails over these lanes, the access from above
        retry = np.flatnonzero(dec & ~r_ok)
        if len(retry):
            above, adec, (rows, sol) = above_envelope(
                site, scenario, k, face_lanes_k, poses[cands[uc[retry]]], offsets[retry]
            )
            acc_ok[retry[above]] = True
            above_dec[retry[adec]] = True
            blk["up"][0].append(retry[rows])
            blk["up"][1].append(sol)

        def cat(key, blk=blk):
            rows, sol = blk[key]
            return (
                (np.concatenate(rows), np.concatenate(sol))
                if rows
                else (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
            )

        b_blk, a_blk, above_blk = cat("b"), cat("a"), cat("up")
        done = boom_ok & acc_ok
        for sel, restricted in ((~done[inv] & decided[inv], True), (~decided[inv], False)):
            rest = idx[sel]
            if not len(rest):
                continue
            owner = inv[sel]
            if restricted:
                kw = dict(
                    boom_pairs=_expand(owner, b_blk),
                    access_pairs=_expand(owner, a_blk),
                    boom_known=boom_ok[owner],
                    access_known=acc_ok[owner],
                )
                if above_dec[owner].all():
                    kw["above_pairs"] = _expand(owner, above_blk)
            else:
                kw = {}
            ok, _ = strokes_clear(
                site, scenario, k, poses[cands[ci[rest]]], pts[li[rest], 0], pts[li[rest], -1], **kw
            )
            keep[rest[~ok]] = False
    whole_rows = (cands[ci[keep]], lane_arr[li[keep]], mmin[keep])
    has_whole = np.zeros(n_l, dtype=bool)
    has_whole[li[keep]] = True
    # pass 3: lanes that nobody reaches whole, every near candidate, every sample, every cell
    for j in np.flatnonzero(~has_whole):
        lane = int(lane_arr[j])
        ok_rows = []
        for b0 in range(0, len(cands), block):
            cb = cands[b0 : b0 + block]
            code = model.check(poses[cb][:, None, :], pts[j][None], panel.normal)
            ok_rows.append(code == 0)
        ok = np.concatenate(ok_rows, axis=0)
        cell = ok[:, :-1] & ok[:, 1:] & pad_ok[lane][None, :]
        rows = np.flatnonzero(cell.any(axis=1))
        if len(rows):
            cell[rows] = cells_clear(site, scenario, k, poses[cands[rows]], pts[j], cell[rows])
        for r in rows.tolist():
            if not swing_ok[cands[r]] and cell[r].any():
                p_ok = swing_paths_clear(site, scenario, poses[cands[r]], k, pts[j])
                cell[r] &= p_ok[:-1] & p_ok[1:]
        rows = np.flatnonzero(cell.any(axis=1))
        partial[lane] = (cands[rows], cell[rows])
    return _PanelRows(*whole_rows, partial, reach_whole)
