"""Plans of the shipped scenarios, re-checked independently of the planner's bookkeeping.

The checker below is written from ``spec/plan.md`` and ``spec/scenario.md``
only: its own RRP inverse kinematics, alignment angle and centre-of-pressure
margin, its own face frames and panel footprints, a 1 cm raster of the stroke
rectangles for coverage and overlap, and shapely for the rover footprint. It
reads nothing of the planner but the plan file (and the scenario for the
geometry the plan refers to).
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from planner.fieldgen import grid_field, vsat_scenario
from planner.plan import NoPlanError, dumps_plan, last_plan_info, plan_command, plan_scenario, write_plan
from planner.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ["benchtop", "vsat_pair", "tilted_rows", "mixed_site"]  # field_1000: benchmarks/plan_scaling.py

TOP_KEYS = ["format", "created_by", "scenario", "frame", "robot", "mission", "stances", "strokes", "drives",
            "uncovered", "summary"]
SUMMARY_KEYS = ["panels", "face_area", "covered_area", "coverage", "overlap", "stances", "strokes",
                "drive_length", "drive_time", "sweep_time", "mission_time", "min_stability_margin",
                "planning_time"]


# ----------------------------------------------------------------------------- independent model
def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def face_frame(panel):
    """(c, n, u, v) from the spec's formulas."""
    a, t = panel.azimuth, panel.tilt
    n = np.array([math.cos(a) * math.sin(t), math.sin(a) * math.sin(t), math.cos(t)])
    u = np.array([-math.sin(a), math.cos(a), 0.0])
    v = np.array([-math.cos(a) * math.cos(t), -math.sin(a) * math.cos(t), math.sin(t)])
    return np.asarray(panel.center, dtype=float), n, u, v


def panel_ground_polygon(panel):
    c, n, u, v = face_frame(panel)
    corners = [c + su * panel.width / 2 * u + sv * panel.height / 2 * v for su in (-1, 1) for sv in (-1, 1)]
    pts = [p[:2] for p in corners]
    nxy = n[:2]
    if np.hypot(*nxy) > 1e-12:
        back = -nxy / np.hypot(*nxy) * panel.structure_depth
        pts += [p + back for p in pts]
    return shapely.MultiPoint(pts).convex_hull


def ik(base, point, robot):
    """[yaw, pitch, ext] of the RRP boom for a pad point, relative to the base."""
    x, y, yaw = base
    mx, my, mz = robot["mount"]
    c, s = math.cos(yaw), math.sin(yaw)
    piv = np.array([x + c * mx - s * my, y + s * mx + c * my, mz])
    r = np.asarray(point, dtype=float) - piv
    h = np.hypot(r[..., 0], r[..., 1])
    return np.stack([wrap(np.arctan2(r[..., 1], r[..., 0]) - yaw), np.arctan2(r[..., 2], h),
                     np.sqrt(h ** 2 + r[..., 2] ** 2)], axis=-1)


def boom_dir(base_yaw, q):
    psi = base_yaw + q[..., 0]
    cp = np.cos(q[..., 1])
    return np.stack([cp * np.cos(psi), cp * np.sin(psi), np.sin(q[..., 1])], axis=-1)


def cop_margin(base_yaw, q, n, force, robot, g):
    """The spec's static centre-of-pressure margin (positive inside the support rectangle)."""
    yaw, pitch, ext = q[..., 0], q[..., 1], q[..., 2]
    d = np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)], axis=-1)
    mount = np.asarray(robot["mount"])
    pad = mount + ext[..., None] * d
    mid = mount + 0.5 * ext[..., None] * d
    m_r, m_b, m_t = robot["mass"], robot["linear_density"] * ext, robot["tip_mass"]
    com = np.asarray(robot["com"])
    fw = force * np.asarray(n)
    c, s = math.cos(base_yaw), math.sin(base_yaw)
    f = np.array([c * fw[0] + s * fw[1], -s * fw[0] + c * fw[1], fw[2]])
    m_all = m_r + m_b + m_t
    sx = m_r * com[0] + m_b * mid[..., 0] + m_t * pad[..., 0]
    sy = m_r * com[1] + m_b * mid[..., 1] + m_t * pad[..., 1]
    den = g * m_all - f[2]
    cx = (g * sx + pad[..., 2] * f[0] - pad[..., 0] * f[2]) / den
    cy = (g * sy + pad[..., 2] * f[1] - pad[..., 1] * f[2]) / den
    hx, hy = robot["wheelbase"] / 2, robot["track"] / 2
    dx, dy = np.abs(cx) - hx, np.abs(cy) - hy
    inside = (dx <= 0) & (dy <= 0)
    return np.where(inside, -np.maximum(dx, dy), -np.hypot(np.maximum(dx, 0), np.maximum(dy, 0)))


