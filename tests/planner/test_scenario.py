"""Scenario loader: resolution (defaults, rows, radians, CCW keep-outs, digest), face frames and
footprints, aggregated errors, and robustness against arbitrary mutations of a valid file."""

from __future__ import annotations

import copy
import hashlib
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from shapely.geometry import Point, Polygon

from control.errors import InputError
from control.params import MISSION_KEYS, MissionParams
from planner.field import Panel
from planner.scenario import ScenarioError, load_scenario, rover_footprint
from wbc.params import ROBOT_KEYS, RobotParams

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))

MINI = {
    "format": "lunarsweep.scenario/1",
    "name": "mini",
    "site": {
        "bounds": {"x": [-5.0, 30.0], "y": [-10.0, 10.0]},
        "start": {"x": 0.0, "y": 0.0, "yaw_deg": 30.0},
        "keep_out": [{"name": "cw-square", "polygon": [[3, 3], [3, 5], [5, 5], [5, 3]]}],
    },
    "panels": [
        {
            "id": "P1",
            "center": [10.0, 0.0, 2.0],
            "width": 2.0,
            "height": 2.0,
            "azimuth_deg": 180,
            "tilt_deg": 90,
        }
    ],
    "robot": {"wheelbase": 1.0, "yaw_limits_deg": [-90, 90]},
    "mission": {"force": 3, "stroke_axis": "horizontal"},
}


def _write(tmp_path: Path, doc: dict | str, name: str = "s.yaml") -> Path:
    f = tmp_path / name
    f.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False))
    return f


def test_defaults_overrides_and_radians(tmp_path):
    f = _write(tmp_path, MINI)
    s = load_scenario(f)
    assert s.name == "mini"
    assert s.site.gravity == pytest.approx(1.62)
    assert s.site.start == pytest.approx((0.0, 0.0, math.radians(30.0)))
    assert s.robot.wheelbase == 1.0
    assert s.robot.yaw_limits == pytest.approx((-math.pi / 2, math.pi / 2))
    untouched = {k for k in ROBOT_KEYS if k not in MINI["robot"]}
    resolved = s.robot.to_scenario()
    for key in untouched:  # every missing key takes the default of the ROBOT_KEYS table
        np.testing.assert_allclose(resolved[key], ROBOT_KEYS[key][0], rtol=1e-12, err_msg=key)
    assert s.mission.force == 3.0 and s.mission.stroke_axis == "horizontal"
    assert s.mission.force_limit == MISSION_KEYS["force_limit"][0]
    assert s.mission == MissionParams.from_scenario(MINI["mission"])
    p = s.panels[0]
    assert p.azimuth == pytest.approx(math.pi) and p.tilt == pytest.approx(math.pi / 2)
    assert p.structure_depth == 0.3
    assert s.path == str(f)
    assert s.sha256 == hashlib.sha256(f.read_bytes()).hexdigest()


