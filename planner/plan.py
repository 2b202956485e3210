r"""The planning pipeline and the plan file (``spec/plan.md``, ``lunarsweep.plan/1``).

Stages (``DESIGN.md``): coverage (:mod:`planner.coverage`) → reachability
(:mod:`planner.reach`, :mod:`planner.reachtable`) → stances
(:mod:`planner.stances`) → order (:mod:`planner.order`) → drives
(:mod:`planner.drives`) → plan (this module). The plan is verified from its
own rounded numbers before it is returned: every stroke is re-checked at
1 cm spacing with the shared kinematics and stability functions, every
drive entry with the footprint checker, coverage and overlap are computed
from the rounded stroke ends.

Public entry points: :func:`plan_scenario`, :func:`write_plan`,
:func:`plan_command` (for the CLI), :class:`NoPlanError`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from control.errors import InputError, LunarsweepError
from planner import __version__
from planner.boompath import boom_reach_radius
from planner.collision import FootprintChecker
from planner.coverage import (
    coverage_areas,
    face_lanes,
    face_point,
    stroke_rect,
)
from planner.drives import DriveError, plan_drive
from planner.field import Scenario
from planner.geodesic import geodesic_grid
from planner.order import order_stances
from planner.reach import ReachModel
from planner.reachtable import ReachTable, build_reach_table
from planner.stances import cover_lower_bound, generate_candidates, set_cover
from planner.timing import release_distance, stance_times, standoff_joints
from planner.uncovered import explain_uncovered
from wbc.kinematics import inverse, wrap_angle

FORMAT = "lunarsweep.plan/1"
#: decimals of every number in the plan file
DECIMALS = 6
#: spacing of the final per-stroke verification [m]
VERIFY_STEP = 0.01
#: fields with at least this many panels report progress
PROGRESS_PANELS = 50
#: set cover is solved exactly (MILP) on fields with at most this many panels
EXACT_PANELS = 30
#: tile side of the heuristic set cover [m]: larger tiles (better covers, slower MILPs) on
#: instances with at most TILE_SMALL_ROWS elements
TILE_SMALL, TILE_LARGE, TILE_SMALL_ROWS = 20.0, 12.0, 3000
#: how many times a stance that cannot be driven to is replaced before giving up
MAX_DRIVE_RETRIES = 25
#: at most this many faces get second-round (dense) stance candidates; beyond, the first round stands
DENSE_MAX_PANELS = 40


class NoPlanError(LunarsweepError):
    """No plan can be made for this scenario (the CLI exits with 1); the message says why."""


@dataclass
class Piece:
    """A stroke before ordering: a lane (or part of one) assigned to a candidate stance.

    ``k0``/``k1`` index the lane's sample points (:attr:`ReachTable.params`).
    """

    lane: int
    k0: int
    k1: int
    cand: int


# ----------------------------------------------------------------------------- helpers
def _r(x: float) -> float:
    """Round a number for the plan file (no negative zero)."""
    return float(round(float(x), DECIMALS)) + 0.0


def _rv(v) -> list[float]:
    return [_r(x) for x in np.asarray(v, dtype=float).ravel()]


def _clean(value):
    """Numbers of the resolved robot/mission blocks, rounded to 9 decimals (undo deg/rad noise)."""
    if isinstance(value, bool) or isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (int, float)):
        return float(round(float(value), 9)) + 0.0
    return value


def _ids(prefix: str, n: int, width: int) -> list[str]:
    w = max(width, len(str(n)))
    return [f"{prefix}{i + 1:0{w}d}" for i in range(n)]


# ----------------------------------------------------------------------------- selection
def _elements(table: ReachTable, n_lanes: int, n_cands: int, banned: set[int]):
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
        cell = ok[:, :-1] & ok[:, 1:]  # (n, S-1)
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


def _assign(table: ReachTable, lanes, chosen: np.ndarray, lanes_whole: np.ndarray,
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
        cell = ok[:, :-1] & ok[:, 1:]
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


# ----------------------------------------------------------------------------- ordering of strokes
def _order_strokes(scenario: Scenario, lanes, table: ReachTable, pose: np.ndarray,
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
    ordered: list[Piece] = []
    for k in sorted(by_panel, key=lambda k: (panel_yaw[k], k)):
        ps = sorted(by_panel[k], key=lambda p: (lanes[p.lane].index, p.k0))
        if len(ps) > 1 and yaw_mid[id(ps[0])] > yaw_mid[id(ps[-1])]:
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


# ----------------------------------------------------------------------------- drives
def _continuous(path: np.ndarray, yaw0: float) -> np.ndarray:
    """The path with its yaw unwrapped and shifted by whole turns to start exactly at ``yaw0``."""
    p = np.array(path, dtype=float)
    yaw = np.unwrap(p[:, 2])
    yaw += 2.0 * math.pi * round((yaw0 - yaw[0]) / (2.0 * math.pi))
    yaw[0] = yaw0
    p[:, 2] = yaw
    return p


# ----------------------------------------------------------------------------- pipeline
def plan_scenario(scenario: Scenario, seed: int = 0,
                  progress: Callable[[str], None] | None = None, *, with_bound: bool = False) -> dict:
    """Plan a scenario and return the plan (``spec/plan.md``) as a JSON-ready dict.

    Args:
        scenario: a validated scenario (:func:`planner.scenario.load_scenario`).
        seed: seed of every random choice (drive searches).
        progress: called with one-line status messages (stderr in the CLI).
        with_bound: on fields solved heuristically (more than :data:`EXACT_PANELS`
            panels), also compute a lower bound on the stance count (LP relaxation or
            Lagrangian), reported through ``progress`` and :func:`last_plan_info`.

    Raises:
        NoPlanError: nothing can be cleaned, or no stance can be driven to.
    """
    t0 = time.perf_counter()
    say = progress or (lambda _msg: None)
    robot, mission, site = scenario.robot, scenario.mission, scenario.site
    n_panels = len(scenario.panels)
    loud = n_panels >= PROGRESS_PANELS
    model = ReachModel(robot, site.gravity, mission.force)
    lanes = face_lanes(scenario.panels, robot.pad_width, mission.overlap, mission.stroke_axis)
    checker = FootprintChecker(scenario)
    poses, _owner = generate_candidates(scenario)
    start = np.array(site.start, dtype=float)
    poses = np.vstack([poses, start[None]])  # cleaning from where the rover stands is allowed
    free = checker.free(poses)
    all_poses = poses
    fposes = poses[free]
    if loud:
        say(f"stances: {len(fposes)}/{len(poses)} candidate poses are collision-free; "
            f"{len(lanes)} strokes on {n_panels} panels")
    table = build_reach_table(scenario, lanes, fposes, model, say if loud else None)
    # second round: faces with a lane no first-round stance reaches whole get dense candidates
    # (oblique approaches, more headings, finer distances)
    whole = np.zeros(len(lanes), dtype=bool)
    whole[table.whole_lane] = True
    short = sorted({lanes[i].panel for i in np.nonzero(~whole)[0].tolist()})
    if short and len(short) <= DENSE_MAX_PANELS:
        extra, _ = generate_candidates(scenario, short, dense=True)
        poses = np.vstack([poses, extra])
        key = np.round(poses * 1e4).astype(np.int64)
        _, first = np.unique(key, axis=0, return_index=True)
        poses = poses[np.sort(first)]
        free = checker.free(poses)
        all_poses = poses
        fposes = poses[free]
        if loud:
            say(f"stances: {len(short)} faces not reached whole, {len(fposes)} collision-free candidates "
                "with dense ones")
        table = build_reach_table(scenario, lanes, fposes, model, say if loud else None)
    banned: set[int] = set()
    drive_cache: dict[tuple, object] = {}
    drive_failures: dict[int, str] = {}
    # stances walled off from the start (complete clearance-grid test: no drive could join them)
    grid = geodesic_grid(checker, resolution=0.5, penalty=0.0, slack=0.5 / math.sqrt(2.0) + 1e-9)
    start_comp = grid.component(start[:2])
    useful = np.unique(np.concatenate([table.whole_cand] + [c for c, _ in table.partial.values()]))
    for c in useful.tolist():
        if grid.component(fposes[c][:2]) != start_comp:
            banned.add(int(c))
            drive_failures[int(c)] = "walled off from the start pose by obstacles or the bounds"
    walled = len(banned)
    # tie-breaker between minimum covers: the smallest stability margin over what a candidate reaches
    preference = np.full(len(fposes), 0.0)
    if len(table.whole_cand):
        worst = np.full(len(fposes), np.inf)
        np.minimum.at(worst, table.whole_cand, table.whole_margin)
        preference = np.where(np.isfinite(worst), worst, 0.0)
    lower_bound = None
    for _attempt in range(MAX_DRIVE_RETRIES + 1):
        mat, lanes_whole, runs = _elements(table, len(lanes), len(fposes), banned)
        if mat.shape[0] == 0:
            if walled and walled == len(useful):
                raise NoPlanError(
                    f"scenario {scenario.name!r}: the start pose {tuple(round(v, 3) for v in site.start)} "
                    f"cannot reach any stance: every one of the {walled} stances that reach a face is walled "
                    "off from it by keep-outs, panels or the site bounds (the rover footprint cannot pass)")
            reasons = explain_uncovered(scenario, lanes, table, [], all_poses, free, fposes, banned,
                                        drive_failures, model)
            lines = "; ".join(f"{p['panel']}: {p['reason']}" for p in reasons)
            raise NoPlanError(f"scenario {scenario.name!r}: no stroke can be reached from any usable "
                              f"stance, nothing to plan ({lines})")
        if loud:
            say(f"set cover: {mat.shape[0]} elements, {mat.shape[1]} candidates")
        row_lane = np.concatenate([lanes_whole, np.array([r[0] for r in runs], dtype=np.int64)])
        positions = np.array([scenario.panels[lanes[i].panel].center[:2] for i in row_lane]).reshape(-1, 2)
        tc = time.perf_counter()
        tile = TILE_SMALL if mat.shape[0] <= TILE_SMALL_ROWS else TILE_LARGE
        cover = set_cover(mat, exact=n_panels <= EXACT_PANELS, with_bound=False, positions=positions,
                          tile=tile, preference=preference)
        cover_seconds = time.perf_counter() - tc
        bound_seconds = 0.0
        if with_bound and not cover.optimal:
            tb = time.perf_counter()
            cover.lower_bound = cover_lower_bound(mat)
            bound_seconds = time.perf_counter() - tb
        lower_bound = cover.lower_bound
        if loud:
            bound = f"lower bound {cover.lower_bound:g}" if (cover.optimal or with_bound) else "no bound"
            say(f"set cover: {len(cover.chosen)} stances ({bound}, "
                f"{'optimal' if cover.optimal else 'tiled MILP'})")
        pieces = _assign(table, lanes, cover.chosen, lanes_whole, banned)
        used = sorted({p.cand for p in pieces})
        order = order_stances(tuple(start), fposes[used], robot.turning_radius, mission.return_to_start,
                              seed)
        seq = [used[i] for i in order]
        legs = [(-1, seq[0])] + list(zip(seq[:-1], seq[1:], strict=True))
        if mission.return_to_start:
            legs.append((seq[-1], -1))
        drives = []
        failed = None
        for li, (a, b) in enumerate(legs):
            pa = start if a < 0 else fposes[a]
            pb = start if b < 0 else fposes[b]
            key = (tuple(pa.tolist()), tuple(pb.tolist()))
            if key not in drive_cache:
                try:
                    drive_cache[key] = plan_drive(pa, pb, checker, robot, site.bounds, seed)
                except DriveError as exc:
                    drive_cache[key] = exc
            res = drive_cache[key]
            if isinstance(res, DriveError):
                failed = (a, b, res)
                break
            drives.append(res)
            if loud and (li % max(1, len(legs) // 10) == 0):
                say(f"drives: leg {li + 1}/{len(legs)}")
        if failed is None:
            break
        a, b, exc = failed
        culprit = b if b >= 0 else a
        if culprit < 0:
            raise NoPlanError(f"scenario {scenario.name!r}: {exc}")
        banned.add(culprit)
        drive_failures[culprit] = str(exc)
        if loud:
            say(f"drives: stance at {fposes[culprit].round(3).tolist()} cannot be driven to; replanning")
    else:
        raise NoPlanError(f"scenario {scenario.name!r}: {len(banned)} stances in a row could not be "
                          f"reached by driving from the start pose {tuple(site.start)}; the last: "
                          f"{drive_failures[max(drive_failures)]}")
    if len(banned) and all(c in banned for c in range(len(fposes))):
        raise NoPlanError(f"scenario {scenario.name!r}: the start pose cannot reach any stance")
    plan = _build_plan(scenario, lanes, table, fposes, seq, pieces, drives, legs, model, checker)
    plan["uncovered"] = explain_uncovered(scenario, lanes, table, plan.pop("_pieces_kept"), all_poses,
                                          free, fposes, banned, drive_failures, model,
                                          covered=plan.pop("_covered"))
    plan["summary"]["planning_time"] = _r(time.perf_counter() - t0)
    plan["summary"] = plan.pop("summary")  # keep "summary" last
    if not (with_bound or n_panels <= EXACT_PANELS):
        lower_bound = None
    if lower_bound is not None and loud:
        say(f"stances: {len(seq)} chosen, set-cover lower bound {lower_bound:g} "
            f"(gap {len(seq) - lower_bound:g})")
    plan_info = {"lower_bound": lower_bound, "candidates": len(fposes), "cover_seconds": cover_seconds,
                 "bound_seconds": bound_seconds, "cover_matrix": mat}
    _LAST_INFO.clear()
    _LAST_INFO.update(plan_info)
    return plan


#: facts about the last :func:`plan_scenario` call that the plan format has no room for
#: (``lower_bound``: the set-cover lower bound; ``candidates``: collision-free candidates;
#: ``cover_seconds``/``bound_seconds``: wall time of the set cover and of the bound;
#: ``cover_matrix``: the final set-cover incidence, elements x collision-free candidates)
_LAST_INFO: dict[str, object] = {}


def last_plan_info() -> dict[str, object]:
    """Set-cover lower bound and candidate count of the last :func:`plan_scenario` call."""
    return dict(_LAST_INFO)


def _build_plan(scenario: Scenario, lanes, table: ReachTable, fposes: np.ndarray, seq: list[int],
                pieces: list[Piece], drives, legs, model: ReachModel, checker: FootprintChecker) -> dict:
    robot, mission = scenario.robot, scenario.mission
    axis = mission.stroke_axis
    strict = ReachModel(robot, scenario.site.gravity, mission.force, safety=0.0)
    by_cand: dict[int, list[Piece]] = {}
    for p in pieces:
        by_cand.setdefault(p.cand, []).append(p)
    # stance yaws continue the incoming drive path (so each path starts and ends on the stance numbers)
    start = np.array(scenario.site.start, dtype=float)
    stance_pose: dict[int, np.ndarray] = {}
    paths = []
    cur_yaw = float(start[2])
    for (_a, b), d in zip(legs, drives, strict=True):
        p = _continuous(d.path, cur_yaw)
        if b >= 0:
            stance_pose[b] = np.array([fposes[b][0], fposes[b][1], p[-1, 2]])
        else:
            # the return leg ends exactly on the start pose as the scenario gives it; when the tour
            # winds (e.g. once around a lander) the continuous heading arrives a whole turn away, so the
            # last step is a 2*pi relabelling of the same heading (0 rad after wrapping), not a turn
            p[-1, :] = start
        cur_yaw = float(p[-1, 2])
        paths.append(p)
    n_st = len(seq)
    stance_ids = _ids("S", n_st, 3)
    sid = {c: stance_ids[i] for i, c in enumerate(seq)}
    stances, strokes = [], []
    kept: list[Piece] = []
    covered_rects: dict[int, list] = {}
    timing_rows = []
    n_strokes_total = len(pieces)
    stroke_ids = _ids("K", n_strokes_total, 4)
    kidx = 0
    min_margin_all = math.inf
    dropped = 0
    for c in seq:
        pose = np.array([_r(v) for v in stance_pose[c]])
        ordered = _order_strokes(scenario, lanes, table, pose, by_cand[c])
        ids_here, margin_here, rows_here = [], math.inf, []
        geo = []
        for p, rev in ordered:
            ln = lanes[p.lane]
            panel = scenario.panels[ln.panel]
            s = table.params[p.lane]
            a0, a1 = (s[p.k1], s[p.k0]) if rev else (s[p.k0], s[p.k1])
            pa = np.round(face_point(panel, axis, ln.offset, a0), DECIMALS) + 0.0
            pb = np.round(face_point(panel, axis, ln.offset, a1), DECIMALS) + 0.0
            geo.append((p, ln, panel, pa, pb))
        # one vectorised re-check of every stroke of this stance at VERIFY_STEP, from the rounded numbers
        pts_all, nrm_all, counts = [], [], []
        for _p, _ln, panel, pa, pb in geo:
            n = max(1, math.ceil(float(np.linalg.norm(pb - pa)) / VERIFY_STEP))
            pts_all.append(pa + np.linspace(0.0, 1.0, n + 1)[:, None] * (pb - pa))
            nrm_all.append(np.broadcast_to(panel.normal, (n + 1, 3)))
            counts.append(n + 1)
        code_all, m_all = strict.check_reference(pose, np.vstack(pts_all), np.vstack(nrm_all),
                                                 with_margin=True)
        ends = np.cumsum(counts)
        lo, hi = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
        for gi, (p, ln, panel, pa, pb) in enumerate(geo):
            sl = slice(ends[gi] - counts[gi], ends[gi])
            code, m = code_all[sl], m_all[sl]
            length = float(np.linalg.norm(pb - pa))
            q0 = np.round(inverse(pose, pa, robot), DECIMALS) + 0.0
            q1 = np.round(inverse(pose, pb, robot), DECIMALS) + 0.0
            if np.any(code != 0) or np.any(q0 < lo) or np.any(q0 > hi) or np.any(q1 < lo) or np.any(q1 > hi):
                dropped += 1
                continue
            kid = stroke_ids[kidx]
            kidx += 1
            mm = float(np.min(m))
            margin_here = min(margin_here, mm)
            ids_here.append(kid)
            kept.append(p)
            # areas from the exact lane geometry: rounding the file's numbers (<= 5e-7 m) must not
            # open slivers between strokes that abut (overlap 0) or at split points
            s = table.params[p.lane]
            covered_rects.setdefault(ln.panel, []).append(
                stroke_rect(panel, axis, robot.pad_width, ln.offset, s[p.k0], s[p.k1]))
            strokes.append({
                "id": kid, "panel": panel.id, "stance": sid[c],
                "start": pa.tolist(), "end": pb.tolist(),
                "width": _r(robot.pad_width), "force": _r(mission.force), "speed": _r(mission.sweep_speed),
                "q_start": q0.tolist(), "q_end": q1.tolist(),
            })
            rows_here.append((length, mission.sweep_speed, q0, q1,
                              release_distance(pose[2], q1, panel.normal, mission.force, robot),
                              standoff_joints(pose, pa, panel.normal, robot),
                              standoff_joints(pose, pb, panel.normal, robot)))
        if not ids_here:
            continue
        min_margin_all = min(min_margin_all, margin_here)
        stances.append({"id": sid[c], "pose": {"x": _r(pose[0]), "y": _r(pose[1]), "yaw": _r(pose[2])},
                        "strokes": ids_here, "min_stability_margin": _r(margin_here)})
        timing_rows.append((pose, rows_here))
    if dropped:
        raise NoPlanError(f"internal check failed: {dropped} strokes did not pass the 1 cm re-check; "
                          "this is a planner bug, please report it with the scenario")
    # drives (paths rounded; endpoints are exactly the rounded stance / start numbers)
    drive_out = []
    drive_len = 0.0
    for (a, b), p in zip(legs, paths, strict=True):
        p = np.round(np.asarray(p, dtype=float), DECIMALS) + 0.0
        ep_a = start if a < 0 else stance_pose[a]
        ep_b = start if b < 0 else stance_pose[b]
        p[0] = [_r(v) for v in ep_a]
        p[-1] = [_r(v) for v in ep_b] if b >= 0 else [_r(start[0]), _r(start[1]), p[-1, 2]]
        p = _densify(p, checker)
        length = _r(float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0)
        drive_len += length
        drive_out.append({"from": "start" if a < 0 else sid[a], "to": "start" if b < 0 else sid[b],
                          "length": length, "path": p.tolist()})
    # summary
    face_area = 0.0
    covered = 0.0
    twice = 0.0
    cov_by_panel: dict[int, float] = {}
    for k, panel in enumerate(scenario.panels):
        face_area += panel.area
        cov, two = coverage_areas(panel, covered_rects.get(k, []))
        cov_by_panel[k] = cov
        covered += cov
        twice += two
    sweep = 0.0
    deploy = 0.0
    centers = np.array([p.center for p in scenario.panels], dtype=float).reshape(-1, 3)
    reach = boom_reach_radius(robot, max((max(p.width, p.height) for p in scenario.panels), default=0.0))
    tree = cKDTree(centers[:, :2]) if len(centers) else None
    for pose, rows in timing_rows:
        # the faces the boom could meet from this stance (the deploy and stow go around them): the
        # k-d tree proposes (with a hair of slack), the same hypot test as a full scan decides
        near = np.zeros(0, dtype=np.int64)
        if tree is not None:
            near = np.sort(np.asarray(tree.query_ball_point(pose[:2], reach * (1.0 + 1e-9) + 1e-9),
                                      dtype=np.int64))
            near = near[np.hypot(*(centers[near, :2] - pose[:2]).T) <= reach]
        s_t, d_t = stance_times(rows, robot, pose, [scenario.panels[i] for i in near])
        sweep += s_t
        deploy += d_t
    drive_time = drive_len / robot.max_speed
    summary = {
        "panels": len(scenario.panels), "face_area": _r(face_area), "covered_area": _r(covered),
        "coverage": _r(covered / face_area if face_area > 0 else 0.0),
        "overlap": _r(twice / face_area if face_area > 0 else 0.0),
        "stances": len(stances), "strokes": len(strokes),
        "drive_length": _r(drive_len), "drive_time": _r(drive_time), "sweep_time": _r(sweep),
        "mission_time": _r(drive_time + sweep + deploy),
        "min_stability_margin": _r(min_margin_all if stances else 0.0),
        "planning_time": 0.0,
    }
    return {
        "format": FORMAT,
        "created_by": f"lunarsweep {__version__}",
        "scenario": {"name": scenario.name, "sha256": scenario.sha256 or _sha_of(scenario)},
        "frame": {"name": "site", "units": "m", "angles": "rad", "up": "z"},
        "robot": {k: _clean(v) for k, v in robot.to_scenario().items()},
        "mission": {k: _clean(v) for k, v in mission.to_scenario().items()},
        "stances": stances,
        "strokes": strokes,
        "drives": drive_out,
        "uncovered": [],
        "summary": summary,
        "_pieces_kept": kept,
        "_covered": cov_by_panel,
    }


def _sha_of(scenario: Scenario) -> str:
    if scenario.path and Path(scenario.path).is_file():
        return hashlib.sha256(Path(scenario.path).read_bytes()).hexdigest()
    return ""


def _densify(p: np.ndarray, checker: FootprintChecker, max_step: float = 0.25, max_turn: float = 0.2
             ) -> np.ndarray:
    """Insert interpolated entries where rounding pushed two entries past the spec's spacing."""
    if len(p) < 2:
        return p
    d = np.diff(p, axis=0)
    d[:, 2] = wrap_angle(d[:, 2])  # wrapped: a 2*pi relabel is no turn
    gap = np.maximum(np.hypot(d[:, 0], d[:, 1]) / (max_step - 1e-6), np.abs(d[:, 2]) / (max_turn - 1e-6))
    if np.all(gap <= 1.0):
        return p
    out = [p[0]]
    for i in range(len(p) - 1):
        n = max(1, math.ceil(gap[i]))
        for t in np.arange(1, n) / n:
            out.append(np.array([_r(v) for v in p[i] + t * d[i]]))
        out.append(p[i + 1])
    q = np.array(out)
    bad = ~checker.free(q)
    if bad.any():
        raise NoPlanError(f"internal check failed: a drive path entry {q[np.argmax(bad)].tolist()} collides")
    return q


