r"""The boom's compliance identified from its gravity sag, seen by vision while the boom holds still.

Why: the control laws are scheduled on the lumped boom stiffnesses (``k_eq`` of the admittance, the
shear decoupling's ``C_nt``, the sag model that aims the pad). A boom softer than assumed sags more,
couples more friction into the normal force and tracks worse (issue 6: the keep-out mission at 1.2 m
reach with the boom at half its assumed stiffness, RMS 0.60 N). The in-air alignment before every
approach already holds the boom still and averages the vision estimate of the pad over a bending
period; the difference between that mean and the rigid forward kinematics of the encoders *is* the
boom's sag (odometry and encoders are exact, the base's tilt is not observed). Its ratio to the sag
the model predicts is the compliance scale ``s`` (``k_true = k_assumed / s``).

Estimator: weighted least squares of ``m_i = s u_i(s)`` over the looks ``i`` (``m_i`` the measured
sag (3,) [m], ``u_i(s) = p_i(s) / s`` the model's sag per unit scale at the current estimate, ``p_i``
the model's sag with the stiffnesses divided by ``s``), with a prior ``s ~ N(1, prior_sigma²)``:

.. math::  s = \frac{\sum_i w_i\, m_i \cdot u_i + w_0}{\sum_i w_i\, |u_i|^2 + w_0},
           \quad w_i = \frac{1}{\sigma_i^2 / N_i + \sigma_0^2}, \quad w_0 = \frac{1}{\sigma_s^2}

(``σ_i`` the larger of the vision noise assumed and the look's own frame scatter)

iterated a few times because the sag is not quite linear in the compliance (the deflected boom's own
weight moves). The gravity sag loads the pitch spring only (the yaw axis is vertical), so what is
observed is the pitch compliance; the scale is applied to both springs (they are the same boom tube
bending in two planes: an error in its bending stiffness ``EI`` scales both alike). Only the
estimator's arithmetic is here; the runner supplies the measurements and the model's prediction.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from control.errors import ControlError

#: model's sag [m] (3,) for a compliance scale [1]
SagPrediction = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class ComplianceGains:
    """Settings of :class:`ComplianceEstimator`.

    Attributes:
        prior_sigma: standard deviation of the prior on the scale around 1 [1].
        model_sigma: per-axis error of a look beyond the vision noise (unobserved base tilt, the
            sag model's own error) [m].
        min_scale, max_scale: the estimate is clamped to ``[min_scale, max_scale]`` [1].
        iterations: fixed-point iterations per update (the sag's nonlinearity) [1].
    """

    prior_sigma: float = 0.5
    model_sigma: float = 0.002
    min_scale: float = 0.25
    max_scale: float = 4.0
    iterations: int = 3

    def __post_init__(self) -> None:
        for name in ("prior_sigma", "model_sigma", "min_scale", "max_scale"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"compliance estimator {name} must be finite and > 0, got {v!r}")
        if not self.min_scale < 1.0 < self.max_scale:
            raise ControlError(
                "compliance estimator needs min_scale < 1 < max_scale, "
                f"got {self.min_scale}, {self.max_scale}"
            )
        if not (isinstance(self.iterations, int) and self.iterations >= 1):
            raise ControlError(
                f"compliance estimator iterations must be an int >= 1, got {self.iterations!r}"
            )


class ComplianceEstimator:
    """Boom compliance scale ``s`` from looks at the sagging boom (``s = 1``: as assumed).

    Each look's ``u_i`` is evaluated at the estimate while that look is added (iterated to a fixed
    point) and then kept in the running sums: O(1) per look, whatever the mission's length.

    Args:
        vision_noise: per-axis standard deviation of one vision estimate [m].
        gains: :class:`ComplianceGains`.
    """

    def __init__(self, vision_noise: float, gains: ComplianceGains | None = None) -> None:
        if not (math.isfinite(vision_noise) and vision_noise >= 0):
            raise ControlError(f"vision noise must be finite and >= 0 [m], got {vision_noise!r}")
        self.vision_noise = float(vision_noise)
        self.gains = gains or ComplianceGains()
        w0 = 1.0 / self.gains.prior_sigma**2
        self._num, self._den = w0, w0  # Σ w m·u + w_0, Σ w |u|² + w_0
        self.looks = 0
        self.scale = 1.0

    @property
    def sigma(self) -> float:
        """Standard deviation of the current estimate [1]."""
        return 1.0 / math.sqrt(self._den)

    def add(
        self, measured_sag: np.ndarray, predict: SagPrediction, frames: int, scatter: float | None = None
    ) -> float:
        """Add one look and return the updated scale.

        Args:
            measured_sag: mean vision position of the pad minus the rigid forward kinematics of the
                encoders (3,) [m].
            predict: the model's sag (3,) [m] at the look's joints for a compliance scale; a
                non-finite result (no equilibrium) makes the look count for nothing.
            frames: number of vision frames averaged (>= 1).
            scatter: the frames' own standard deviation per axis [m], if known: the look's noise is
                taken as the larger of it and the vision noise assumed (a camera noisier than its
                datasheet, or a swinging boom, must not make the estimate overconfident).

        Raises:
            ControlError: a non-finite measurement or fewer than one frame.
        """
        m = np.asarray(measured_sag, dtype=float).reshape(3)
        if not np.all(np.isfinite(m)):
            raise ControlError(f"measured sag must be finite, got {m.tolist()}")
        if frames < 1:
            raise ControlError(f"a look needs at least one vision frame, got {frames}")
        g = self.gains
        noise = self.vision_noise
        if scatter is not None and math.isfinite(scatter) and scatter > noise:
            noise = float(scatter)
        w = 1.0 / (noise**2 / frames + g.model_sigma**2)
        s, mu, uu = self.scale, 0.0, 0.0
        for _ in range(g.iterations):
            u = np.asarray(predict(s), dtype=float).reshape(3) / s
            if not np.all(np.isfinite(u)):
                return self.scale
            mu, uu = w * float(m @ u), w * float(u @ u)
            s_new = min(max((self._num + mu) / (self._den + uu), g.min_scale), g.max_scale)
            converged = abs(s_new - s) < 1e-6 * s
            s = s_new
            if converged:
                break
        self._num += mu
        self._den += uu
        self.looks += 1
        self.scale = s
        return s


__all__ = ["ComplianceEstimator", "ComplianceGains", "SagPrediction"]
