r"""The admittance's entry at first contact: the start speed that settles the force with the least error.

At contact the force error ``e = F_d − F`` is ``e₀ > 0`` (the contact is detected at
``contact_fraction · F_d``) and the admittance (:mod:`control.admittance`) makes it obey the mission's
dynamics ``ë + 2ηω ė + ω² e = 0`` (``ω`` = ``mission.natural_frequency``, ``η`` =
``mission.damping_ratio``: the user's choice, not ours to change). The one free quantity is the normal
speed ``v₀`` the admittance starts from, which sets ``ė₀ = −k v₀`` (``k`` the contact's stiffness along
the normal). The settle's share of the paper's "RMS after initial contact" is the integral

.. math::
    E = \int_0^\infty e^2\,dt = p_1 e_0^2 + 2 p_2 e_0 \dot e_0 + p_3 \dot e_0^2,\quad
    p_1 = \frac{\eta}{\omega} + \frac{1}{4\eta\omega},\
    p_2 = \frac{1}{2\omega^2},\ p_3 = \frac{1}{4\eta\omega^3}

(the Lyapunov equation of the loop with ``Q = diag(1, 0)``), smallest at ``ė₀ = −2ηω e₀``, i.e.

.. math::  v_0^* = 2\eta\omega\,e_0 / k, \qquad E_{min} = e_0^2 / (4\eta\omega).

At ``η = 1`` the error is then ``e₀ (1 − ωt) e^{−ωt}``: it crosses zero at ``1/ω`` and overshoots by
``e₀ e^{−2}`` (0.135 ``e₀``) at ``2/ω``. The pure exponential ``e₀ e^{−ωt}`` (``v₀ = ω e₀/k``, no
overshoot) has twice that energy, ``e₀²/(2ω)``, and a start from rest ``(η/ω + 1/(4ηω)) e₀²``, 2.5 times
it at ``η = 1``. Both ``v₀*`` and ``E_min`` depend only on the product ``ηω``, which a stiffness
``r k`` against the ``k`` the gains are scheduled on leaves unchanged (the loop has ``ω√r``, ``η/√r``):
what matters is the true ``k`` in ``v₀* = 2ηω e₀/k``, not the scheduled one.

**The floor this puts on the RMS after contact**: a stroke whose window (contact detection to lift-off)
lasts ``T`` cannot read below ``sqrt(E_min / T)`` even with a perfect sweep: 0.076 N on the benchtop
(``e₀`` 1.29 N, ``T`` 17.9 s, ``ω`` 4 rad/s), 0.08 N on a 15 s envelope cell.

**The contact's stiffness** is taken from the force's rise during the last readings of the approach,
at the constant approach speed (:class:`TouchStiffness`): the model's ``k_eq`` was 13 % above what the
benchtop's boom gave (708 against 614 N/m) and 5-12 % below at 1-2 m; the stroke controller holds it
between ``0.5 k_eq`` and the pad's ``k_ee`` and, without one (a contact detected at the knock of the
impact), enters at the no-overshoot speed ``ω e₀/k_eq`` instead.

:func:`entry_speed` is ``min(v_touch, v₀*, v_cap)``: never faster than the approach itself (a speed step up
is one the servos must follow from the impact on), and never with an overshoot above ``max_overshoot``
(at 10 N, ``e₀`` 7 N would overshoot by 0.95 N against the first touch's allowance of 0.5 N).
"""

from __future__ import annotations

import math

from control.errors import ControlError


def settle_energy(e0: float, edot0: float, omega: float, eta: float) -> float:
    """``∫₀^∞ e² dt`` [N² s] of ``ë + 2ηω ė + ω² e = 0`` from ``e(0) = e0`` [N], ``ė(0) = edot0`` [N/s]."""
    p1 = eta / omega + 1.0 / (4.0 * eta * omega)
    p2 = 1.0 / (2.0 * omega * omega)
    p3 = 1.0 / (4.0 * eta * omega**3)
    return p1 * e0 * e0 + 2.0 * p2 * e0 * edot0 + p3 * edot0 * edot0


