"""Why parts of faces stay uncovered: reasons a person can act on.

For every panel whose covered area falls short of its face area, the
uncovered sample points of its lanes are evaluated again against every
candidate stance generated near the face, including the ones whose
footprint collides and the ones that could not be driven to. The reason
names, in this order of precedence:

1. stances that would reach the points, clear, but cannot be driven to ("no
   stance that can be driven to reaches it");
2. stances that can be driven to and reach the points, but not clear: the
   clearance failure most of them share, with the solids that cause it ("the
   boom would pass through (or within 0.05 m of) panel A0-02 from every stance
   that reaches it", the pad, or the boom move from stowed);
3. stances that would reach the points but whose footprint is blocked
   (``blocked by keep-out 'lander'``, ``panel 'A-03'``, ``the site bounds``);
4. otherwise the constraints that fail from the collision-free stances that
   come closest (fewest violated constraints): boom reach, pitch or yaw
   limits, wrist alignment, stability margin.

The part of the face is described by where the points lie (``top edge``,
``left side``, ...), as seen from in front of the face, with heights above
the ground.
"""

from __future__ import annotations

import math

import numpy as np

from planner.clearance import NONE, SiteModel
from planner.collision import plan_checker
from planner.coverage import face_point
from planner.field import Scenario
from planner.reach import (
    ACCESS,
    ALIGN,
    ALL_BITS,
    BOOM,
    CLEAR_BITS,
    EXT_MAX,
    EXT_MIN,
    FORCE,
    PAD,
    PITCH_MAX,
    PITCH_MIN,
    SERVO,
    STABILITY,
    STABILITY_FREE,
    YAW,
    ReachModel,
)
from planner.reachtable import ReachTable, candidates_near
from planner.strokeclear import axes, points_accessible, swing_clear
from planner.timing import APPROACH_STANDOFF
from wbc.kinematics import pivot_position

#: the reason of parts that only stances the rover cannot drive to reach
UNDRIVABLE_TEXT = "no stance that can be driven to reaches it"
#: uncovered areas below this are rounding, not gaps [m^2]
AREA_EPS = 1e-6
#: largest number of points evaluated per panel to find the reason
MAX_POINTS = 400
#: at most this many candidate stances examined per panel for the reason text
MAX_REASON_CANDIDATES = 600
#: at most this many reaching candidates per point get the clearance checks of the reason text
CLEAR_PAIRS_PER_POINT = 40


def _bit_text(bit: int, scenario: Scenario) -> str:
    r, m = scenario.robot, scenario.mission
    lo, hi = r.extension_limits
    return {
        EXT_MAX: f"beyond boom reach ({hi:g} m)",
        EXT_MIN: f"closer than the shortest boom extension ({lo:g} m)",
        PITCH_MAX: f"above the boom pitch limit ({math.degrees(r.pitch_limits[1]):g} deg)",
        PITCH_MIN: f"below the boom pitch limit ({math.degrees(r.pitch_limits[0]):g} deg)",
        YAW: f"outside the boom yaw limits (±{math.degrees(max(abs(v) for v in r.yaw_limits)):g} deg)",
        ALIGN: f"wrist alignment over {math.degrees(r.wrist_alignment):g} deg",
        STABILITY: f"stability margin below {r.stability_margin:g} m at {m.force:g} N",
        STABILITY_FREE: f"stability margin below {r.stability_margin:g} m under the boom's own weight",
        SERVO: "joint limits once the boom's sag and the contact force deflect it (the servos would have to "
        "go past a limit to press there)",
        FORCE: "force control not proven there (control/envelope.py)",
    }[bit]


def _where(scenario: Scenario, k: int, pts: np.ndarray, area: float) -> str:
    panel = scenario.panels[k]
    if area >= 0.9 * panel.area:
        return "the whole face"
    f = panel.to_face(pts)
    u = (f[:, 0] + 0.5 * panel.width) / panel.width
    v = (f[:, 1] + 0.5 * panel.height) / panel.height
    tol = 0.02
    vert = "top" if v.min() >= 0.5 - tol else ("bottom" if v.max() <= 0.5 + tol else "")
    horiz = "right" if u.min() >= 0.5 - tol else ("left" if u.max() <= 0.5 + tol else "")
    if vert and horiz:
        name = f"the {vert} {horiz} corner"
    elif vert:
        name = f"the {vert} edge region"
    elif horiz:
        name = f"the {horiz} side"
    else:
        name = "parts of the face"
    z = pts[:, 2]
    return f"{name} ({z.min():.2f}-{z.max():.2f} m above the ground)"


def _obstacle_text(names: list[str]) -> str:
    out = []
    for n in names:
        if n == "bounds":
            out.append("the site bounds")
        elif n.startswith("keep-out "):
            out.append(f"keep-out '{n[len('keep-out '):]}'")
        elif n.startswith("panel "):
            out.append(f"panel '{n[len('panel '):]}'")
        else:
            out.append(n)
    return ", ".join(out)


