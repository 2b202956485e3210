"""Task-space stiffness: the paper's planar formula, finite differences, a deflection experiment."""

import numpy as np
import pytest

from control.errors import ControlError
from control.stiffness import rrp_tip_jacobian, task_compliance, task_stiffness, tip_compliance
from control.taskframe import TaskFrame


def _tip(psi, th, e):
    """Independent forward kinematics of the boom relative to its pivot."""
    return e * np.array([np.cos(th) * np.cos(psi), np.cos(th) * np.sin(psi), np.sin(th)])


def test_planar_case_reproduces_paper_formula():
    rng = np.random.default_rng(1)
    wall = np.array([-1.0, 0.0, 0.0])  # the paper's wall: outward normal -x
    for _ in range(50):
        th = rng.uniform(0.1, 1.4)
        d = rng.uniform(0.3, 10.0)
        k_th = rng.uniform(20.0, 2000.0)
        k_pad = rng.uniform(50.0, 2000.0)
        J = rrp_tip_jacobian(0.0, th, d)
        # the yaw column is orthogonal to the wall normal: any yaw stiffness gives the same result
        k_x_paper = k_th / (d**2 * np.sin(th) ** 2)
        assert 1.0 / tip_compliance(J, rng.uniform(1, 500), k_th, wall) == pytest.approx(k_x_paper, rel=1e-12)
        k_eq = task_stiffness(J, rng.uniform(1, 500), k_th, wall, k_pad)
        assert k_eq == pytest.approx(1.0 / (1.0 / k_x_paper + 1.0 / k_pad), rel=1e-12)


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(30):
        psi, th, e = rng.uniform(-3, 3), rng.uniform(-0.5, 1.4), rng.uniform(0.3, 10)
        J = rrp_tip_jacobian(psi, th, e)
        fd_yaw = (_tip(psi + h, th, e) - _tip(psi - h, th, e)) / (2 * h)
        fd_pitch = (_tip(psi, th + h, e) - _tip(psi, th - h, e)) / (2 * h)
        np.testing.assert_allclose(J[:, 0], fd_yaw, atol=1e-7 * e)
        np.testing.assert_allclose(J[:, 1], fd_pitch, atol=1e-7 * e)


def test_stiffness_matches_a_small_deflection_experiment():
    """Push the tip with F along n, deflect the joints by K⁻¹ Jᵀ n F, measure the tip displacement."""
    rng = np.random.default_rng(3)
    for _ in range(30):
        psi, th, e = rng.uniform(-3, 3), rng.uniform(-0.5, 1.4), rng.uniform(0.3, 10)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        k_yaw, k_pitch = rng.uniform(20, 2000, size=2)
        J = rrp_tip_jacobian(psi, th, e)
        force = 1e-4  # [N], small: the FK is nonlinear
        dq = (J.T @ n) * force / np.array([k_yaw, k_pitch])
        dx = _tip(psi + dq[0], th + dq[1], e) - _tip(psi, th, e)
        compliance = tip_compliance(J, k_yaw, k_pitch, n)
        if compliance > 1e-9:
            assert force / (n @ dx) == pytest.approx(1.0 / compliance, rel=1e-4)


def test_boom_along_the_normal_is_rigid_and_gives_pad_stiffness():
    # boom horizontal along +x, face normal -x: nᵀJ_c = 0
    J = rrp_tip_jacobian(0.0, 0.0, 7.0)
    assert np.allclose(np.array([-1.0, 0, 0]) @ J, 0.0)
    assert task_stiffness(J, 200.0, 200.0, [-1.0, 0, 0], 800.0) == pytest.approx(800.0, rel=1e-12)
    # rigid joints (inf) anywhere also give the pad stiffness
    J = rrp_tip_jacobian(0.3, 0.7, 5.0)
    assert task_stiffness(J, np.inf, np.inf, [0.2, -1.0, 0.1], 800.0) == pytest.approx(800.0)
    # a soft boom lowers k_eq below the pad
    assert task_stiffness(J, 200.0, 200.0, [0.2, -1.0, 0.1], 800.0) < 800.0


