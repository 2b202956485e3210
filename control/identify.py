r"""Measure ``ω_n`` and ``η`` of a recorded second-order response (force-error steps).

Two independent estimators that only look at the samples ``(t, e)``:

* :func:`fit_second_order`: least squares fit of the free response of
  ``ë + 2ηω ė + ω² e = 0`` (any damping). For a trial ``(ω, η)`` the response
  is a linear combination of two modes, ``e^{−ηωt} C(t)`` and
  ``e^{−ηωt} S(t)`` with ``(C, S) = (cos ω_d t, sin ω_d t / ω_d)`` below
  critical damping, ``(1, t)`` at ``η = 1`` (the ``(1 + ωt) e^{−ωt}`` family)
  and ``(cosh βt, sinh βt / β)`` above; the two amplitudes are solved
  linearly (variable projection) and ``(ln ω, η)`` by a zooming grid search.
* :func:`log_decrement`: successive extrema of an underdamped response
  (peak ratio and spacing, sub-sample parabolic peaks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from control.errors import ControlError


@dataclass(frozen=True)
class SecondOrderFit:
    """Result of :func:`fit_second_order`."""

    omega: float  # [rad/s]
    eta: float  # [1]
    rms_residual: float  # same unit as the fitted signal


def _modes(t: np.ndarray, omega: float, eta: float) -> np.ndarray:
    sigma = eta * omega
    q = omega * omega * (1.0 - eta * eta)  # ω_d² (negative above critical damping)
    decay = np.exp(-sigma * t)
    if abs(q) < 1e-12 * omega * omega:
        c, s = np.ones_like(t), t
    elif q > 0:
        wd = np.sqrt(q)
        c, s = np.cos(wd * t), np.sin(wd * t) / wd
    else:
        beta = np.sqrt(-q)
        # cosh/sinh times the decay, written with decaying exponentials only (no overflow)
        ep, em = np.exp((beta - sigma) * t), np.exp(-(beta + sigma) * t)
        return np.stack([0.5 * (ep + em), 0.5 * (ep - em) / beta], axis=1)
    return np.stack([decay * c, decay * s], axis=1)


def _residual(t: np.ndarray, e: np.ndarray, omega: float, eta: float) -> float:
    A = _modes(t, omega, eta)
    coef, *_ = np.linalg.lstsq(A, e, rcond=None)
    r = e - A @ coef
    return float(r @ r)


def _check(t: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    if t.ndim != 1 or t.shape != e.shape or t.size < 10:
        raise ControlError(f"need two 1-D arrays of equal length >= 10, got {t.shape} and {e.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(e))):
        raise ControlError("response samples must be finite")
    if np.any(np.diff(t) <= 0):
        raise ControlError("time stamps must increase strictly")
    return t - t[0], e


def fit_second_order(
    t: np.ndarray,
    e: np.ndarray,
    omega_range: tuple[float, float] = (0.05, 500.0),
    eta_range: tuple[float, float] = (0.05, 3.0),
) -> SecondOrderFit:
    """Fit ``(ω_n, η)`` of a free second-order response sampled at times ``t`` [s].

    Args:
        t: sample times [s], strictly increasing (the fit starts at ``t[0]``).
        e: the response (e.g. force error [N]), decaying to 0.
        omega_range: search interval for ω_n [rad/s].
        eta_range: search interval for η.

    Returns:
        the best fit and its RMS residual.
    """
    t, e = _check(t, e)
    lo = np.array([np.log(omega_range[0]), eta_range[0]])
    hi = np.array([np.log(omega_range[1]), eta_range[1]])
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    best = (np.inf, centre)
    for _ in range(16):
        g0 = np.linspace(max(lo[0], centre[0] - half[0]), min(hi[0], centre[0] + half[0]), 11)
        g1 = np.linspace(max(lo[1], centre[1] - half[1]), min(hi[1], centre[1] + half[1]), 11)
        for a in g0:
            for b in g1:
                r = _residual(t, e, float(np.exp(a)), float(b))
                if r < best[0]:
                    best = (r, np.array([a, b]))
        centre = best[1]
        half = half * 0.4
    omega, eta = float(np.exp(best[1][0])), float(best[1][1])
    return SecondOrderFit(omega=omega, eta=eta, rms_residual=float(np.sqrt(best[0] / e.size)))


def log_decrement(t: np.ndarray, e: np.ndarray, max_extrema: int = 4) -> tuple[float, float]:
    """``(ω_n, η)`` of an underdamped free response from its successive extrema.

    Consecutive extrema of ``e`` are half a damped period apart and shrink by
    ``exp(π η / √(1 − η²))``. The first ``max_extrema`` extrema after ``t[0]``
    that stand clear of the noise are used (parabolic sub-sample peaks).

    Raises:
        ControlError: fewer than two extrema (overdamped or too short a record).
    """
    t, e = _check(t, e)
    d = np.diff(e)
    idx = np.nonzero(np.sign(d[1:]) != np.sign(d[:-1]))[0] + 1  # interior extrema
    peaks_t, peaks_v = [], []
    floor = 1e-3 * np.max(np.abs(e))
    for i in idx:
        y0, y1, y2 = e[i - 1], e[i], e[i + 1]
        den = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        if abs(y1) < floor:
            break
        h = t[i + 1] - t[i]
        peaks_t.append(t[i] + shift * h)
        peaks_v.append(abs(y1 - 0.25 * (y0 - y2) * shift))
        if len(peaks_t) >= max_extrema:
            break
    if len(peaks_t) < 2:
        raise ControlError("log_decrement needs at least two extrema (is the response underdamped?)")
    half_period = float(np.mean(np.diff(peaks_t)))  # [s]
    delta = float(np.mean(np.log(np.array(peaks_v[:-1]) / np.array(peaks_v[1:]))))  # per half period
    eta = delta / np.sqrt(np.pi**2 + delta**2)
    omega_d = np.pi / half_period
    return float(omega_d / np.sqrt(1.0 - eta**2)), float(eta)
