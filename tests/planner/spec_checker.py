"""The one plan checker of the tests, written from ``spec/plan.md`` and ``spec/scenario.md`` only.

It reads the raw scenario document (the YAML mapping, degrees and all) and the
plan JSON; it imports nothing of the planner. Geometry (face frames, row
expansion, ground footprints), RRP inverse kinematics, wrist alignment, the
centre-of-pressure margin (every 5 cm along each stroke, and at both ends),
coverage (shapely union of the pad rectangles clipped to their faces) and the
doubly covered area (union of pairwise overlaps, exact) are all recomputed here
from the spec's formulas; so is the clearance of the boom, the pad and the rover
footprint from the spec's solids (``spec_clearance.py``). Both the shipped-scenario tests (``test_plans.py``)
and the fuzz tests (``test_plan_fuzz.py``) run it.

Use :func:`check_plan` (raises ``AssertionError`` with a message on the first
broken rule; returns per-panel coverage fractions).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from spec_clearance import check_stroke_clearance, footprint_clearance, site_solids

#: top-level and summary keys of a plan, in the order of spec/plan.md
TOP_KEYS = ["format", "created_by", "scenario", "frame", "robot", "mission", "stances", "strokes", "drives",
            "uncovered", "summary"]
SUMMARY_KEYS = ["panels", "face_area", "covered_area", "coverage", "overlap", "stances", "strokes",
                "drive_length", "drive_time", "sweep_time", "mission_time", "min_stability_margin",
                "planning_time"]
#: scenario.md robot defaults (names and units of the file)
ROBOT_DEFAULTS = {
    "mass": 80.0,
    "com": [0.0, 0.0, 0.4],
    "wheelbase": 1.2,
    "track": 1.0,
    "footprint": [1.6, 1.2],
    "turning_radius": 0.8,
    "max_speed": 0.3,
    "max_yaw_rate": 0.5,
    "mount": [0.3, 0.0, 1.5],
    "yaw_limits_deg": [-170.0, 170.0],
    "pitch_limits_deg": [-30.0, 80.0],
    "extension_limits": [0.3, 10.0],
    "yaw_rate": 0.3,
    "pitch_rate": 0.2,
    "extension_rate": 0.15,
    "linear_density": 0.25,
    "tip_mass": 1.5,
    "pitch_stiffness": 200.0,
    "yaw_stiffness": 200.0,
    "pad_width": 0.25,
    "boom_radius": 0.05,
    "pad_stiffness": 800.0,
    "wrist_alignment_deg": 60.0,
    "stability_margin": 0.10,
    "force_noise": 0.05,
    "vision_noise": 0.005,
    "vision_latency": 0.05,
}
MISSION_DEFAULTS = {
    "force": 2.0,
    "force_limit": 10.0,
    "overlap": 0.10,
    "sweep_speed": 0.05,
    "stroke_axis": "slope",
    "return_to_start": True,
    "admittance_rate": 500.0,
    "tangential_rate": 10.0,
    "natural_frequency": 4.0,
    "damping_ratio": 1.0,
    "virtual_mass": 1.0,
    "clearance": 0.05,
}
SAMPLE = 0.05  # [m] spacing of the checked points along a stroke


def wrap(a):
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


class Face:
    """One panel of the scenario document, with the spec's face frame."""

    def __init__(self, pid: str, center, width, height, azimuth_deg, tilt_deg, depth):
        self.id = pid
        self.c = np.asarray(center, dtype=float)
        self.w, self.h, self.depth = float(width), float(height), float(depth)
        a, t = math.radians(azimuth_deg), math.radians(tilt_deg)
        self.n = np.array([math.cos(a) * math.sin(t), math.sin(a) * math.sin(t), math.cos(t)])
        self.u = np.array([-math.sin(a), math.cos(a), 0.0])
        self.v = np.array([-math.cos(a) * math.cos(t), -math.sin(a) * math.cos(t), math.sin(t)])
        self.area = self.w * self.h
        self.rect = shapely.box(-self.w / 2, -self.h / 2, self.w / 2, self.h / 2)

    def ground(self):
        corners = [
            self.c + su * self.w / 2 * self.u + sv * self.h / 2 * self.v for su in (-1, 1) for sv in (-1, 1)
        ]
        pts = [p[:2] for p in corners]
        nxy = self.n[:2]
        if np.hypot(*nxy) > 1e-12:
            back = -nxy / np.hypot(*nxy) * self.depth
            pts += [p + back for p in pts]
        return shapely.MultiPoint(pts).convex_hull

    def uv(self, p):
        d = np.asarray(p, dtype=float) - self.c
        return d @ self.u, d @ self.v