def rover_polygons(poses, footprint):
    poses = np.atleast_2d(poses)
    hl, hw = footprint[0] / 2, footprint[1] / 2
    loc = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = poses[:, 0:1] + c[:, None] * loc[:, 0] - s[:, None] * loc[:, 1]
    y = poses[:, 1:2] + s[:, None] * loc[:, 0] + c[:, None] * loc[:, 1]
    return np.stack([x, y], axis=-1)


def raster_coverage(panel, rects, cell_u, cell_v):
    """(covered, covered twice) fractions of a face: (u0, u1, v0, v1) rectangles sampled at cell centres.

    The doubly covered strips between neighbouring strokes are only ~3 cm
    wide, so the raster is 0.5 mm across the strokes and 1 cm along them.
    """
    nu, nv = max(1, round(panel.width / cell_u)), max(1, round(panel.height / cell_v))
    uc = (np.arange(nu) + 0.5) * panel.width / nu - panel.width / 2
    vc = (np.arange(nv) + 0.5) * panel.height / nv - panel.height / 2
    count = np.zeros((nu, nv), dtype=np.int16)
    for u0, u1, v0, v1 in rects:
        iu = (uc >= u0) & (uc <= u1)
        iv = (vc >= v0) & (vc <= v1)
        count[np.ix_(iu, iv)] += 1
    return float((count >= 1).mean()), float((count >= 2).mean())


def stroke_rects(plan, scenario):
    """Per panel id, the stroke rectangles in face coordinates (lateral = pad width)."""
    axis = plan["mission"]["stroke_axis"]
    panels = {p.id: p for p in scenario.panels}
    out = {pid: [] for pid in panels}
    for s in plan["strokes"]:
        c, n, u, v = face_frame(panels[s["panel"]])
        a, b = np.asarray(s["start"]) - c, np.asarray(s["end"]) - c
        ua, va, ub, vb = a @ u, a @ v, b @ u, b @ v
        w = s["width"] / 2
        if axis == "slope":
            out[s["panel"]].append((min(ua, ub) - w, max(ua, ub) + w, min(va, vb), max(va, vb)))
        else:
            out[s["panel"]].append((min(ua, ub), max(ua, ub), min(va, vb) - w, max(va, vb) + w))
    return out


