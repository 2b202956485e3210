r"""Dynamic observer of the boom's bending: the lumped springs' deflections and rates at the control rate.

The boom is the lumped model the controller assumes (:mod:`control.stiffness`): a rod of ``ρ e`` at
``e/2`` and the tip mass at ``e``, pivoting about the yaw and pitch servos through passive springs
``k_yaw``, ``k_pitch`` with structural damping ``ζ`` (of critical, for the boom's inertia). Per axis
``i`` the spring deflection ``δ_i`` (boom angle = servo angle + ``δ_i``) obeys

.. math::
    I_i (\ddot\theta_{s,i} + \ddot\delta_i) = -k_i \delta_i - c_i \dot\delta_i + \tau_i, \qquad
    \tau = J_c^\top f + \tau_g

with ``I_pitch = ρe³/3 + m_t e²``, ``I_yaw = I_pitch cos²θ``, ``J_c`` the tip Jacobian w.r.t. the boom
angles at the deflected configuration, ``f`` the face's force on the pad (the wrist sensor, 500 Hz),
``τ_g = −g cos θ (ρ e²/2 + m_t e)`` on pitch, and ``θ̈_s`` the servos' acceleration (second difference
of the encoders). Everything on the right is measured or known, so the prediction runs open loop at
the control rate; the vision frames (10 Hz, delayed) correct the slow drift of the model errors: the
pad position predicted at each frame's *capture* time (a short history is kept) is compared with the
frame, the difference is projected on the two bending directions and a fraction of it corrects the
deflections and their rates. A constant model error (a spring off) is only partly taken out: the
model's spring pulls the corrections back (a 15 % stiffness error leaves two thirds of its sag error;
the compliance identification of the in-air looks is what fixes the stiffness). A torque-bias state
that learnt it from the frames was tried: it rang the observer's slow mode in contact and on the
approach (9-9.6 m: 5-17 contact losses per stroke).

Why (issue 12): on a 5-10 m boom the first bending mode (0.9-2 rad/s) is below the admittance's
``ω_n`` and the vision loop's reach; a stick-slip or a sweep ramp sets it ringing with 5 % damping,
and the force follows it through the contact. The observer gives the damping law
(:mod:`control.boom_damping`) the deflection rates it needs, without the vision's latency and noise.
"""

from __future__ import annotations

import math
from collections import deque

from control.errors import ControlError

#: vision corrections per frame, of the deflection and its rate [1], [1/s], for a frame whose angular
#: noise (vision noise over the extension) is at most CORRECTION_NOISE; a noisier frame (a short boom)
#: gets them scaled by (CORRECTION_NOISE / noise)²: on the 1.2 m boom a 5 mm frame is 4 mrad of angle,
#: far more than the open-loop prediction's error, and the full gains made the rate estimate noise
CORRECTION_GAINS = (0.15, 0.3)
CORRECTION_NOISE = 0.5e-3  # [rad]
#: predictions kept for the delayed vision frames [s]
HISTORY = 0.5


