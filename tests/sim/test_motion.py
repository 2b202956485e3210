"""sim.motion.JointMove: the boom's coordinated move profile, against the planner's time model."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planner import timing
from sim.motion import JointMove
from wbc.params import RobotParams

RATES = np.array([0.3, 0.3, 0.5])  # [rad/s, rad/s, m/s]


def _integrate(mv: JointMove, dt: float = 1e-4) -> tuple[np.ndarray, float]:
    ts = np.arange(mv.t0, mv.t0 + mv.duration + 0.5, dt)
    rates = np.array([mv.rate(t) for t in ts])
    return rates.sum(axis=0) * dt, float(np.max(np.abs(rates) / RATES))


@pytest.mark.parametrize(
    "dq, ramps",
    [
        ((0.6, -0.2, 1.0), (0.5, 0.5)),  # long move: a plateau at the rate limit
        ((0.18, 0.01, 0.0), (2.0, 2.0)),  # shorter than its ramps (the tilted-row move)
        ((0.05, 0.0, -0.3), (1.0, 3.0)),  # unequal ramps, no plateau
        ((0.0, 0.0, 2.0), (0.5, 6.0)),
    ],
)
def test_the_move_lands_on_its_target_within_the_rate_limits(dq, ramps):
    q0 = np.array([0.1, -0.2, 3.0])
    mv = JointMove(2.0, q0, q0 + np.asarray(dq), RATES, accel_time=ramps[0], decel_time=ramps[1])
    moved, peak = _integrate(mv)
    assert moved == pytest.approx(np.asarray(dq), abs=2e-4)
    assert peak <= 1.0 + 1e-9
    assert mv.duration >= ramps[0] + ramps[1] - 1e-12
    assert mv.rate(mv.t0 + mv.duration + 1e-6).tolist() == [0.0, 0.0, 0.0]


def test_the_move_lasts_what_the_planner_times_it():
    robot = RobotParams()
    rng = np.random.default_rng(4)
    for _ in range(50):
        q0 = np.array([rng.uniform(-1, 1), rng.uniform(-0.4, 0.6), rng.uniform(0.5, 10.0)])
        q1 = q0 + rng.normal(0, [0.3, 0.1, 1.0]) * rng.uniform(0.01, 1.0)
        q1[2] = min(max(q1[2], 0.3), 10.0)
        ta = timing.move_ramp_time(robot, q0[2])
        td = timing.move_ramp_time(robot, q1[2])
        mv = JointMove(0.0, q0, q1, robot.joint_rates, accel_time=ta, decel_time=td)
        assert mv.duration + timing.MOVE_OVERHEAD == pytest.approx(timing.boom_move_time(q0, q1, robot))


@pytest.mark.parametrize("dq", [0.05, 0.18, 1.2])
def test_ramps_of_one_period_leave_the_mode_at_rest(dq):
    """A spring-mass of period T driven at its base by the profile: no residual swing (ramps = T),
    against a visible one with ramps of 0.6 T (the spectrum of a ramp of T has a zero at 1/T)."""
    period = 2.0
    w = 2 * math.pi / period

    def residual(ramp: float) -> float:
        mv = JointMove(0.0, np.zeros(3), np.array([dq, 0.0, 0.0]), RATES, accel_time=ramp)
        dt, x, v, base = 1e-4, 0.0, 0.0, 0.0  # x: the mass, relative to the base
        t = 0.0
        while t < mv.duration:
            r0 = mv.rate(t)[0]
            r1 = mv.rate(t + dt)[0]
            acc_base = (r1 - r0) / dt
            v += (-w * w * x - acc_base) * dt
            x += v * dt
            base += r0 * dt
            t += dt
        return math.hypot(x, v / w)

    assert residual(period) < 0.02 * residual(0.6 * period)


def _benchtop_mission():
    from planner.plan import plan_scenario
    from planner.scenario import load_scenario
    from sim.runner import simulate_plan

    root = Path(__file__).resolve().parents[2]
    sc = load_scenario(root / "scenarios" / "benchtop.yaml")
    return simulate_plan(plan_scenario(sc, seed=0), sc, seed=0)


_BENCHTOP: list = []


def test_the_benchtop_mission_never_touches_the_board_outside_its_stroke():
    """Deploy and stow are routed clear of the board (planner.boompath: the stowed boom folds back, the
    deploy swings round above the board's lower edge): no push stops a move, no pad inside the board
    from its edge, no collision."""
    _BENCHTOP[:] = _BENCHTOP or [_benchtop_mission()]
    m = _BENCHTOP[0]
    events = [e["event"] for e in m["events"]]
    assert "bump" not in events and "collision" not in events and "skip" not in events
    assert m["pad_intrusions"] == 0 and m["collision_count"] == 0


def test_the_benchtop_mission_takes_the_time_the_plan_says():
    _BENCHTOP[:] = _BENCHTOP or [_benchtop_mission()]
    m = _BENCHTOP[0]
    assert m["mission_time"] == pytest.approx(m["mission_time_planned"], rel=0.10)


def _benchtop_runner():
    from planner.plan import plan_scenario
    from planner.scenario import load_scenario
    from sim.runner import MissionRunner

    root = Path(__file__).resolve().parents[2]
    sc = load_scenario(root / "scenarios" / "benchtop.yaml")
    return MissionRunner(plan_scenario(sc, seed=0), sc, seed=0)


def test_a_push_on_the_pad_stops_a_boom_move_but_its_own_weight_does_not():
    """Earth gravity, the boom pitching up to 1.2 rad: the pad's 0.2 N weight along the boom is
    compensated (no stop); a 1 N push on the pad halfway through stops the move and backs off."""
    r = _benchtop_runner()
    q_up = np.array([0.6, 1.2, 0.3])  # turned aside: clear of the board's face
    # a move toward a stroke on the board (the runner names its face: the pad's corners may pass the
    # board's stand 2 cm from the stowed pad; spec/scenario.md: the pad on its way to its face)
    r.plant.set_cleaning_face(0)
    r2_face = 0
    assert r._joint_move("move", q_up)
    assert not any(e["event"] == "bump" for e in r.events)
    assert np.allclose(r.readings.q, q_up, atol=1e-3)

    r2 = _benchtop_runner()
    r2.plant.set_cleaning_face(r2_face)
    step = r2._step

    def pushed(phase, *a, **k):
        if r2.t > 2.0:
            r2.plant.external_tip_force[:] = (0.0, 0.0, -1.0)
        return step(phase, *a, **k)

    r2._step = pushed
    assert not r2._joint_move("move", q_up)
    bumps = [e for e in r2.events if e["event"] == "bump"]
    assert len(bumps) == 1 and 2.0 < bumps[0]["t"] < 2.1
    assert r2.readings.q[1] < 1.0  # stopped short of the target
