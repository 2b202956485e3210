"""A small slice of the force envelope (benchmarks/force_envelope.py): the cell geometry against plain
trigonometry, and a few cells simulated against the issue's targets and the measured map's verdict.

The measured map (``data/envelope_map_measured.json``, from the full map of 2026-12-17: 986 cells, 680
where force control holds) is not packaged as the planner's default (``control/envelope_map.json``):
it would withdraw a third to a half of the shipped scenarios' strokes (see the README, *Status*).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from control.envelope import ForceEnvelope, cell_proven, rms_target
from sim.stroke_trial import STROKE_LENGTH, Cell, cell_plan, cell_points, cell_reachable, run_cell
from wbc.params import RobotParams

ROBOT = RobotParams()
MEASURED = Path(__file__).resolve().parent / "data" / "envelope_map_measured.json"


@pytest.mark.parametrize("e, p, t, d", [(5.0, 10.0, 90.0, "up"), (8.0, -10.0, 60.0, "down"),
                                        (2.0, 25.0, 90.0, "horizontal")])
def test_a_cell_is_the_configuration_it_names(e, p, t, d):
    """The stroke's middle sits at extension ``e`` and pitch ``p`` from the pivot, on a face tilted ``t``
    that looks back at the rover, and the stroke runs 0.6 m the named way (checked by hand-written trig)."""
    cell = Cell(e, math.radians(p), math.radians(t), d)
    pts, normal = cell_points(cell, ROBOT)
    mid = pts[len(pts) // 2] - np.asarray(ROBOT.mount)
    assert np.linalg.norm(mid) == pytest.approx(e)
    assert math.degrees(math.atan2(mid[2], math.hypot(mid[0], mid[1]))) == pytest.approx(p)
    assert math.degrees(math.acos(normal[2])) == pytest.approx(t)
    assert normal[0] < 0 and abs(normal[1]) < 1e-12  # facing the rover (azimuth 180 deg)
    step = pts[-1] - pts[0]
    assert np.linalg.norm(step) == pytest.approx(STROKE_LENGTH)
    assert abs(step @ normal) < 1e-9
    if d == "horizontal":
        assert abs(step[2]) < 1e-9
    else:
        assert np.sign(step[2]) == (1 if d == "up" else -1)
    scenario, plan = cell_plan(cell, ROBOT, scenario_mission())
    assert plan["strokes"][0]["force"] == cell.force and scenario.panels[0].tilt == pytest.approx(cell.tilt)


def scenario_mission():
    from control.params import MissionParams

    return MissionParams()


def test_reachability_follows_the_planners_model():
    """Beyond the wrist's 60 deg or below the ground a cell is not producible."""
    assert cell_reachable(Cell(5.0, math.radians(10), math.radians(90), "up"), ROBOT, 1.62)[0]
    assert not cell_reachable(Cell(5.0, math.radians(70), math.radians(90), "up"), ROBOT, 1.62)[0]
    assert not cell_reachable(Cell(5.0, math.radians(-30), math.radians(90), "up"), ROBOT, 1.62)[0]


#: cells the measured map proves, one per regime: near horizontal at mid reach (friction jams the pad
#: upward), a soft long boom reaching up (the first touch bounced), a short boom on a tilted face
PROVEN = [Cell(5.0, math.radians(0), math.radians(90), "down"),
          Cell(9.6, math.radians(20), math.radians(90), "up"),
          Cell(2.0, math.radians(10), math.radians(60), "horizontal")]


def _name(c):
    return f"{c.extension}m_{math.degrees(c.pitch):.0f}deg_{c.direction}"


@pytest.mark.parametrize("cell", PROVEN, ids=_name)
def test_a_proven_cell_holds_when_run_again(cell):
    env = ForceEnvelope.load(MEASURED)
    assert env.proven(cell.extension, cell.pitch, cell.tilt, cell.direction, cell.force)
    r = run_cell(cell)
    assert r["outcome"] == "done" and r["contact_losses"] == 0
    assert r["first_touch_peak"] <= cell.force + 0.5
    assert r["rms_sweep"] <= float(rms_target(cell.force, cell.extension))
    assert cell_proven(r)