def check_plan(plan: dict, scenario, allow_uncovered: bool = False) -> dict:
    """Every property of spec/plan.md that a checker can recompute; returns per-face coverage."""
    robot, mission = plan["robot"], plan["mission"]
    g = scenario.site.gravity
    assert list(plan) == TOP_KEYS
    assert plan["format"] == "lunarsweep.plan/1"
    assert list(plan["summary"]) == SUMMARY_KEYS
    assert plan["frame"] == {"name": "site", "units": "m", "angles": "rad", "up": "z"}
    panels = {p.id: p for p in scenario.panels}
    ylo, yhi = np.radians(robot["yaw_limits_deg"])
    plo, phi = np.radians(robot["pitch_limits_deg"])
    elo, ehi = robot["extension_limits"]
    align_max = math.radians(robot["wrist_alignment_deg"])
    stances = {s["id"]: s for s in plan["stances"]}
    strokes = {k["id"]: k for k in plan["strokes"]}
    assert len(stances) == len(plan["stances"]) and len(strokes) == len(plan["strokes"])
    listed = [k for s in plan["stances"] for k in s["strokes"]]
    assert sorted(listed) == sorted(strokes)
    # strokes: every point every 5 cm within limits, alignment and margin
    for st in plan["stances"]:
        base = (st["pose"]["x"], st["pose"]["y"], st["pose"]["yaw"])
        worst = math.inf
        for kid in st["strokes"]:
            k = strokes[kid]
            assert k["stance"] == st["id"]
            assert k["width"] == robot["pad_width"] and k["force"] == mission["force"]
            assert k["speed"] == mission["sweep_speed"]
            c, n, u, v = face_frame(panels[k["panel"]])
            p0, p1 = np.asarray(k["start"]), np.asarray(k["end"])
            for p in (p0, p1):
                assert abs((p - c) @ n) < 1e-5, "stroke end off the face plane"
                assert abs((p - c) @ u) <= panels[k["panel"]].width / 2 + 1e-5
                assert abs((p - c) @ v) <= panels[k["panel"]].height / 2 + 1e-5
            length = float(np.linalg.norm(p1 - p0))
            n_pts = max(2, math.ceil(length / 0.05) + 1)
            pts = p0 + np.linspace(0, 1, n_pts)[:, None] * (p1 - p0)
            pts = np.vstack([pts, p0 + np.arange(0, length, 0.05)[:, None] * (p1 - p0) / max(length, 1e-12)])
            q = ik(base, pts, robot)
            assert np.all((q[:, 0] >= ylo) & (q[:, 0] <= yhi)), f"{kid}: boom yaw outside its limits"
            assert np.all((q[:, 1] >= plo) & (q[:, 1] <= phi)), f"{kid}: boom pitch outside its limits"
            assert np.all((q[:, 2] >= elo) & (q[:, 2] <= ehi)), f"{kid}: extension outside its limits"
            d = boom_dir(base[2], q)
            ang = np.arccos(np.clip(-(d @ n), -1, 1))
            assert np.all(ang <= align_max), f"{kid}: wrist alignment {np.degrees(ang.max()):.2f} deg"
            m = cop_margin(base[2], q, n, k["force"], robot, g)
            assert np.all(m >= robot["stability_margin"]), f"{kid}: margin {m.min():.4f} m"
            worst = min(worst, float(m.min()))
            for key, p in (("q_start", p0), ("q_end", p1)):
                qq = ik(base, p, robot)
                assert np.allclose(k[key], qq, atol=2e-6), f"{kid}: {key} {k[key]} != IK {qq}"
        assert st["min_stability_margin"] >= robot["stability_margin"]
        assert abs(st["min_stability_margin"] - worst) < 1e-3
    if plan["stances"]:
        worst_stance = min(s["min_stability_margin"] for s in plan["stances"])
        assert plan["summary"]["min_stability_margin"] == worst_stance
    # coverage and overlap: raster of the stroke rectangles on every face
    rects = stroke_rects(plan, scenario)
    face_area = sum(p.area for p in scenario.panels)
    cov_area = twice_area = 0.0
    per_face = {}
    for pid, p in panels.items():
        fine, coarse = 0.0005, 0.01
        cu, cv = (fine, coarse) if mission["stroke_axis"] == "slope" else (coarse, fine)
        cov, two = raster_coverage(p, rects[pid], cu, cv)
        per_face[pid] = cov
        cov_area += cov * p.area
        twice_area += two * p.area
    s = plan["summary"]
    assert abs(s["face_area"] - face_area) < 1e-6
    assert abs(s["coverage"] - cov_area / face_area) <= 0.002
    assert abs(s["overlap"] - twice_area / face_area) <= 0.002
    assert abs(s["covered_area"] - s["coverage"] * s["face_area"]) < 1e-4
    assert s["overlap"] <= mission["overlap"] + 0.05
    assert s["panels"] == len(panels) and s["stances"] == len(stances) and s["strokes"] == len(strokes)
    # uncovered: exactly the faces not fully covered, with an area and a reason
    unc = {u["panel"]: u for u in plan["uncovered"]}
    for pid, p in panels.items():
        missing = (1 - per_face[pid]) * p.area
        if pid in unc:
            assert unc[pid]["reason"] and isinstance(unc[pid]["reason"], str)
            assert abs(unc[pid]["area"] - missing) <= 0.002 * p.area + 1e-4
        else:
            assert missing <= 0.002 * p.area, f"{pid} misses {missing:.4f} m^2 and is not in 'uncovered'"
    if not allow_uncovered:
        assert not plan["uncovered"]
    # drives: chained, endpoints, spacing, collisions, length
    seq = ["start"] + [st["id"] for st in plan["stances"]]
    if mission["return_to_start"]:
        seq.append("start")
    legs = plan["drives"]
    assert [(d["from"], d["to"]) for d in legs] == list(zip(seq[:-1], seq[1:], strict=True))
    sx, sy, syaw = scenario.site.start
    pose_of = {sid: (st["pose"]["x"], st["pose"]["y"], st["pose"]["yaw"]) for sid, st in stances.items()}
    pose_of["start"] = (sx, sy, syaw)
    obstacles = [shapely.Polygon(k.polygon) for k in scenario.site.keep_out]
    obstacles += [panel_ground_polygon(p) for p in scenario.panels]
    tree = shapely.STRtree(obstacles)
    (xmin, xmax), (ymin, ymax) = scenario.site.bounds
    total = 0.0
    for d in legs:
        path = np.asarray(d["path"], dtype=float)
        assert path.ndim == 2 and path.shape[1] == 3 and len(path) >= 2
        for end, name in ((path[0], d["from"]), (path[-1], d["to"])):
            ref = pose_of[name]
            assert abs(end[0] - ref[0]) < 1e-6 and abs(end[1] - ref[1]) < 1e-6
            assert abs(wrap(end[2] - ref[2])) < 1e-5
        step = np.diff(path, axis=0)
        assert np.all(np.hypot(step[:, 0], step[:, 1]) <= 0.25), "drive entries more than 0.25 m apart"
        assert np.all(np.abs(wrap(step[:, 2])) <= 0.2), "drive entries more than 0.2 rad apart"
        corners = rover_polygons(path, robot["footprint"])
        assert np.all((corners[..., 0] >= xmin) & (corners[..., 0] <= xmax)), "rover leaves the site bounds"
        assert np.all((corners[..., 1] >= ymin) & (corners[..., 1] <= ymax)), "rover leaves the site bounds"
        hits = tree.query(shapely.polygons(corners), predicate="intersects")
        assert hits.shape[1] == 0, f"drive {d['from']}->{d['to']} collides at entry {hits[0][:1]}"
        length = float(np.hypot(step[:, 0], step[:, 1]).sum())
        assert abs(d["length"] - length) <= 1e-4 + 1e-4 * length
        total += d["length"]
    # every stance footprint is free too
    if plan["stances"]:
        sp = np.array([pose_of[s] for s in stances])
        assert tree.query(shapely.polygons(rover_polygons(sp, robot["footprint"])), predicate="intersects"
                          ).shape[1] == 0
    assert abs(s["drive_length"] - total) < 1e-4
    assert abs(s["drive_time"] - s["drive_length"] / robot["max_speed"]) < 1e-3
    sweep_min = sum(np.linalg.norm(np.subtract(k["end"], k["start"])) / k["speed"] for k in plan["strokes"])
    assert s["sweep_time"] >= sweep_min - 1e-3
    assert s["mission_time"] >= s["drive_time"] + s["sweep_time"] - 1e-3
    return per_face


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """Each shipped scenario planned once and written to disk (plan read back from plan.json)."""
    out = {}
    for name in SHIPPED:
        sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        plan = plan_scenario(sc, seed=0)
        info = last_plan_info()
        d = tmp_path_factory.mktemp(name)
        paths = write_plan(plan, sc, d)
        out[name] = (sc, json.loads(paths["plan"].read_text()), info, paths, plan)
    return out


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_plan_passes_independent_check(shipped, name):
    sc, plan, _info, _paths, _ = shipped[name]
    per_face = check_plan(plan, sc)
    assert all(c >= 0.995 for c in per_face.values()), per_face
    assert plan["summary"]["coverage"] >= 0.995