def overshoot(e0: float, edot0: float, omega: float, eta: float) -> float:
    """How far the error of the same loop goes below zero [N] (``max(−e(t), 0)``, the force above ``F_d``)."""
    a, b = 2.0 * eta * omega, omega * omega
    disc = a * a / 4.0 - b
    if abs(disc) < 1e-12 * b:  # critically damped: e = (e0 + c t) e^{-ωt}, c = ė0 + ω e0
        c = edot0 + omega * e0
        if c >= 0.0:  # no zero crossing
            return 0.0
        t_min = 1.0 / omega - e0 / c
        return max(-(e0 + c * t_min) * math.exp(-omega * t_min), 0.0)
    if disc > 0.0:  # overdamped: e = A e^{s1 t} + B e^{s2 t}
        r = math.sqrt(disc)
        s1, s2 = -a / 2.0 + r, -a / 2.0 - r  # s1 the slow pole
        amp_b = (edot0 - s1 * e0) / (s2 - s1)
        amp_a = e0 - amp_b
        if amp_a >= 0.0:  # the slow mode keeps its sign: no crossing
            return 0.0
        # extremum where s1 A e^{s1 t} + s2 B e^{s2 t} = 0
        t_min = math.log(-(s2 * amp_b) / (s1 * amp_a)) / (s1 - s2)
        return max(-(amp_a * math.exp(s1 * t_min) + amp_b * math.exp(s2 * t_min)), 0.0)
    # underdamped: sample the response (it overshoots anyway)
    wd, sig = math.sqrt(-disc), a / 2.0
    cb = (edot0 + sig * e0) / wd
    worst = 0.0
    for i in range(1, 400):
        t = i * (2.0 * math.pi / wd) / 200.0
        worst = max(worst, -math.exp(-sig * t) * (e0 * math.cos(wd * t) + cb * math.sin(wd * t)))
    return worst


def entry_speed(
    e0: float,
    k: float,
    omega: float,
    eta: float,
    v_touch: float,
    max_overshoot: float,
) -> float:
    """The normal speed the admittance starts from at contact [m/s].

    Args:
        e0: force error at contact ``F_d − F`` [N] (``<= 0``: start from rest).
        k: the contact's stiffness along the normal [N/m].
        omega, eta: the mission's force dynamics [rad/s], [1].
        v_touch: the approach speed at contact [m/s] (the upper bound: bumpless).
        max_overshoot: the most the force may go above ``F_d`` [N].

    Returns:
        ``min(v_touch, 2ηω e0/k, v_cap)`` with ``v_cap`` the fastest start whose overshoot is
        ``max_overshoot`` (bisection on :func:`overshoot`).
    """
    if not (math.isfinite(k) and k > 0):
        raise ControlError(f"contact stiffness must be finite and > 0 [N/m], got {k!r}")
    if e0 <= 0.0:
        return 0.0
    v = min(max(v_touch, 0.0), 2.0 * eta * omega * e0 / k)
    if overshoot(e0, -k * v, omega, eta) <= max_overshoot:
        return v
    lo, hi = 0.0, v  # overshoot grows with the start speed
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if overshoot(e0, -k * mid, omega, eta) <= max_overshoot:
            lo = mid
        else:
            hi = mid
    return lo


class TouchStiffness:
    """The contact's normal stiffness from the force's rise during the approach [N/m].

    While approaching at a constant normal speed ``v`` the force rises at ``k v``: a least-squares line
    through the fresh readings since the force last rose above ``start`` (earlier ones are free flight
    and the knock of the first touch) gives ``k``; three readings in a row below ``start / 2`` (a bounce,
    not the sensor's noise) start it afresh.

    Args:
        start: the force above which readings count [N].
        min_samples: fewest readings for an estimate.
    """

    def __init__(self, start: float, min_samples: int = 6) -> None:
        self.start = float(start)
        self.min_samples = int(min_samples)
        self.reset()

    def reset(self) -> None:
        """Forget the readings (a new approach)."""
        self._n = 0
        self._st = self._sf = self._stt = self._stf = 0.0
        self._t0: float | None = None
        self._speed = 0.0
        self._speed_ok = True
        self._low = 0  # readings in a row below start / 2

    def observe(self, t: float, force: float, speed: float) -> None:
        """One fresh reading ``force`` [N] at ``t`` [s], approaching at ``speed`` [m/s]."""
        if self._t0 is None and force < self.start:
            return
        if force < 0.5 * self.start:  # back to free flight (a bounce) when it stays there: start again
            self._low += 1
            if self._low >= 3:
                self.reset()
            return
        self._low = 0
        if self._t0 is None:
            self._t0, self._speed = t, speed
        elif abs(speed - self._speed) > 0.05 * abs(self._speed):
            self._speed_ok = False  # the approach speed changed within the fit: no estimate
        x = t - self._t0
        self._n += 1
        self._st += x
        self._sf += force
        self._stt += x * x
        self._stf += x * force

    def estimate(self) -> float | None:
        """``k`` [N/m], or ``None`` (too few readings, a changing or zero speed, a force not rising)."""
        n = self._n
        if n < self.min_samples or not self._speed_ok or self._speed <= 0.0:
            return None
        den = n * self._stt - self._st * self._st
        if den <= 0.0:
            return None
        slope = (n * self._stf - self._st * self._sf) / den  # [N/s]
        return slope / self._speed if slope > 0.0 else None
