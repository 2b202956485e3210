"""The admittance's entry at first contact (control.contact_entry) against a numerical oracle: the
force-error ODE integrated with scipy, a brute-force scan for the best start speed, and the stroke
controller on the spring rig with a scheduled k_eq that is off by -20 % .. +25 %."""

import math

import numpy as np
import pytest
from control_kit import FaceRig
from scipy.integrate import solve_ivp

from control.contact_entry import TouchStiffness, entry_speed, overshoot, settle_energy
from control.phases import PhaseConfig
from control.stroke_controller import ENTRY_OVERSHOOT, StrokeController


def _response(e0, edot0, omega, eta, t_end=None):
    slow = omega * (eta - math.sqrt(eta * eta - 1.0)) if eta > 1.0 else omega * eta  # slowest decay [1/s]
    t_end = t_end or 15.0 / slow
    sol = solve_ivp(lambda t, x: [x[1], -2 * eta * omega * x[1] - omega**2 * x[0]], (0.0, t_end),
                    [e0, edot0], t_eval=np.linspace(0.0, t_end, 20001), rtol=1e-10, atol=1e-12)
    return sol.t, sol.y[0]


CASES = [(e0, edot0, omega, eta) for e0 in (0.5, 1.4) for edot0 in (0.0, -2.0, -9.0)
         for omega in (2.0, 4.0, 9.0) for eta in (0.7, 1.0, 1.6)]


@pytest.mark.parametrize("e0,edot0,omega,eta", CASES)
def test_energy_and_overshoot_match_the_integrated_ode(e0, edot0, omega, eta):
    t, e = _response(e0, edot0, omega, eta)
    assert settle_energy(e0, edot0, omega, eta) == pytest.approx(np.trapezoid(e * e, t), rel=1e-4)
    assert overshoot(e0, edot0, omega, eta) == pytest.approx(max(-e.min(), 0.0), abs=2e-4 * e0)


@pytest.mark.parametrize("omega,eta", [(4.0, 1.0), (2.0, 1.5), (6.0, 0.8)])
def test_entry_speed_is_the_scanned_optimum_and_the_floor(omega, eta):
    e0, k = 1.3, 700.0
    speeds = np.linspace(0.0, 0.05, 5001)
    energy = [settle_energy(e0, -k * v, omega, eta) for v in speeds]
    best = speeds[int(np.argmin(energy))]
    v = entry_speed(e0, k, omega, eta, v_touch=1.0, max_overshoot=10.0)
    assert v == pytest.approx(best, abs=2e-5)
    assert settle_energy(e0, -k * v, omega, eta) == pytest.approx(e0 * e0 / (4 * eta * omega), rel=1e-6)
    # never faster than the approach (bumpless); the overshoot cap holds
    assert entry_speed(e0, k, omega, eta, v_touch=0.3 * v, max_overshoot=10.0) == pytest.approx(0.3 * v)
    v_cap = entry_speed(6.0, k, omega, eta, v_touch=1.0, max_overshoot=0.25)
    assert overshoot(6.0, -k * v_cap, omega, eta) <= 0.25 + 1e-9
    assert overshoot(6.0, -k * (v_cap + 1e-4), omega, eta) > 0.25 or eta < 1.0


def test_touch_stiffness_from_a_noisy_ramp():
    rng = np.random.default_rng(3)
    for k, v in ((600.0, 0.02), (150.0, 0.02), (2000.0, 0.01)):
        est = TouchStiffness(0.2)
        for i in range(400):
            t = 0.002 * i
            f = k * v * max(t - 0.1, 0.0)  # touches at 0.1 s
            if f > 1.0:
                break
            est.observe(t, f + rng.normal(0.0, 0.02), v)
        assert est.estimate() == pytest.approx(k, rel=0.15)
    est = TouchStiffness(0.2)
    for i, f in enumerate((0.3, 0.5, 0.05, 0.04, 0.05, 0.3, 0.4)):
        est.observe(0.002 * i, f, 0.02)
    assert est.estimate() is None  # too few readings since the bounce


@pytest.mark.parametrize("k,ratio,v_approach", [(800.0, 1.0, 0.02), (800.0, 0.8, 0.02), (600.0, 1.25, 0.02),
                                                 (2000.0, 1.0, 0.01), (800.0, 1.0, 0.01)])
def test_rig_settle_energy(k, ratio, v_approach):
    """The true stiffness k, the controller scheduled on ratio*k: the settle's integral of e^2 is within
    20 % of the continuous loop's (omega sqrt(r), eta / sqrt(r), r = 1/ratio) from the least-error start
    2 eta omega e0 / k, or the approach speed where that is lower; at the floor e0^2/(4 eta omega) when the
    approach is fast enough. The peak stays within F_d + ENTRY_OVERSHOOT (+ one tick, the noise)."""
    rig = FaceRig(k=k, noise=0.02)
    ctrl = StrokeController(rig.stroke, rig.mission, config=PhaseConfig(approach_speed=v_approach))
    log = rig.run(ctrl, 12.0, k_scheduled=ratio * k)
    t, f, ph = log["t"], log["f"], log["phase"]
    t_c = next(e["t"] for e in ctrl.events if e["to"] == "SETTLE")
    e0 = ctrl.entry["e0"]
    m = rig.mission
    w, eta = m.natural_frequency, m.damping_ratio
    after = (t >= t_c) & ((ph == 1) | (ph == 2))  # contact to lift-off
    # the sweep's own error on the rig is ~0 (a flat face, a rigid tip): the settle's is all of it
    energy = float(np.sum((f[after] - 2.0) ** 2) * rig.dt)  # the true force (no sensor noise in it)
    v0 = min(v_approach, 2.0 * eta * w * e0 / k)
    r = 1.0 / ratio
    expected = settle_energy(e0, -k * v0, w * math.sqrt(r), eta / math.sqrt(r))
    assert energy == pytest.approx(expected, rel=0.2)
    if v0 < v_approach:
        assert energy == pytest.approx(e0 * e0 / (4 * eta * w), rel=0.2)
    assert np.max(f) < 2.0 + ENTRY_OVERSHOOT + 0.06
    assert ctrl.entry["k_touch"] == pytest.approx(k, rel=0.15)
    assert not np.any((ph == 1) & (f < 0.5))  # no loss in the settle
