"""The boom observer and the bending damping against an independent model of a rod on a pivot spring.

Oracle: the lumped boom as the plant builds it (a rod ``ρ e`` at ``e/2`` plus a tip mass, on a passive
pitch spring behind a position servo), integrated here with scipy's adaptive RK45 from the rigid-body
equation ``I φ̈ = −k (φ − θ_s) − c (φ̇ − θ̇_s) − g cos φ (ρ e²/2 + m e) + e f_⊥``: not the observer's own
fixed-step implicit scheme. The observer sees only what the controller sees: the servo angle, the
force on the pad and (optionally) noisy, delayed pad positions.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from control.boom_damping import BoomDamping, DampingGains
from control.boom_observer import BoomObserver

RHO, M_TIP, G, K, ZETA = 0.25, 1.5, 1.62, 200.0, 0.05
DT = 0.002


def inertia(e):
    return RHO * e**3 / 3.0 + M_TIP * e * e


def truth(e, theta0, servo, force_perp, t_end, k=K):
    """Pitch plane only (yaw 0): boom angle φ(t), rate; ``servo(t)`` -> (θ_s, θ̇_s); ``force_perp(t)`` the
    force on the pad across the boom (along ∂p/∂θ / e) [N]."""
    i = inertia(e)
    c = 2.0 * ZETA * math.sqrt(k * i)
    w = 0.5 * RHO * e * e + M_TIP * e

    def rhs(t, y):
        phi, dphi = y
        th, dth = servo(t)
        return [dphi, (-k * (phi - th) - c * (dphi - dth) - G * math.cos(phi) * w + e * force_perp(t)) / i]

    th0 = phi0 = servo(0.0)[0]
    for _ in range(50):  # the static sag under gravity
        phi0 = th0 - G * math.cos(phi0) * w / k
    ts = np.arange(0.0, t_end, DT)
    sol = solve_ivp(rhs, (0.0, t_end), [phi0, 0.0], t_eval=ts, rtol=1e-9, atol=1e-12, max_step=DT)
    return ts, sol.y[0], sol.y[1]


def run_observer(e, ts, servo, force_perp, phi, vision=None):
    obs = BoomObserver((0.0, 0.0, 0.0), 0.0, K, K, RHO, M_TIP, G, damping_ratio=ZETA, dt=DT)
    th0 = servo(0.0)[0]
    obs.start(0.0, (0.0, th0, e), (0.0, phi[0] - th0))
    est, rate = [], []
    for k, t in enumerate(ts):
        th = servo(t)[0]
        if k:
            p = phi[k]
            # the force on the pad, site frame: across the boom in the pitch plane
            f = force_perp(t) * np.array([-math.sin(p), 0.0, math.cos(p)])
            obs.predict(t, (0.0, th, e), f)
            if vision is not None and k % 50 == 25:
                tc = ts[k - 25]  # captured 50 ms earlier
                pc = phi[k - 25]
                obs.correct(e * np.array([math.cos(pc), 0.0, math.sin(pc)]) + vision(), tc)
        est.append(th + obs.delta[1])
        rate.append(obs.boom_rate[1])
    return np.array(est), np.array(rate)


@pytest.mark.parametrize("e, theta0", [(1.2, 0.2), (5.0, 0.17), (9.0, 0.8)])
def test_observer_follows_a_swinging_boom_from_servo_and_force_alone(e, theta0):
    """A servo ramp and a friction-like force step set the boom swinging; no vision at all."""

    def servo(t):
        s = 0.02 * min(max(t - 0.5, 0.0), 2.0)  # [rad] ramp for 2 s
        return theta0 + s, (0.02 if 0.5 < t < 2.5 else 0.0)

    def force(t):
        return -0.6 if t > 1.0 else 0.0  # [N] the pad's friction appears

    ts, phi, dphi = truth(e, theta0, servo, force, 8.0)
    est, rate = run_observer(e, ts, servo, force, phi)
    swing = np.ptp(dphi)
    assert np.max(np.abs(est - phi)) < 0.01 * np.ptp(phi) + 2e-4  # [rad]
    assert np.max(np.abs(rate - dphi)) < 0.03 * swing


def test_vision_corrections_reduce_a_wrong_stiffness_and_stay_quiet_on_a_short_boom():
    """The observer believes k = 200 but the boom has 170 (15 % off): the frames pull the deflection back
    part of the way (the model's spring pulls against them; the in-air identification is what fixes a
    wrong stiffness). On a 1.2 m boom a 5 mm frame is 4 mrad of angle: the corrections are weighted down
    so that the estimate does not become noisier than the prediction alone."""
    rng = np.random.default_rng(1)
    e, theta0 = 6.0, 0.3

    def servo(t):
        return theta0, 0.0

    def force(t):
        return 0.0

    ts, phi, _ = truth(e, theta0, servo, force, 20.0, k=170.0)
    est_open, _ = run_observer(e, ts, servo, force, phi)
    est_vis, _ = run_observer(e, ts, servo, force, phi, vision=lambda: rng.normal(0.0, 0.005, 3))
    err_open, err_vis = abs(est_open[-1] - phi[-1]), abs(est_vis[-1] - phi[-1])
    assert err_open > 0.005  # the wrong spring: 15 % of the sag
    assert err_vis < 0.8 * err_open
    # short boom: the same corrections on true parameters must not add noise beyond 1 mrad
    e, theta0 = 1.2, 0.2
    ts, phi, _ = truth(e, theta0, servo, force, 10.0)
    est_vis, _ = run_observer(e, ts, servo, force, phi, vision=lambda: rng.normal(0.0, 0.005, 3))
    assert np.max(np.abs(est_vis - phi)) < 1e-3


def test_damping_adds_the_asked_damping_ratio_to_the_free_mode():
    """Free decay of the rod on its spring, the servo moved by the damping law: the decay rate of the
    swing's envelope gives the damping ratio (log decrement), ``ζ + ζ_a`` within 20 %."""
    for e, zeta_a in ((1.2, 0.3), (5.0, 0.3), (9.0, 0.2)):
        i = inertia(e)
        c = 2.0 * ZETA * math.sqrt(K * i)
        w = math.sqrt(K / i)
        damp = BoomDamping(DampingGains(zeta=zeta_a, max_rate=10.0, leak_periods=1e6))
        phi, dphi, th = 0.01, 0.0, 0.0
        hist = []
        for _ in range(int(4 * 2 * math.pi / w / DT)):
            dyn = (phi - th) - 0.0  # no external torque: the whole deflection is dynamic
            _, rate = damp.update(DT, (0.0, dyn), (w, w))
            acc = (-K * (phi - th) - c * (dphi - rate)) / i
            dphi += acc * DT
            phi += dphi * DT
            th += rate * DT
            hist.append(phi - th)
        hist = np.array(hist)
        a = np.abs(hist)
        peaks = [a[k] for k in range(1, len(a) - 1) if a[k] >= a[k - 1] and a[k] >= a[k + 1] and a[k] > 1e-9]
        assert len(peaks) >= 2
        # successive extremes are half a period apart: ratio exp(-pi zeta/sqrt(1-zeta^2))
        r = peaks[1] / peaks[0]
        zeta = -math.log(r) / math.sqrt(math.pi**2 + math.log(r) ** 2)
        assert zeta == pytest.approx(ZETA + zeta_a, rel=0.2), (e, zeta)


def test_damping_is_silent_in_slow_contact_and_its_offset_stays_bounded_under_a_bias():
    damp = BoomDamping(DampingGains(zeta=0.5, leak_periods=3.0))
    w = 2.0
    assert damp.update(DT, (0.0, 0.0), (w, w)) == (0.0, 0.0)
    # a model error leaves 2 mrad of apparent dynamic deflection for ever: the offset winds to at most
    # 2 zeta leak_periods times that (a bounded servo offset, not a drift)
    for _ in range(int(60 / DT)):
        damp.update(DT, (0.0, 0.002), (w, w))
    assert 0.0 < damp.offset[1] <= 2 * 0.5 * 3.0 * 0.002 * 1.001
    assert BoomDamping(DampingGains(enabled=False)).update(DT, (1, 1), (w, w)) == (0, 0)
