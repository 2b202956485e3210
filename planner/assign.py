"""Selection of strokes: the set-cover elements, the strokes given to the chosen stances, their order.

The set-cover rows are whole lanes (reached whole and clear by some candidate) and runs of cells of the
lanes that no candidate reaches whole (:class:`planner.reachtable.ReachTable`); after the cover every
reachable lane (or run) is given to one chosen stance (:func:`assign_pieces`), and each stance's strokes
are put in execution order (:func:`order_strokes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from planner.coverage import face_point
from planner.field import Scenario
from planner.reachtable import ReachTable
from wbc.kinematics import inverse

#: faces whose ground lines lie within this of each other [m] count as one row when ordering strokes
ROW_LINE = 1.0


@dataclass
class Piece:
    """A stroke before ordering: a lane (or part of one) assigned to a candidate stance.

    ``k0``/``k1`` index the lane's sample points (:attr:`ReachTable.params`).
    """

    lane: int
    k0: int
    k1: int
    cand: int


def cover_elements(table: ReachTable, n_lanes: int, n_cands: int, banned: set[int]):
    """Set-cover rows: whole lanes and runs of cells of split lanes.

    Returns ``(matrix (E, M), whole_lanes, runs)`` where ``runs`` lists
    ``(lane, c0, c1)`` cell ranges (cells ``c0..c1-1``) of split lanes in
    row order after the whole lanes.
    """
    keep = ~np.isin(table.whole_cand, np.fromiter(banned, dtype=np.int64, count=len(banned)))
    wc, wl = table.whole_cand[keep], table.whole_lane[keep]
    lanes_whole = np.unique(wl)
    row_of = np.full(n_lanes, -1, dtype=np.int64)
    row_of[lanes_whole] = np.arange(len(lanes_whole))
    rows = [row_of[wl]]
    cols = [wc]
    runs: list[tuple[int, int, int]] = []
    r = len(lanes_whole)
    for lane in sorted(table.partial):
        if row_of[lane] >= 0:
            continue
        cands, ok = table.partial[lane]
        if len(cands):
            good = ~np.isin(cands, list(banned))
            cands, ok = cands[good], ok[good]
        if len(cands) == 0:
            continue
        cell = ok  # (n, S-1) usable cells
        n_cells = cell.shape[1]
        start = 0
        for k in range(1, n_cells + 1):
            if k == n_cells or not np.array_equal(cell[:, k], cell[:, start]):
                who = np.flatnonzero(cell[:, start])
                if len(who):
                    runs.append((lane, start, k))
                    rows.append(np.full(len(who), r, dtype=np.int64))
                    cols.append(cands[who])
                    r += 1
                start = k
    rr, cc = np.concatenate(rows), np.concatenate(cols)
    mat = sparse.csr_matrix((np.ones(len(rr)), (rr, cc)), shape=(r, n_cands))
    return mat, lanes_whole, runs


def assign_pieces(table: ReachTable, lanes, chosen: np.ndarray, lanes_whole: np.ndarray,
            banned: set[int]) -> list[Piece]:
    """Give every reachable lane (or run of cells) to one chosen stance."""
    chosen_set = set(int(c) for c in chosen)
    pieces: list[Piece] = []
    sel = np.isin(table.whole_cand, chosen)
    wc, wl, wm = table.whole_cand[sel], table.whole_lane[sel], table.whole_margin[sel]
    # how many whole lanes of each panel every chosen stance covers (keeps faces together)
    panel_of = np.array([ln.panel for ln in lanes], dtype=np.int64)
    per_pair: dict[tuple[int, int], int] = {}
    for c, ln in zip(wc.tolist(), wl.tolist(), strict=True):
        key = (c, int(panel_of[ln]))
        per_pair[key] = per_pair.get(key, 0) + 1
    best: dict[int, tuple] = {}
    for c, ln, m in zip(wc.tolist(), wl.tolist(), wm.tolist(), strict=True):
        score = (per_pair[(c, int(panel_of[ln]))], round(m, 9), -c)
        if ln not in best or score > best[ln][0]:
            best[ln] = (score, c)
    for ln in lanes_whole.tolist():
        if ln in best:
            pieces.append(Piece(ln, 0, len(table.params[ln]) - 1, best[ln][1]))
    whole_set = set(lanes_whole.tolist())
    for lane in sorted(table.partial):
        if lane in whole_set:
            continue
        cands, ok = table.partial[lane]
        mask = np.array([int(c) in chosen_set and int(c) not in banned for c in cands], dtype=bool)
        if not mask.any():
            continue
        cands, ok = cands[mask], ok[mask]
        cell = ok
        n_cells = cell.shape[1]
        # run length of True from every cell, per candidate
        run = np.zeros_like(cell, dtype=np.int64)
        acc = np.zeros(len(cands), dtype=np.int64)
        for k in range(n_cells - 1, -1, -1):
            acc = np.where(cell[:, k], acc + 1, 0)
            run[:, k] = acc
        k = 0
        while k < n_cells:
            if not cell[:, k].any():
                k += 1
                continue
            j = int(np.argmax(run[:, k]))  # longest reachable run from here, lowest index on ties
            pieces.append(Piece(lane, k, k + int(run[j, k]), int(cands[j])))
            k += int(run[j, k])
    return pieces


def order_strokes(scenario: Scenario, lanes, table: ReachTable, pose: np.ndarray,
                   pieces: list[Piece]) -> list[tuple[Piece, bool]]:
    """Execution order of one stance's strokes and their direction (True = reversed)."""
    robot = scenario.robot
    axis = scenario.mission.stroke_axis

    def mid_point(p: Piece) -> np.ndarray:
        ln = lanes[p.lane]
        s = table.params[p.lane]
        return face_point(scenario.panels[ln.panel], axis, ln.offset, 0.5 * (s[p.k0] + s[p.k1]))

    yaw_mid = {id(p): float(inverse(pose, mid_point(p), robot)[0]) for p in pieces}
    by_panel: dict[int, list[Piece]] = {}
    for p in pieces:
        by_panel.setdefault(lanes[p.lane].panel, []).append(p)
    panel_yaw = {k: float(np.mean([yaw_mid[id(p)] for p in ps])) for k, ps in by_panel.items()}
    # faces in one row (same azimuth, on one ground line) are done together, the nearest row first, each
    # row swept by yaw, every other row backwards: a move between rows (reaching over the nearer one)
    # is the one the boom has to go around, so there are as few as the rows
    rows: dict[tuple, list[int]] = {}
    for k in by_panel:
        panel = scenario.panels[k]
        nxy = panel.normal[:2]
        norm = float(np.hypot(*nxy))
        line = round(float(nxy @ panel.center[:2]) / norm / ROW_LINE, 0) if norm > 1e-9 else 0.0
        rows.setdefault((round(panel.azimuth % (2 * np.pi), 2) if norm > 1e-9 else -1.0, line), []).append(k)
    dist = {key: min(float(np.hypot(*(scenario.panels[k].center[:2] - pose[:2]))) for k in ks)
            for key, ks in rows.items()}
    panel_order: list[tuple[int, bool]] = []
    for i, key in enumerate(sorted(rows, key=lambda key: (dist[key], key))):
        ks = sorted(rows[key], key=lambda k: (panel_yaw[k], k))
        panel_order.extend((k, i % 2 == 1) for k in (ks if i % 2 == 0 else ks[::-1]))
    ordered: list[Piece] = []
    for k, down in panel_order:
        ps = sorted(by_panel[k], key=lambda p: (lanes[p.lane].index, p.k0))
        if len(ps) > 1 and (yaw_mid[id(ps[0])] > yaw_mid[id(ps[-1])]) != down:
            ps = sorted(ps, key=lambda p: (-lanes[p.lane].index, p.k0))
        ordered.extend(ps)
    out: list[tuple[Piece, bool]] = []
    prev_end = None
    for p in ordered:
        ln = lanes[p.lane]
        s = table.params[p.lane]
        panel = scenario.panels[ln.panel]
        a = face_point(panel, axis, ln.offset, s[p.k0])
        b = face_point(panel, axis, ln.offset, s[p.k1])
        if prev_end is None:
            rev = False
        else:
            rev = bool(np.linalg.norm(b - prev_end) < np.linalg.norm(a - prev_end) - 1e-9)
        out.append((p, rev))
        prev_end = a if rev else b
    return out


__all__ = ["Piece", "assign_pieces", "cover_elements", "order_strokes"]
