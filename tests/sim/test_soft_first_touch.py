"""The first touch of the long soft boom (issue 12, mechanism 4) on the real plant: a cell of the map
that bounced off the face 17-18 times at the first touch (9.6 m, 20 deg pitch, a face tilted 60 deg,
downward) holds the contact with the touch speed made the pad's own (``SoftContact.true_touch_speed``),
and loses it without (the boom's swing after the in-air look brings the pad in at several times the
commanded touch speed)."""

import math

import control.stroke_controller as stroke_controller
from control.soft_contact import SoftContact
from sim.stroke_trial import Cell, run_cell

CELL = Cell(9.6, math.radians(20), math.radians(60), "down")


def test_long_soft_boom_keeps_contact_after_the_first_touch():
    r = run_cell(CELL)
    assert r["outcome"] == "done"
    assert r["contact_losses"] == 0
    assert r["first_touch_peak"] <= CELL.force + 0.5


def test_without_the_true_touch_speed_it_bounces(monkeypatch):
    monkeypatch.setattr(stroke_controller, "SoftContact", lambda: SoftContact(true_touch_speed=False))
    r = run_cell(CELL)
    assert r["contact_losses"] >= 3