def faces_of(doc: dict) -> dict[str, Face]:
    """Panels of a scenario document, rows expanded (ids ``{id}-{k:02d}``)."""
    out = {}
    for p in doc.get("panels", []) or []:
        out[p["id"]] = Face(
            p["id"],
            p["center"],
            p["width"],
            p["height"],
            p["azimuth_deg"],
            p["tilt_deg"],
            p.get("structure_depth", 0.3),
        )
    for r in doc.get("rows", []) or []:
        d = math.radians(r["direction_deg"])
        step = r["spacing"] * np.array([math.cos(d), math.sin(d), 0.0])
        digits = max(2, len(str(r["count"])))
        for k in range(r["count"]):
            pid = f"{r['id']}-{k + 1:0{digits}d}"
            out[pid] = Face(
                pid,
                np.asarray(r["origin"], dtype=float) + k * step,
                r["width"],
                r["height"],
                r["azimuth_deg"],
                r["tilt_deg"],
                r.get("structure_depth", 0.3),
            )
    return out


def resolved(doc: dict) -> tuple[dict, dict]:
    robot = {**ROBOT_DEFAULTS, **(doc.get("robot") or {})}
    mission = {**MISSION_DEFAULTS, **(doc.get("mission") or {})}
    return robot, mission


def ik(base, point, robot):
    """[yaw, pitch, ext] of the RRP boom for pad points, relative to the base."""
    x, y, yaw = base
    mx, my, mz = robot["mount"]
    c, s = math.cos(yaw), math.sin(yaw)
    piv = np.array([x + c * mx - s * my, y + s * mx + c * my, mz])
    r = np.asarray(point, dtype=float) - piv
    h = np.hypot(r[..., 0], r[..., 1])
    return np.stack(
        [
            wrap(np.arctan2(r[..., 1], r[..., 0]) - yaw),
            np.arctan2(r[..., 2], h),
            np.sqrt(h**2 + r[..., 2] ** 2),
        ],
        axis=-1,
    )


def boom_dir(base_yaw, q):
    psi = base_yaw + q[..., 0]
    cp = np.cos(q[..., 1])
    return np.stack([cp * np.cos(psi), cp * np.sin(psi), np.sin(q[..., 1])], axis=-1)


def cop_margin(base_yaw, q, n, force, robot, g):
    """The spec's static centre-of-pressure margin (positive inside the support rectangle)."""
    yaw, pitch, ext = q[..., 0], q[..., 1], q[..., 2]
    d = np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), np.sin(pitch)], axis=-1)
    mount = np.asarray(robot["mount"], dtype=float)
    pad = mount + ext[..., None] * d
    mid = mount + 0.5 * ext[..., None] * d
    m_r, m_b, m_t = robot["mass"], robot["linear_density"] * ext, robot["tip_mass"]
    com = np.asarray(robot["com"], dtype=float)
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
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    hl, hw = footprint[0] / 2, footprint[1] / 2
    loc = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = poses[:, 0:1] + c[:, None] * loc[:, 0] - s[:, None] * loc[:, 1]
    y = poses[:, 1:2] + s[:, None] * loc[:, 0] + c[:, None] * loc[:, 1]
    return np.stack([x, y], axis=-1)


def stroke_polygon(face: Face, stroke: dict):
    """The pad rectangle of a stroke in face coordinates (u, v), clipped to the face."""
    a = np.array(face.uv(stroke["start"]))
    b = np.array(face.uv(stroke["end"]))
    d = b - a
    length = float(np.hypot(*d))
    w = stroke["width"] / 2
    if length < 1e-12:
        return shapely.Polygon()
    t = d / length
    nrm = np.array([-t[1], t[0]]) * w
    poly = shapely.Polygon([a + nrm, b + nrm, b - nrm, a - nrm])
    return poly.intersection(face.rect)


