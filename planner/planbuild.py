"""The plan dict from the chosen stances: strokes, stances, drives, summary, all re-checked.

:func:`build_plan` turns the selection (stances in tour order, their strokes, the drive legs) into the
plan of ``spec/plan.md`` and verifies it from its own rounded numbers before it is returned.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from control.errors import LunarsweepError
from planner import __version__
from planner.assign import Piece, order_strokes
from planner.boompath import BoomPathError
from planner.clearance import SiteModel
from planner.collision import FootprintChecker
from planner.coverage import SAMPLE_STEP, coverage_areas, face_point, stroke_rect
from planner.field import Scenario
from planner.parallel import ordered_map
from planner.planfile import DECIMALS, FORMAT, clean_number, make_ids, rnd
from planner.reach import ReachModel
from planner.reachtable import ReachTable
from planner.strokeclear import cells_clear, strokes_clear, swing_clear, swing_paths_clear
from planner.timing import release_distance, stance_times, standoff_joints
from wbc.kinematics import inverse, wrap_angle

#: spacing of the final per-stroke verification [m]
VERIFY_STEP = 0.01
#: fewer stances than this are built in process (forking costs more than it saves)
BUILD_MIN_STANCES = 20


@dataclass
class _StancePart:
    """One stance's share of the plan: its pose, kept strokes (without ids), their pieces, pad
    rectangles by panel, timing rows, smallest margin, dropped count, ``(sweep, deploy)`` times
    [s] (a message where a boom move has no clear way; None when not timed)."""

    pose: np.ndarray
    strokes: list
    kept: list
    rects: list
    rows: list
    margin: float
    dropped: int
    times: tuple[float, float] | str | None
    first_deploy: bool = False


def _times(rows: list, robot, pose: np.ndarray, site: SiteModel, first_deploy: bool
           ) -> tuple[float, float] | str:
    """:func:`planner.timing.stance_times` of one stance, or the message of its :class:`BoomPathError`."""
    try:
        return stance_times(rows, robot, pose, site, first_deploy=first_deploy)
    except BoomPathError as exc:
        return str(exc)


class NoPlanError(LunarsweepError):
    """No plan can be made for this scenario (the CLI exits with 1); the message says why."""


def continuous_yaw(path: np.ndarray, yaw0: float) -> np.ndarray:
    """The path with its yaw unwrapped and shifted by whole turns to start exactly at ``yaw0``."""
    p = np.array(path, dtype=float)
    yaw = np.unwrap(p[:, 2])
    yaw += 2.0 * math.pi * round((yaw0 - yaw[0]) / (2.0 * math.pi))
    yaw[0] = yaw0
    p[:, 2] = yaw
    return p


def _clear_from_numbers(scenario: Scenario, exact: SiteModel, pose: np.ndarray, geo: list) -> np.ndarray:
    """(G,) bool: each stroke ``(piece, lane, panel, start, end)`` of ``geo`` is clear from ``pose`` (the
    rounded numbers, no safety distance), and the boom can turn at its shortest extension there."""
    out = np.zeros(len(geo), dtype=bool)
    if not geo:
        return out
    swing = bool(swing_clear(exact, scenario, pose[None])[0][0])
    by_panel: dict[int, list[int]] = {}
    for gi, (_p, ln, _panel, _pa, _pb) in enumerate(geo):
        by_panel.setdefault(ln.panel, []).append(gi)
    for k, idx in by_panel.items():
        t0 = np.array([geo[i][3] for i in idx])
        t1 = np.array([geo[i][4] for i in idx])
        ok, _ = strokes_clear(exact, scenario, k, np.broadcast_to(pose, t0.shape).copy(), t0, t1)
        for m in np.flatnonzero(~ok).tolist():
            # not clear as one pyramid (e.g. a standoff clipped to the shortest extension): cell by cell
            n = max(1, math.ceil(float(np.linalg.norm(t1[m] - t0[m])) / SAMPLE_STEP - 1e-9))
            pts = t0[m] + np.linspace(0.0, 1.0, n + 1)[:, None] * (t1[m] - t0[m])
            ok[m] = bool(
                cells_clear(exact, scenario, k, pose[None], pts, np.ones((1, len(pts) - 1), bool)).all()
            )
        if not swing:
            both = swing_paths_clear(exact, scenario, pose, k, np.vstack([t0, t1]))
            ok &= both[: len(idx)] & both[len(idx) :]
        out[idx] = ok
    return out


def build_plan(
    scenario: Scenario,
    lanes,
    table: ReachTable,
    fposes: np.ndarray,
    seq: list[int],
    pieces: list[Piece],
    drives,
    legs,
    checker: FootprintChecker,
    site: SiteModel,
    workers: int | None = 1,
) -> dict:
    """The plan dict (``spec/plan.md``) of the chosen stances in tour order, verified from its own numbers.

    Every stroke is re-checked from the rounded numbers (reach every :data:`VERIFY_STEP`, clearance
    of the boom and the ray moves with no safety distance), every boom move of every stance is
    planned (:func:`planner.timing.stance_times`: a move without a clear way is a planner bug), every
    drive entry is re-checked with the footprint checker.

    Args:
        seq: the chosen candidates (``fposes`` indices) in tour order; ``pieces`` their strokes;
        drives, legs: the drive paths and the ``(from, to)`` candidate indices (-1: start) of each leg.
        checker: the footprint checker; site: the collision model.
        workers: processes re-checking and timing the stances (:func:`planner.parallel.ordered_map`).

    Raises:
        NoPlanError: an internal check failed (a planner bug).
    """
    robot, mission = scenario.robot, scenario.mission
    axis = mission.stroke_axis
    strict = ReachModel(robot, scenario.site.gravity, mission.force, safety=0.0)
    exact = site.with_safety(0.0)
    by_cand: dict[int, list[Piece]] = {}
    for p in pieces:
        by_cand.setdefault(p.cand, []).append(p)
    # stance yaws continue the incoming drive path (so each path starts and ends on the stance numbers)
    start = np.array(scenario.site.start, dtype=float)
    stance_pose: dict[int, np.ndarray] = {}
    paths = []
    cur_yaw = float(start[2])
    for (_a, b), d in zip(legs, drives, strict=True):
        p = continuous_yaw(d.path, cur_yaw)
        if b >= 0:
            stance_pose[b] = np.array([fposes[b][0], fposes[b][1], p[-1, 2]])
        else:
            # the return leg ends exactly on the start pose as the scenario gives it; when the tour
            # winds (e.g. once around a lander) the continuous heading arrives a whole turn away, so the
            # last step is a 2*pi relabelling of the same heading (0 rad after wrapping), not a turn
            p[-1, :] = start
        cur_yaw = float(p[-1, 2])
        paths.append(p)
    stance_ids = make_ids("S", len(seq), 3)
    sid = {c: stance_ids[i] for i, c in enumerate(seq)}
    lo, hi = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)

    def stance_part(item: tuple[int, int]) -> _StancePart:
        """Stance ``seq[i] = c``: its strokes re-checked from the rounded numbers, and its times."""
        i, c = item
        pose = np.array([rnd(v) for v in stance_pose[c]])
        ordered = order_strokes(scenario, lanes, table, pose, by_cand[c])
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
        code_all, m_all = strict.check_reference(
            pose, np.vstack(pts_all), np.vstack(nrm_all), with_margin=True
        )
        ends = np.cumsum(counts)
        clear_ok = _clear_from_numbers(scenario, exact, pose, geo)
        part = _StancePart(pose, [], [], [], [], math.inf, 0, None)
        for gi, (p, ln, panel, pa, pb) in enumerate(geo):
            sl = slice(ends[gi] - counts[gi], ends[gi])
            code, m = code_all[sl], m_all[sl]
            length = float(np.linalg.norm(pb - pa))
            q0 = np.round(inverse(pose, pa, robot), DECIMALS) + 0.0
            q1 = np.round(inverse(pose, pb, robot), DECIMALS) + 0.0
            if (
                np.any(code != 0)
                or np.any(q0 < lo)
                or np.any(q0 > hi)
                or np.any(q1 < lo)
                or np.any(q1 > hi)
                or not clear_ok[gi]
            ):
                part.dropped += 1
                continue
            part.margin = min(part.margin, float(np.min(m)))
            part.kept.append(p)
            # areas from the exact lane geometry: rounding the file's numbers (<= 5e-7 m) must not
            # open slivers between strokes that abut (overlap 0) or at split points
            s = table.params[p.lane]
            rect = stroke_rect(panel, axis, robot.pad_width, ln.offset, s[p.k0], s[p.k1])
            part.rects.append((ln.panel, rect))
            part.strokes.append(
                {
                    "panel": panel.id,
                    "stance": sid[c],
                    "start": pa.tolist(),
                    "end": pb.tolist(),
                    "width": rnd(robot.pad_width),
                    "force": rnd(mission.force),
                    "speed": rnd(mission.sweep_speed),
                    "q_start": q0.tolist(),
                    "q_end": q1.tolist(),
                }
            )
            part.rows.append(
                (
                    length,
                    mission.sweep_speed,
                    q0,
                    q1,
                    release_distance(pose[2], q1, panel.normal, mission.force, robot),
                    standoff_joints(pose, pa, panel.normal, robot),
                    standoff_joints(pose, pb, panel.normal, robot),
                )
            )
        if part.rows and not part.dropped:
            # every boom move of the stance (the first stance has the mission's first deploy)
            part.first_deploy = i == 0
            part.times = _times(part.rows, robot, pose, site, part.first_deploy)
        return part

    parts = ordered_map(stance_part, list(enumerate(seq)), workers, min_items=BUILD_MIN_STANCES,
                        stats=site.stats)
    stances, strokes = [], []
    kept: list[Piece] = []
    covered_rects: dict[int, list] = {}
    stroke_ids = make_ids("K", len(pieces), 4)
    kidx = 0
    min_margin_all = math.inf
    dropped = sum(part.dropped for part in parts)
    if dropped:
        raise NoPlanError(
            f"internal check failed: {dropped} strokes did not pass the 1 cm and clearance re-check; "
            "this is a planner bug, please report it with the scenario"
        )
    for c, part in zip(seq, parts, strict=True):
        if not part.strokes:
            continue
        ids_here = stroke_ids[kidx : kidx + len(part.strokes)]
        kidx += len(part.strokes)
        for kid, st in zip(ids_here, part.strokes, strict=True):
            strokes.append({"id": kid, **st})
        kept.extend(part.kept)
        for k, rect in part.rects:
            covered_rects.setdefault(k, []).append(rect)
        min_margin_all = min(min_margin_all, part.margin)
        pose = part.pose
        stances.append(
            {
                "id": sid[c],
                "pose": {"x": rnd(pose[0]), "y": rnd(pose[1]), "yaw": rnd(pose[2])},
                "strokes": list(ids_here),
                "min_stability_margin": rnd(part.margin),
            }
        )
    # drives (paths rounded; endpoints are exactly the rounded stance / start numbers)
    drive_out = []
    drive_len = 0.0
    for (a, b), p in zip(legs, paths, strict=True):
        p = np.round(np.asarray(p, dtype=float), DECIMALS) + 0.0
        ep_a = start if a < 0 else stance_pose[a]
        ep_b = start if b < 0 else stance_pose[b]
        p[0] = [rnd(v) for v in ep_a]
        p[-1] = [rnd(v) for v in ep_b] if b >= 0 else [rnd(start[0]), rnd(start[1]), p[-1, 2]]
        p = densify(p, checker)
        length = rnd(float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0)
        drive_len += length
        drive_out.append(
            {
                "from": "start" if a < 0 else sid[a],
                "to": "start" if b < 0 else sid[b],
                "length": length,
                "path": p.tolist(),
            }
        )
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
    first = True
    for part in parts:
        if not part.rows:
            continue
        if first != part.first_deploy:  # (a stance before it kept no stroke: timed here, as it counts)
            part.times = _times(part.rows, robot, part.pose, site, first)
        first = False
        if isinstance(part.times, str):
            raise NoPlanError(
                f"internal check failed: {part.times}; this is a planner bug, please report it with the "
                "scenario"
            )
        sweep += part.times[0]
        deploy += part.times[1]
    drive_time = drive_len / robot.max_speed
    summary = {
        "panels": len(scenario.panels),
        "face_area": rnd(face_area),
        "covered_area": rnd(covered),
        "coverage": rnd(covered / face_area if face_area > 0 else 0.0),
        "overlap": rnd(twice / face_area if face_area > 0 else 0.0),
        "stances": len(stances),
        "strokes": len(strokes),
        "drive_length": rnd(drive_len),
        "drive_time": rnd(drive_time),
        "sweep_time": rnd(sweep),
        "mission_time": rnd(drive_time + sweep + deploy),
        "min_stability_margin": rnd(min_margin_all if stances else 0.0),
        "planning_time": 0.0,
    }
    return {
        "format": FORMAT,
        "created_by": f"lunarsweep {__version__}",
        "scenario": {"name": scenario.name, "sha256": scenario.sha256 or sha_of(scenario)},
        "frame": {"name": "site", "units": "m", "angles": "rad", "up": "z"},
        "robot": {k: clean_number(v) for k, v in robot.to_scenario().items()},
        "mission": {k: clean_number(v) for k, v in mission.to_scenario().items()},
        "stances": stances,
        "strokes": strokes,
        "drives": drive_out,
        "uncovered": [],
        "summary": summary,
        "_pieces_kept": kept,
        "_covered": cov_by_panel,
    }


def sha_of(scenario: Scenario) -> str:
    """SHA-256 of the scenario's file ("" when it was built in code)."""
    if scenario.path and Path(scenario.path).is_file():
        return hashlib.sha256(Path(scenario.path).read_bytes()).hexdigest()
    return ""


def densify(
    p: np.ndarray, checker: FootprintChecker, max_step: float = 0.25, max_turn: float = 0.2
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
            out.append(np.array([rnd(v) for v in p[i] + t * d[i]]))
        out.append(p[i + 1])
    q = np.array(out)
    bad = ~checker.free(q)
    if bad.any():
        raise NoPlanError(f"internal check failed: a drive path entry {q[np.argmax(bad)].tolist()} collides")
    return q


__all__ = ["NoPlanError", "VERIFY_STEP", "build_plan", "continuous_yaw", "densify", "sha_of"]
