r"""Friction-to-normal decoupling: the servo follows the boom deflection the measured shear causes.

Why (issue 6, measured on the simulated keepout mission, 1.2 m reach, boom stiffness x0.5): the pad
sticks at the sweep start and the tangential servo winds the boom up. To move a *free* tip along the
face with the boom pitched ``θ`` at it, the resolved-rate map adds extension ``ė = v_t tan θ``; with the
pad pinned the pitch rotation goes into the spring but that extension pushes the pad into the face
(``k_ee`` per metre): the normal force rose from 2 N to 4.6 N in 1.1 s while the admittance, scheduled
on ``k_eq``, pulled back at only 8 mm/s; the break-away then needed ``μ_s · 4.6 N`` of shear, and when
the pad let go the tip sprang to the servo-side point the admittance had pulled 6 mm back: contact lost,
re-approach, stick again: a 3 s stick-slip cycle (RMS 1.19 N, peaks 5.1 N).

Law: the lumped compliances deflect the tip, along the inward normal, by ``−(C_nn F_n + C_nt f_t +
C_nl f_l)`` (``C = control.stiffness.task_compliance``, ``f_t, f_l`` the face's shear on the pad from the
wrist sensor). The admittance is scheduled on ``k_eq``, which models the ``C_nn`` part only. Moving
the servo along the inward normal by ``C_nt Δf_t + C_nl Δf_l`` cancels the rest:

.. math::  v_{n,ff} = \frac{d}{dt}\left(C_{nt} \bar f_t + C_{nl} \bar f_l\right)

(``f̄``: first-order low-pass of the noisy readings), so that ``F_n = k_eq (u − a)`` whatever the
friction does: stuck (the tangential wind-up becomes a pure rotation of the boom, no push), sliding (a
friction change no longer moves the normal force by ``k_eq C_nt Δf_t``) or breaking away.

Loop gain: the shear itself responds to the normal servo motion. With the pad pinned, feeding it back
is a loop of static gain ``G = C_nn k_ee`` (``= k_ee/k_x``, the ratio ``k_stuck/k_eq − 1``): 0.2–0.4 on
the 1.2 m boom, but 13–95 on the 3–8 m booms, where a sampled, filtered loop of that gain through
the boom's slow bending mode would ring or diverge. The compensation is therefore applied only where
``G <= max_loop_gain`` (``α = 1``, else ``α = 0``): on short stiff booms. (A scaled-down ``α =
max_loop_gain / G`` on the long booms was tried: at ``α G = 1`` the tilted-row sweep-start peak rose
from 0.71 N to 1.01 N, at 0.5 to 0.88 N; a small fraction of the decoupling buys nothing there.)

The gate is 2, not 1: on the 1.2 m boom ``G`` grows with the pitch along the stroke, and at a gate of 1
a boom softer than assumed (or identified as softer, :mod:`control.compliance`) crossed it mid-sweep;
the decoupling then switched off under a stuck pad and the stick-slip it had held back rang at the
boom's bending mode. Keep-out mission RMS per stroke at gates 1 / 2 / 3 / 5 (measured with the
identification in place, before the settle check read a low-passed force; timing-sensitive
figures), plant nominal, boom x0.5, boom and pad x0.5, all x1.5: 0.103 / 0.097 / 0.099 / 0.101 N,
0.224 / 0.190 / 0.193 / 0.195 N, 0.422 / 0.256 / 0.253 / 0.257 N, 0.143 / 0.133 / 0.134 / 0.131 N
(0.5: 0.404 N and 0.506 N in the two softer cases; off entirely: 0.122, 0.94, 0.457, 0.182 N). The
3-10 m booms (``G`` >= 13) are not affected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control.errors import ControlError
from control.stiffness import _inverse_stiffness, _task_compliance


@dataclass(frozen=True)
class ShearGains:
    """Settings of :class:`ShearCompensation`.

    Attributes:
        enabled: apply the compensation (``False``, the default: the feedforward is 0). Off since the
            bending observer's corrections (:mod:`control.stick`, :mod:`control.boom_damping`) took its
            place: with them the keep-out mission (1.2 m boom) tracks at 0.083 N RMS without it and
            0.086 N with it, and at 2 m, 0° pitch its differentiated shear noise raised a 0.6 m stroke
            from 0.2 to 0.44-0.51 N with 4 N peaks (issue 12).
        time_constant: low-pass time constant of the shear readings [s].
        max_loop_gain: the compensation acts where the static loop gain ``C_nn k_ee`` is at most this [1].
        max_speed: clamp of the feedforward normal speed [m/s].
        max_coupling: ... and where ``|C_nt|`` and ``|C_nl|`` are at most this [m/N]: the feedforward
            differentiates the noisy shear, and its noise is ``C_nt`` times about 2.4 N/s (the
            datasheet's 0.05 N through the 0.02 s low-pass, per tick); 0.003 m/N keeps it below
            7 mm/s (at 5 m and 0-10° pitch, ``C_nt`` 0.01-0.02 m/N, the clamped noise of 0.02 m/s
            pushed the pad off the face: 1-8 contact losses per 0.6 m stroke).
    """

    enabled: bool = False
    time_constant: float = 0.02
    max_loop_gain: float = 2.0
    max_speed: float = 0.02
    max_coupling: float = 0.003

    def __post_init__(self) -> None:
        for name in ("time_constant", "max_loop_gain", "max_speed", "max_coupling"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"shear compensation {name} must be finite and > 0, got {v!r}")


def compensation_scale(c_nn: float, k_pad: float, max_loop_gain: float) -> float:
    """``α`` [1]: 1 when the loop gain ``C_nn k_ee <= max_loop_gain`` (a rigid boom has 0), else 0.

    Args:
        c_nn: boom compliance along the normal [m/N] (>= 0).
        k_pad: pad contact stiffness ``k_ee`` [N/m] (> 0).
        max_loop_gain: largest loop gain allowed [1] (> 0).
    """
    if not (math.isfinite(c_nn) and c_nn >= 0):
        raise ControlError(f"C_nn must be finite and >= 0 [m/N], got {c_nn!r}")
    if not (math.isfinite(k_pad) and k_pad > 0):
        raise ControlError(f"k_pad must be finite and > 0 [N/m], got {k_pad!r}")
    return 1.0 if c_nn * k_pad <= max_loop_gain else 0.0


def shear_coupling(
    J_c: np.ndarray,
    k_yaw: float,
    k_pitch: float,
    R_WT: np.ndarray,
    k_pad: float,
    max_loop_gain: float,
    max_coupling: float = math.inf,
) -> tuple[float, float]:
    """``(α C_nt, α C_nl)`` [m/N] for :meth:`ShearCompensation.update`.

    Args:
        J_c: tip Jacobian w.r.t. (yaw, pitch) at the (estimated) deflected boom (3, 2) [m/rad].
        k_yaw: lumped yaw stiffness the controller assumes [N·m/rad].
        k_pitch: lumped pitch stiffness [N·m/rad].
        R_WT: task frame, columns ``(t, l, n)`` (``TaskFrame.R_WT``).
        k_pad: pad contact stiffness ``k_ee`` [N/m].
        max_loop_gain: :attr:`ShearGains.max_loop_gain` [1].
        max_coupling: :attr:`ShearGains.max_coupling` [m/N] (default: no limit).
    """
    return ShearCoupling(k_yaw, k_pitch, R_WT, k_pad, max_loop_gain, max_coupling)(J_c)


class ShearCoupling:
    """:func:`shear_coupling` of one task frame and fixed stiffnesses, as a function of ``J_c`` alone:
    the stiffnesses and the frame are checked once (the mission runner refreshes the coupling at 10 Hz
    along a stroke); each call makes the same operations as :func:`control.stiffness.task_compliance`.

    Args: those of :func:`shear_coupling` but ``J_c``.
    """

    def __init__(
        self,
        k_yaw: float,
        k_pitch: float,
        R_WT: np.ndarray,
        k_pad: float,
        max_loop_gain: float,
        max_coupling: float = math.inf,
    ) -> None:
        R = np.asarray(R_WT, dtype=float)
        if R.shape[-2:] != (3, 3):
            raise ControlError(f"R_WT must have shape (..., 3, 3), got {R.shape}")
        self._R, self._inv_k = R, _inverse_stiffness(k_yaw, k_pitch)
        self._k_pad, self._max_loop_gain, self._max_coupling = k_pad, max_loop_gain, max_coupling

    def __call__(self, J_c: np.ndarray) -> tuple[float, float]:
        """``(α C_nt, α C_nl)`` [m/N] at the tip Jacobian ``J_c`` (3, 2) [m/rad]."""
        J = np.asarray(J_c, dtype=float)
        if J.shape[-2:] != (3, 2):
            raise ControlError(f"J_c must have shape (..., 3, 2), got {J.shape}")
        C = _task_compliance(J, self._inv_k, self._R)
        alpha = compensation_scale(float(C[2, 2]), self._k_pad, self._max_loop_gain)
        c_nt, c_nl = float(C[2, 0]), float(C[2, 1])
        if max(abs(c_nt), abs(c_nl)) > self._max_coupling:
            alpha = 0.0
        return alpha * c_nt, alpha * c_nl


class ShearCompensation:
    r"""Normal feedforward ``v_{n,ff}`` [m/s] (toward the face) from the measured shear, one call per tick.

    Args:
        dt: tick [s].
        gains: :class:`ShearGains`.
    """

    def __init__(self, dt: float, gains: ShearGains | None = None) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ControlError(f"shear compensation dt must be finite and > 0, got {dt!r}")
        self.dt = float(dt)
        self.gains = gains or ShearGains()
        self._a = 1.0 - math.exp(-self.dt / self.gains.time_constant)  # low-pass weight per tick
        self.reset()

    def reset(self) -> None:
        """Forget the filter state (the next reading starts it: no step)."""
        self._f: tuple[float, float] | None = None  # [N] filtered (f_t, f_l)
        self.velocity = 0.0  # [m/s] last feedforward

    def update(self, shear: tuple[float, float] | None, coupling: tuple[float, float, float] | None) -> float:
        """This tick's feedforward [m/s].

        Args:
            shear: ``(f_t, f_l)`` the face's force on the pad along the stroke tangent and the lateral
                axis [N], or ``None`` (no fresh reading: the feedforward is 0, the filter holds).
            coupling: ``(α C_nt, α C_nl, ...)`` [m/N] (:func:`compensation_scale` applied), or ``None``.

        Returns:
            ``v_{n,ff}`` [m/s], positive toward the face, clamped to ``± max_speed``.
        """
        g = self.gains
        if not g.enabled or shear is None or coupling is None:
            self.velocity = 0.0
            return 0.0
        ft, fl = float(shear[0]), float(shear[1])
        c_t, c_l = float(coupling[0]), float(coupling[1])
        # a finite sum has finite terms (a sum that overflows falls through to the term-wise check)
        if not math.isfinite(ft + fl + c_t + c_l) and not all(map(math.isfinite, (ft, fl, c_t, c_l))):
            self.velocity = 0.0
            return 0.0
        if self._f is None:
            self._f = (ft, fl)
            self.velocity = 0.0
            return 0.0
        a, (pt, pl) = self._a, self._f
        self._f = (pt + a * (ft - pt), pl + a * (fl - pl))
        # the change of the filtered shear with the current coupling (a coupling refreshed at 10 Hz
        # while the shear is not zero must not step the servo)
        v = (c_t * (self._f[0] - pt) + c_l * (self._f[1] - pl)) / self.dt
        v = min(max(v, -g.max_speed), g.max_speed)
        self.velocity = v
        return v
