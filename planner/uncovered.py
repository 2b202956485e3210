"""Why parts of faces stay uncovered: reasons a person can act on.

For every panel whose covered area falls short of its face area, the
uncovered sample points of its lanes are evaluated again against every
candidate stance generated near the face, including the ones whose
footprint collides and the ones that could not be driven to. The reason
names, in this order of precedence:

1. stances that would reach the points but cannot be driven to;
2. stances that would reach the points but whose footprint is blocked
   (``blocked by keep-out 'lander'``, ``panel 'A-03'``, ``the site bounds``);
3. otherwise the constraints that fail from the collision-free stances that
   come closest (fewest violated constraints): boom reach, pitch or yaw
   limits, wrist alignment, stability margin.

The part of the face is described by where the points lie (``top edge``,
``left side``, ...), as seen from in front of the face, with heights above
the ground.
"""

from __future__ import annotations

import math

import numpy as np

from planner.collision import FootprintChecker
from planner.coverage import face_point
from planner.field import Scenario
from planner.reach import (
    ALIGN,
    ALL_BITS,
    EXT_MAX,
    EXT_MIN,
    FORCE,
    PITCH_MAX,
    PITCH_MIN,
    SERVO,
    STABILITY,
    STABILITY_FREE,
    YAW,
    ReachModel,
)
from planner.reachtable import ReachTable, candidates_near

#: uncovered areas below this are rounding, not gaps [m^2]
AREA_EPS = 1e-6
#: largest number of points evaluated per panel to find the reason
MAX_POINTS = 400
#: at most this many candidate stances examined per panel for the reason text
MAX_REASON_CANDIDATES = 600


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
                      free: np.ndarray, fposes: np.ndarray, banned: set[int],
                      drive_failures: dict[int, str], model: ReachModel,
                      covered: dict[int, float] | None = None) -> list[dict]:
    """The ``uncovered`` list of the plan: one entry per panel not fully covered.

    Args:
        scenario: the scenario.
        lanes, table: coverage lanes and their reach table.
        pieces: the strokes kept in the plan (:class:`planner.plan.Piece`).
        all_poses: every candidate pose (M, 3), ``free`` its collision mask;
            ``fposes = all_poses[free]``, the indices the table and ``banned`` use.
        banned: candidates (``fposes`` indices) that could not be driven to.
        drive_failures: their drive error messages.
        model: the reachability model.
        covered: covered area [m^2] per panel index (None: nothing covered).
    """
    covered = covered or {}
    free_idx = np.flatnonzero(free)
    usable = free.copy()
    undrivable = np.zeros(len(all_poses), dtype=bool)
    for b in banned:
        usable[free_idx[b]] = False
        undrivable[free_idx[b]] = True
    near = None
    checker = None
    out = []
    for k, panel in enumerate(scenario.panels):
        area = panel.area - covered.get(k, 0.0)
        if area <= AREA_EPS:
            continue
        if near is None:
            near = candidates_near(scenario, all_poses)
            checker = FootprintChecker(scenario)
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
        reason = _reason(scenario, model, checker, all_poses, cands, usable, undrivable, free, pts,
                         panel.normal)
        out.append({"panel": panel.id, "area": float(round(area, 6)) + 0.0, "reason": f"{where}: {reason}"})
    return out


def _reason(scenario, model, checker, all_poses, cands, usable, undrivable, free, pts, normal) -> str:
    reach_m = scenario.robot.extension_limits[1]
    if len(cands) == 0:
        return f"no candidate stance within boom reach ({reach_m:g} m) of the face"
    code = model.check(all_poses[cands][:, None, :], pts[None], normal)
    ok = code == 0
    use, drv, col = usable[cands], undrivable[cands], ~free[cands]
    by_usable = ok[use].any(axis=0) if use.any() else np.zeros(len(pts), dtype=bool)
    rest = ~by_usable
    if drv.any() and (ok[drv][:, rest].any()):
        return ("reachable only from stances the rover cannot drive to (walled off by obstacles, or no "
                "collision-free Reeds-Shepp path found)")
    if col.any() and ok[col][:, rest].any():
        hit_rows = np.flatnonzero(ok[col][:, rest].any(axis=1))
        names: list[str] = []
        for j in cands[col][hit_rows][:50]:
            for n in checker.colliding(all_poses[j]):
                if n not in names:
                    names.append(n)
        return f"reachable only from stances blocked by {_obstacle_text(names)}"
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
