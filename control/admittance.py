r"""Normal-axis force admittance (the paper's law, gains scheduled on ``k_eq``).

Sign convention (the whole package uses it):

* ``F_n`` [N] is the measured **compressive** normal force magnitude: positive
  when the pad presses on the face, 0 out of contact. (The paper's sensor
  reads −2 N in compression; we use the magnitude, so ``F_d = +2 N``.)
* ``v_n`` [m/s] is positive **toward the face**, i.e. along ``−n`` (the face's
  inward normal). With ``F_n = k_eq · x`` for a penetration ``x`` this gives
  ``ẋ = v_n``.

Law and gains:

.. math::
    M \dot v_n + B v_n = K_f (F_d - F_n), \qquad
    K_f = \frac{\omega_n^2 M}{k_{eq}}, \quad B = 2\eta\omega_n M

so that the force error ``e = F_d − F_n`` obeys ``ë + 2ηω_n ė + ω_n² e = 0``
whatever ``k_eq`` is. Discretisations at ``Δt = 1/admittance_rate``:

* ``"euler"`` (the paper's form, default)::

      v_n ← Δt K_f/M (F_d − F_n) + (1 − Δt B/M) v_n

* ``"zoh"``: the exact solution of the same ODE with the force error held over
  the tick::

      v_n ← e^{−BΔt/M} v_n + (K_f/B)(1 − e^{−BΔt/M}) (F_d − F_n)

Sampled closed loop: the force measured at tick ``k`` reflects the velocity
commanded up to tick ``k−1`` (``x_{k+1} = x_k + Δt v_k``). With the gains
scheduled on the true ``k_eq`` the loop polynomial

.. math::  z^2 - (2 - b - c) z + (1 - b), \qquad b = 2\eta\omega_n\Delta t,\ c = (\omega_n\Delta t)^2

(Euler) does not depend on ``k_eq`` at all: the discrete poles, hence the
step response, are the same from 10 to 2000 N/m. It is stable iff
``0 < b < 2`` and ``2b + c < 4`` (``ω_nΔt < 2√2 − 2 ≈ 0.83`` for ``η = 1``:
``ω_n < 414 rad/s`` at 500 Hz); ZOH (``b = 1 − e^{−2ηω_nΔt}``, ``c =
ω_nΔt·b/(2η)``) holds out to ``ω_nΔt ≈ 4.0`` for ``η = 1``. At the defaults (``ω_nΔt = 0.008``) Euler
shifts the equivalent continuous ``ω_n`` and ``η`` by about +0.4 % (the
double pole splits slightly), well inside ±5 %; ZOH matches the decay of the
velocity state exactly and lands within 0.01 % of both. A wrong ``k_eq`` (plant
``r·k_eq``) scales ``c`` by ``r``: the continuous loop then has
``ω_n√r`` and ``η/√r`` and the discrete loop stays stable up to
``r = (4 − 2b)/c`` (≈ 62 000 at the defaults); one extra tick of actuator
delay lowers that to ``r < b/c = 2η/(ω_nΔt)`` (= 250). See
:func:`closed_loop_poles`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control.errors import ControlError
from control.params import MissionParams

METHODS = ("euler", "zoh")


@dataclass(frozen=True)
class AdmittanceGains:
    """Scheduled gains for one stiffness."""

    K_f: float  # [m/s per N ... as kg/(s²)·(m/N)]: force gain, ω_n² M / k_eq
    B: float  # [N·s/m]: virtual damping, 2 η ω_n M
    M: float  # [kg]: virtual mass


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise ControlError(f"admittance method must be one of {METHODS}, got {method!r}")
    return method


def _step_coefficients(omega: float, eta: float, dt: float, method: str) -> tuple[float, float]:
    """``(b, c)`` of ``v ← (1 − b) v + c/(k_eq Δt) · e`` (dimensionless per tick)."""
    if method == "euler":
        return 2.0 * eta * omega * dt, (omega * dt) ** 2
    decay = math.exp(-2.0 * eta * omega * dt)
    return 1.0 - decay, omega * dt * (1.0 - decay) / (2.0 * eta)


def closed_loop_poles(
    omega: float,
    eta: float,
    dt: float,
    method: str = "euler",
    stiffness_ratio: float = 1.0,
    extra_delay_ticks: int = 0,
) -> np.ndarray:
    r"""Poles of the sampled admittance loop on a spring (``z`` plane).

    Plant: ``x_{k+1} = x_k + Δt v_{k−d}``, ``F_k = r k_eq x_k`` with the gains
    scheduled on ``k_eq`` (``r`` = ``stiffness_ratio``, ``d`` =
    ``extra_delay_ticks`` beyond the inherent one-sample delay).

    Returns:
        complex poles, shape ``(max(2, d + 1),)``; the loop is stable iff all ``|z| < 1``.
    """
    _check_method(method)
    if extra_delay_ticks < 0:
        raise ControlError(f"extra_delay_ticks must be >= 0, got {extra_delay_ticks}")
    b, c = _step_coefficients(omega, eta, dt, method)
    c *= stiffness_ratio
    # (z − 1)(z − 1 + b) z^d + c z = 0  (divided by z when d >= 1)
    quad = np.array([1.0, b - 2.0, 1.0 - b])
    if extra_delay_ticks == 0:
        poly = quad + np.array([0.0, c, 0.0])
    else:
        poly = np.concatenate([quad, np.zeros(extra_delay_ticks - 1)])
        poly[-1] += c
    return np.roots(poly)


def equivalent_continuous(poles: np.ndarray, dt: float) -> tuple[float, float]:
    """``(ω_n, η)`` of the two dominant discrete poles mapped by ``s = ln z / Δt``."""
    z = np.asarray(poles, dtype=complex)
    z = z[np.argsort(-np.abs(z))][:2]
    s = np.log(z) / dt
    omega = float(np.sqrt(np.real(s[0] * s[1])))
    eta = float(-np.real(s[0] + s[1]) / (2.0 * omega))
    return omega, eta


class NormalAdmittance:
    r"""Velocity admittance on the normal axis, one tick per force sample.

    Args:
        mission: ``admittance_rate`` [Hz], ``natural_frequency`` ω_n [rad/s],
            ``damping_ratio`` η, ``virtual_mass`` M [kg], ``force`` F_d [N].
        v_max: clamp on ``|v_n|`` [m/s]; the clamp acts on the state itself
            (no windup).
        method: ``"euler"`` (the paper's update) or ``"zoh"`` (exact).

    Raises:
        ControlError: when the sampled loop would be unstable at this rate, or a
            setting is not positive.
    """

    def __init__(self, mission: MissionParams, v_max: float = 0.1, method: str = "euler") -> None:
        self.method = _check_method(method)
        for name in ("admittance_rate", "natural_frequency", "damping_ratio", "virtual_mass"):
            v = getattr(mission, name)
            if not (math.isfinite(v) and v > 0):
                raise ControlError(f"mission.{name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(v_max) and v_max > 0):
            raise ControlError(f"v_max must be finite and > 0 [m/s], got {v_max!r}")
        self.dt = 1.0 / mission.admittance_rate  # [s]
        self.omega = mission.natural_frequency  # [rad/s]
        self.eta = mission.damping_ratio  # [1]
        self.M = mission.virtual_mass  # [kg]
        self.force_desired = mission.force  # [N]
        self.v_max = v_max  # [m/s]
        poles = closed_loop_poles(self.omega, self.eta, self.dt, method)
        if np.max(np.abs(poles)) >= 1.0:
            raise ControlError(
                f"admittance loop unstable with {method}: natural_frequency {self.omega} rad/s at "
                f"admittance_rate {mission.admittance_rate} Hz (omega*dt = {self.omega * self.dt:.3f}, "
                f"poles |z| = {np.abs(poles).round(4).tolist()}); raise admittance_rate or lower "
                "natural_frequency"
            )
        self._b, self._c = _step_coefficients(self.omega, self.eta, self.dt, method)
        self._v = 0.0  # [m/s] state: the normal velocity command

    @property
    def velocity(self) -> float:
        """Current normal velocity state ``v_n`` [m/s], positive toward the face."""
        return self._v

    def gains(self, k_eq: float) -> AdmittanceGains:
        """Scheduled ``K_f = ω_n² M / k_eq`` and ``B = 2 η ω_n M`` for stiffness ``k_eq`` [N/m]."""
        k_eq = self._check_stiffness(k_eq)
        return AdmittanceGains(
            K_f=self.omega**2 * self.M / k_eq, B=2.0 * self.eta * self.omega * self.M, M=self.M
        )

    def update(self, force: float, k_eq: float, force_desired: float | None = None) -> float:
        """One tick: new ``v_n`` [m/s] from the compressive force ``F_n`` [N] measured now.

        Args:
            force: measured compressive normal force ``F_n`` [N] (finite).
            k_eq: current task-space normal stiffness [N/m].
            force_desired: ``F_d`` [N]; defaults to ``mission.force``.
        """
        k_eq = self._check_stiffness(k_eq)
        if force is None or not math.isfinite(force):
            raise ControlError(f"force reading must be a finite number [N], got {force!r}")
        f_d = self.force_desired if force_desired is None else force_desired
        err = f_d - force  # [N]
        # (1 − b) v + c/(k Δt) e; for Euler c/(kΔt) = Δt K_f/M and b = Δt B/M
        v = (1.0 - self._b) * self._v + self._c / (k_eq * self.dt) * err
        self._v = min(max(v, -self.v_max), self.v_max)
        return self._v

    def take_achieved(self, v_achieved: float) -> None:
        """Anti-windup: set the state to the normal velocity the whole-body QP achieved [m/s].

        Call it after the solve when constraints clipped ``v_n``; the next
        :meth:`update` continues from what the tip really did.
        """
        if v_achieved is None or not math.isfinite(v_achieved):
            raise ControlError(f"achieved normal velocity must be finite [m/s], got {v_achieved!r}")
        self._v = min(max(float(v_achieved), -self.v_max), self.v_max)

    def reset(self, velocity: float = 0.0) -> None:
        """Restart from ``v_n = velocity`` [m/s] (bumpless switch from a constant-speed approach)."""
        self.take_achieved(velocity)

    @staticmethod
    def _check_stiffness(k_eq: float) -> float:
        if k_eq is None or not (math.isfinite(k_eq) and k_eq > 0):
            raise ControlError(f"k_eq must be finite and > 0 [N/m], got {k_eq!r}")
        return float(k_eq)
