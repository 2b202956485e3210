"""The whole-body controller keeps the plant upright where the plant alone would tip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.field import Panel
from sim.plant import Plant
from sim.sensors import SensorSuite
from wbc import stability
from wbc.controller import SensedState, WholeBodyController
from wbc.deflection import deflected_margin_force, tipping_force
from wbc.params import RobotParams
from wbc.tasks import BaseHoldTask, Task, TickContext, TipVelocityTask

G = 1.62  # [m/s^2]
DT = 0.002  # [s]


def _heavy_tip_rover() -> RobotParams:
    """Default rover with a 6 kg tool: the spec margin with the boom level forward is 0 near 7.3 m.

    The pitch cannot go below level (lower limit 0): the only way to stay upright is to stop
    extending. (With the default -30 deg limit the QP's top-task least squares trades pitch for
    extension and dives the boom, then stops abruptly at the pitch limit: see the report.)
    """
    return RobotParams().replace(
        tip_mass=6.0, pitch_stiffness=1e5, yaw_stiffness=1e5, pitch_limits=(0.0, math.radians(80.0))
    )


def _tipping_extension(robot: RobotParams) -> float:
    lo, hi = 2.0, 10.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        m = float(stability.stability_margin(0.0, np.array([0.0, 0.0, mid]), np.zeros(3), 0.0, robot, G))
        lo, hi = (mid, hi) if m > 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


class ExtensionRateTask(Task):
    """Top task: extend at ``rate`` [m/s] (nothing else asked)."""

    name = "extension rate"

    def __init__(self, rate: float) -> None:
        self.b = np.array([rate])

    def compute(self, ctx: TickContext):
        return np.array([[0.0, 0.0, 0.0, 0.0, 1.0]]), self.b


class HoldBoomAnglesTask(Task):
    """Secondary: keep the boom yaw and pitch still."""

    name = "hold boom angles"

    def compute(self, ctx: TickContext):
        return np.array([[0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0]]), np.zeros(2)


def _loop(plant, sensors, wbc, task, seconds, secondary=None, on_clip=None, contact=True):
    """Run the WBC on sensor values only; returns (min wheel load, max tilt, first clipping result).

    ``on_clip(task)`` is called once when the WBC first reports that stability clipped the task
    (what the runner does then: the phase machine retracts).
    """
    t, min_load, max_tilt, res, clip = 0.0, math.inf, 0.0, None, None
    secondary = secondary or [BaseHoldTask()]
    while t < seconds:
        r = sensors.read(t)
        # in free space the runner passes no force (the WBC would read sensor noise as a push)
        f = np.zeros(3) if (r.wrist_force is None or not contact) else r.wrist_force
        res = wbc.step(SensedState(tuple(r.base), tuple(r.q), tuple(f)), task, secondary)
        if clip is None and "stability" in res.reason:
            clip = res
            if on_clip is not None:
                on_clip(task)
        plant.command(res.qdot[0], res.qdot[1], res.qdot[2:5])
        plant.step(DT)
        t += DT
        min_load = min(min_load, float(plant.wheel_loads().min()))
        max_tilt = max(max_tilt, plant.base_tilt())
    return min_load, max_tilt, clip or res


def test_wbc_stops_the_extension_before_the_rover_tips():
    """Extending level toward full reach: without the WBC the plant tips where the spec says (checked
    here too); with it the extension stops at the stability margin and the rover stays down."""
    robot = _heavy_tip_rover()
    e_tip = _tipping_extension(robot)
    assert 6.0 < e_tip < 9.0
    alone = Plant(robot, (), G, q0=(0.0, 0.0, 2.0))
    t, onset = 0.0, None
    while t < 60.0 and alone.base_tilt() < 0.05:
        alone.command(0.0, 0.0, (0.0, 0.0, 0.15))
        alone.step(DT)
        t += DT
        loads = alone.wheel_loads()
        if onset is None and loads[2] + loads[3] <= 1e-9:
            onset = float(alone.servo_q()[2])
    assert onset == pytest.approx(e_tip, abs=0.25)
    plant = Plant(robot, (), G, q0=(0.0, 0.0, 2.0))
    sensors = SensorSuite(plant, 10.0, seed=1)
    wbc = WholeBodyController(robot, G, dt=DT)
    secondary = [BaseHoldTask(), HoldBoomAnglesTask()]
    min_load, max_tilt, res = _loop(
        plant, sensors, wbc, ExtensionRateTask(0.15), 55.0, secondary=secondary, contact=False
    )
    ext = float(plant.servo_q()[2])
    margin = float(stability.stability_margin(0.0, plant.servo_q(), np.zeros(3), 0.0, robot, G))
    assert max_tilt < 0.01 and min_load > 0.0
    assert ext < e_tip
    assert margin >= robot.stability_margin - 0.01
    assert "stability" in res.reason


def test_wbc_limits_a_hard_push_on_a_horizontal_face():
    """Pressing down on a floor panel at 5 m lifts the rear wheels; the stability rows stop the push."""
    # a wrist that seats up to 89 deg off the boom axis lets the level boom press on a floor
    robot = RobotParams().replace(
        pitch_stiffness=2000.0, yaw_stiffness=2000.0, wrist_alignment=math.radians(89)
    )
    floor = Panel("floor", np.array([5.3, 0.0, 1.2]), 1.0, 1.0, 0.0, 0.0, 0.05)
    n = floor.normal
    q0 = (0.0, math.atan2(-0.2, 5.0), math.hypot(5.0, 0.2))  # pad 0.1 m above the face
    plant = Plant(robot, (floor,), G, q0=q0)
    sensors = SensorSuite(plant, 10.0, seed=2)
    wbc = WholeBodyController(robot, G, dt=DT)
    task = TipVelocityTask(n, np.array([1.0, 0.0, 0.0]), (0.02, 0.0, 0.0))  # 2 cm/s into the face, always
    peak = {"f": 0.0, "q": None, "f3": None}

    def retract(task):  # what the phase machine does when the WBC clips for stability
        peak["f"], peak["q"] = plant.contact_normal_force, plant.servo_q()
        peak["f3"] = plant.contact_normal_force * n + plant.contact_tangential_force  # friction too
        task.set_velocity((-0.02, 0.0, 0.0))

    min_load, max_tilt, res = _loop(plant, sensors, wbc, task, 20.0, on_clip=retract)
    assert "stability" in res.reason
    q = peak["q"]
    f_tip_rigid = tipping_force(0.0, q, n, robot, G, deflected=False)
    f_tip_bent = tipping_force(0.0, q, n, robot, G, deflected=True)
    assert max_tilt < 0.01 and min_load > 0.0
    assert 1.0 < peak["f"] < min(f_tip_rigid, f_tip_bent)
    m_peak = deflected_margin_force(0.0, q, peak["f3"], robot, G)
    assert m_peak == pytest.approx(robot.stability_margin, abs=0.03)
    assert plant.contact_normal_force < 0.5 * peak["f"]  # and it let go


@pytest.mark.parametrize("ext, pitch", [(5.0, 0.2), (7.5, 0.5)])
def test_compliant_boom_tipping_force_matches_the_deflected_statics(ext, pitch):
    """k_theta = 200: the plant's real tipping force under a downward push is the deflected model's.
    (The ground is solid for the pad: the pitch keeps the pad above it at the tipping force.)"""
    robot = RobotParams()
    q = np.array([0.0, pitch, ext])
    u = np.array([0.0, 0.0, -1.0])
    f_bent = tipping_force(0.0, q, u, robot, G, deflected=True)
    f_rigid = tipping_force(0.0, q, u, robot, G, deflected=False)
    plant = Plant(robot, (), G, q0=q, settle=3.0)
    f = 0.0
    rate = 0.5  # [N/s]: slow against the boom's ~0.2 Hz bending mode
    while f < 2 * f_rigid:
        f += rate * plant.model.opt.timestep
        plant.external_tip_force = f * u
        plant.step()
        loads = plant.wheel_loads()
        if loads[2] + loads[3] <= 1e-9:
            break
    assert f == pytest.approx(f_bent, rel=0.05)