def test_keep_out_is_stored_counter_clockwise(tmp_path):
    s = load_scenario(_write(tmp_path, MINI))
    poly = s.site.keep_out[0].polygon
    x, y = poly[:, 0], poly[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(4.0)
    assert {tuple(v) for v in poly} == {(3, 3), (3, 5), (5, 5), (5, 3)}


def test_rows_expansion_ids_and_positions(tmp_path):
    doc = copy.deepcopy(MINI)
    doc["rows"] = [
        {
            "id": "N",
            "origin": [0.0, 6.0, 0.8],
            "direction_deg": 0,
            "count": 3,
            "spacing": 2.5,
            "width": 2,
            "height": 1,
            "azimuth_deg": 90,
            "tilt_deg": 30,
        },
        {
            "id": "D",
            "origin": [20.0, -9.0, 0.8],
            "direction_deg": 90,
            "count": 120,
            "spacing": 0.15,
            "width": 0.1,
            "height": 1,
            "azimuth_deg": 0,
            "tilt_deg": 30,
            "structure_depth": 0.05,
        },
    ]
    s = load_scenario(_write(tmp_path, doc))
    ids = [p.id for p in s.panels]
    assert ids[:4] == ["P1", "N-01", "N-02", "N-03"]
    assert ids[4] == "D-001" and ids[-1] == "D-120" and len(ids) == 1 + 3 + 120
    assert len(set(ids)) == len(ids)
    n = [p for p in s.panels if p.id.startswith("N-")]
    np.testing.assert_allclose([p.center for p in n], [[0, 6, 0.8], [2.5, 6, 0.8], [5, 6, 0.8]], atol=1e-12)
    d = s.panel("D-120")
    np.testing.assert_allclose(d.center, [20.0, -9.0 + 119 * 0.15, 0.8], atol=1e-9)
    assert d.structure_depth == 0.05 and n[0].structure_depth == 0.3
    assert d.tilt == pytest.approx(math.radians(30)) and n[0].azimuth == pytest.approx(math.pi / 2)


def test_rows_direction_is_a_heading(tmp_path):
    doc = copy.deepcopy(MINI)
    doc["panels"] = []
    doc["rows"] = [
        {
            "id": "Q",
            "origin": [10.0, 0.0, 1.0],
            "direction_deg": 135,
            "count": 4,
            "spacing": 2.0,
            "width": 1,
            "height": 1,
            "azimuth_deg": 45,
            "tilt_deg": 20,
        }
    ]
    s = load_scenario(_write(tmp_path, doc))
    steps = np.diff([p.center for p in s.panels], axis=0)
    np.testing.assert_allclose(steps, np.tile([-math.sqrt(2), math.sqrt(2), 0.0], (3, 1)), atol=1e-12)


def test_face_frame_properties():
    rng = np.random.default_rng(7)
    for _ in range(200):
        a, t = rng.uniform(-math.pi, math.pi), rng.uniform(0, math.pi / 2)
        w, h = rng.uniform(0.1, 5, size=2)
        p = Panel("x", rng.uniform(-10, 10, size=3) + [0, 0, 10], w, h, a, t, rng.uniform(0, 1))
        frame = np.array([p.normal, p.u, p.v])
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(p.v, np.cross(p.normal, p.u), atol=1e-12)
        np.testing.assert_allclose(
            p.v, [-math.cos(a) * math.cos(t), -math.sin(a) * math.cos(t), math.sin(t)], atol=1e-12
        )
        assert p.u[2] == 0.0 and p.v[2] >= -1e-12  # u horizontal, v goes up-slope
        assert math.atan2(p.normal[2], math.hypot(*p.normal[:2])) == pytest.approx(math.pi / 2 - t, abs=1e-9)
        c = p.corners
        np.testing.assert_allclose(c.mean(axis=0), p.center, atol=1e-12)
        np.testing.assert_allclose((c - p.center) @ p.normal, 0.0, atol=1e-12)  # corners on the face plane
        np.testing.assert_allclose(np.linalg.norm(c[1] - c[0]), w)
        np.testing.assert_allclose(np.linalg.norm(c[3] - c[0]), h)
        np.testing.assert_allclose(
            p.to_face(c), [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]], atol=1e-12
        )
        np.testing.assert_allclose(p.from_face(*p.to_face(c).T), c, atol=1e-12)


def test_ground_footprint_contains_projected_and_shifted_corners():
    rng = np.random.default_rng(11)
    for _ in range(200):
        a, t = rng.uniform(-math.pi, math.pi), rng.uniform(0, math.pi / 2)
        depth = rng.uniform(0.01, 1)
        p = Panel("x", np.array([0.0, 0.0, 10.0]), rng.uniform(0.1, 5), rng.uniform(0.1, 5), a, t, depth)
        fp = p.footprint
        x, y = fp[:, 0], fp[:, 1]
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > -1e-12  # counter-clockwise
        poly = Polygon(fp) if len(fp) >= 3 else None
        nxy = p.normal[:2] / max(np.linalg.norm(p.normal[:2]), 1e-300)
        pts = list(p.corners[:, :2]) + [c - depth * nxy for c in p.corners[:, :2]]
        for q in pts:
            assert poly is not None and poly.buffer(1e-9).covers(Point(q))


def test_rover_footprint_rectangle():
    r = RobotParams()
    fp = rover_footprint((2.0, -1.0, 0.7), r)
    np.testing.assert_allclose(fp.mean(axis=0), [2.0, -1.0], atol=1e-12)
    assert Polygon(fp).area == pytest.approx(r.footprint[0] * r.footprint[1])
    np.testing.assert_allclose(fp[1] - fp[0], r.footprint[0] * np.array([math.cos(0.7), math.sin(0.7)]))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_shipped_scenarios_resolve(path):
    s = load_scenario(path)
    assert s.panels and s.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert len({p.id for p in s.panels}) == len(s.panels)
    assert min(p.corners[:, 2].min() for p in s.panels) >= 0
    for k in s.site.keep_out:
        x, y = k.polygon[:, 0], k.polygon[:, 1]
        assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0


def test_benchtop_is_the_paper_geometry():
    """One stance: the stroke ends take the boom from ~0.3 m to ~1.0 m; the rig stays stable at 2-10 N."""
    from wbc.kinematics import alignment_angle, inverse, within_limits
    from wbc.stability import stability_margin

    s = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    assert s.site.gravity == pytest.approx(9.81) and s.mission.force == 2.0 and len(s.panels) == 1
    p = s.panels[0]
    ends = p.from_face([0.0, 0.0], [-p.height / 2, p.height / 2])
    base = np.array(s.site.start)
    q = inverse(base, ends, s.robot)
    assert q[0, 2] == pytest.approx(0.3, abs=0.02) and q[1, 2] == pytest.approx(1.0, abs=0.01)
    assert within_limits(q, s.robot).all()
    assert (alignment_angle(np.broadcast_to(base, q.shape), q, p.normal) <= s.robot.wrist_alignment).all()
    for force in (2.0, 10.0):
        m = stability_margin(base[2], q, np.broadcast_to(p.normal, q.shape), force, s.robot, s.site.gravity)
        assert (m > s.robot.stability_margin).all()


