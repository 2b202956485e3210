"""Mission metrics: the coverage raster's footprint and the running stroke statistics against plain
recomputations (the per-tick code takes shortcuts: a separable footprint along u or v, running maxima)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.field import Panel
from sim.metrics import SWEEP_START_WINDOW, CoverageRaster, StrokeStats


def _panel() -> Panel:
    return Panel("P", np.array([3.0, 0.0, 1.0]), 0.53, 0.31, math.pi, math.pi / 2)


def _mark_reference(raster: CoverageRaster, k: int, su: float, sv: float, tangent) -> np.ndarray:
    """The footprint test on full grids, for every cell of the face (the general formula)."""
    p, g, c = raster.panels[k], raster.grids[k], raster.cell
    t = np.asarray(tangent, dtype=float)
    nt = float(np.hypot(t[0], t[1]))
    t = np.array([1.0, 0.0]) if nt < 1e-9 else t / nt
    lat = np.array([-t[1], t[0]])
    half = 0.5 * raster.w
    cu = (np.arange(g.shape[0]) + 0.5) * c - 0.5 * p.width - su
    cv = (np.arange(g.shape[1]) + 0.5) * c - 0.5 * p.height - sv
    du, dv = np.meshgrid(cu, cv, indexing="ij")
    a = du * t[0] + dv * t[1]
    b = du * lat[0] + dv * lat[1]
    return (np.abs(a) <= half) & (np.abs(b) <= half)


def test_coverage_footprint_equals_the_general_test():
    """Marks along u, along v (either sign) and oblique: each raster equals the union of the reference
    footprints, cell for cell."""
    rng = np.random.default_rng(3)
    panel = _panel()
    tangents = [(0.0, 1.0), (0.0, -2.0), (1.0, 0.0), (-0.5, 0.0), (0.6, 0.8), (0.0, 0.0)]
    for tangent in tangents:
        raster = CoverageRaster([panel], pad_width=0.1)
        ref = np.zeros_like(raster.grids[0])
        for _ in range(40):
            su, sv = rng.uniform(-0.35, 0.35), rng.uniform(-0.25, 0.25)
            raster.mark(0, su, sv, np.array(tangent))
            ref |= _mark_reference(raster, 0, su, sv, tangent)
        assert ref.any() and not ref.all()
        assert np.array_equal(raster.grids[0], ref), tangent


def test_stroke_stats_equal_a_plain_recomputation():
    rng = np.random.default_rng(8)
    fd = 2.0
    st = StrokeStats("S", fd)
    t = np.arange(3000) * 0.002
    force = np.clip(fd + rng.normal(0, 0.4, t.size), 0.0, None)
    force[2200] = 5.0  # the largest error, after the start window of the sweep (t = 4.4 s)
    sweep = (t > 0.5) & (t < 5.5)
    for tk, fk, sk in zip(t, force, sweep, strict=True):
        st.add(float(tk), float(fk), bool(sk))
    e = force[sweep] - fd
    start = sweep & (t - t[sweep][0] <= SWEEP_START_WINDOW)
    d = st.to_dict()
    assert d["max_force"] == force.max()
    assert d["rms_force_error"] == pytest.approx(math.sqrt(np.mean(e * e)), rel=1e-12)
    assert d["max_abs_force_error"] == np.abs(e).max() == 3.0
    assert d["sweep_start_peak_error"] == np.abs(force[start] - fd).max()
    assert d["sweep_start_peak_error"] < 3.0
    assert d["contact_fraction"] == pytest.approx(np.mean(force[sweep] > 0.5 * fd))
    assert d["sweep_ticks"] == int(sweep.sum())
