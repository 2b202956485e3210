"""The executive's boom routes (sim.boom_route): the move the plan timed is the move that is run.

The benchtop case that showed it: after the lift-off the boom stands 6 mm further out and 4 mrad off
the standoff the planner's time model stows from; routed from there the router's first clear candidate
was a different, 7 s longer stow (mission time +15 % against the plan)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from planner import timing
from planner.boompath import MoveChecker, own_panels, site_model
from planner.boomshape import air_servo
from planner.plan import plan_scenario
from planner.scenario import load_scenario
from sim.boom_route import boom_route, stow_route

BENCHTOP = Path(__file__).resolve().parents[2] / "scenarios" / "benchtop.yaml"


@pytest.fixture(scope="module")
def bench():
    sc = load_scenario(BENCHTOP)
    plan = json.loads(json.dumps(plan_scenario(sc, seed=0)))
    s = plan["strokes"][0]
    pose = plan["stances"][0]["pose"]
    base = np.array([pose["x"], pose["y"], pose["yaw"]])
    normal = sc.panel(s["panel"]).normal
    r = sc.robot

    def servo(q):
        return np.clip(air_servo(np.asarray(q, float), r, sc.site.gravity), r.joint_lower, r.joint_upper)

    ends = (servo(timing.standoff_joints(base, s["start"], normal, r)),
            servo(timing.standoff_joints(base, s["end"], normal, r)))
    return sc, base, ends


def _clear(sc, base, q_from, route) -> bool:
    model = site_model(sc)
    chk = MoveChecker(model, base, own_panels(model, base, [q_from, route[-1]]), ends=[q_from, route[-1]])
    return chk.path_clear(q_from, route)


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (-0.004, 0.0, 0.0057), (0.003, -0.002, -0.004)])
def test_the_stow_from_near_the_planned_standoff_takes_the_planned_time(bench, offset):
    sc, base, (_, end) = bench
    q_from = np.clip(end + np.asarray(offset), sc.robot.joint_lower, sc.robot.joint_upper)
    planned = timing.stow_time(end, sc.robot, base, sc)
    route, clear = stow_route(base, q_from, sc, sc.robot, q_ref=end)
    assert clear and np.allclose(route[-1], timing.stow_q(sc.robot))
    assert _clear(sc, base, q_from, route)
    assert timing.path_time(q_from, route, sc.robot) == pytest.approx(planned, rel=0.02)


def test_a_far_reference_is_not_followed_blindly(bench):
    """A reference whose route is not clear from where the boom stands is dropped: the route returned
    is still clear and ends where asked."""
    sc, base, (start, end) = bench
    far = np.array([1.2, 0.3, 0.9])  # swung 70 deg away from the board: not where the boom is
    route = boom_route(base, end, start, sc, sc.robot, q_ref=far)
    assert route is not None and np.allclose(route[-1], start)
    assert _clear(sc, base, end, route)