def test_scientific_notation_is_a_number(tmp_path):
    text = yaml.safe_dump(MINI, sort_keys=False).replace("force: 3", "force: 3e0")
    assert load_scenario(_write(tmp_path, text)).mission.force == 3.0


def test_error_is_an_input_error_with_one_line_per_problem(tmp_path):
    doc = copy.deepcopy(MINI)
    doc["panels"][0]["tilt_deg"] = 95
    doc["robot"]["wheelbase"] = True
    doc["site"]["bounds"]["z"] = [0, 1]
    f = _write(tmp_path, doc)
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    err = info.value
    assert isinstance(err, InputError)
    lines = str(err).splitlines()
    assert len(lines) == len(err.problems) == 3
    for line in lines:
        assert re.match(rf"^{re.escape(str(f))}:\d+: \S+: .+; expected .+$", line)
    tilt = next(p for p in err.problems if p.path == "panels[0].tilt_deg")
    assert f.read_text().splitlines()[tilt.line - 1].strip() == "tilt_deg: 95"


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    yield path


JUNK = [None, True, "x", -1, 0, 1e9, float("nan"), float("inf"), [], [1], [1, 2, 3, 4], {}, {"a": 1}, "1.0"]


def test_random_mutations_never_escape_as_other_errors(tmp_path):
    """Any value anywhere replaced by junk: either a valid scenario or a ScenarioError, nothing else."""
    rng = np.random.default_rng(3)
    base = yaml.safe_load((ROOT / "scenarios" / "mixed_site.yaml").read_text())
    paths = [p for p in _leaves(base) if p]
    refused = 0
    for trial in range(150):
        doc = copy.deepcopy(base)
        for _ in range(int(rng.integers(1, 3))):
            path = paths[int(rng.integers(len(paths)))]
            node = doc
            try:
                for k in path[:-1]:
                    node = node[k]
                node[path[-1]] = copy.deepcopy(JUNK[int(rng.integers(len(JUNK)))])
            except (KeyError, IndexError, TypeError):
                continue
        f = _write(tmp_path, doc, f"m{trial}.yaml")
        try:
            load_scenario(f)
        except ScenarioError as exc:
            refused += 1
            assert all(p.line is not None for p in exc.problems)
    assert refused > 100


def test_start_check_agrees_with_the_footprint_checker(tmp_path):
    """The loader refuses a start exactly when planner.collision says the start pose is not free."""
    from planner.collision import FootprintChecker

    raw = yaml.safe_load((ROOT / "scenarios" / "mixed_site.yaml").read_text())
    checker = FootprintChecker(load_scenario(ROOT / "scenarios" / "mixed_site.yaml"))
    rng = np.random.default_rng(5)
    targets = [(9.0, 0.0), (15.0, 8.0), (24.0, 0.0), (17.0, -9.0), (-4.5, 0.0), (21.0, 8.8)]
    outcomes = set()
    for trial in range(60):
        tx, ty = targets[trial % len(targets)]
        x, y = tx + rng.normal(0, 1.5), ty + rng.normal(0, 1.5)
        yaw = rng.uniform(-180, 180)
        doc = copy.deepcopy(raw)
        doc["site"]["start"] = {"x": float(x), "y": float(y), "yaw_deg": float(yaw)}
        f = _write(tmp_path, doc, f"start{trial}.yaml")
        try:
            load_scenario(f)
            accepted = True
        except ScenarioError as exc:
            assert all(p.path == "site.start" for p in exc.problems), str(exc)
            accepted = False
        assert accepted == bool(checker.free(np.array([[x, y, math.radians(yaw)]]))[0]), (x, y, yaw)
        outcomes.add(accepted)
    assert outcomes == {True, False}


def test_start_touching_a_panel_footprint_is_refused(tmp_path):
    raw = yaml.safe_load((ROOT / "scenarios" / "vsat_pair.yaml").read_text())
    raw["site"]["start"] = {"x": 12.0 - 0.8, "y": -4.0, "yaw_deg": 0.0}  # front edge on the blanket's face
    with pytest.raises(ScenarioError, match="VSAT-1"):
        load_scenario(_write(tmp_path, raw))
    raw["site"]["start"]["x"] = 12.0 - 0.81
    load_scenario(_write(tmp_path, raw))


def test_scenario_error_survives_pickling(tmp_path):
    import pickle

    doc = copy.deepcopy(MINI)
    doc["panels"][0]["width"] = -1
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, doc))
    again = pickle.loads(pickle.dumps(info.value))
    assert again.problems == info.value.problems and str(again) == str(info.value)