def _uncovered_points(scenario: Scenario, lanes, table: ReachTable, pieces, k: int,
                      lane_ids: list[int] | None = None) -> np.ndarray:
    """Mid-points of the cells of panel ``k``'s lanes that no stroke covers.

    ``pieces`` may be all strokes or only panel ``k``'s; ``lane_ids``: panel ``k``'s lane
    indices in order (None: found by scanning every lane).
    """
    axis = scenario.mission.stroke_axis
    panel = scenario.panels[k]
    covered: dict[int, np.ndarray] = {}
    for p in pieces:
        if lanes[p.lane].panel != k:
            continue
        n_cells = len(table.params[p.lane]) - 1
        c = covered.setdefault(p.lane, np.zeros(n_cells, dtype=bool))
        c[p.k0:p.k1] = True
    if lane_ids is None:
        lane_ids = [i for i, ln in enumerate(lanes) if ln.panel == k]
    pts = []
    all_pts = []
    for i in lane_ids:
        ln = lanes[i]
        s = table.params[i]
        mid = 0.5 * (s[:-1] + s[1:])
        c = covered.get(i, np.zeros(len(mid), dtype=bool))
        all_pts.append(face_point(panel, axis, ln.offset, mid))
        if (~c).any():
            pts.append(face_point(panel, axis, ln.offset, mid[~c]))
    if pts:
        return np.vstack(pts)
    return np.vstack(all_pts)


def explain_uncovered(scenario: Scenario, lanes, table: ReachTable, pieces, all_poses: np.ndarray,
                      free: np.ndarray, drivable: np.ndarray, model: ReachModel,
                      covered: dict[int, float] | None = None, site: SiteModel | None = None) -> list[dict]:
    """The ``uncovered`` list of the plan: one entry per panel not fully covered.

    Args:
        scenario: the scenario.
        lanes, table: coverage lanes and their reach table.
        pieces: the strokes kept in the plan (:class:`planner.assign.Piece`).
        all_poses: every candidate pose (M, 3), ``free`` its collision mask, ``drivable`` the mask of
            the free ones the drive lattice reaches (``all_poses[drivable]``: the table's candidates).
        model: the reachability model.
        covered: covered area [m^2] per panel index (None: nothing covered).
        site: the collision model (built here when not given).
    """
    covered = covered or {}
    usable = free & drivable
    undrivable = free & ~drivable
    near = None
    checker = None
    out = []
    for k, panel in enumerate(scenario.panels):
        area = panel.area - covered.get(k, 0.0)
        if area <= AREA_EPS:
            continue
        if near is None:
            near = candidates_near(scenario, all_poses)
            checker = plan_checker(scenario)
            site = SiteModel(scenario) if site is None else site
            # lanes and strokes by panel, once (a scan per uncovered panel would be quadratic)
            lanes_of: dict[int, list[int]] = {}
            for i, ln in enumerate(lanes):
                lanes_of.setdefault(ln.panel, []).append(i)
            pieces_of: dict[int, list] = {}
            for p in pieces:
                pieces_of.setdefault(lanes[p.lane].panel, []).append(p)
        pts = _uncovered_points(scenario, lanes, table, pieces_of.get(k, []), k, lanes_of.get(k, []))
        if len(pts) > MAX_POINTS:
            pts = pts[np.linspace(0, len(pts) - 1, MAX_POINTS).round().astype(int)]
        where = _where(scenario, k, pts, area)
        cands = near[k]
        if len(cands) > MAX_REASON_CANDIDATES:  # a diagnosis: an even, deterministic subset suffices
            cands = cands[np.linspace(0, len(cands) - 1, MAX_REASON_CANDIDATES).round().astype(int)]
        reason = _reason(scenario, model, site, checker, all_poses, cands, usable, undrivable, free, pts, k)
        out.append({"panel": panel.id, "area": float(round(area, 6)) + 0.0, "reason": f"{where}: {reason}"})
    return out


