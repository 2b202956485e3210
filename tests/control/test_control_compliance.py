"""Boom compliance identification from looks at the sag (control.compliance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control.compliance import ComplianceEstimator, ComplianceGains
from control.errors import ControlError
from wbc.deflection import deflect, deflected_q
from wbc.kinematics import forward
from wbc.params import RobotParams


def _linear(sag: np.ndarray):
    """A model whose sag is exactly proportional to the compliance scale."""
    return lambda s: s * sag


def test_noise_free_looks_recover_the_scale():
    est = ComplianceEstimator(vision_noise=0.0, gains=ComplianceGains(model_sigma=1e-4))
    sag = np.array([0.0, 0.0, -0.05])
    for _ in range(3):
        s = est.add(2.0 * sag, _linear(sag), frames=10)
    assert s == pytest.approx(2.0, rel=1e-3)
    assert est.looks == 3


def test_noisy_looks_converge_within_their_standard_deviation():
    rng = np.random.default_rng(1)
    noise = 0.005
    est = ComplianceEstimator(vision_noise=noise)
    sag = np.array([0.01, 0.0, -0.04])
    for _ in range(20):
        measured = 0.6 * sag + rng.normal(0.0, noise, (10, 3)).mean(axis=0)
        est.add(measured, _linear(sag), frames=10)
    assert abs(est.scale - 0.6) < 3.0 * est.sigma
    assert est.sigma < 0.05  # twenty looks at 4 cm of sag pin it down


def test_a_look_without_sag_leaves_the_prior():
    """A level boom with no sag to see (tiny prediction) carries almost no information."""
    est = ComplianceEstimator(vision_noise=0.005)
    est.add(np.array([0.0, 0.0, -0.004]), _linear(np.array([0.0, 0.0, -1e-5])), frames=10)
    assert est.scale == pytest.approx(1.0, abs=0.01)
    assert est.sigma == pytest.approx(0.5, rel=0.01)


def test_the_estimate_is_clamped():
    est = ComplianceEstimator(vision_noise=0.0, gains=ComplianceGains(model_sigma=1e-4, max_scale=4.0))
    sag = np.array([0.0, 0.0, -0.01])
    est.add(100.0 * sag, _linear(sag), frames=10)
    assert est.scale == 4.0


def test_a_model_without_equilibrium_makes_the_look_count_for_nothing():
    est = ComplianceEstimator(vision_noise=0.005)
    est.add(np.array([0.0, 0.0, -0.1]), lambda s: np.full(3, math.nan), frames=10)
    assert est.scale == 1.0 and est.looks == 0


def test_bad_inputs_are_refused():
    est = ComplianceEstimator(vision_noise=0.005)
    with pytest.raises(ControlError, match="finite"):
        est.add(np.array([math.nan, 0.0, 0.0]), _linear(np.ones(3)), frames=10)
    with pytest.raises(ControlError, match="frame"):
        est.add(np.zeros(3), _linear(np.ones(3)), frames=0)
    with pytest.raises(ControlError, match="vision noise"):
        ComplianceEstimator(vision_noise=-1.0)
    with pytest.raises(ControlError, match="min_scale < 1 < max_scale"):
        ComplianceGains(min_scale=1.5)


def test_the_nonlinear_boom_statics_are_identified():
    """The real sag model (deflected boom's own weight) at 8 m, plant boom at half the stiffness."""
    robot = RobotParams()
    g = 1.62
    base = np.zeros(3)
    q = np.array([0.0, 0.3, 8.0])
    rigid = forward(base, q, robot)

    def sag(scale: float) -> np.ndarray:
        k_y, k_p = robot.yaw_stiffness / scale, robot.pitch_stiffness / scale
        r = RobotParams(yaw_stiffness=k_y, pitch_stiffness=k_p)
        d = deflect(0.0, q, np.zeros(3), r, g)
        assert d.converged
        return forward(base, deflected_q(q, d), robot) - rigid

    measured = sag(2.0)  # what the half-stiffness plant shows, noise-free
    assert np.linalg.norm(measured) > 0.2  # a large, nonlinear sag
    est = ComplianceEstimator(vision_noise=0.0, gains=ComplianceGains(model_sigma=1e-4, iterations=6))
    assert est.add(measured, sag, frames=10) == pytest.approx(2.0, rel=0.01)


def test_a_look_noisier_than_assumed_counts_for_less():
    """The frames' own scatter, when above the assumed vision noise, sets the look's weight."""
    sag = np.array([0.0, 0.0, -0.02])
    calm = ComplianceEstimator(vision_noise=0.005)
    calm.add(0.5 * sag, _linear(sag), frames=10, scatter=0.004)  # below the assumed noise: ignored
    noisy = ComplianceEstimator(vision_noise=0.005)
    noisy.add(0.5 * sag, _linear(sag), frames=10, scatter=0.02)
    plain = ComplianceEstimator(vision_noise=0.005)
    plain.add(0.5 * sag, _linear(sag), frames=10)
    assert calm.sigma == pytest.approx(plain.sigma) and calm.scale == pytest.approx(plain.scale)
    assert noisy.sigma > 2.0 * plain.sigma
    assert abs(noisy.scale - 1.0) < abs(plain.scale - 1.0)  # pulled less far from the prior
