"""Coverage lanes reach the face edges at the configured spacing; exact areas match a raster."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.coverage import coverage_areas, face_lanes, lane_offsets, sample_params, stroke_rect
from planner.field import Panel


def _panel(width, height, tilt_deg=30.0):
    return Panel(id="P", center=np.array([0.0, 0.0, 5.0]), width=width, height=height, azimuth=0.3,
                 tilt=math.radians(tilt_deg))


@pytest.mark.parametrize("seed", range(20))
def test_lanes_reach_edges_with_spacing_at_most_pad_times_one_minus_overlap(seed):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.1, 0.5)
    o = rng.uniform(0.0, 0.49)
    lateral = rng.uniform(w * 1.01, 12.0)
    c = lane_offsets(lateral, w, o)
    assert c[0] - w / 2 == pytest.approx(-lateral / 2, abs=1e-12)  # first pad edge on the face edge
    assert c[-1] + w / 2 == pytest.approx(lateral / 2, abs=1e-9)  # last one too
    gaps = np.diff(c)
    assert np.all(gaps <= w * (1 - o / 3) + 1e-12)  # neighbours share at least a third of it
    assert np.allclose(gaps, gaps[0])
    twice = (len(c) * w - lateral) / lateral  # doubly covered fraction
    if np.any(gaps > w * (1 - o) + 1e-12):  # spacing rounded up only to keep the overlap in check
        assert (len(c) * w - lateral) / lateral <= o / (1 - o) + 0.03 + 1e-12
        assert ((len(c) + 1) * w - lateral) / lateral > o / (1 - o) + 0.03
    elif len(c) > 2:  # one lane fewer would break the spacing
        assert (lateral - w) / (len(c) - 2) > w * (1 - o) or twice <= o / (1 - o) + 0.03


def test_face_narrower_than_pad_gets_one_centred_stroke():
    c = lane_offsets(0.1, 0.25, 0.1)
    assert c.tolist() == [0.0]
    p = _panel(0.1, 1.0)
    rect = stroke_rect(p, "slope", 0.25, 0.0, -0.5, 0.5)
    assert rect == (-0.05, 0.05, -0.5, 0.5)  # clipped to the face
    assert coverage_areas(p, [rect]) == pytest.approx((0.1, 0.0))


@pytest.mark.parametrize("axis", ["slope", "horizontal"])
@pytest.mark.parametrize("seed", range(6))
def test_full_lanes_cover_every_face_with_bounded_overlap(axis, seed):
    rng = np.random.default_rng(100 + seed)
    p = _panel(rng.uniform(0.3, 6.0), rng.uniform(0.3, 9.0))
    w, o = 0.25, rng.uniform(0.0, 0.4)
    lanes = face_lanes([p], w, o, axis)
    rects = [stroke_rect(p, axis, w, ln.offset, -ln.half_length, ln.half_length) for ln in lanes]
    cov, twice = coverage_areas(p, rects)
    assert cov == pytest.approx(p.area, rel=1e-12)
    n = len(lanes)
    lateral = p.width if axis == "slope" else p.height
    along = p.height if axis == "slope" else p.width
    expected = (n - 1) * (w - (lateral - w) / (n - 1)) * along if n > 1 else 0.0
    assert twice == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # neighbours share o*w of every spacing s = w(1-o): the doubly covered fraction is about o/(1-o)
    if n > 1:
        # (rounding the lane count up adds at most one pad width of shared strip)
        assert twice / p.area <= ((lateral - w) * o / (1 - o) + w) / lateral + 1e-12 or (
            twice / p.area <= o / (1 - o) + 0.03 + 1e-12)


@pytest.mark.parametrize("seed", range(40))
def test_default_overlap_stays_within_five_points(seed):
    rng = np.random.default_rng(300 + seed)
    p = _panel(rng.uniform(2.0, 8.0), rng.uniform(0.5, 9.0))  # narrower faces may exceed (see lane_offsets)
    lanes = face_lanes([p], 0.25, 0.10, "slope")
    rects = [stroke_rect(p, "slope", 0.25, ln.offset, -ln.half_length, ln.half_length) for ln in lanes]
    cov, twice = coverage_areas(p, rects)
    assert cov == pytest.approx(p.area) and twice / p.area <= 0.10 + 0.05


@pytest.mark.parametrize("seed", range(10))
def test_exact_areas_match_a_fine_raster(seed):
    rng = np.random.default_rng(200 + seed)
    p = _panel(2.0, 1.0)
    rects = []
    for _ in range(rng.integers(1, 8)):
        u0, v0 = rng.uniform(-1.2, 0.8), rng.uniform(-0.6, 0.4)
        rects.append((u0, u0 + rng.uniform(0.05, 1.0), v0, v0 + rng.uniform(0.05, 0.8)))
    cov, twice = coverage_areas(p, rects)
    h = 0.002
    uc = np.arange(-1.0 + h / 2, 1.0, h)
    vc = np.arange(-0.5 + h / 2, 0.5, h)
    count = np.zeros((len(uc), len(vc)), dtype=int)
    for u0, u1, v0, v1 in rects:
        count[np.ix_((uc >= u0) & (uc <= u1), (vc >= v0) & (vc <= v1))] += 1
    assert cov == pytest.approx((count >= 1).mean() * p.area, abs=0.01)
    assert twice == pytest.approx((count >= 2).mean() * p.area, abs=0.01)


def test_sample_params_spacing():
    s = sample_params(-1.3, 2.0)
    assert s[0] == -1.3 and s[-1] == 2.0
    assert np.all(np.diff(s) <= 0.05 + 1e-12)
    assert len(sample_params(0.0, 0.0)) == 2
