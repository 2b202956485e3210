"""Friction-to-normal decoupling (control.shear) on the exact linear statics of a compliant boom."""

import math

import numpy as np
import pytest

from control.errors import ControlError
from control.shear import ShearCompensation, ShearGains, compensation_scale, shear_coupling
from control.stiffness import rrp_tip_jacobian, task_compliance
from control.taskframe import TaskFrame

K_PAD, K_SHEAR = 800.0, 2000.0  # [N/m] pad normal and pre-sliding shear stiffness
DT = 0.002
ON = ShearGains(enabled=True)  # the compensation is off by default (control.shear.ShearGains.enabled)


def _pinned_force(u, a, D, n):
    """Force of the face on a stuck pad: ``f = −K_pad (x − a)``, tip ``x = u + D f`` (exact statics)."""
    K = K_SHEAR * (np.eye(3) - np.outer(n, n)) + K_PAD * np.outer(n, n)
    return np.linalg.solve(np.eye(3) + K @ D, -K @ (u - a))


def _wind_up(pitch, yaw, ext, k_pitch, k_yaw, compensate, seconds=1.0, speed=0.05, gains=None):
    """Servo side moved along the stroke tangent against a stuck pad; returns the normal forces [N]."""
    J = rrp_tip_jacobian(yaw, pitch, ext)
    frame = TaskFrame(np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))  # vertical face, stroke up
    n = frame.n
    D = J @ np.diag([1.0 / k_yaw, 1.0 / k_pitch]) @ J.T  # [m/N] tip compliance, site frame
    coupling = shear_coupling(J, k_yaw, k_pitch, frame.R_WT, K_PAD, 1e9)
    a = np.zeros(3)
    u = -0.0025 * n  # 2 N of preload
    comp = ShearCompensation(DT, gains or ON)
    forces = []
    for _ in range(int(seconds / DT)):
        f = _pinned_force(u, a, D, n)
        forces.append(f @ n)
        v_ff = comp.update((f @ frame.t, f @ frame.l), coupling) if compensate else 0.0
        u = u + DT * (speed * frame.t - v_ff * n)  # v_n > 0 toward the face (along -n)
    return np.array(forces)


@pytest.mark.parametrize(
    "pitch, yaw, ext, k",
    [(0.19, -0.09, 1.2, 100.0), (0.19, -0.09, 1.2, 200.0), (-0.3, 0.2, 3.0, 200.0), (0.5, 0.0, 1.0, 400.0)],
)
def test_a_stuck_pad_wound_up_keeps_its_normal_force(pitch, yaw, ext, k):
    """Without the decoupling the wind-up pushes (or pulls) the stuck pad along the normal; with it the
    normal force stays at the preload (the residual is the low-pass lag)."""
    f_off = _wind_up(pitch, yaw, ext, k, k, compensate=False)
    f_on = _wind_up(pitch, yaw, ext, k, k, compensate=True)
    drift_off = abs(f_off[-1] - f_off[0])
    assert drift_off > 0.3  # [N] the coupling is real here
    assert np.max(np.abs(f_on - f_on[0])) < 0.1 * drift_off


def test_underestimated_compliance_still_removes_part_of_the_drift():
    """The plant twice as soft as assumed (the controller's coupling is half the true one)."""
    J = rrp_tip_jacobian(-0.09, 0.19, 1.2)
    frame = TaskFrame(np.array([-1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    true_c = shear_coupling(J, 100.0, 100.0, frame.R_WT, K_PAD, 1e9)
    nominal_c = shear_coupling(J, 200.0, 200.0, frame.R_WT, K_PAD, 1e9)
    np.testing.assert_allclose(nominal_c, 0.5 * np.asarray(true_c), rtol=1e-12)
    off = _wind_up(0.19, -0.09, 1.2, 100.0, 100.0, compensate=False)
    # compensation with the nominal (stiffer) coupling on the soft plant
    D = J @ np.diag([1 / 100.0, 1 / 100.0]) @ J.T
    n = frame.n
    u, comp, forces = -0.0025 * n, ShearCompensation(DT, ON), []
    for _ in range(500):
        f = _pinned_force(u, np.zeros(3), D, n)
        forces.append(f @ n)
        u = u + DT * (0.05 * frame.t - comp.update((f @ frame.t, f @ frame.l), nominal_c) * n)
    drift_on, drift_off = abs(forces[-1] - forces[0]), abs(off[-1] - off[0])
    assert 0.3 * drift_off < drift_on < 0.7 * drift_off


def test_coupling_matches_the_task_compliance_and_the_loop_gain_switch():
    rng = np.random.default_rng(3)
    for _ in range(20):
        yaw, pitch, ext = rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6), rng.uniform(1.0, 10.0)
        J = rrp_tip_jacobian(yaw, pitch, ext)
        frame = TaskFrame(rng.normal(size=3), rng.normal(size=3))
        C = task_compliance(J, 150.0, 250.0, frame.R_WT)
        g = C[2, 2] * K_PAD
        got = shear_coupling(J, 150.0, 250.0, frame.R_WT, K_PAD, 1.0)
        want = (C[2, 0], C[2, 1]) if g <= 1.0 else (0.0, 0.0)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)
    assert compensation_scale(0.0, K_PAD, 1.0) == 1.0  # rigid along the normal
    assert compensation_scale(1.0 / K_PAD, K_PAD, 1.0) == 1.0
    assert compensation_scale(1.01 / K_PAD, K_PAD, 1.0) == 0.0
    for bad in ((-1e-3, K_PAD, 1.0), (math.nan, K_PAD, 1.0), (1e-3, 0.0, 1.0)):
        with pytest.raises(ControlError):
            compensation_scale(*bad)
    with pytest.raises(ControlError):
        ShearGains(time_constant=0.0)
    with pytest.raises(ControlError):
        ShearCompensation(0.0)


def test_constant_or_missing_shear_gives_no_feedforward_and_noise_is_filtered():
    comp = ShearCompensation(DT, ON)
    c = (2e-3, -1e-3)
    assert comp.update((0.7, -0.2), c) == 0.0  # the first reading starts the filter: no step
    assert all(comp.update((0.7, -0.2), c) == 0.0 for _ in range(100))
    assert comp.update(None, c) == 0.0 and comp.update((0.7, -0.2), None) == 0.0
    assert ShearCompensation(DT, ShearGains(enabled=False)).update((5.0, 5.0), c) == 0.0
    # white shear noise (0.05 N): the servo offset it causes is the filtered noise, ~sqrt(dt/2tau) of raw
    rng = np.random.default_rng(0)
    comp = ShearCompensation(DT, ON)
    comp.update((0.0, 0.0), c)
    offset = np.cumsum([comp.update(tuple(rng.normal(0.0, 0.05, 2)), c) * DT for _ in range(5000)])
    raw = 0.05 * math.hypot(*c)
    assert np.std(offset) < 0.35 * raw