def test_broadcasts_over_configurations():
    rng = np.random.default_rng(4)
    psi, th, e = rng.uniform(-1, 1, 20), rng.uniform(0, 1.2, 20), rng.uniform(0.3, 10, 20)
    n = np.array([0.0, -1.0, 0.0])
    k = task_stiffness(rrp_tip_jacobian(psi, th, e), 150.0, 250.0, n, 800.0)
    assert k.shape == (20,)
    one = [
        task_stiffness(rrp_tip_jacobian(a, b, c), 150.0, 250.0, n, 800.0)
        for a, b, c in zip(psi, th, e, strict=True)
    ]
    np.testing.assert_allclose(k, one)


@pytest.mark.parametrize(
    "args",
    [
        (np.zeros((3, 3)), 1.0, 1.0, [0, 0, 1.0], 1.0),
        (np.zeros((3, 2)), -1.0, 1.0, [0, 0, 1.0], 1.0),
        (np.zeros((3, 2)), 1.0, np.nan, [0, 0, 1.0], 1.0),
        (np.zeros((3, 2)), 1.0, 1.0, [0, 0, 0.0], 1.0),
        (np.zeros((3, 2)), 1.0, 1.0, [0, 0, 1.0], np.inf),
        (np.zeros((3, 2)), 1.0, 1.0, [0, 0, 1.0], 0.0),
        (np.full((3, 2), np.nan), 1.0, 1.0, [0, 0, 1.0], 1.0),
    ],
)
def test_bad_inputs_raise_control_error(args):
    with pytest.raises(ControlError):
        task_stiffness(*args)


def test_task_compliance_matrix():
    rng = np.random.default_rng(5)
    for _ in range(20):
        psi, th, e = rng.uniform(-3, 3), rng.uniform(-0.5, 1.4), rng.uniform(0.3, 10)
        frame = TaskFrame(rng.normal(size=3), rng.normal(size=3))
        k_yaw, k_pitch = rng.uniform(20, 2000, size=2)
        J = rrp_tip_jacobian(psi, th, e)
        C = task_compliance(J, k_yaw, k_pitch, frame.R_WT)
        np.testing.assert_allclose(C, C.T, atol=1e-15)
        assert np.min(np.linalg.eigvalsh(C)) > -1e-12
        assert C[2, 2] == pytest.approx(tip_compliance(J, k_yaw, k_pitch, frame.n), rel=1e-12)
        # a tangential force on the pad: normal deflection from the nonlinear FK = the (n, t) entry
        force = 1e-4  # [N]
        dq = (J.T @ frame.t) * force / np.array([k_yaw, k_pitch])
        dx = _tip(psi + dq[0], th + dq[1], e) - _tip(psi, th, e)
        assert frame.n @ dx / force == pytest.approx(C[2, 0], rel=1e-3, abs=1e-9)


def test_normal_stiffness_equals_task_stiffness_bit_for_bit():
    """NormalStiffness (checked once per stroke) and ShearCoupling give task_stiffness' and shear_coupling's
    results exactly, and refuse the same bad arguments."""
    from control.shear import ShearCoupling, shear_coupling
    from control.stiffness import NormalStiffness

    rng = np.random.default_rng(4)
    for _ in range(200):
        n = rng.normal(size=3) * rng.uniform(0.5, 2.0)  # not unit: normalised the same way
        t = np.cross(n, rng.normal(size=3))
        frame = TaskFrame(n / np.linalg.norm(n), t / np.linalg.norm(t))
        k_yaw, k_pitch, k_pad = rng.uniform(20.0, 2000.0, 3)
        J = rrp_tip_jacobian(rng.uniform(-3, 3), rng.uniform(-0.5, 1.4), rng.uniform(0.3, 10.0))
        k = task_stiffness(J, k_yaw, k_pitch, n, k_pad)
        k2 = NormalStiffness(k_yaw, k_pitch, n, k_pad)(J)
        assert k2 == k and type(k2) is type(k)
        gain = rng.uniform(0.1, 3.0)
        assert ShearCoupling(k_yaw, k_pitch, frame.R_WT, k_pad, gain)(J) == shear_coupling(
            J, k_yaw, k_pitch, frame.R_WT, k_pad, gain
        )
    with pytest.raises(ControlError):
        NormalStiffness(200.0, 200.0, np.zeros(3), 800.0)
    with pytest.raises(ControlError):
        NormalStiffness(200.0, -1.0, np.ones(3), 800.0)
    with pytest.raises(ControlError):
        NormalStiffness(200.0, 200.0, np.ones(3), 800.0)(np.full((3, 2), np.nan))
