"""The site's solids follow ``spec/scenario.md`` (*Solids*), checked against the spec's own words."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from planner.field import KeepOut, Panel, Scenario, Site
from planner.solids import (
    DEGENERATE_THICKNESS,
    keep_out_solids,
    panel_solid,
    point_depth,
    site_solids,
    solid_volume,
)


def _panels(rng: np.random.Generator, n: int) -> list[Panel]:
    out = []
    for k in range(n):
        tilt = float(rng.choice([0.0, rng.uniform(0, 90), 90.0]))
        w, h = rng.uniform(0.3, 4.0, size=2)
        zmin = 0.5 * h * math.sin(math.radians(tilt))
        centre = np.array([*rng.uniform(-20, 20, size=2), zmin + rng.uniform(0, 2)])
        depth = float(rng.choice([0.0, rng.uniform(0, 1)]))
        out.append(Panel(id=f"P{k}", center=centre, width=float(w), height=float(h),
                         azimuth=float(rng.uniform(-math.pi, math.pi)), tilt=math.radians(tilt),
                         structure_depth=depth))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_panel_solid_is_the_spec_hull(seed):
    """Corners on the hull; structure and supports inside; ground shadow = the spec's footprint."""
    rng = np.random.default_rng(seed)
    for p in _panels(rng, 25):
        s = panel_solid(p, 0)
        assert solid_volume(s) > 0.0
        assert np.all(np.abs(point_depth(s, p.corners)) < 1e-6)
        assert s.lower[2] == pytest.approx(0.0, abs=1e-12)
        # the spec's points, written out again: corners, moved straight back, all dropped to z = 0
        nxy = p.normal[:2]
        back = p.corners.copy()
        if np.hypot(*nxy) > 1e-12:
            back[:, :2] -= p.structure_depth * nxy / np.hypot(*nxy)
        pts = np.vstack([p.corners, back])
        pts = np.vstack([pts, pts * [1, 1, 0]])
        # every spec point is inside or on the solid; the solid's vertices are spec points (up to the
        # degenerate thickness)
        assert np.all(point_depth(s, pts) < 1e-6)
        gap = np.min(np.linalg.norm(s.vertices[:, None, :] - pts[None], axis=2), axis=1)
        assert np.all(gap <= DEGENERATE_THICKNESS + 1e-9)
        # its ground shadow is the ground footprint of the spec (the planner's drive obstacle)
        shadow = shapely.MultiPoint(s.vertices[:, :2]).convex_hull
        spec_fp = shapely.Polygon(p.footprint) if len(p.footprint) >= 3 else shapely.LineString(p.footprint)
        assert shadow.buffer(DEGENERATE_THICKNESS + 1e-9).contains(spec_fp)
        assert spec_fp.buffer(DEGENERATE_THICKNESS + 1e-9).contains(shadow)
        # a point just in front of the face centre is outside, one just behind it inside (when it has depth)
        assert point_depth(s, p.center + 0.01 * p.normal)[0] > 0.0
        assert point_depth(s, p.center - 1e-4 * p.normal)[0] < 0.0


def test_degenerate_wall_gets_thickness_behind_its_face():
    p = Panel(id="W", center=np.array([0.0, 0.0, 1.0]), width=2.0, height=2.0, azimuth=0.0,
              tilt=math.pi / 2, structure_depth=0.0)
    s = panel_solid(p, 0)
    assert solid_volume(s) == pytest.approx(2.0 * 2.0 * DEGENERATE_THICKNESS, rel=1e-6)
    assert s.upper[0] == pytest.approx(0.0, abs=1e-12)  # the face does not move
    assert s.lower[0] == pytest.approx(-DEGENERATE_THICKNESS, abs=1e-12)


def test_keep_out_prisms_cover_the_polygon_to_its_height():
    l_shape = np.array([[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [0, 3]], dtype=float)
    ko = KeepOut("lander", l_shape, height=2.5)
    pieces = keep_out_solids(ko, 3)
    assert len(pieces) >= 2 and all(p.index == 3 and p.name == "keep-out lander" for p in pieces)
    assert sum(solid_volume(p) for p in pieces) == pytest.approx(shapely.Polygon(l_shape).area * 2.5)
    for p in pieces:
        assert p.lower[2] == pytest.approx(0.0) and p.upper[2] == pytest.approx(2.5)
    assert keep_out_solids(KeepOut("crater", l_shape), 0) == []  # flat: not a solid


def test_site_solids_order_and_names():
    panels = tuple(_panels(np.random.default_rng(9), 3))
    site = Site(bounds=((-30, 30), (-30, 30)), start=(0.0, 0.0, 0.0),
                keep_out=(KeepOut("a", np.array([[0, 0], [1, 0], [1, 1.0]]), 1.0),
                          KeepOut("b", np.array([[5, 5], [6, 5], [6, 6.0]]))))
    solids = site_solids(Scenario(name="t", site=site, panels=panels))
    assert [s.name for s in solids] == [f"panel {p.id}" for p in panels] + ["keep-out a"]