@pytest.mark.parametrize("name", SHIPPED)
def test_stance_count_is_the_set_cover_optimum(shipped, name):
    sc, plan, info, _paths, _ = shipped[name]
    assert len(sc.panels) <= 30
    assert plan["summary"]["stances"] == info["lower_bound"]  # exact MILP: optimum == proven bound
    # re-solve the same incidence here, with a MILP set up from scratch
    from scipy.optimize import LinearConstraint, milp

    a = info["cover_matrix"].tocsr()
    res = milp(np.ones(a.shape[1]), constraints=LinearConstraint(a, lb=1.0), integrality=np.ones(a.shape[1]),
               bounds=(0, 1), options={"mip_rel_gap": 0.0})
    assert res.success and round(res.fun) == plan["summary"]["stances"]


@pytest.mark.parametrize("name", SHIPPED)
def test_files_written(shipped, name):
    sc, plan, _info, paths, _ = shipped[name]
    src = Path(sc.path).read_bytes()
    assert paths["scenario"].read_bytes() == src
    assert plan["scenario"] == {"name": sc.name, "sha256": hashlib.sha256(src).hexdigest()}
    png = paths["map"].read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not [p for p in paths["plan"].parent.iterdir() if p.name.startswith(".")]  # no temp files left


def test_same_scenario_same_bytes(shipped):
    sc, _plan, _info, _paths, first = shipped["mixed_site"]
    again = plan_scenario(sc, seed=0)

    def strip(p):
        p = json.loads(json.dumps(p))
        p.pop("created_by")
        p["summary"].pop("planning_time")
        return dumps_plan(p)

    assert strip(first) == strip(again)