def twice_area(face: Face, polys) -> float:
    """Exact area covered by two or more of ``polys`` (face coordinates): the union of pairwise overlaps."""
    polys = [p for p in polys if not p.is_empty]
    if len(polys) < 2:
        return 0.0
    tree = shapely.STRtree(polys)
    a, b = tree.query(polys, predicate="intersects")
    keep = a < b
    pieces = [polys[i].intersection(polys[k]) for i, k in zip(a[keep], b[keep], strict=True)]
    return float(shapely.union_all(pieces).area) if pieces else 0.0


def sample_points(p0, p1, step: float = SAMPLE):
    """Points of a stroke at most ``step`` apart: spread end to end, and every ``step`` from the start."""
    length = float(np.linalg.norm(p1 - p0))
    n_pts = max(2, math.ceil(length / step) + 1)
    even = p0 + np.linspace(0, 1, n_pts)[:, None] * (p1 - p0)
    fixed = p0 + np.arange(0, length, step)[:, None] * (p1 - p0) / max(length, 1e-12)
    return np.vstack([even, fixed])


def _check_header(plan: dict, doc: dict, robot: dict, mission: dict) -> None:
    assert list(plan) == TOP_KEYS, f"top-level keys {list(plan)} (want {TOP_KEYS}, in that order)"
    assert plan["format"] == "lunarsweep.plan/1"
    assert list(plan["summary"]) == SUMMARY_KEYS, f"summary keys {list(plan['summary'])}"
    assert plan["frame"] == {"name": "site", "units": "m", "angles": "rad", "up": "z"}
    assert plan["scenario"]["name"] == doc["name"]
    assert set(plan["robot"]) == set(ROBOT_DEFAULTS), f"robot keys {sorted(plan['robot'])}"
    assert set(plan["mission"]) == set(MISSION_DEFAULTS), f"mission keys {sorted(plan['mission'])}"
    for key, want in robot.items():
        got = plan["robot"][key]
        assert np.allclose(
            np.asarray(got, dtype=float), np.asarray(want, dtype=float), rtol=1e-9, atol=1e-9
        ), f"robot.{key}: {got} != {want}"
    for key, want in mission.items():
        got = plan["mission"][key]
        if isinstance(want, (bool, str)):
            assert got == want and type(got) is type(want), f"mission.{key}: {got!r} != {want!r}"
        else:
            assert abs(float(got) - float(want)) < 1e-9, f"mission.{key}: {got} != {want}"


def _check_ids(plan: dict, faces: dict) -> tuple[dict, dict]:
    stances = {s["id"]: s for s in plan["stances"]}
    strokes = {k["id"]: k for k in plan["strokes"]}
    assert len(stances) == len(plan["stances"]), "duplicate stance ids"
    assert len(strokes) == len(plan["strokes"]), "duplicate stroke ids"
    listed = [k for s in plan["stances"] for k in s["strokes"]]
    assert len(listed) == len(set(listed)), "a stroke listed twice"
    assert set(listed) == set(strokes), "stances[].strokes and strokes[] differ"
    for k in plan["strokes"]:
        assert k["panel"] in faces, f"{k['id']}: unknown panel {k['panel']!r}"
        assert k["stance"] in stances and k["id"] in stances[k["stance"]]["strokes"], f"{k['id']}: stance ref"
    for s in plan["stances"]:
        assert s["strokes"], f"stance {s['id']} has no strokes"
        assert set(s["pose"]) == {"x", "y", "yaw"}
    return stances, strokes