class BoomObserver:
    """Deflections ``δ = (δ_yaw, δ_pitch)`` [rad] and rates of the lumped boom springs.

    Args:
        pivot: the boom pivot in the site frame (3,) [m] (the base holds still during a stroke).
        base_yaw: base heading [rad].
        k_yaw: yaw spring the controller assumes (nominal or identified) [N·m/rad].
        k_pitch: pitch spring [N·m/rad].
        linear_density: deployed boom mass per metre [kg/m].
        tip_mass: wrist, sensor and pad [kg].
        gravity: [m/s²].
        damping_ratio: structural damping of the springs the controller assumes [1].
        dt: control tick [s].
        vision_noise: the tip estimate's noise the controller assumes [m] (weights the corrections).
    """

    def __init__(
        self,
        pivot,
        base_yaw: float,
        k_yaw: float,
        k_pitch: float,
        linear_density: float,
        tip_mass: float,
        gravity: float,
        damping_ratio: float = 0.05,
        dt: float = 0.002,
        vision_noise: float = 0.005,
    ) -> None:
        for name, v in (("k_yaw", k_yaw), ("k_pitch", k_pitch), ("dt", dt)):
            if not (math.isfinite(v) and v > 0):
                raise ControlError(f"boom observer {name} must be finite and > 0, got {v!r}")
        px, py, pz = (float(v) for v in pivot)
        self.pivot = (px, py, pz)
        self.base_yaw = float(base_yaw)
        self.k = (float(k_yaw), float(k_pitch))
        self.rho, self.m_tip, self.g = float(linear_density), float(tip_mass), float(gravity)
        self.zeta, self.dt = float(damping_ratio), float(dt)
        self.vision_noise = float(vision_noise)
        self.delta = [0.0, 0.0]  # [rad]
        self.rate = [0.0, 0.0]  # [rad/s]
        self._q: tuple[float, float, float] | None = None  # last encoder reading
        self._qd = (0.0, 0.0)  # [rad/s] last servo rates (yaw, pitch)
        self._ed = 0.0  # [m/s] last extension rate
        self._f = (0.0, 0.0, 0.0)  # [N] last force reading (held through dropouts)
        self._hist: deque = deque()  # (t, tip x, y, z)
        self._tau = (0.0, 0.0)  # [N·m] the last external torques (contact and gravity)
        self.t: float | None = None

    @property
    def boom_rate(self) -> tuple[float, float]:
        """The boom's angular rates ``(ψ̇, θ̇)`` [rad/s]: the servos' (encoders) plus the deflections'."""
        return self._qd[0] + self.rate[0], self._qd[1] + self.rate[1]

    def axis(self) -> tuple[float, float, float]:
        """The deflected boom's unit axis (pivot to pad, site frame)."""
        q = self._q
        psi, th = self.base_yaw + q[0] + self.delta[0], q[1] + self.delta[1]
        ct = math.cos(th)
        return ct * math.cos(psi), ct * math.sin(psi), math.sin(th)

    def tip_velocity(self) -> tuple[float, float, float]:
        """The pad's velocity [m/s] (site frame): the servos' rates, the extension's and the bending's."""
        (a0, a1, a2), (b0, b1, b2) = self.jacobian()
        wy, wp = self.boom_rate
        q = self._q
        psi, th = self.base_yaw + q[0] + self.delta[0], q[1] + self.delta[1]
        ct, ed = math.cos(th), self._ed
        return (
            wy * a0 + wp * b0 + ed * ct * math.cos(psi),
            wy * a1 + wp * b1 + ed * ct * math.sin(psi),
            wy * a2 + wp * b2 + ed * math.sin(th),
        )

    def dynamic_deflection(self) -> tuple[float, float]:
        """``δ − τ/k`` [rad]: the deflections less their static share for the measured loads (contact and
        gravity): the part the boom's inertia holds, ``−(I φ̈ + c δ̇)/k`` (0 at rest, and in slow contact)."""
        return self.delta[0] - self._tau[0] / self.k[0], self.delta[1] - self._tau[1] / self.k[1]

    def inertia(self) -> tuple[float, float]:
        """``(I_yaw, I_pitch)`` [kg·m²] of the boom about the pivot at the current extension and pitch."""
        q = self._q
        e, ct = q[2], math.cos(q[1] + self.delta[1])
        i_p = self.rho * e**3 / 3.0 + self.m_tip * e * e + 1e-6
        return i_p * ct * ct + 1e-6, i_p

    # -- geometry ------------------------------------------------------------------
    def tip(self, q=None) -> tuple[float, float, float]:
        """Pad position [m] at servo joints ``q`` (default: the last) with the estimated deflection."""
        q = self._q if q is None else q
        psi = self.base_yaw + q[0] + self.delta[0]
        th, e = q[1] + self.delta[1], q[2]
        ct = math.cos(th)
        px, py, pz = self.pivot
        return px + e * ct * math.cos(psi), py + e * ct * math.sin(psi), pz + e * math.sin(th)

    def jacobian(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Columns ``∂p/∂ψ``, ``∂p/∂θ`` [m/rad] of the pad at the deflected boom (site frame)."""
        q = self._q
        psi = self.base_yaw + q[0] + self.delta[0]
        th, e = q[1] + self.delta[1], q[2]
        cp, sp, ct, st = math.cos(psi), math.sin(psi), math.cos(th), math.sin(th)
        return (-e * ct * sp, e * ct * cp, 0.0), (-e * st * cp, -e * st * sp, e * ct)

    # -- estimation ------------------------------------------------------------------
    def start(self, t: float, q, delta=(0.0, 0.0)) -> None:
        """Start from encoders ``q`` at rest with static deflection ``delta`` [rad] (e.g. the sag model's)."""
        self.t = float(t)
        self._q = (float(q[0]), float(q[1]), float(q[2]))
        self._qd = (0.0, 0.0)
        self.delta = [float(delta[0]), float(delta[1])]
        self.rate = [0.0, 0.0]
        self._hist.clear()
        # at rest in the air: the springs carry gravity (and whatever the given deflection holds)
        self._tau = (self.k[0] * self.delta[0], self.k[1] * self.delta[1])

    def predict(self, t: float, q, force=None) -> None:
        """One control tick: encoders ``q`` [rad, rad, m] and the face's force on the pad ``force``
        (site frame (3,) [N], ``None`` in a dropout: the last reading is held)."""
        if self.t is None:
            self.start(t, q)
            return
        dt = t - self.t
        if not dt > 0:
            return
        q0, q1, q2 = float(q[0]), float(q[1]), float(q[2])
        p0, p1, _ = self._q
        qd0, qd1 = (q0 - p0) / dt, (q1 - p1) / dt
        self._ed = (q2 - self._q[2]) / dt
        a0, a1 = (qd0 - self._qd[0]) / dt, (qd1 - self._qd[1]) / dt
        self._q, self._qd, self.t = (q0, q1, q2), (qd0, qd1), float(t)
        if force is not None:
            fx, fy, fz = (float(v) for v in force)
            if math.isfinite(fx + fy + fz):
                self._f = (fx, fy, fz)
        fx, fy, fz = self._f
        (jy0, jy1, jy2), (jp0, jp1, jp2) = self.jacobian()
        e, th = q2, q1 + self.delta[1]
        ct = math.cos(th)
        i_p = self.rho * e**3 / 3.0 + self.m_tip * e * e + 1e-6
        i_y = i_p * ct * ct + 1e-6
        tau_y = jy0 * fx + jy1 * fy + jy2 * fz
        tau_p = jp0 * fx + jp1 * fy + jp2 * fz - self.g * ct * (0.5 * self.rho * e * e + self.m_tip * e)
        self._tau = (tau_y, tau_p)
        for i, (inertia, tau, acc) in enumerate(((i_y, tau_y, a0), (i_p, tau_p, a1))):
            k = self.k[i]
            c = 2.0 * self.zeta * math.sqrt(k * inertia)
            # symplectic Euler (no numerical damping of the mode; stable for ω_b Δt < 2, 0.13 for a
            # 0.3 m boom at 500 Hz), the structural damping implicit
            r = (self.rate[i] + dt * ((tau - k * self.delta[i]) / inertia - acc)) / (1.0 + dt * c / inertia)
            self.rate[i] = r
            self.delta[i] += dt * r
        x, y, z = self.tip()
        hist = self._hist
        hist.append((self.t, x, y, z))
        while hist and hist[0][0] < self.t - HISTORY:
            hist.popleft()

    def correct(self, tip, capture_time: float) -> None:
        """A vision frame of the pad (3,) [m] captured at ``capture_time`` [s]: correct toward it."""
        if self._q is None or not self._hist:
            return
        tx, ty, tz = (float(v) for v in tip)
        if not math.isfinite(tx + ty + tz + capture_time):
            return
        best = min(self._hist, key=lambda h: abs(h[0] - capture_time))
        if abs(best[0] - capture_time) > 0.05:
            return
        nx, ny, nz = tx - best[1], ty - best[2], tz - best[3]
        (a0, a1, a2), (b0, b1, b2) = self.jacobian()
        # least squares of the two bending columns (the boom axis, rigid, carries no deflection)
        aa, ab, bb = a0 * a0 + a1 * a1 + a2 * a2, a0 * b0 + a1 * b1 + a2 * b2, b0 * b0 + b1 * b1 + b2 * b2
        ra, rb = a0 * nx + a1 * ny + a2 * nz, b0 * nx + b1 * ny + b2 * nz
        det = aa * bb - ab * ab
        if det <= 1e-12:
            return
        d0, d1 = (bb * ra - ab * rb) / det, (aa * rb - ab * ra) / det
        noise = self.vision_noise / max(self._q[2], 1e-3)  # [rad] of the frame
        w = min(1.0, (CORRECTION_NOISE / noise) ** 2) if noise > 0 else 1.0
        g1, g2 = (g * w for g in CORRECTION_GAINS)
        self.delta[0] += g1 * d0
        self.delta[1] += g1 * d1
        self.rate[0] += g2 * d0
        self.rate[1] += g2 * d1
