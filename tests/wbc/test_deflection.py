"""Static deflection of the compliant boom, and the deflected stability margin."""

import math

import numpy as np
import pinocchio as pin
import pytest

from tests.wbc.conftest import LUNAR_G, random_q
from wbc import stability
from wbc.deflection import (
    boom_torques,
    deflect,
    deflected_margin,
    deflected_margin_force,
    deflected_q,
    is_stable,
    tipping_force,
)
from wbc.model import RobotModel, to_pinocchio_q


def test_torques_match_pinocchio_gravity_and_jacobian(robot, rng):
    """The closed-form torques are Pinocchio's generalized gravity and J_c^T f."""
    rm = RobotModel(robot, LUNAR_G)
    for q in random_q(rng, robot, 50):
        pose = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi)])
        f = rng.normal(0, 10, 3)
        st = rm.state(pose, q)
        g_pin = pin.computeGeneralizedGravity(rm.model, rm.data, to_pinocchio_q(pose, q))
        tau = -g_pin[3:5] + st.compliance_jacobian.T @ f
        t = boom_torques(pose[2] + q[0], q[1], q[2], f, robot, LUNAR_G)
        assert np.allclose(t[:2], tau, atol=1e-10)


def test_torque_derivatives_match_finite_differences(robot, rng):
    h = 1e-6
    for q in random_q(rng, robot, 50):
        f = rng.normal(0, 10, 3)
        psi, th, e = rng.uniform(-np.pi, np.pi), q[1], q[2]
        _, _, h_pp, h_pt, h_tt, d_pe, d_te = boom_torques(psi, th, e, f, robot, LUNAR_G)

        def t(a, b, c, f=f):
            return np.array(boom_torques(a, b, c, f, robot, LUNAR_G)[:2])

        fd_psi = (t(psi + h, th, e) - t(psi - h, th, e)) / (2 * h)
        fd_th = (t(psi, th + h, e) - t(psi, th - h, e)) / (2 * h)
        fd_e = (t(psi, th, e + h) - t(psi, th, e - h)) / (2 * h)
        assert np.allclose(fd_psi, [h_pp, h_pt], atol=1e-6)
        assert np.allclose(fd_th, [h_pt, h_tt], atol=1e-6)
        assert np.allclose(fd_e, [d_pe, d_te], atol=1e-6)


def test_deflection_solves_the_statics(robot, rng):
    """K_c delta = tau(q + delta), checked with Pinocchio at the deflected configuration."""
    rm = RobotModel(robot, LUNAR_G)
    k = np.array([robot.yaw_stiffness, robot.pitch_stiffness])
    n_ok = 0
    for q in random_q(rng, robot, 60):
        f = rng.normal(0, 3, 3)
        d = deflect(0.3, q, f, robot, LUNAR_G)
        if not d.ok:
            continue
        n_ok += 1
        qa = deflected_q(q, d)
        st = rm.state([0, 0, 0.3], qa)
        tau = -pin.computeGeneralizedGravity(rm.model, rm.data, to_pinocchio_q([0, 0, 0.3], qa))[3:5]
        tau += st.compliance_jacobian.T @ f
        assert np.allclose(k * np.array(d.delta), tau, atol=1e-8)
    assert n_ok >= 50


def test_sag_under_own_weight_matches_hand_value(robot):
    """Horizontal boom, no force: small-angle sag g(rho e^2/2 + m_t e)/k_theta (then exact cos term)."""
    e = 5.0
    d = deflect(0.0, np.array([0.0, 0.0, e]), np.zeros(3), robot, LUNAR_G)
    a = robot.linear_density * e**2 / 2 + robot.tip_mass * e
    # exact: k d = -g a cos(d)
    assert d.ok
    assert robot.pitch_stiffness * d.delta[1] == pytest.approx(-LUNAR_G * a * math.cos(d.delta[1]), abs=1e-9)
    assert d.delta[0] == 0.0