def _check_strokes(plan: dict, faces: dict, strokes: dict, robot: dict, mission: dict, g: float,
                   solids: list) -> None:
    """Every stroke from its stance: on its face, along the stroke axis, reachable every 5 cm, q_* = IK,
    boom and pad clear every 5 cm."""
    ylo, yhi = np.radians(robot["yaw_limits_deg"])
    plo, phi = np.radians(robot["pitch_limits_deg"])
    elo, ehi = robot["extension_limits"]
    align_max = math.radians(robot["wrist_alignment_deg"])
    axis = mission["stroke_axis"]
    for st in plan["stances"]:
        base = (st["pose"]["x"], st["pose"]["y"], st["pose"]["yaw"])
        worst = math.inf
        for kid in st["strokes"]:
            k = strokes[kid]
            face = faces[k["panel"]]
            assert k["stance"] == st["id"], f"{kid}: stance {k['stance']} but listed by {st['id']}"
            # exactly the plan's own robot/mission values, and those within 1e-12 of the resolved scenario
            pad = robot["pad_width"]
            assert k["width"] == plan["robot"]["pad_width"] and abs(k["width"] - pad) < 1e-12, (
                f"{kid}: width {k['width']}"
            )
            assert k["force"] == plan["mission"]["force"] and abs(k["force"] - mission["force"]) < 1e-12, (
                f"{kid}: force {k['force']}"
            )
            speed = mission["sweep_speed"]
            assert k["speed"] == plan["mission"]["sweep_speed"] and abs(k["speed"] - speed) < 1e-12, (
                f"{kid}: speed {k['speed']}"
            )
            p0, p1 = np.asarray(k["start"], dtype=float), np.asarray(k["end"], dtype=float)
            for p in (p0, p1):
                assert abs((p - face.c) @ face.n) < 1e-5, f"{kid}: end off the face plane"
                uu, vv = face.uv(p)
                assert abs(uu) <= face.w / 2 + 1e-5 and abs(vv) <= face.h / 2 + 1e-5, (
                    f"{kid}: end off the face"
                )
            length = float(np.linalg.norm(p1 - p0))
            assert length > 0, f"{kid}: zero-length stroke"
            # scenario.md: ``slope`` strokes run along v, ``horizontal`` ones along u
            across = abs((p1 - p0) @ (face.u if axis == "slope" else face.v))
            assert across <= 1e-5, f"{kid}: runs {across:.2e} m across the stroke axis {axis!r}"
            q = ik(base, sample_points(p0, p1), robot)
            assert np.all((q[:, 0] >= ylo) & (q[:, 0] <= yhi)), (
                f"{kid}: boom yaw {np.degrees(q[:, 0]).min():.3f}..{np.degrees(q[:, 0]).max():.3f} deg"
            )
            assert np.all((q[:, 1] >= plo) & (q[:, 1] <= phi)), (
                f"{kid}: boom pitch {np.degrees(q[:, 1]).min():.3f}..{np.degrees(q[:, 1]).max():.3f} deg"
            )
            assert np.all((q[:, 2] >= elo) & (q[:, 2] <= ehi)), (
                f"{kid}: extension {q[:, 2].min():.4f}..{q[:, 2].max():.4f} outside limits"
            )
            d = boom_dir(base[2], q)
            ang = np.arccos(np.clip(-(d @ face.n), -1, 1))
            assert np.all(ang <= align_max), f"{kid}: wrist alignment {np.degrees(ang.max()):.3f} deg"
            m = cop_margin(base[2], q, face.n, k["force"], robot, g)
            assert np.all(m >= robot["stability_margin"]), f"{kid}: margin {m.min():.5f} m"
            mx, my, mz = robot["mount"]
            cy, sy = math.cos(base[2]), math.sin(base[2])
            pivot = np.array([base[0] + cy * mx - sy * my, base[1] + sy * mx + cy * my, mz])
            check_stroke_clearance(kid, pivot, sample_points(p0, p1), face, solids, robot, mission)
            worst = min(worst, float(m.min()))
            for key, p in (("q_start", p0), ("q_end", p1)):
                qq = ik(base, p, robot)
                got = np.asarray(k[key], dtype=float)
                err = np.abs(got - qq)
                # as IK returns them (yaw in (-pi, pi]), and to 2e-6 with the yaw compared modulo 2 pi
                assert np.allclose(got, qq, atol=2e-6), f"{kid}: {key} {k[key]} != IK {qq}"
                err[0] = abs(wrap(got[0] - qq[0]))
                assert np.all(err < 2e-6), f"{kid}: {key} {k[key]} != IK {qq}"
                assert ylo <= got[0] <= yhi, f"{kid}: {key} yaw outside limits"
        assert st["min_stability_margin"] >= robot["stability_margin"], (
            f"{st['id']}: min_stability_margin {st['min_stability_margin']} below the robot's margin"
        )
        assert abs(st["min_stability_margin"] - worst) < 1e-3, (
            f"{st['id']}: min_stability_margin {st['min_stability_margin']} != recomputed {worst}"
        )
    if plan["stances"]:
        worst_stance = min(x["min_stability_margin"] for x in plan["stances"])
        assert plan["summary"]["min_stability_margin"] == worst_stance, (
            f"summary.min_stability_margin {plan['summary']['min_stability_margin']} != {worst_stance}"
        )


