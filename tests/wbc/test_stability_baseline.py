"""Compliant boom pushed horizontally: the deflected stability constraint vs a rigid-model baseline.

A quasi-static plant stands in for the simulator: the servo angles move with the
commanded rates; the boom deflection ``δ`` and the contact force ``F`` of a
vertical face (stiffness ``pad_stiffness``) solve the statics together,
``K_c δ = τ(q + δ, F n)`` and ``F = k_ee · penetration(q + δ)``. The controller
pushes the pad into the face until its stability rows stop it. The force it
allows must stay below the force at which the real (deflected) rover fails:
tip-over (centre of pressure on the support edge) or boom collapse. The same
run with the rigid model in the constraint is the baseline.
"""

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import fsolve

from tests.wbc.conftest import LUNAR_G
from wbc import kinematics
from wbc.controller import SensedState, WholeBodyController
from wbc.deflection import boom_torques, deflect, deflected_margin_force, tipping_force
from wbc.tasks import BaseHoldTask, BoomPostureTask, TipVelocityTask

N_FACE = np.array([-1.0, 0.0, 0.0])  # the face looks back at the rover


class QuasiStaticPlant:
    """Boom with lumped springs pressing on a vertical face at x = x_face; unicycle base."""

    def __init__(self, robot, q0, x_face):
        self.robot, self.x_face = robot, x_face
        self.q = np.array(q0, float)
        self.pose = np.zeros(3)
        self.sol = np.array([*deflect(0.0, self.q, np.zeros(3), robot, LUNAR_G).delta, 0.0])

    def move(self, qdot, dt):
        v, w = qdot[0], qdot[1]
        self.pose = self.pose + dt * np.array([v * math.cos(self.pose[2]), v * math.sin(self.pose[2]), w])
        self.q = self.q + dt * qdot[2:]

    def _residual(self, z):
        r = self.robot
        dy, dp, F = z
        qa = self.q + np.array([dy, dp, 0.0])
        pad = kinematics.forward(self.pose, qa, r)
        t = boom_torques(self.pose[2] + qa[0], qa[1], qa[2], F * N_FACE, r, LUNAR_G)
        pen = pad[0] - self.x_face
        return [
            r.yaw_stiffness * dy - t[0],
            r.pitch_stiffness * dp - t[1],
            F - r.pad_stiffness * max(pen, 0.0),
        ]

    def solve(self):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # "not making good progress": checked below
            z = fsolve(self._residual, self.sol, xtol=1e-12)
        ok = np.max(np.abs(self._residual(z))) < 1e-7
        d = deflect(self.pose[2], self.q, z[2] * N_FACE, self.robot, LUNAR_G, delta0=z[:2])
        ok = ok and d.ok and np.allclose(d.delta, z[:2], atol=1e-6)  # the stable branch, not collapsed
        self.sol = z
        return ok, float(z[2])

    def margin(self):
        f = self.sol[2] * N_FACE
        return deflected_margin_force(self.pose[2], self.q, f, self.robot, LUNAR_G, conservative=False)


def push(robot, q0, deflected, dt=0.02, max_ticks=1500):
    """Push into the face until the controller stalls.

    Returns (largest force reached [N], smallest plant margin over the run [m], plant ok, plant).
    """
    pad0 = kinematics.forward(np.zeros(3), np.array(q0), robot)
    plant = QuasiStaticPlant(robot, q0, pad0[0])
    ctrl = WholeBodyController(robot, LUNAR_G, dt=dt, deflected=deflected)
    task = TipVelocityTask(N_FACE, [0.0, 0.0, 1.0])
    secondary = [BaseHoldTask(1e3), BoomPostureTask()]
    ok, force = plant.solve()
    stalled, f_max, m_min = 0, 0.0, plant.margin()
    for _ in range(max_ticks):
        res = ctrl.step(
            SensedState(tuple(plant.pose), tuple(plant.q), tuple(force * N_FACE)), task, secondary
        )
        if not res.ok:
            break
        # about 0.1 N more per tick: small against the force resolution of the test
        k_eq = max(abs(ctrl.last_linearisation.k_eq), 1.0)
        task.set_velocity((min(0.15, 0.1 / (k_eq * dt)), 0.0, 0.0))
        plant.move(res.qdot, dt)
        ok, force = plant.solve()
        if not ok:
            return f_max, -math.inf, False, plant
        f_max, m_min = max(f_max, force), min(m_min, plant.margin())
        stalled = stalled + 1 if res.achieved_task_velocity[0] < 1e-5 else 0
        if stalled > 20:
            break
    return f_max, m_min, True, plant


@pytest.mark.parametrize("ext", [5.0, 7.5])
@pytest.mark.parametrize("pitch_deg", [0.0, 30.0])
def test_deflected_constraint_stops_before_the_rover_fails(robot, ext, pitch_deg):
    q0 = (0.0, math.radians(pitch_deg), ext)
    f_max, m_min, plant_ok, plant = push(robot, q0, deflected=True)
    f_allowed = plant.sol[2]  # the force where the controller stopped
    # true tipping force at that configuration, deflected statics (tip-over or boom collapse, first)
    f_tip = tipping_force(plant.pose[2], plant.q, N_FACE, robot, LUNAR_G, deflected=True)
    # the same at the start configuration, and the rigid model's tipping force there (for the report)
    f_tip0 = tipping_force(0.0, np.array(q0), N_FACE, robot, LUNAR_G, deflected=True)
    f_rigid0 = tipping_force(0.0, np.array(q0), N_FACE, robot, LUNAR_G, deflected=False)
    print(
        f"\next {ext} m pitch {pitch_deg} deg: allowed {f_allowed:.2f} N (max {f_max:.2f}), "
        "true tipping force "
        f"there {f_tip:.2f} N; at the start: deflected {f_tip0:.2f} N, rigid model {f_rigid0:.2f} N "
        f"({100 * (f_rigid0 / f_tip0 - 1):.0f} % optimistic); min plant margin {m_min:.3f} m"
    )
    assert plant_ok
    assert m_min >= 0.0  # the rover never tips: every force on the way was below the tipping force
    assert m_min >= robot.stability_margin - 5e-3  # and the margin holds, up to the per-tick force step
    assert f_allowed <= f_tip
    assert f_allowed > 5.0  # it did push (the test is not passing by refusing to move)


def test_rigid_baseline_allows_a_force_that_tips_the_rover(robot):
    """With the rigid model in the constraint, the same push tips the (compliant) rover."""
    q0 = (0.0, math.radians(30.0), 7.5)
    f_rigid, m_rigid, ok_rigid, _ = push(robot, q0, deflected=False)
    f_defl, m_defl, _, _ = push(robot, q0, deflected=True)
    print(
        f"\nrigid baseline: {f_rigid:.2f} N, min margin {m_rigid:.3f} m; "
        f"deflected: {f_defl:.2f} N, {m_defl:.3f} m"
    )
    assert m_defl >= 0.0
    assert (not ok_rigid) or m_rigid < 0.0
    assert f_rigid > 1.2 * f_defl