def _clear_codes(scenario: Scenario, site: SiteModel, poses: np.ndarray, pts: np.ndarray, k: int,
                 ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clearance bits and culprits (C, P) of the reachable (candidate, point) pairs ``ok`` (C, P).

    Per point: the seated pad (stance-independent), the boom segment from the pivot to the point, the
    access capsule to the point's standoff (and the turn at the shortest extension). At most
    :data:`CLEAR_PAIRS_PER_POINT` candidates per point are examined (the others keep code 0).
    """
    n_c, n_p = ok.shape
    code = np.zeros((n_c, n_p), dtype=np.int64)
    cul = np.full((n_c, n_p), -1, dtype=np.int64)
    if not ok.any():
        return code, cul
    panel = scenario.panels[k]
    r = scenario.robot
    h = 0.5 * r.pad_width
    along, lateral = axes(panel, scenario.mission.stroke_axis)
    box = []
    for sa in (-h, h):
        for sl in (-h, h):
            c = pts + sa * along + sl * lateral
            box += [c, c + APPROACH_STANDOFF * panel.normal]
    pad_ok, pad_cul = site.clear(np.stack(box, axis=1), 0.0, own=np.full(n_p, k))
    keep = ok & (np.cumsum(ok, axis=0) <= CLEAR_PAIRS_PER_POINT)
    ci, pi = np.nonzero(keep)
    swing_ok, swing_cul = swing_clear(site, scenario, poses)
    piv = pivot_position(poses[ci], r)
    b_ok, b_cul = site.clear(np.stack([piv, pts[pi]], axis=1), r.boom_radius, own=np.full(len(ci), k))
    a_ok, a_cul = points_accessible(site, scenario, k, poses[ci], pts[pi])
    a_cul = np.where(a_ok, swing_cul[ci], a_cul)
    a_ok &= swing_ok[ci]
    code[ci, pi] = (np.where(b_ok, 0, BOOM) | np.where(pad_ok[pi], 0, PAD) | np.where(a_ok, 0, ACCESS))
    cul[ci, pi] = np.where(~b_ok, b_cul, np.where(~pad_ok[pi], pad_cul[pi], a_cul))
    return code, cul


def _clear_text(bit: int, names: list[str], scenario: Scenario) -> str:
    c = scenario.mission.clearance
    what = " or ".join(names) if names else "a solid"
    return {
        BOOM: f"the boom would pass through (or within {c:g} m of) {what} from every stance that reaches it",
        PAD: f"the pad would touch (or come within {c:g} m of) {what} from every stance that reaches it",
        ACCESS: f"no clear boom move from stowed to it: the boom or pad would meet {what} on the way, from "
        "every stance that reaches it",
    }[bit]


def _reason(scenario, model, site, checker, all_poses, cands, usable, undrivable, free, pts, k) -> str:
    normal = scenario.panels[k].normal
    reach_m = scenario.robot.extension_limits[1]
    if len(cands) == 0:
        return f"no candidate stance within boom reach ({reach_m:g} m) of the face"
    code = model.check(all_poses[cands][:, None, :], pts[None], normal)
    reach_ok = code == 0
    ccode, ccul = _clear_codes(scenario, site, all_poses[cands], pts, k, reach_ok & (free[cands][:, None]))
    ok = reach_ok & (ccode == 0)
    use, drv, col = usable[cands], undrivable[cands], ~free[cands]
    by_usable = ok[use].any(axis=0) if use.any() else np.zeros(len(pts), dtype=bool)
    rest = ~by_usable
    if drv.any() and (ok[drv][:, rest].any()):
        return (f"{UNDRIVABLE_TEXT}: the stances that reach it clear are walled off from the start pose, or "
                "the drive lattice found no drive to them")
    if use.any() and reach_ok[use][:, rest].any():
        # reached, but not clear, from every usable stance: the most frequent clearance failure, named
        c, u = ccode[use][:, rest], ccul[use][:, rest]
        hit = reach_ok[use][:, rest] & (c != 0)
        counts = {b: int(((c & b) != 0)[hit].sum()) for b in CLEAR_BITS}
        bit = max(CLEAR_BITS, key=lambda b: (counts[b], -b))
        if counts[bit] > 0:
            who = u[hit & ((c & bit) != 0)]
            vals, n = np.unique(who[who != NONE], return_counts=True)
            names = [site.culprit_name(int(v)) for v in vals[np.argsort(-n, kind="stable")][:2]]
            return _clear_text(bit, names, scenario)
    if col.any() and ok[col][:, rest].any():
        hit_rows = np.flatnonzero(ok[col][:, rest].any(axis=1))
        names: list[str] = []
        for j in cands[col][hit_rows][:50]:
            for n in checker.colliding(all_poses[j]):
                if n not in names:
                    names.append(n)
        return (f"reachable only from stances blocked by {_obstacle_text(names)} (the rover keeps "
                f"{scenario.mission.clearance:g} m from panels and tall keep-outs)")
    pool = use if use.any() else np.ones(len(cands), dtype=bool)
    c = code[pool][:, rest] if rest.any() else code[pool]
    if c.size == 0:
        return "not reachable from any collision-free stance"
    pop = np.zeros(c.shape, dtype=np.int32)
    for b in ALL_BITS:
        pop += (c & b) != 0
    best = pop.min(axis=0)
    counts = {}
    for b in ALL_BITS:
        hit = ((c & b) != 0) & (pop == best[None, :])
        counts[b] = int(hit.any(axis=0).sum())
    top = sorted((b for b in ALL_BITS if counts[b] > 0), key=lambda b: (-counts[b], b))
    if not top:
        return "reachable only at isolated points, too short for a stroke"
    total = c.shape[1]
    main = [b for b in top if counts[b] >= 0.25 * total][:2] or top[:1]
    text = " or ".join(
        model.force_text(all_poses[cands][pool][:, None, :], pts[None], normal) if b == FORCE
        else _bit_text(b, scenario) for b in main
    )
    if not use.any():
        blocked = []
        for j in cands[:50]:
            for n in checker.colliding(all_poses[j]):
                if n not in blocked:
                    blocked.append(n)
        return (f"no collision-free stance in front of the face (blocked by {_obstacle_text(blocked)}); "
                f"from the blocked ones it would also be {text}")
    return f"{text} from every collision-free stance"