def test_robot_and_mission_blocks_resolved(shipped):
    sc, plan, *_ = shipped["benchtop"]
    assert plan["robot"]["mass"] == 25.0 and plan["robot"]["wrist_alignment_deg"] == 80.0
    assert plan["robot"]["yaw_limits_deg"] == [-170.0, 170.0]
    assert plan["mission"]["stroke_axis"] == "slope" and plan["mission"]["force"] == 2.0


# ----------------------------------------------------------------------------- generated cases
def test_generated_100_panel_field():
    sc = grid_field(100, per_row=25)
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check_plan(plan, sc)
    assert min(per_face.values()) >= 0.995


def test_long_horizontal_strokes_are_split_into_reachable_pieces():
    # a 24 m wide, 2 m tall wall with horizontal strokes: no stance reaches 24 m of stroke
    from control.params import MissionParams

    sc = vsat_scenario(height=2.0, width=24.0, mission=MissionParams(stroke_axis="horizontal"))
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check_plan(plan, sc)
    assert per_face["VSAT-1"] >= 0.995
    lengths = [np.linalg.norm(np.subtract(k["end"], k["start"])) for k in plan["strokes"]]
    assert max(lengths) < 24.0 - 1e-6 and len(plan["stances"]) >= 2


def test_unreachable_top_is_reported_with_reach_reason():
    sc = vsat_scenario(height=14.0, width=2.0)
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check_plan(plan, sc, allow_uncovered=True)
    (u,) = plan["uncovered"]
    assert u["panel"] == "VSAT-1" and u["area"] > 0.5
    assert "top" in u["reason"] and ("reach" in u["reason"] or "alignment" in u["reason"])
    assert per_face["VSAT-1"] > 0.3


def test_blocked_face_reports_the_keep_out(tmp_path):
    from planner.field import KeepOut, Scenario, Site

    base = vsat_scenario(height=4.0, width=2.0)
    pit = KeepOut("pit", np.array([[-9.0, -9.0], [9.8, -9.0], [9.8, 9.0], [-9.0, 9.0]]))
    side = vsat_scenario(height=4.0, width=2.0).panels[0]
    site = Site(bounds=((-10.0, 14.0), (-10.0, 10.0)), start=(12.5, -8.0, math.pi / 2), keep_out=(pit,))
    panel2 = type(side)(id="EAST", center=np.array([13.0, 6.0, 1.5]), width=1.0, height=1.0,
                        azimuth=-math.pi / 2, tilt=math.pi / 2)
    sc = Scenario(name="blocked", site=site, panels=(base.panels[0], panel2), robot=base.robot)
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    check_plan(plan, sc, allow_uncovered=True)
    unc = {u["panel"]: u for u in plan["uncovered"]}
    assert "VSAT-1" in unc and "keep-out 'pit'" in unc["VSAT-1"]["reason"]


