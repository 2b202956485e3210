"""planner.clearance and planner.strokeclear against the spec checker's own geometry (spec_clearance).

spec_clearance rebuilds the spec's solids with scipy hulls and measures point distances exactly
(facet planes, closest points on triangles); a shape's distance is taken here as the smallest over a
dense sample of its hull. The planner's model (coal, with its conservative prefilters) must never
call a shape clear that the oracle finds closer than the clearance, and must agree with it away from
the boundary.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from spec_checker import faces_of
from spec_clearance import site_solids
from test_plans import document_of

from planner.clearance import GROUND, SiteModel
from planner.collision import FootprintChecker, plan_checker
from planner.coverage import face_lanes
from planner.faceenvelope import above_envelope, envelope_clear
from planner.field import KeepOut, Panel, Scenario, Site
from planner.fieldgen import grid_field
from planner.reach import ReachModel
from planner.reachtable import lane_points
from planner.strokeclear import (
    access_clear,
    strokes_clear,
)


def _site(seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    panels = []
    for k in range(12):
        tilt = float(rng.choice([0.0, rng.uniform(10, 80), 90.0]))
        h = rng.uniform(0.5, 3.0)
        c = np.array([*rng.uniform(-8, 8, 2), 0.5 * h * math.sin(math.radians(tilt)) + rng.uniform(0, 1.5)])
        panels.append(
            Panel(
                f"P{k}",
                c,
                rng.uniform(0.5, 3.0),
                h,
                rng.uniform(-math.pi, math.pi),
                math.radians(tilt),
                float(rng.choice([0.0, 0.3, 0.8])),
            )
        )
    ko = (KeepOut("tall", np.array([[9.0, -3.0], [11.0, -3.0], [10.0, 0.5], [11.5, 2.0], [9.0, 2.5]]), 2.5),)
    site = Site(bounds=((-12.0, 14.0), (-12.0, 12.0)), start=(-11.0, -11.0, 0.0), keep_out=ko)
    return Scenario(name=f"clutter-{seed}", site=site, panels=tuple(panels))


def _oracle_distance(solids, points: np.ndarray, radius: float, own=()) -> float:
    """Smallest distance of a hull (sampled densely) swept by ``radius`` to the solids and the ground."""
    pts = np.asarray(points, dtype=float)
    # dense sample of the hull: convex combinations of the vertices on a fine simplex-free grid
    rng = np.random.default_rng(0)
    w = rng.dirichlet(np.ones(len(pts)) * 0.3, size=3000)
    sample = np.vstack(
        [pts, w @ pts]
        + [
            pts[i] + t * (pts[j] - pts[i])
            for i in range(len(pts))
            for j in range(i + 1, len(pts))
            for t in np.linspace(0, 1, 60)[1:-1, None]
        ]
    )
    best = float(sample[:, 2].min()) - radius
    # exact pruning: a solid farther from the sample's centre than the sample's radius plus the best
    # distance so far cannot be closer (triangle inequality); nearest first
    centre = sample.mean(axis=0)
    spread = float(np.linalg.norm(sample - centre, axis=1).max())
    near = sorted((float(s.distance(centre[None])[0]), i) for i, s in enumerate(solids) if s.panel not in own)
    for dc, i in near:
        if dc - spread - radius >= best:
            break
        best = min(best, float(solids[i].distance(sample).min()) - radius)
    return best


@pytest.mark.parametrize("seed", range(3))
def test_clear_never_passes_a_shape_the_oracle_finds_too_close(seed):
    sc = _site(seed)
    doc = document_of(sc)
    solids = site_solids(doc, faces_of(doc))
    site = SiteModel(sc, safety=0.0)
    rng = np.random.default_rng(100 + seed)
    c = sc.mission.clearance
    checked = disagree = 0
    for _ in range(250):
        k = int(rng.choice([2, 4, 5]))
        centre = rng.uniform([-9, -9, 0.2], [12, 9, 3.0])
        pts = centre + rng.normal(scale=rng.uniform(0.2, 2.5), size=(k, 3))
        pts[:, 2] = np.abs(pts[:, 2])
        radius = float(rng.choice([0.0, 0.05, 0.2]))
        own = [int(rng.integers(0, 12))] if rng.random() < 0.3 else []
        ok, culprit = site.clear(pts[None], radius, own=[own[0] if own else -1])
        d = _oracle_distance(solids, pts, radius, own=[f"P{o}" for o in own])
        checked += 1
        if ok[0]:
            # the oracle samples the hull, so its distance is an upper bound of the true one
            assert d >= c - 1e-6, f"clear() passed a shape {d:.4f} m from a solid"
        elif d > c + 0.02:
            disagree += 1  # blocked although the oracle's upper bound is well clear: must not happen either
        if not ok[0] and culprit[0] == GROUND:
            assert pts[:, 2].min() - radius < c + 1e-9
    assert disagree == 0 and checked == 250


def test_exact_distance_agrees_with_the_oracle():
    sc = _site(7)
    doc = document_of(sc)
    solids = site_solids(doc, faces_of(doc))
    site = SiteModel(sc)
    rng = np.random.default_rng(3)
    for _ in range(60):
        p = rng.uniform([-9, -9, 0.1], [12, 9, 3.0], size=(1, 3))
        d, _who = site.distance(p, 0.0, ground=False)
        want = min(float(s.distance(p)[0]) for s in solids)
        if want > 0:
            assert d == pytest.approx(want, abs=1e-6)
        else:
            assert d <= 1e-9


def test_fans_are_the_same_as_whole_shapes():
    sc = grid_field(40, per_row=10, row_pitch=4.0)
    site = SiteModel(sc)
    rng = np.random.default_rng(2)
    apex = rng.uniform([-2, -2, 1.4], [25, 30, 1.6], size=(1500, 1, 3))
    fans = np.concatenate([apex, apex + rng.normal(scale=[4, 4, 0.7], size=(1500, 4, 3))], axis=1)
    a, _ = site.clear(fans, 0.05)
    b, _ = site.clear_fans(fans, 0.05)
    assert np.array_equal(a, b) and 0 < a.sum() < len(a)


def test_footprint_keeps_the_clearance_from_solids_not_from_flat_keep_outs():
    import shapely

    base = grid_field(6, per_row=3)
    flat = KeepOut("crater", np.array([[20.0, 0.0], [22.0, 0.0], [22.0, 2.0], [20.0, 2.0]]))
    tall = KeepOut("lander", np.array([[20.0, 6.0], [22.0, 6.0], [22.0, 8.0], [20.0, 8.0]]), 2.0)
    site = Site(bounds=((-8.0, 30.0), (-8.0, 20.0)), start=(-4.0, -4.0, 0.0), keep_out=(flat, tall))
    sc = Scenario(name="fp", site=site, panels=base.panels)
    chk = FootprintChecker(sc, solid_clearance=sc.mission.clearance)
    c = sc.mission.clearance
    rng = np.random.default_rng(5)
    poses = np.column_stack(
        [rng.uniform(-8, 30, 4000), rng.uniform(-8, 20, 4000), rng.uniform(-3.2, 3.2, 4000)]
    )
    got = chk.free(poses)
    exact = FootprintChecker(sc)
    solids = [shapely.Polygon(p.footprint) for p in sc.panels] + [shapely.Polygon(tall.polygon)]
    for pose, ok, free0 in zip(poses, got, exact.free(poses), strict=True):
        fp = exact.footprints(pose[None])[0]
        d = min(float(shapely.distance(fp, s)) for s in solids)
        if ok:
            assert free0 and d > c - 1e-9  # free: the exact footprint is free and keeps the clearance
        elif free0 and d > c * math.sqrt(2.0) + 1e-9:
            raise AssertionError(
                f"{pose}: refused at {d:.3f} m (the mitred growth costs at most c*(sqrt2-1))"
            )
    assert got.sum() > 500 and (~got).sum() > 500


def test_a_start_closer_than_the_clearance_may_drive_out():
    panel = Panel("P", np.array([3.0, 0.0, 1.0]), 2.0, 1.5, math.pi, math.pi / 2, 0.3)
    other = Panel("Q", np.array([3.0, 7.0, 1.0]), 2.0, 1.5, math.pi, math.pi / 2, 0.3)
    site = Site(bounds=((-10.0, 10.0), (-10.0, 10.0)), start=(3.0 - 0.8 - 0.02, 0.0, 0.0))
    sc = Scenario(name="tight-start", site=site, panels=(panel, other))
    chk = plan_checker(sc)
    start = np.array(site.start)
    assert chk.free(start[None])[0]  # 0.02 m from the panel: kept as it is
    assert not chk.free((start + [0.1, 0.0, 0.0])[None])[0]  # but no closer
    far = np.array([[-6.0, 5.0, 0.0]])
    assert chk.free(far)[0]
    moved = np.array([[3.0 - 0.8 - 0.03, 7.0, 0.0]])  # as close to the other panel, far from the start
    assert not chk.free(moved)[0]
    assert chk.free(moved - [0.1, 0.0, 0.0])[0]  # 0.13 m from it: clear


def _random_pairs(seed: int):
    """Candidate (pose, face) pairs around a cluttered site, reached whole by the reach model."""
    sc = _site(seed)
    robot = sc.robot
    lanes = face_lanes(sc.panels, robot.pad_width, sc.mission.overlap, sc.mission.stroke_axis)
    model = ReachModel(robot, sc.site.gravity, sc.mission.force)
    chk = plan_checker(sc)
    rng = np.random.default_rng(seed)
    poses = np.column_stack(
        [rng.uniform(-11, 13, 6000), rng.uniform(-11, 11, 6000), rng.uniform(-3.2, 3.2, 6000)]
    )
    poses = poses[chk.free(poses)]
    out = []
    for k in range(len(sc.panels)):
        ids = [i for i, ln in enumerate(lanes) if ln.panel == k]
        s = np.linspace(-lanes[ids[0]].half_length, lanes[ids[0]].half_length, 11)
        pts = np.stack([lane_points(sc, lanes[i], s) for i in ids])
        code = model.check(poses[:, None, None, :], pts[None], sc.panels[k].normal)
        good = np.flatnonzero(np.all(code == 0, axis=(1, 2)))
        out.append((k, [lanes[i] for i in ids], pts, poses[good[:40]]))
    return sc, out


@pytest.mark.parametrize("seed", range(2))
def test_face_envelopes_only_pass_what_every_stroke_passes(seed):
    sc, pairs = _random_pairs(seed)
    site = SiteModel(sc)
    n_boom = n_acc = 0
    for k, lanes, pts, poses in pairs:
        if not len(poses):
            continue
        boom_ok, ray_ok, decided, _, _ = envelope_clear(site, sc, k, lanes, poses)
        above_ok, above_dec, _ = above_envelope(site, sc, k, lanes, poses)
        for j, pose in enumerate(poses):
            rep = np.repeat(pose[None], len(pts), 0)
            if decided[j] and boom_ok[j]:
                n_boom += 1
                ok, _ = strokes_clear(
                    site, sc, k, rep, pts[:, 0], pts[:, -1], access_known=np.ones(len(pts), bool)
                )
                assert ok.all(), f"face {k}: the boom envelope passed, a stroke's pyramid does not"
            if (decided[j] and ray_ok[j]) or (above_dec[j] and above_ok[j]):
                n_acc += 1
                ends = np.vstack([pts[:, 0], pts[:, -1]])
                ok, _ = access_clear(site, sc, k, np.repeat(pose[None], len(ends), 0), ends)
                assert ok.all(), f"face {k}: an access envelope passed, a stroke end's access does not"
    assert n_boom > 20 and n_acc > 20