def _check_coverage(
    plan: dict, faces: dict, robot: dict, mission: dict, allow_uncovered: bool
) -> dict[str, float]:
    s = plan["summary"]
    polys = {pid: [] for pid in faces}
    for k in plan["strokes"]:
        polys[k["panel"]].append(stroke_polygon(faces[k["panel"]], k))
    face_area = sum(f.area for f in faces.values())
    cov_total = two_total = 0.0
    per_face, bounds = {}, {}
    unc = {}
    for u in plan["uncovered"]:
        assert u["panel"] in faces and u["panel"] not in unc, (
            f"uncovered: bad or repeated panel {u['panel']!r}"
        )
        unc[u["panel"]] = u
    for pid, face in faces.items():
        covered = shapely.union_all(polys[pid]).area if polys[pid] else 0.0
        two = twice_area(face, polys[pid])
        bounds[pid] = overlap_bound(face, robot["pad_width"], mission["overlap"], mission["stroke_axis"])
        assert two <= bounds[pid] + 2e-3 * face.area, (
            f"{pid}: doubly covered {two:.4f} m^2 > {bounds[pid]:.4f} m^2, the most that the fewest strokes"
            f" of mission.overlap {mission['overlap']} need"
        )
        per_face[pid] = covered / face.area
        cov_total += covered
        two_total += two
        missing = face.area - covered
        if pid in unc:
            assert isinstance(unc[pid]["reason"], str) and unc[pid]["reason"].strip(), f"{pid}: empty reason"
            assert abs(unc[pid]["area"] - missing) <= 2e-3 * face.area + 1e-4, (
                f"{pid}: uncovered area {unc[pid]['area']} != {missing}"
            )
        else:
            assert missing <= 2e-3 * face.area, f"{pid} misses {missing:.4f} m^2 and is not in 'uncovered'"
    if not allow_uncovered:
        assert not plan["uncovered"], plan["uncovered"]
    assert abs(s["face_area"] - face_area) < 1e-6
    assert abs(s["covered_area"] - cov_total) <= 2e-3 * face_area, (
        f"covered_area {s['covered_area']} != {cov_total}"
    )
    # coverage is written to 1e-6 (TOL of spec_clearance): times face_area that is up to 0.5e-6 x face_area
    # [m^2] (2e-4 m^2 on 400 m^2), beyond a fixed 1e-4 m^2 on fields of more than 200 m^2
    assert abs(s["covered_area"] - s["coverage"] * s["face_area"]) < 1e-4 + 0.5e-6 * s["face_area"], (
        f"covered_area {s['covered_area']} != coverage {s['coverage']} x face_area {s['face_area']}")
    assert abs(s["coverage"] - cov_total / face_area) <= 2e-3, (
        f"coverage {s['coverage']} != {cov_total / face_area}"
    )
    assert abs(s["overlap"] - two_total / face_area) <= 2e-3, (
        f"overlap {s['overlap']} != {two_total / face_area}"
    )
    bound_total = sum(bounds.values())
    assert s["overlap"] <= bound_total / face_area + 2e-3, (
        f"overlap {s['overlap']:.4f} > {bound_total / face_area:.4f}, the most that the fewest strokes of"
        f" mission.overlap {mission['overlap']} need"
    )
    return per_face


