"""planner.boompath: boom moves around faces, checked by an independent dense sampler."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner import timing
from planner.boompath import CLEARANCE, boom_waypoints
from planner.scenario import load_scenario
from wbc.kinematics import forward

ROOT = Path(__file__).resolve().parents[2]


def _hits(base, qa, qb, panels, robot, n=2000) -> int:
    """Samples of the straight joint move ``qa -> qb`` (ends excluded) whose pad centre is within a
    face's rectangle grown by half the pad width, between 0.25 m behind and ``CLEARANCE`` in front."""
    s = np.linspace(0, 1, n)[1:-1, None]
    q = np.asarray(qa) + s * (np.asarray(qb) - np.asarray(qa))
    pts = forward(np.broadcast_to(np.asarray(base, float), (len(q), 3)), q, robot)
    hits = 0
    for p in panels:
        d = pts - p.center
        g = 0.5 * robot.pad_width + CLEARANCE
        inside = (np.abs(d @ p.u) <= 0.5 * p.width + g) & (np.abs(d @ p.v) <= 0.5 * p.height + g)
        w = d @ p.normal
        hits += int(np.sum(inside & (w > -0.25) & (w < CLEARANCE)))
    return hits


def _path_hits(base, q0, waypoints, panels, robot) -> int:
    total, q = 0, np.asarray(q0, float)
    for w in waypoints:
        total += _hits(base, q, w, panels, robot)
        q = np.asarray(w, float)
    return total


def test_the_benchtop_stow_goes_around_the_board():
    sc = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    r, base = sc.robot, (0.0, 0.0, 0.0)
    top = np.array([0.0, 1.2, 0.3])  # the end of the upward stroke, retracted
    stow = timing.stow_q(r)
    assert _hits(base, top, stow, sc.panels, r) > 0  # the straight move sweeps the board's lower edge
    path = boom_waypoints(base, top, stow, sc.panels, r)
    assert len(path) == 3 and np.allclose(path[-1], stow)
    assert _path_hits(base, top, path, sc.panels, r) == 0
    for w in path[:-1]:  # the detour's corners are clear and within the joint limits
        assert _hits(base, w, w, sc.panels, r, n=3) == 0
        assert np.all(w >= r.joint_lower) and np.all(w <= r.joint_upper)


def test_a_clear_move_is_left_straight():
    sc = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    r = sc.robot
    q0, q1 = np.array([0.0, 0.9, 0.3]), np.array([0.0, 1.3, 0.6])  # up the board, 6-9 cm off it
    path = boom_waypoints((0.0, 0.0, 0.0), q0, q1, sc.panels, r)
    assert len(path) == 1 and np.allclose(path[0], q1)
    assert _hits((0.0, 0.0, 0.0), q0, q1, sc.panels, r) == 0
    no_faces = boom_waypoints((0.0, 0.0, 0.0), q0, timing.stow_q(r), [], r)
    assert len(no_faces) == 1 and np.allclose(no_faces[0], timing.stow_q(r))


def test_the_time_model_pays_for_the_detour():
    sc = load_scenario(ROOT / "scenarios" / "benchtop.yaml")
    r, base = sc.robot, (0.0, 0.0, 0.0)
    q_end = np.array([0.0, 1.2, 1.0])
    straight = timing.stow_time(q_end, r)
    around = timing.stow_time(q_end, r, base, sc.panels)
    legs = timing.stow_waypoints(q_end, r, base, sc.panels)
    assert around == pytest.approx(timing.path_time(q_end, legs, r))
    assert around > straight
