"""Sensors: noise, rates, latency and dropouts are what the settings say."""

from __future__ import annotations

import numpy as np
import pytest

from sim.perturb import PerturbationError, PlantPerturbation
from sim.plant import Plant
from sim.sensors import SensorSuite
from wbc.params import RobotParams


def test_force_noise_rate_and_dropouts():
    pert = PlantPerturbation(force_noise=0.2, force_dropouts=((1.0, 0.1), (2.0, 0.25)))
    plant = Plant(RobotParams(), (), 1.62, pert, settle=0.2)
    s = SensorSuite(plant, 10.0, seed=4)
    vals, missing = [], []
    for k in range(1, 1501):
        t = k * 0.002
        r = s.read(t)
        (missing if r.force is None else vals).append(t)
        if r.force is not None:
            vals[-1] = r.force
    assert np.std(vals) == pytest.approx(0.2, rel=0.08)
    assert abs(np.mean(vals)) < 0.05  # free space: nothing but noise (and the pad's weight, 0.03 N)
    # 50 + 125 samples silent, exactly inside the dropout windows
    assert len(missing) == 50 + 125
    assert all(1.0 <= t < 1.1 + 1e-9 or 2.0 <= t < 2.25 + 1e-9 for t in missing)


def test_vision_rate_latency_and_noise():
    robot = RobotParams().replace(vision_noise=0.01, vision_latency=0.05)
    plant = Plant(robot, (), 1.62, settle=0.2)
    s = SensorSuite(plant, 10.0, seed=5)
    true = plant.pad_position()
    fresh_t, errs = [], []
    for k in range(1, 5001):
        t = k * 0.002
        r = s.read(t)
        if r.tip_fresh:
            fresh_t.append(t)
            assert t - r.tip_time == pytest.approx(0.05, abs=0.0021)
            errs.append(r.tip - true)
    assert np.diff(fresh_t) == pytest.approx(0.1, abs=0.0021)
    assert np.std(np.array(errs)) == pytest.approx(0.01, rel=0.2)


def test_encoders_read_the_servo_side_not_the_deflected_boom():
    plant = Plant(RobotParams(), (), 1.62, q0=(0.0, 0.3, 9.0), settle=2.0)
    r = SensorSuite(plant, 10.0).read(0.002)
    assert r.q == pytest.approx(plant.servo_q())
    assert abs(plant.deflection()[1]) > 0.05  # the boom sags a lot ...
    assert r.q[1] == pytest.approx(0.3, abs=2e-3)  # ... the encoder does not see it


def test_perturbation_round_trip_and_validation():
    p = PlantPerturbation(pitch_stiffness_scale=0.5, force_dropouts=[(1, 0.1)], gravity=1.7)
    assert PlantPerturbation.from_dict(p.to_dict()) == p
    assert PlantPerturbation().is_nominal and not p.is_nominal
    assert p.in_dropout(1.05) and not p.in_dropout(1.1)
    for bad in (
        {"pitch_stiffness_scale": 0},
        {"gravity": -1},
        {"force_dropouts": [(1,)]},
        {"bogus": 1},
        {"force_noise": float("nan")},
    ):
        with pytest.raises(PerturbationError):
            PlantPerturbation.from_dict(bad)


def test_vision_estimate_is_read_only_and_kept_between_frames():
    """The readings between two frames hand out the same (read-only) estimate; a frame brings a new one."""
    plant = Plant(RobotParams(), (), 1.62, settle=0.1)
    s = SensorSuite(plant, 10.0, seed=6)
    tips = [s.read(k * 0.002).tip for k in range(1, 400)]
    given = [t for t in tips if t is not None]
    assert given and all(not t.flags.writeable for t in given)
    with pytest.raises(ValueError):
        given[0][0] = 1.0
    distinct = {id(t) for t in given}
    assert 5 <= len(distinct) <= 8  # one array per frame at 10 Hz over ~0.8 s, not one per tick