def overlap_bound(face: Face, pad: float, overlap: float, axis: str) -> float:
    """Most doubly covered area [m^2] a face needs: its fewest parallel strokes, spread evenly.

    ``n`` pads of width ``pad`` whose neighbours share at least ``overlap * pad`` cover an across-stroke
    width ``W`` when ``n >= (W - pad) / (pad (1 - overlap)) + 1``. With the fewest such strokes the doubly
    covered width is ``(n - 1) * overlap * pad`` when the edge pads overhang the face, at most
    ``n * pad - W`` when they stay inside it: the bound is the latter, times the face's extent along
    the strokes (pieces of a stroke split between stances abut, they do not overlap).
    """
    across, along = (face.w, face.h) if axis == "slope" else (face.h, face.w)
    if across <= pad:
        return 0.0
    n = math.ceil((across - pad) / (pad * (1 - overlap)) - 1e-9) + 1
    return along * (n * pad - across)


def _check_drives(plan: dict, faces: dict, stances: dict, robot: dict, mission: dict, site: dict) -> float:
    """Chained legs, endpoints, spacing, bounds, collisions, lengths; stance footprints; clearance from the
    solids' ground shapes; returns the total."""
    seq = ["start"] + [st["id"] for st in plan["stances"]]
    if mission["return_to_start"]:
        seq.append("start")
    legs = plan["drives"]
    want = list(zip(seq[:-1], seq[1:], strict=True))
    assert [(d["from"], d["to"]) for d in legs] == want, f"drive chain {[(d['from'], d['to']) for d in legs]}"
    st0 = site["start"]
    pose_of = {sid: (x["pose"]["x"], x["pose"]["y"], x["pose"]["yaw"]) for sid, x in stances.items()}
    pose_of["start"] = (st0["x"], st0["y"], math.radians(st0["yaw_deg"]))
    obstacles = [shapely.Polygon(k["polygon"]) for k in site.get("keep_out", []) or []]
    obstacles += [f.ground() for f in faces.values()]
    tree = shapely.STRtree(obstacles)
    (xmin, xmax), (ymin, ymax) = site["bounds"]["x"], site["bounds"]["y"]

    def inside(corners):
        return bool(np.all((corners[..., 0] >= xmin) & (corners[..., 0] <= xmax)
                           & (corners[..., 1] >= ymin) & (corners[..., 1] <= ymax)))

    clear = _FootprintClearance(doc_faces=faces, site=site, robot=robot, mission=mission,
                                start=pose_of["start"])
    total = 0.0
    for d in legs:
        path = np.asarray(d["path"], dtype=float)
        name = f"drive {d['from']}->{d['to']}"
        assert path.ndim == 2 and path.shape[1] == 3 and len(path) >= 2, f"{name}: path shape {path.shape}"
        for end, ref_name in ((path[0], d["from"]), (path[-1], d["to"])):
            ref = pose_of[ref_name]
            assert abs(end[0] - ref[0]) < 1e-6 and abs(end[1] - ref[1]) < 1e-6, (
                f"{name}: endpoint {end} != {ref}"
            )
            assert abs(wrap(end[2] - ref[2])) < 1e-6, f"{name}: endpoint heading {end[2]} != {ref[2]}"
        step = np.diff(path, axis=0)
        assert np.all(np.hypot(step[:, 0], step[:, 1]) <= 0.25), f"{name}: entries > 0.25 m apart"
        assert np.all(np.abs(wrap(step[:, 2])) <= 0.2), f"{name}: entries > 0.2 rad apart"
        corners = rover_polygons(path, robot["footprint"])
        assert inside(corners), f"{name}: the rover leaves the site bounds"
        hits = tree.query(shapely.polygons(corners), predicate="intersects")
        assert hits.shape[1] == 0, f"{name}: collides at entry {hits[0][:1]} with obstacle {hits[1][:1]}"
        clear.check(name, path, corners)
        length = float(np.hypot(step[:, 0], step[:, 1]).sum())
        assert abs(d["length"] - length) <= 1e-4 + 1e-4 * length, f"{name}: length {d['length']} != {length}"
        total += d["length"]
    if plan["stances"]:
        corners = rover_polygons(np.array([pose_of[x] for x in stances]), robot["footprint"])
        hits = tree.query(shapely.polygons(corners), predicate="intersects")
        assert hits.shape[1] == 0, "a stance footprint collides"
        assert inside(corners), "a stance leaves the bounds"
        clear.check("stances", np.array([pose_of[x] for x in stances]), corners)
    return total


