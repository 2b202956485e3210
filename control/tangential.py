r"""Tangential (along-stroke) and lateral loop from the delayed vision estimate of the tip.

At ``mission.tangential_rate`` (10 Hz) the loop computes, and then holds
(zero-order hold; ``smooth``: ramps to it, see below) until its next update,

.. math::
    v_t = \dot s_{task} + K_p\,(s_{task}(t_m) - \hat s), \qquad v_l = -K_l\,\hat l

where ``ŝ`` and ``l̂`` are the arc length along the stroke and the lateral
offset of the latest tip estimate, taken at capture time ``t_m``. Latency
compensation: the estimate is compared with the reference **at the capture
time** ``t_m`` (the delayed reference), not with ``s_task(t)``; comparing with
the current reference would read the latency ``t − t_m`` as a lag of
``ṡ (t − t_m)`` and make the pad run ahead by that much. The feedforward
``ṡ_task`` is the mean reference speed over the coming hold interval, so the
held command integrates exactly to the reference.

Reference ``s_task(t)``: from the (re)start point ``s₀`` to ``L`` at the
stroke's speed, with raised-cosine speed ramps of ``ramp_time`` at both
ends. The start ramp limits the shear step on the pad at the transition into
the sweep (where the benchtop paper saw its largest force error, from pad
stiction); the end ramp stops the pad at the face edge instead of overshooting
it. Progress is the estimate's arc length clipped to ``[0, L]``.

Estimates older than ``max_estimate_age`` are not used (feedforward only).

Stiction (``TangentialGains.stick_hold``): on a long compliant boom the tangential stiffness at
the pad is only ``≈ k/e²`` (3 N/m at 8 m), so the servos must wind the boom ``μ_s N / k_t``
(0.3 m) before the pad breaks away. While it is stuck the loop winds at the feedforward speed
only (the position correction would add up to the speed cap and release the pad violently), and
at break-away the reference is shifted back onto the pad (``breakaway_shift``).

Why friction matters for the *normal* force (issue 6, measured in the simulated missions): the
boom's lumped compliances couple a tangential pad force into the normal direction. While the pad
slides, a change ``Δf_t`` of the friction force moves the normal force by ``−k_eq C_nt Δf_t``
(``C = control.stiffness.task_compliance``), and ``k_eq C_nt`` is 0.65–1.1 N/N at 1.2–9.6 m reach
in these missions: each newton of friction change is about a newton of normal force error. While
it is stuck the pad pins the tip and the admittance sees ``k_stuck = (1/k_ee + C_nn − C_nt²/C_tt)⁻¹``,
1–137 times ``k_eq``, so its loop is under-damped there. Hence the loop avoids friction changes:

* ``no_reverse``: the normal force built up in SETTLE deflects the boom along the stroke
  (``C_tn F_d``: 0.15–0.3 m at 8 m reach), so the pad may sit ahead of the stroke start when the
  sweep begins; a reference from the start would pull it back and reverse its friction
  (``Δf_t = 2 μ_d F_d`` = 1.2 N, a 1.2 N normal error at 8 m). The reference starts at the pad.
* ``breakaway_shift``: restarting the reference from rest at break-away stops the servos while the
  boom is wound up, the boom unwinds, the pad surges and sticks again; the shifted reference keeps
  its speed profile.
* ``smooth``: the command ramps linearly from one update's value to the next over the period (it is
  reached one period later) instead of stepping at 10 Hz; with ``gain`` 0.5 (was 1) the vision noise
  (5 mm) reaches the servo rates at half the amplitude. Both lower the RMS force error of the stiff
  1.2 m boom, where the 10 Hz rate steps kept the pitch bending mode (9 rad/s) ringing: 0.19 → 0.12 N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from control.errors import ControlError

#: weight of a new sample in the smoothed tracking lag used for the resume point [1]
LAG_FILTER = 0.3


@dataclass(frozen=True)
class TangentialGains:
    """Settings of the tangential loop.

    Attributes:
        gain: ``K_p`` on the along-stroke error [1/s].
        lateral_gain: ``K_l`` on the lateral offset [1/s].
        ramp_time: duration of the start and end speed ramps [s] (0 = none).
        speed_cap_factor: ``|v_t|, |v_l| <= factor · stroke speed`` [1].
        end_tolerance: the stroke is done when progress >= ``L − end_tolerance`` [m].
        end_timeout: ... or this long after the reference reached ``L`` [s].
        max_estimate_age: estimates older than this are ignored [s].
        compensate_latency: compare the estimate with the reference at its capture time.
        approach_gain: in-plane gain while approaching [1/s]: before contact the pad is steered onto
            the (re)start point of the stroke from the vision estimate (0 = no correction), so the
            sweep does not start with a position-error step.
        stick_hold: stiction anti-windup at the start of a (re)started sweep: until the estimate
            shows the pad ``breakaway_distance`` past where the sweep began, the along-stroke
            correction never adds speed (the servos wind the compliant boom up at the feedforward
            speed only, not at the speed cap), and at break-away the reference restarts from the
            pad's estimate with its ramp, so the lag accumulated while stuck is not caught up.
        breakaway_distance: pad travel that counts as break-away [m] (4 sigma of the vision noise).
        no_reverse: a :meth:`TangentialLoop.start` without ``s0`` starts the reference at the pad's
            fresh estimate when it is ahead of the resume point (never pull the pad back at a start).
        breakaway_shift: at break-away, shift the reference back onto the pad (its estimate at
            capture time) keeping its speed profile; ``False``: restart it at the pad from rest.
        smooth: ramp the command linearly from the previous update's value to the new one over one
            period (``False``: zero-order hold, the value steps at each update).
    """

    gain: float = 0.5
    lateral_gain: float = 0.5
    ramp_time: float = 1.0
    speed_cap_factor: float = 2.0
    end_tolerance: float = 0.01
    end_timeout: float = 5.0
    max_estimate_age: float = 0.5
    compensate_latency: bool = True
    approach_gain: float = 0.3
    stick_hold: bool = True
    breakaway_distance: float = 0.02
    no_reverse: bool = True
    breakaway_shift: bool = True
    smooth: bool = True

    def __post_init__(self) -> None:
        for name in (
            "gain",
            "lateral_gain",
            "ramp_time",
            "end_tolerance",
            "end_timeout",
            "max_estimate_age",
            "approach_gain",
            "breakaway_distance",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ControlError(f"tangential {name} must be finite and >= 0, got {v!r}")
        if not (math.isfinite(self.speed_cap_factor) and self.speed_cap_factor >= 1.0):
            raise ControlError(f"tangential speed_cap_factor must be >= 1, got {self.speed_cap_factor!r}")


class RampReference:
    r"""``s(t)`` from ``s₀`` to ``L`` at speed ``V`` with raised-cosine ramps of duration ``T_r``.

    A segment too short for full ramps is run at the lower peak speed
    ``V' = (L − s₀)/T_r`` (two ramps, no cruise).
    """

    def __init__(self, t0: float, s0: float, length: float, speed: float, ramp_time: float) -> None:
        self.t0, self.s0, self.length = t0, s0, length
        dist = max(length - s0, 0.0)
        self.ramp = ramp_time
        if ramp_time > 0 and dist < speed * ramp_time:
            speed = dist / ramp_time
        self.speed = speed  # [m/s] peak
        self.cruise = (dist - speed * ramp_time) / speed if speed > 0 else 0.0  # [s]
        self.duration = self.cruise + 2 * ramp_time if speed > 0 else 0.0

    def _ramp_distance(self, tau: float) -> float:
        """Distance covered ``tau`` seconds into a ramp-up [m]."""
        T = self.ramp
        return self.speed * (0.5 * tau - T / (2 * math.pi) * math.sin(math.pi * tau / T))

    def position(self, t: float) -> float:
        """``s_task(t)`` [m]."""
        tau = t - self.t0
        if tau <= 0 or self.speed == 0:
            return min(self.s0, self.length)
        T, V = self.ramp, self.speed
        if tau >= self.duration:
            return self.length
        if T > 0 and tau < T:
            return self.s0 + self._ramp_distance(tau)
        if tau < T + self.cruise:
            return self.s0 + 0.5 * V * T + V * (tau - T)
        # mirrored ramp-down
        return self.length - self._ramp_distance(self.duration - tau)

    def velocity(self, t: float) -> float:
        """``ṡ_task(t)`` [m/s]."""
        tau = t - self.t0
        if tau <= 0 or tau >= self.duration:
            return 0.0
        T, V = self.ramp, self.speed
        if T > 0 and tau < T:
            return 0.5 * V * (1 - math.cos(math.pi * tau / T))
        if tau < T + self.cruise:
            return V
        return 0.5 * V * (1 - math.cos(math.pi * (self.duration - tau) / T))

    def finished(self, t: float) -> bool:
        return t - self.t0 >= self.duration


class TangentialLoop:
    """Along-stroke tracking and lateral correction, updated at ``rate`` and held between updates.

    Args:
        length: stroke length ``L`` [m].
        speed: stroke speed [m/s].
        rate: update rate [Hz] (``mission.tangential_rate``).
        gains: :class:`TangentialGains`.
    """

    def __init__(
        self, length: float, speed: float, rate: float, gains: TangentialGains | None = None
    ) -> None:
        for name, v in (("length", length), ("speed", speed), ("rate", rate)):
            if not (math.isfinite(v) and v > 0):
                raise ControlError(f"tangential loop {name} must be finite and > 0, got {v!r}")
        self.length, self.speed, self.period = float(length), float(speed), 1.0 / rate
        self.gains = gains or TangentialGains()
        self._ref: RampReference | None = None
        self._next_update = -math.inf
        self._held = (0.0, 0.0)  # [m/s] (v_t, v_l)
        self._estimate: tuple[float, float, float] | None = None  # (s, lateral, capture time)
        self._resume_s = 0.0
        self._finished_at: float | None = None
        self._stuck_at: float | None = None
        self._lag: float | None = None  # [m] filtered s_task(t_m) − ŝ of the running segment
        self._from: tuple[float, float] | None = None
        self._t_upd = -math.inf

    # -- reference -----------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._ref is not None

    @property
    def resume_point(self) -> float:
        """Arc length [m] where the next :meth:`start` without ``s0`` begins."""
        return self._resume_s

    def start(self, t: float, s0: float | None = None) -> None:
        """(Re)start the reference at time ``t`` [s] from ``s0`` [m].

        Default ``s0``: the :attr:`resume_point`, or with ``gains.no_reverse`` the latest estimate
        (no older than ``max_estimate_age``) when the pad is ahead of it.
        """
        if s0 is None:
            s0 = self._resume_s
            est = self._estimate
            if self.gains.no_reverse and est is not None and t - est[2] <= self.gains.max_estimate_age:
                s0 = max(s0, est[0])  # never start by pulling the pad back against its friction
        s0 = min(max(float(s0), 0.0), self.length)
        self._ref = RampReference(t, s0, self.length, self.speed, self.gains.ramp_time)
        est = self._estimate
        self._stuck_at = est[0] if (est is not None and self.gains.stick_hold) else None
        self._next_update = t
        self._finished_at = None
        self._lag = None
        self._from = None

    def pause(self, t: float) -> float:
        """Stop the reference (the command becomes 0); returns the resume point [m].

        The resume point is where the tip is now by the latest estimates, the
        reference minus the measured lag (``LAG_FILTER``-smoothed ``s_task(t_m)
        − ŝ``), never ahead of the reference, so a lost stretch is re-cleaned
        rather than skipped.
        """
        if self._ref is not None:
            s = self._ref.position(t) - max(self._lag or 0.0, 0.0)
            self._resume_s = min(max(s, 0.0), self.length)
        self._ref = None
        self._held = (0.0, 0.0)
        return self._resume_s

    def reference(self, t: float) -> tuple[float, float]:
        """``(s_task, ṡ_task)`` at ``t`` [m, m/s] (the resume point and 0 while paused)."""
        if self._ref is None:
            return self._resume_s, 0.0
        return self._ref.position(t), self._ref.velocity(t)

    # -- estimate ------------------------------------------------------------------
    def observe(self, s: float, lateral: float, capture_time: float) -> None:
        """A tip estimate in stroke coordinates ``(s, lateral)`` [m] captured at ``capture_time`` [s]."""
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (s, lateral, capture_time)):
            return  # a missing or broken estimate is simply not used
        if self._estimate is None or capture_time > self._estimate[2]:
            self._estimate = (float(s), float(lateral), float(capture_time))
            if self._ref is not None and capture_time >= self._ref.t0:
                lag = self._ref.position(capture_time) - float(s)
                self._lag = lag if self._lag is None else self._lag + LAG_FILTER * (lag - self._lag)

    @property
    def progress(self) -> float:
        """Estimated arc length along the stroke, clipped to ``[0, L]`` [m] (0 before any estimate)."""
        if self._estimate is None:
            return 0.0
        return min(max(self._estimate[0], 0.0), self.length)

    def done(self, t: float) -> str | None:
        """Why the stroke is complete at ``t`` (``None`` while not)."""
        if self._ref is None or not self._ref.finished(t):
            return None
        if self._finished_at is None:
            self._finished_at = t
        if self._estimate is not None and self.progress >= self.length - self.gains.end_tolerance:
            return f"end of stroke reached (progress {self.progress:.3f} of {self.length:.3f} m)"
        if t - self._finished_at >= self.gains.end_timeout:
            return (
                f"reference at the end for {self.gains.end_timeout:.1f} s, estimated progress "
                f"{self.progress:.3f} of {self.length:.3f} m"
            )
        return None

    # -- command -------------------------------------------------------------------
    def approach_command(self, t: float) -> tuple[float, float]:
        r"""In-plane ``(v_t, v_l)`` [m/s] that steers the free pad onto the (re)start point.

        ``v_t = K_a (s_0 − ŝ)``, ``v_l = −K_a l̂`` with ``s_0`` the :attr:`resume_point`
        (the stroke start for a first approach), from the latest estimate no older than
        ``max_estimate_age`` (else zero), capped like the sweep command. Used before
        contact, where an in-plane motion costs no force; in contact it would wind the boom
        up against the pad's stiction.
        """
        g, est = self.gains, self._estimate
        if est is None or g.approach_gain <= 0 or t - est[2] > g.max_estimate_age:
            return 0.0, 0.0
        cap = g.speed_cap_factor * self.speed
        v_t = g.approach_gain * (self._resume_s - est[0])
        v_l = -g.approach_gain * est[1]
        return min(max(v_t, -cap), cap), min(max(v_l, -cap), cap)

    def update(self, t: float) -> tuple[float, float]:
        """``(v_t, v_l)`` [m/s] at ``t``: recomputed at the loop rate; held in between, or with
        ``smooth`` ramped from the previous update's value to this one, reached one period later."""
        if self._ref is None:
            return 0.0, 0.0
        if t + 1e-9 < self._next_update:
            if self.gains.smooth and self._from is not None:
                w = min(max((t - self._t_upd) / self.period, 0.0), 1.0)
                a, b = self._from, self._held
                return a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])
            return self._held
        g, ref = self.gains, self._ref
        feedforward = (ref.position(t + self.period) - ref.position(t)) / self.period
        v_t, v_l = feedforward, 0.0
        est = self._estimate
        if self._stuck_at is not None and est is not None and est[0] - self._stuck_at > g.breakaway_distance:
            # the pad broke away: the reference restarts where the pad is, with its ramp (no catch-up
            # of the lag the stuck pad accumulated, which would shoot the released pad ahead)
            self._stuck_at = None
            if g.breakaway_shift:
                # shift the reference back onto the pad, keeping its speed profile: the servos keep
                # their speed (stopping them and ramping up again lets the wound-up boom unwind)
                lag = ref.position(est[2]) - est[0]
                self._ref = ref = RampReference(ref.t0, ref.s0 - lag, self.length, self.speed, g.ramp_time)
            else:
                self._ref = ref = RampReference(
                    t, min(max(est[0], 0.0), self.length), self.length, self.speed, g.ramp_time
                )
            feedforward = (ref.position(t + self.period) - ref.position(t)) / self.period
            v_t = feedforward
        if est is not None and t - est[2] <= g.max_estimate_age:
            s_hat, l_hat, t_meas = est
            s_cmp = ref.position(t_meas) if g.compensate_latency else ref.position(t)
            corr = g.gain * (s_cmp - s_hat)
            if self._stuck_at is not None:
                corr = min(corr, 0.0)  # stuck: wind up at the feedforward speed only (anti-windup)
            v_t += corr
            v_l = -g.lateral_gain * l_hat
        cap = g.speed_cap_factor * self.speed
        if self.gains.smooth:
            if self._from is None:
                self._from = self._held
            else:
                w = min(max((t - self._t_upd) / self.period, 0.0), 1.0)
                a, b = self._from, self._held
                self._from = (a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]))
            self._t_upd = t
        self._held = (min(max(v_t, -cap), cap), min(max(v_l, -cap), cap))
        while self._next_update <= t + 1e-9:
            self._next_update += self.period
        return self._from if self.gains.smooth else self._held