@pytest.mark.parametrize("ext", [5.0, 7.5])
def test_horizontal_push_large_deflection_converges_or_reports(robot, ext):
    """Elevated boom pushed horizontally: tens of degrees at 7.5 m, and buckling beyond k/e is reported."""
    q = np.array([0.0, math.radians(40), ext])
    push = np.array([-1.0, 0.0, 0.0])  # face in front pushes the pad back toward the rover
    degs = []
    for force in (0.0, 5.0, 10.0, 15.0, 20.0):
        d = deflect(0.0, q, force * push, robot, LUNAR_G)
        if d.ok:
            degs.append(math.degrees(d.delta[1]))
        else:
            assert math.isinf(deflected_margin_force(0.0, q, force * push, robot, LUNAR_G))
    assert degs == sorted(degs)  # the push lifts the boom ever more
    if ext == 7.5:
        assert max(degs) > 20.0
    # beyond the buckling load (stiffness exhausted) there is no stable equilibrium
    d = deflect(0.0, np.array([0.0, 0.0, ext]), 1.5 * robot.pitch_stiffness / ext * push, robot, LUNAR_G)
    assert not d.ok
    assert (
        deflected_margin_force(
            0.0, np.array([0.0, 0.0, ext]), 1.5 * robot.pitch_stiffness / ext * push, robot, LUNAR_G
        )
        == -math.inf
    )


def test_is_stable_agrees_with_energy_hessian(robot, rng):
    """Stability = positive-definite Hessian of the potential, by finite differences of the residual."""
    h = 1e-6
    for q in random_q(rng, robot, 30):
        f = rng.normal(0, 10, 3)
        k = np.array([robot.yaw_stiffness, robot.pitch_stiffness])

        def r(a, k=k, q=q, f=f):
            return k * (a - q[:2]) - np.array(boom_torques(a[0], a[1], q[2], f, robot, LUNAR_G)[:2])

        a = q[:2] + rng.normal(0, 0.1, 2)
        hess = np.column_stack([(r(a + h * e) - r(a - h * e)) / (2 * h) for e in np.eye(2)])
        assert is_stable(a[0], a[1], q[2], f, robot, LUNAR_G) == bool(
            np.all(np.linalg.eigvalsh(0.5 * (hess + hess.T)) > 0)
        )


def test_deflected_margin_never_above_spec(robot, rng):
    normals = rng.normal(size=(300, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    lower = 0
    for q, n in zip(random_q(rng, robot, 300), normals, strict=True):
        yaw = rng.uniform(-np.pi, np.pi)
        force = rng.uniform(0, 15)
        m_spec = float(stability.stability_margin(yaw, q, n, force, robot, LUNAR_G))
        m_def = deflected_margin(yaw, q, n, force, robot, LUNAR_G)
        m_raw = deflected_margin(yaw, q, n, force, robot, LUNAR_G, conservative=False)
        assert m_def <= m_spec + 1e-12
        assert m_def == min(m_raw, m_spec)
        lower += m_raw < m_spec - 1e-3
    assert lower > 30  # the deflection really matters in a good share of cases


@pytest.mark.parametrize("ext", [5.0, 7.5])
def test_rigid_model_is_optimistic_on_the_compliant_boom(robot, ext):
    """Elevated boom pushed horizontally: the true (deflected) tipping force is well below the rigid one."""
    q = np.array([0.0, math.radians(30), ext])
    push = np.array([-1.0, 0.0, 0.0])
    f_rigid = tipping_force(0.0, q, push, robot, LUNAR_G, deflected=False)
    f_true = tipping_force(0.0, q, push, robot, LUNAR_G, deflected=True)
    assert f_true < 0.9 * f_rigid
    # at the true tipping force, the deflected margin is zero while the rigid one still looks positive
    assert deflected_margin_force(0.0, q, f_true * push, robot, LUNAR_G) == pytest.approx(0.0, abs=1e-6)
    f_base = stability.force_to_base(f_true * push, 0.0)
    assert stability.support_margin(stability.centre_of_pressure(q, f_base, robot, LUNAR_G), robot) > 0.05


def test_deflect_stable_flag_is_is_stable_at_the_solution(robot, rng):
    """deflect() tests stability on the torques its Newton returned: the same verdict as is_stable() at
    the returned deflection, over random loads up to and beyond buckling (both verdicts seen)."""
    verdicts = set()
    for k, q in enumerate(random_q(rng, robot, 200)):
        f = rng.normal(0, 2.0 if k % 2 else 0.6 * robot.pitch_stiffness / max(q[2], 0.5), 3)
        d = deflect(0.3, q, f, robot, LUNAR_G, delta0=(0.0, 0.0) if k % 3 else None)
        if d.converged:
            ref = is_stable(0.3 + q[0] + d.delta[0], q[1] + d.delta[1], q[2], f, robot, LUNAR_G)
            assert d.stable == ref
            verdicts.add(ref)
        else:
            assert not d.stable
    assert verdicts == {True, False}