class _FootprintClearance:
    """The footprint keeps ``mission.clearance`` from the solids' ground shapes (panel footprints, keep-outs
    with a height). The start may be closer (the rover stands there): within the relief radius of the
    planner's README (the footprint's length plus two turning radii) of the start, no closer than the
    start's own distance."""

    def __init__(self, doc_faces: dict, site: dict, robot: dict, mission: dict, start) -> None:
        self.c = float(mission.get("clearance", 0.05))
        self.solids = [f.ground() for f in doc_faces.values()]
        self.solids += [shapely.Polygon(k["polygon"]) for k in site.get("keep_out", []) or []
                        if float(k.get("height", 0.0)) > 0.0]
        self.flat = [shapely.Polygon(k["polygon"]) for k in site.get("keep_out", []) or []
                     if not float(k.get("height", 0.0)) > 0.0]
        self.start = np.asarray(start, dtype=float)
        self.radius = max(robot["footprint"]) + 2.0 * robot["turning_radius"]
        d0, _ = footprint_clearance(shapely.polygons(rover_polygons(self.start[None], robot["footprint"])),
                                    self.solids, [])
        self.start_d = float(d0[0])

    def check(self, name: str, poses: np.ndarray, corners: np.ndarray) -> None:
        d, _ = footprint_clearance(shapely.polygons(corners), self.solids, self.flat)
        low = d < self.c - 1e-6
        if not low.any():
            return
        near = np.hypot(poses[:, 0] - self.start[0], poses[:, 1] - self.start[1]) <= self.radius + 1e-6
        ok = near & (d >= min(self.c, self.start_d) * 0.999 - 1e-6)
        bad = np.flatnonzero(low & ~ok)
        assert not len(bad), (f"{name}: the footprint at entry {int(bad[0])} is {d[bad[0]]:.4f} m from a "
                              f"solid (clearance {self.c} m)")


def check_plan(plan: dict, doc: dict, *, allow_uncovered: bool = True) -> dict[str, float]:
    """Check a plan against its scenario document; returns per-panel coverage fractions.

    Args:
        plan: the plan as read back from its JSON.
        doc: the scenario document (the YAML mapping of ``spec/scenario.md``: degrees, rows, defaults
            left out).
        allow_uncovered: if False, the plan must cover every face (empty ``uncovered``).
    """
    robot, mission = resolved(doc)
    faces = faces_of(doc)
    site = doc["site"]
    g = float(site.get("gravity", 1.62))
    _check_header(plan, doc, robot, mission)
    stances, strokes = _check_ids(plan, faces)
    _check_strokes(plan, faces, strokes, robot, mission, g, site_solids(doc, faces))
    per_face = _check_coverage(plan, faces, robot, mission, allow_uncovered)
    s = plan["summary"]
    assert s["panels"] == len(faces) and s["stances"] == len(stances) and s["strokes"] == len(strokes)
    total = _check_drives(plan, faces, stances, robot, mission, site)
    assert abs(s["drive_length"] - total) < 1e-4, f"drive_length {s['drive_length']} != {total}"
    assert abs(s["drive_time"] - s["drive_length"] / robot["max_speed"]) < 1e-3
    sweep_min = sum(np.linalg.norm(np.subtract(k["end"], k["start"])) / k["speed"] for k in plan["strokes"])
    assert s["sweep_time"] >= sweep_min - 1e-3, f"sweep_time {s['sweep_time']} < {sweep_min}"
    assert s["mission_time"] >= s["drive_time"] + s["sweep_time"] - 1e-3
    for key in SUMMARY_KEYS:
        assert isinstance(s[key], (int, float)) and math.isfinite(s[key]), f"summary.{key} = {s[key]!r}"
    return per_face