def test_nothing_reachable_is_no_plan():
    sc = vsat_scenario(height=4.0, width=2.0)
    from planner.field import KeepOut, Scenario, Site

    pit = KeepOut("pit", np.array([[-9.0, -9.0], [9.8, -9.0], [9.8, 9.0], [-9.0, 9.0]]))
    site = Site(bounds=((-10.0, 14.0), (-10.0, 10.0)), start=(12.5, -9.0, math.pi / 2), keep_out=(pit,))
    with pytest.raises(NoPlanError, match="pit"):
        plan_scenario(Scenario(name="blocked", site=site, panels=sc.panels, robot=sc.robot))


# ----------------------------------------------------------------------------- CLI entry point
def test_plan_command_exit_codes(tmp_path, capsys):
    assert plan_command(ROOT / "scenarios" / "vsat_pair.yaml", tmp_path / "ok") == 0
    assert (tmp_path / "ok" / "plan.json").is_file() and (tmp_path / "ok" / "plan.png").is_file()
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: lunarsweep.scenario/1\nname: x\n")
    assert plan_command(bad, tmp_path / "bad") == 2
    assert not (tmp_path / "bad" / "plan.json").exists()
    text = (ROOT / "scenarios" / "vsat_pair.yaml").read_text()
    # a boom of 0.5 m: the nearest collision-free stance puts the pivot 0.55 m from the faces
    nope = tmp_path / "nope.yaml"
    nope.write_text(text.replace("panels:", "robot:\n  extension_limits: [0.3, 0.5]\npanels:", 1))
    assert plan_command(nope, tmp_path / "nope") == 1
    err = capsys.readouterr().err
    assert "no plan" in err and "reach" in err


def test_walled_in_start_is_no_plan():
    from planner.field import KeepOut, Scenario, Site

    def box(x0, y0, x1, y1, name):
        return KeepOut(name, np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))

    base = vsat_scenario(height=4.0, width=2.0)
    ring = (box(-8, -3, -2, -2.5, "s"), box(-8, 2.5, -2, 3, "n"), box(-8, -3, -7.5, 3, "w"),
            box(-2.5, -3, -2, 3, "e"))
    site = Site(bounds=((-10.0, 14.0), (-10.0, 10.0)), start=(-5.0, 0.0, 0.0), keep_out=ring)
    with pytest.raises(NoPlanError, match="start pose .* cannot reach any stance"):
        plan_scenario(Scenario(name="ring", site=site, panels=base.panels, robot=base.robot))


@pytest.mark.parametrize("mission", [{"return_to_start": False, "overlap": 0.0},
                                     {"stroke_axis": "horizontal", "overlap": 0.3}])
def test_mixed_faces_and_mission_settings(mission):
    from control.params import MissionParams
    from planner.field import Panel, Scenario, Site

    panels = (Panel("FLAT", np.array([5.0, 0.0, 0.5]), 2.0, 1.0, 0.0, 0.0),  # horizontal: wrist cannot seat
              Panel("T60", np.array([5.0, 6.0, 1.2]), 2.0, 1.5, math.radians(45), math.radians(60)),
              Panel("NARROW", np.array([-4.0, 6.0, 2.0]), 0.2, 2.0, math.radians(-90), math.radians(90)))
    site = Site(bounds=((-10.0, 14.0), (-10.0, 14.0)), start=(0.0, -5.0, math.radians(180)))
    sc = Scenario(name="edge", site=site, panels=panels, mission=MissionParams(**mission))
    plan = json.loads(dumps_plan(plan_scenario(sc)))
    per_face = check_plan(plan, sc, allow_uncovered=True)
    assert per_face["T60"] >= 0.995 and per_face["NARROW"] >= 0.995
    (u,) = plan["uncovered"]
    assert u["panel"] == "FLAT" and u["area"] == pytest.approx(2.0)
    assert "alignment" in u["reason"] or "pitch" in u["reason"]