# ----------------------------------------------------------------------------- files and CLI
def dumps_plan(plan: dict) -> str:
    """The plan as JSON text: top-level keys one per line, list items one per line (compact)."""
    lines = ["{"]
    keys = list(plan)
    for i, k in enumerate(keys):
        v = plan[k]
        comma = "," if i < len(keys) - 1 else ""
        if isinstance(v, list) and v:
            lines.append(f"  {json.dumps(k)}: [")
            for j, item in enumerate(v):
                sep = "," if j < len(v) - 1 else ""
                lines.append("    " + json.dumps(item, separators=(", ", ": ")) + sep)
            lines.append("  ]" + comma)
        else:
            lines.append(f"  {json.dumps(k)}: {json.dumps(v, separators=(', ', ': '))}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _file_mode() -> int:
    """Permissions of a new file under the current umask (mkstemp would make it 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=str(path.parent))
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_plan(plan: dict, scenario: Scenario, outdir: str | Path) -> dict[str, Path]:
    """Write ``plan.json`` (atomically), ``plan.png`` and ``scenario.yaml`` (a byte copy) into ``outdir``.

    Returns:
        ``{"plan": ..., "map": ..., "scenario": ...}`` paths (``scenario`` only when the
        scenario was loaded from a file).
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    if scenario.path and Path(scenario.path).is_file():
        dst = out / "scenario.yaml"
        if Path(scenario.path).resolve() != dst.resolve():
            data = Path(scenario.path).read_bytes()
            _atomic_write(dst, data)
        paths["scenario"] = dst
    from planner.planmap import draw_plan_map

    png = out / "plan.png"
    fd, tmp = tempfile.mkstemp(prefix=".plan.png.", suffix=".png", dir=str(out))
    os.close(fd)
    try:
        draw_plan_map(plan, scenario, tmp)
        os.chmod(tmp, _file_mode())
        os.replace(tmp, png)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    paths["map"] = png
    dst = out / "plan.json"
    _atomic_write(dst, dumps_plan(plan).encode())
    paths["plan"] = dst
    return {k: paths[k] for k in ("plan", "map", "scenario") if k in paths}


def plan_command(scenario_path: str | Path, outdir: str | Path, seed: int = 0) -> int:
    """``lunarsweep plan SCENARIO -o DIR``: exit 0 (plan written), 1 (no plan possible), 2 (bad input).

    Messages go to stderr (progress for large fields, errors); the paths written go to stdout.
    """
    from planner.scenario import load_scenario

    def err(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        scenario = load_scenario(scenario_path)
    except InputError as exc:
        err(str(exc))
        return 2
    try:
        plan = plan_scenario(scenario, seed=seed, progress=lambda m: err(f"plan: {m}"))
    except NoPlanError as exc:
        err(f"no plan: {exc}")
        return 1
    try:
        paths = write_plan(plan, scenario, outdir)
    except OSError as exc:
        err(f"cannot write the plan into {str(outdir)!r}: {exc}")
        return 2
    s = plan["summary"]
    print(f"{paths['plan']}  ({s['stances']} stances, {s['strokes']} strokes, coverage "
          f"{100 * s['coverage']:.2f} %, {len(plan['uncovered'])} panels not fully covered)")
    print(paths["map"])
    if plan["uncovered"]:
        for u in plan["uncovered"]:
            err(f"plan: uncovered {u['panel']}: {u['area']:.3f} m^2, {u['reason']}")
    return 0


__all__ = ["NoPlanError", "plan_scenario", "write_plan", "plan_command", "dumps_plan", "last_plan_info"]
