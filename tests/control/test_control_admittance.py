"""Normal admittance: measured ω_n/η on a spring across k_eq, discrete stability, anti-windup."""

import math

import numpy as np
import pytest
from control_kit import SpringPlant, step_response

from control.admittance import METHODS, NormalAdmittance, closed_loop_poles, equivalent_continuous
from control.errors import ControlError
from control.identify import fit_second_order, log_decrement
from control.params import MissionParams

STIFFNESSES = (10.0, 30.0, 100.0, 300.0, 1000.0, 2000.0)  # [N/m]


def test_gains_follow_the_paper():
    m = MissionParams(natural_frequency=5.0, damping_ratio=0.7, virtual_mass=2.0)
    g = NormalAdmittance(m).gains(400.0)
    assert g.K_f == pytest.approx(25.0 * 2.0 / 400.0)
    assert g.B == pytest.approx(2 * 0.7 * 5.0 * 2.0)


def test_euler_update_is_the_papers_formula():
    m = MissionParams()
    adm = NormalAdmittance(m, method="euler")
    k, dt, v = 250.0, 1.0 / m.admittance_rate, 0.0
    g = adm.gains(k)
    rng = np.random.default_rng(0)
    for f in rng.uniform(0, 4, 50):
        v = dt * g.K_f / g.M * (m.force - f) + (1 - dt * g.B / g.M) * v
        assert adm.update(f, k) == pytest.approx(v, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", STIFFNESSES)
def test_critically_damped_step_matches_configuration(k, method):
    m = MissionParams(natural_frequency=4.0, damping_ratio=1.0)
    adm = NormalAdmittance(m, v_max=1.0, method=method)  # clamp out of the way (tested below)
    t, e = step_response(adm, k, f0=1.0, fd=2.0, duration=3.0)
    fit = fit_second_order(t, e)
    assert fit.omega == pytest.approx(4.0, rel=0.05)
    assert fit.eta == pytest.approx(1.0, rel=0.05)
    assert np.all(e > -1e-9)  # critically damped: no overshoot
    # the same as the (1 + ωt) e^{−ωt} curve of the continuous design
    np.testing.assert_allclose(e, (1 + 4.0 * t) * np.exp(-4.0 * t), atol=0.01)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", (10.0, 300.0, 2000.0))
def test_underdamped_step_log_decrement(k, method):
    m = MissionParams(natural_frequency=4.0, damping_ratio=0.5)
    adm = NormalAdmittance(m, v_max=1.0, method=method)
    t, e = step_response(adm, k, f0=1.5, fd=2.0, duration=4.0)
    omega, eta = log_decrement(t, e)
    assert omega == pytest.approx(4.0, rel=0.05)
    assert eta == pytest.approx(0.5, rel=0.05)
    fit = fit_second_order(t, e)
    assert (fit.omega, fit.eta) == pytest.approx((omega, eta), rel=0.01)


def test_noisy_force_still_gives_the_configured_dynamics():
    m = MissionParams(natural_frequency=4.0, damping_ratio=1.0)
    adm = NormalAdmittance(m, v_max=1.0)
    t, e = step_response(adm, 300.0, f0=0.0, fd=2.0, duration=3.0, noise=0.05, seed=7)
    fit = fit_second_order(t, e)
    assert fit.omega == pytest.approx(4.0, rel=0.05)
    assert fit.eta == pytest.approx(1.0, rel=0.05)
    assert fit.rms_residual == pytest.approx(0.05, rel=0.2)  # what is left is the sensor noise


def test_discrete_poles_do_not_depend_on_stiffness_and_match_simulation():
    dt = 0.002
    for method in METHODS:
        poles = closed_loop_poles(4.0, 0.5, dt, method)
        assert np.all(np.abs(poles) < 1)
        omega, eta = equivalent_continuous(poles, dt)
        assert (omega, eta) == pytest.approx((4.0, 0.5), rel=0.01)
        for k in STIFFNESSES:  # the AR(2) recurrence of the simulated error has exactly these poles
            t, e = step_response(
                NormalAdmittance(MissionParams(damping_ratio=0.5), v_max=1.0, method=method),
                k,
                f0=1.5,
                fd=2.0,
                duration=1.0,
            )
            A = np.stack([e[1:-1], e[:-2]], axis=1)
            (p1, p2), *_ = np.linalg.lstsq(A, e[2:], rcond=None)
            np.testing.assert_allclose(
                np.sort_complex(np.roots([1.0, -p1, -p2])), np.sort_complex(poles), atol=1e-6
            )


def test_instability_boundary_is_where_the_analysis_says():
    # η = 1 with Euler: unstable once 4ηωΔt + (ωΔt)² >= 4, i.e. ωΔt >= 2√2 − 2
    dt = 0.002
    w_lim = (2 * math.sqrt(2) - 2) / dt
    assert np.max(np.abs(closed_loop_poles(0.99 * w_lim, 1.0, dt))) < 1
    assert np.max(np.abs(closed_loop_poles(1.01 * w_lim, 1.0, dt))) > 1
    with pytest.raises(ControlError, match="unstable"):
        NormalAdmittance(MissionParams(natural_frequency=1.01 * w_lim))
    NormalAdmittance(MissionParams(natural_frequency=0.99 * w_lim))  # accepted
    # ZOH (velocity decay e^{−2ηωΔt} never flips sign) holds out to (1 − e^{−2x})(2 + x/2) = 4, x ≈ 4.003
    assert np.max(np.abs(closed_loop_poles(4.0 / dt, 1.0, dt, "zoh"))) < 1
    assert np.max(np.abs(closed_loop_poles(4.1 / dt, 1.0, dt, "zoh"))) > 1
    # stiffness mis-scheduled by r with one extra tick of delay: stable iff r < 2η/(ωΔt) = 250
    m = MissionParams()
    for r, stable in ((200.0, True), (300.0, False)):
        assert (
            np.max(np.abs(closed_loop_poles(4.0, 1.0, dt, stiffness_ratio=r, extra_delay_ticks=1))) < 1
        ) == stable
        t, e = step_response(
            NormalAdmittance(m, v_max=1e9),
            k=r * 10.0,
            k_scheduled=10.0,
            f0=1.0,
            fd=2.0,
            duration=4.0,
            extra_delay=1,
        )
        grows = np.max(np.abs(e[-200:])) > np.max(np.abs(e[:200]))
        assert grows != stable


def _stall_run(aw: bool, eta: float, k: float = 100.0):
    """Start pressing at 1 N, ask for 2 N; the WBC achieves nothing for 1 s (a constraint), then all."""
    adm = NormalAdmittance(MissionParams(damping_ratio=eta), v_max=1.0)
    plant = SpringPlant(k, x0=1.0 / k, dt=adm.dt)
    forces = []
    for i in range(int(6.0 / adm.dt)):
        f = plant.force()
        forces.append(f)
        v = adm.update(f, k, 2.0)
        achieved = plant.apply(0.0 if i * adm.dt < 1.0 else v)
        if aw:
            adm.take_achieved(achieved)
    return np.array(forces)


def test_anti_windup_keeps_overshoot_to_the_unclipped_step():
    nominal = 1.0 * np.exp(-np.pi * 0.5 / np.sqrt(1 - 0.25))  # [N] overshoot of a 1 N step at η = 0.5
    with_aw = _stall_run(True, 0.5).max() - 2.0
    without = _stall_run(False, 0.5).max() - 2.0
    assert with_aw == pytest.approx(nominal, abs=0.02)
    assert without > 1.5 * with_aw
    # critically damped: no overshoot after the stall with anti-windup
    assert _stall_run(True, 1.0).max() <= 2.0 + 1e-6


def test_velocity_clamp_and_input_checks():
    adm = NormalAdmittance(MissionParams(), v_max=0.02)
    for _ in range(2000):
        v = adm.update(0.0, 10.0)  # far from the face: it would accelerate to K_f F_d / B = 0.4 m/s
    assert v == pytest.approx(0.02)
    adm.take_achieved(-5.0)
    assert adm.velocity == pytest.approx(-0.02)
    for bad in (0.0, -1.0, np.nan, np.inf, None):
        with pytest.raises(ControlError):
            adm.update(1.0, bad)
    with pytest.raises(ControlError):
        adm.update(np.nan, 100.0)
    with pytest.raises(ControlError):
        NormalAdmittance(MissionParams(), method="tustin")


def test_mis_scheduled_stiffness_behaves_as_analysed():
    """Plant 1.5x stiffer than scheduled (a sim perturbation): ω_n√r, η/√r, as the poles say."""
    r, dt = 1.5, 0.002
    adm = NormalAdmittance(MissionParams(), v_max=1.0)
    t, e = step_response(adm, k=r * 400.0, k_scheduled=400.0, f0=1.0, fd=2.0, duration=3.0)
    fit = fit_second_order(t, e)
    omega, eta = equivalent_continuous(closed_loop_poles(4.0, 1.0, dt, stiffness_ratio=r), dt)
    assert (fit.omega, fit.eta) == pytest.approx((omega, eta), rel=0.01)
    assert (omega, eta) == pytest.approx((4.0 * math.sqrt(r), 1.0 / math.sqrt(r)), rel=0.02)
