"""The paper's RMS after initial contact (settle included) beside the sweep RMS, per stroke and pooled."""

import math

import numpy as np
import pytest

from sim.metrics import StrokeStats, pooled_after_contact


def _stroke(rng, fd=2.0):
    """A synthetic stroke: approach (no force), contact and settle, sweep with a contact loss and a
    re-approach, lift-off; returns the stats and the (phase, force) ticks."""
    s = StrokeStats("K1", fd)
    ticks = [("approach", 0.0)] * 50 + [("settle", 0.6 + 0.01 * k) for k in range(140)]
    ticks += [("sweep", fd + rng.normal(0, 0.1)) for _ in range(300)]
    ticks += [("approach", 0.0)] * 40 + [("settle", 1.5)] * 20 + [("sweep", fd + 0.05)] * 100
    ticks += [("liftoff", 1.0)] * 30 + [("done", 0.0)]
    t, prev = 0.0, None
    events = {"settle": "contact: force 0.6 N", "sweep": "settled", "approach": "contact lost: force 0.1 N",
              "liftoff": "end of stroke", "done": "released"}
    for phase, f in ticks:
        if phase != prev and prev is not None:
            s.event(t, phase, events[phase])
        prev = phase
        s.add(t, f, phase == "sweep")
        t += 0.002
    return s, ticks


def test_after_contact_rms_counts_every_tick_from_the_first_contact_to_lift_off():
    rng = np.random.default_rng(0)
    s, ticks = _stroke(rng)
    phases = [p for p, _ in ticks]
    first, lift = phases.index("settle"), phases.index("liftoff")
    window = [f - 2.0 for _, f in ticks[first:lift]]  # the re-approach (zero force) counts too
    sweep = [f - 2.0 for p, f in ticks if p == "sweep"]
    d = s.to_dict()
    assert d["rms_force_error_after_contact"] == pytest.approx(math.sqrt(np.mean(np.square(window))))
    assert d["rms_force_error"] == pytest.approx(math.sqrt(np.mean(np.square(sweep))))
    assert d["contact_losses"] == 1
    assert d["first_touch_peak_force"] == pytest.approx(max(f for p, f in ticks[first:phases.index("sweep")]))
    # the mission pools the ticks of every stroke (not the mean of the strokes' figures)
    s2, ticks2 = _stroke(rng)
    w2 = [f - 2.0 for _, f in ticks2[first:lift]]
    assert pooled_after_contact([s, s2]) == pytest.approx(math.sqrt(np.mean(np.square(window + w2))))


def test_a_stroke_that_never_touched_has_no_after_contact_figure():
    s = StrokeStats("K1", 2.0)
    s.event(0.0, "approach", "start")
    s.add(0.0, 0.0, False)
    s.event(0.1, "retract", "no contact after 0.300 m of approach")
    d = s.to_dict()
    assert d["rms_force_error_after_contact"] is None and d["first_touch_peak_force"] is None
    assert pooled_after_contact([s]) is None
