r"""One stroke end to end: the phase machine, the normal admittance and the tangential loop together.

Call :meth:`StrokeController.step` once per admittance tick (``1 /
mission.admittance_rate``) with the sensor readings; send the returned
:class:`~control.command.TaskCommand` (``[v_n, v_t, v_l]`` in the stroke's
task frame, ``v_n`` positive toward the face) to the whole-body controller,
then report what the QP achieved with :meth:`StrokeController.take_achieved`
(anti-windup, and the normal travel that ends LIFTOFF and RETRACT). Stop when
:attr:`StrokeController.finished`.

Per phase: APPROACH ``v_n = approach_speed`` and an in-plane correction onto the stroke's
(re)start point from the vision estimate (:meth:`TangentialLoop.approach_command`); SETTLE admittance; SWEEP
admittance + tangential loop; LIFTOFF ``v_n = −liftoff_speed``; RETRACT
``v_n = −retract_speed``; DONE, ABORTED zero; HOLD zero, except that a HOLD entered from SWEEP keeps
the sweep's tangential motion for up to ``hold_glide`` (0.2 s) with ``v_n = 0`` (see below). At contact the
admittance starts from the speed that settles the force with the least integral of its squared error,
``2ηω_n (F_d − F)/k`` with ``k`` the stiffness the approach felt, or from the approach speed where that
is lower (bumpless; :mod:`control.contact_entry`). Leaving SWEEP pauses the
tangential reference; the next SWEEP (after a re-approach, or a HOLD longer than ``hold_glide``) restarts
it, with its ramp, from where the tip was.

In SETTLE and SWEEP the admittance's ``v_n`` gets the friction-to-normal feedforward of
:mod:`control.shear` (from the wrist sensor's shear, when :meth:`StrokeController.step` is given it):
the boom deflection that friction changes cause along the normal is cancelled by the servo, so the
contact looks like the ``k_eq`` the admittance is scheduled on whether the pad sticks or slides.

Short force dropouts (issue 6 robustness: 100 ms every 3.7 s): stopping the sweep for each and restarting
it with its ramp made the pad stick again each time (keepout mission, 1.2 m reach: RMS 0.51 N against
0.12 N without dropouts). Gliding: for ``hold_glide`` the normal servo holds (the force is unknown, so
nothing pushes) while the tangential reference runs on; the pad keeps sliding, its friction and so
its normal force stay what they were (a sliding pad on a flat face: no friction change to couple into
the normal), and when the readings come back the sweep continues without a restart. A stuck pad during
the glide can change the force by at most ``|S_nt| v_t hold_glide`` (about 0.8 N on the 1.2 m boom,
where ``S_nt ≈ k_ee tan θ``), well below ``force_limit − F_d``; after ``hold_glide`` the HOLD stops every
motion as before and ``stale_timeout`` still retracts.
"""

from __future__ import annotations

import math

import numpy as np

from control.admittance import NormalAdmittance
from control.boom_damping import BoomDamping, DampingGains
from control.boom_observer import BoomObserver
from control.command import TaskCommand
from control.contact_entry import TouchStiffness, entry_speed
from control.errors import ControlError
from control.extension_push import ExtensionPush, ExtensionPushGains
from control.params import MissionParams
from control.phases import (  # (the members as constants: see control.phases)
    APPROACH,
    HOLD,
    LIFTOFF,
    RETRACT,
    SETTLE,
    SWEEP,
    ContactPhaseMachine,
    Phase,
    PhaseConfig,
)
from control.shear import ShearCompensation, ShearGains
from control.soft_contact import SoftContact
from control.stick import StickCompensation, StickGains
from control.stroke import Stroke
from control.tangential import TangentialGains, TangentialLoop

#: the pad counts as felt on the face during an approach above this force (or the release level, if lower) [N]
FELT_FORCE = 0.25
#: the most the admittance's entry may make the force overshoot ``F_d`` at first contact [N] (half the
#: first touch's allowance of 0.5 N: the knock of the impact comes on top)
ENTRY_OVERSHOOT = 0.25
#: the approach's measured contact stiffness is used from this multiple of the model's ``k_eq`` up to the
#: pad's own ``k_ee`` (a pad that sticks as it lands pins the bending: up to ``k_ee``, mechanism 5)
TOUCH_STIFFNESS_MIN = 0.5


class StrokeController:
    """Contact controller of one stroke.

    Args:
        stroke: the stroke (geometry, speed, force ``F_d``).
        mission: rates, admittance dynamics, ``force_limit``.
        config: phase thresholds and speeds.
        gains: tangential loop settings.
        method: admittance discretisation, ``"euler"`` (paper) or ``"zoh"``.
        t0: start time [s]; default: the time of the first :meth:`step`.
        shear_gains: friction-to-normal decoupling (:mod:`control.shear`); it acts only when
            :meth:`step` is given ``shear`` and ``coupling``.
        hold_glide: a HOLD (force readings stale) entered from SWEEP keeps the tangential motion for
            up to this long [s], the normal servo held (``v_n = 0``); readings back within it resume
            the sweep where its reference is, without a restart ramp (0 = stop at once, restart).
    """

    def __init__(
        self,
        stroke: Stroke,
        mission: MissionParams,
        config: PhaseConfig | None = None,
        gains: TangentialGains | None = None,
        method: str = "euler",
        t0: float | None = None,
        shear_gains: ShearGains | None = None,
        hold_glide: float = 0.2,
        boom: BoomObserver | None = None,
        damping_gains: DampingGains | None = None,
        pad_stiffness: float = 800.0,
        stick_gains: StickGains | None = None,
        push_gains: ExtensionPushGains | None = None,
        soft: SoftContact | None = None,
    ) -> None:
        if not (math.isfinite(hold_glide) and hold_glide >= 0):
            raise ControlError(f"hold_glide must be finite and >= 0 [s], got {hold_glide!r}")
        self.hold_glide = float(hold_glide)
        self.stroke, self.mission = stroke, mission
        self.config = config or PhaseConfig()
        self.frame = stroke.frame
        self.machine = ContactPhaseMachine(stroke.force, mission.force_limit, self.config, t0)
        self.admittance = NormalAdmittance(
            mission.replace(force=stroke.force), v_max=self.config.max_normal_speed, method=method
        )
        self.tangential = TangentialLoop(stroke.length, stroke.speed, mission.tangential_rate, gains)
        self.dt = 1.0 / mission.admittance_rate
        self.shear = ShearCompensation(self.dt, shear_gains)
        self.boom = boom
        self.damping = BoomDamping(damping_gains)
        self.stick = StickCompensation(self.dt, stroke.speed, pad_stiffness, stick_gains)
        self.push = ExtensionPush(self.dt, pad_stiffness, push_gains)
        self.soft = soft or SoftContact()
        self._push_tl = (0.0, 0.0)  # [m/s] the extension push's in-plane part this tick
        self._tip_height: float | None = None  # [m] the latest vision estimate's height above the face
        self._v_touch = self.config.approach_speed  # [m/s] the approach speed in use
        self._felt: float | None = None  # [s] when the pad was first felt on the face in this approach
        #: the last contact's entry: ``{"e0" [N], "k_eq", "k_touch" [N/m] (None: not measured)}``
        self.entry: dict | None = None
        self.touch = TouchStiffness(min(self.config.release_fraction * stroke.force, FELT_FORCE))
        self.pad_stiffness = float(pad_stiffness)
        self._v_ff = 0.0  # [m/s] the shear feedforward in the last command's v_n
        self._phase = self.machine.phase
        self._travel = 0.0  # [m] normal travel since the phase began, + toward the face
        self._v_n_cmd = 0.0  # [m/s] v_n of the last command
        self._liftoff_at: tuple[float, float] | None = None  # (s, lateral) where a lift-off began
        self._achieved_n: float | None = None  # [m/s] what the WBC reported for the last command
        self._t: float | None = None
        self._tip_time: float | None = None  # capture time of the last vision estimate observed
        #: stretches swept in contact: ``{"t_start", "s_start", "t_end", "s_end"}`` [s, m]
        self.sweep_segments: list[dict] = []

    # -- state ---------------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        return self.machine.phase

    @property
    def events(self) -> list[dict]:
        """Transitions ``{"t", "from", "to", "reason"}`` in order."""
        return self.machine.events

    @property
    def finished(self) -> bool:
        """DONE or ABORTED."""
        return self.machine.finished

    @property
    def progress(self) -> float:
        """Estimated arc length along the stroke [m], in ``[0, L]``."""
        return self.tangential.progress

    def abort(self, t: float, reason: str) -> None:
        """Retract now (e.g. the whole-body solve failed); logged with ``reason``."""
        before = self.machine.phase
        if before not in (Phase.RETRACT, Phase.ABORTED, Phase.DONE):
            self.machine.go(t, Phase.RETRACT, reason)
            self._on_leave(t, before)
            self._on_enter(t, Phase.RETRACT)

    def take_achieved(self, v_task: np.ndarray | float) -> None:
        """Report the task velocity the whole-body QP achieved for the last command.

        Args:
            v_task: ``[v_n, v_t, v_l]`` [m/s] or just ``v_n``: the QP solution mapped
                to the task frame (``J q̇*``), not a measured (noisy) velocity. While
                the admittance runs its state is set to the achieved ``v_n``
                (anti-windup); in every phase it is the normal travel that ends
                LIFTOFF and RETRACT.
        """
        v = np.atleast_1d(np.asarray(v_task, dtype=float))
        if v.size not in (1, 3) or not np.all(np.isfinite(v)):
            raise ControlError(
                f"achieved task velocity must be finite [v_n] or [v_n, v_t, v_l], got {v_task!r}"
            )
        self._achieved_n = float(v[0])
        if self.machine.phase in (SETTLE, SWEEP):
            # the admittance state is the command without the shear feedforward
            self.admittance.take_achieved(self._achieved_n - self._v_ff)

    # -- the tick ------------------------------------------------------------------
    def step(
        self,
        t: float,
        force: float | None,
        force_time: float | None,
        k_eq: float,
        tip: np.ndarray | None = None,
        tip_time: float | None = None,
        shear: tuple[float, float] | None = None,
        coupling: tuple[float, ...] | None = None,
        q: np.ndarray | None = None,
        wrist: np.ndarray | None = None,
    ) -> TaskCommand:
        """One control tick.

        Args:
            t: controller time [s], increasing.
            force: compressive normal force [N] (``None`` or NaN when the sensor gave nothing).
            force_time: timestamp of that reading [s]; a reading whose timestamp does
                not advance is stale.
            k_eq: current task-space normal stiffness [N/m] (:func:`control.stiffness.task_stiffness`).
            tip: latest tip position estimate in the site frame (3,) [m], or ``None``.
            tip_time: its capture time [s] (not its arrival time).
            shear: ``(f_t, f_l)`` [N], the wrist sensor's force of the face on the pad along the stroke
                tangent and the lateral axis, read with ``force`` (``None``: no shear feedforward).
            coupling: ``(α C_nt, α C_nl)`` [m/N], the boom compliance from the tangential and lateral
                axes to the normal (:func:`control.stiffness.task_compliance`), scaled by
                :func:`control.shear.compensation_scale` (``None``: no shear feedforward).

        Returns:
            the task-frame velocity command and the phase.
        """
        if self._t is not None:
            if not t > self._t:
                raise ControlError(f"step time must increase: got {t} after {self._t}")
            v_n_prev = self._achieved_n if self._achieved_n is not None else self._v_n_cmd
            # an approach that already feels the face is winding a soft boom up, not searching for the
            # face: its travel does not count toward "no contact after max_approach_travel" (at 9.6 m
            # and 10 N the 3 N contact threshold needs 0.6 m of wind-up against 5 N/m)
            if not (self.machine.phase == APPROACH and self._felt is not None):
                self._travel += v_n_prev * (t - self._t)
        self._t = t
        self._achieved_n = None
        boom = self.boom
        if boom is not None and q is not None:
            boom.predict(t, q, wrist)
        if tip is not None and tip_time is not None and tip_time != self._tip_time:
            # a new vision frame (the same estimate is handed in every tick until the next one)
            self._tip_time = tip_time
            s, lateral, height = self.stroke.coordinates(tip)
            self._tip_height = float(height)
            self.tangential.observe(float(s), float(lateral), float(tip_time))
            if boom is not None:
                boom.correct(tip, tip_time)

        sweep_done = self.tangential.done(t) if self.machine.phase == SWEEP else None
        before = self.machine.phase
        n_events = len(self.machine.events)
        phase = self.machine.update(t, force, force_time, self._travel, sweep_done)
        if before == APPROACH and self.machine.monitor.fresh:
            self.touch.observe(t, self.machine.monitor.value, self._v_touch)
        if len(self.machine.events) != n_events:
            self._on_leave(t, before)
            self._on_enter(t, phase)
            if phase == SETTLE and before == APPROACH:
                self.admittance.reset(self._contact_speed(k_eq))

        cfg, mon = self.config, self.machine.monitor
        v_n = v_t = v_l = 0.0
        self._v_ff = 0.0
        if phase == APPROACH:
            v_n = self._approach_speed(t, k_eq)
            v_t, v_l = self.tangential.approach_command(t)
        elif phase in (SETTLE, SWEEP):
            if mon.fresh:
                if not (k_eq is not None and math.isfinite(k_eq) and k_eq > 0):
                    raise ControlError(f"k_eq must be finite and > 0 [N/m], got {k_eq!r}")
                v_bend = 0.0
                if boom is not None and boom.t is not None and phase == SWEEP:
                    v_bend = self.stick.update(boom, self.frame.n, self.frame.t, k_eq)
                v_n = self.admittance.update(mon.value, k_eq, self.stroke.force)
                self._v_ff = self.shear.update(shear, coupling) + v_bend
                v_n += self._v_ff
                if boom is not None and boom.t is not None and (
                    phase == SWEEP or self._soft(k_eq)
                ):
                    ux, uy, uz = boom.axis()
                    fr = self.frame
                    c_u = -(ux * fr.n[0] + uy * fr.n[1] + uz * fr.n[2])
                    e_rate = self.push.update(self.stroke.force - mon.value, c_u)
                    if e_rate:
                        push = (c_u * e_rate, e_rate * (ux * fr.t[0] + uy * fr.t[1] + uz * fr.t[2]),
                                e_rate * (ux * fr.l[0] + uy * fr.l[1] + uz * fr.l[2]))
                        v_n += push[0]
                        self._v_ff += push[0]
                        self._push_tl = push[1:]
            else:  # a single missing sample (shorter than stale_after): keep the last velocity
                v_n = self.admittance.velocity
            if phase == SWEEP:
                v_t, v_l = self.tangential.update(t)
            elif boom is not None and boom.t is not None and self._soft(k_eq):
                v_t, v_l = self._settle_hold()
            v_t, v_l = v_t + self._push_tl[0], v_l + self._push_tl[1]
            self._push_tl = (0.0, 0.0)
        elif phase == HOLD and self.tangential.running:
            # gliding through a short dropout (see hold_glide): tangential motion only
            if t - self.machine.entered <= self.hold_glide:
                v_t, v_l = self.tangential.update(t)
            else:
                self._close_sweep(t)
        elif phase == LIFTOFF:
            v_n = -cfg.liftoff_speed
            if boom is not None and boom.t is not None and self._soft(k_eq):
                v_t, v_l = self._liftoff_hold()
        elif phase == RETRACT:
            v_n = -cfg.retract_speed
        if boom is not None and boom.t is not None and not self.machine.finished:
            dn, dt_, dl = self._damping_velocity()
            v_n, v_t, v_l = v_n + dn, v_t + dt_, v_l + dl
            if phase in (SETTLE, SWEEP):
                self._v_ff += dn
        self._v_n_cmd = v_n
        return TaskCommand.of(v_n, v_t, v_l, int(phase))

    def _damping_velocity(self) -> tuple[float, float, float]:
        """The bending damping's servo offset rates (:mod:`control.boom_damping`) as a task velocity."""
        boom = self.boom
        (ky, kp), (iy, ip) = boom.k, boom.inertia()
        uy, up = self.damping.update(
            self.dt, boom.dynamic_deflection(), (math.sqrt(ky / iy), math.sqrt(kp / ip))
        )
        (a0, a1, a2), (b0, b1, b2) = boom.jacobian()
        vx, vy, vz = uy * a0 + up * b0, uy * a1 + up * b1, uy * a2 + up * b2
        f = self.frame
        n, tt, ll = f.n, f.t, f.l
        return (
            -(vx * n[0] + vy * n[1] + vz * n[2]),
            vx * tt[0] + vy * tt[1] + vz * tt[2],
            vx * ll[0] + vy * ll[1] + vz * ll[2],
        )

    def _contact_speed(self, k_eq: float) -> float:
        r"""Normal speed the admittance starts from at contact [m/s].

        With the stiffness the approach felt (:class:`control.contact_entry.TouchStiffness`, held between
        :data:`TOUCH_STIFFNESS_MIN` ``k_eq`` and the pad's ``k_ee``): the least settle error
        (:func:`control.contact_entry.entry_speed`, ``v₀ = 2ηω e₀ / k``), never above the approach speed
        (bumpless) nor with an overshoot above :data:`ENTRY_OVERSHOOT`. Without it (a contact detected at
        the knock of the impact, before the force had risen along the pad's spring: at 1 N the pad's
        material damping alone reads 0.4 N at 20 mm/s) the true stiffness is not known (a pad that sticks
        as it lands is up to ``k_ee``, three times ``k_eq`` at 5 m and 10°): the speed the critically
        damped loop absorbs without overshoot, ``ω (η + √(η² − 1)) e₀ / k_eq``."""
        e0 = self.stroke.force - (self.machine.monitor.value or 0.0)
        if k_eq is None or not (math.isfinite(k_eq) and k_eq > 0):
            raise ControlError(f"k_eq must be finite and > 0 [N/m], got {k_eq!r}")
        k_touch = self.touch.estimate()
        self.entry = {"e0": e0, "k_eq": k_eq, "k_touch": k_touch}
        m = self.mission
        if k_touch is None:
            eta = m.damping_ratio
            p_fast = m.natural_frequency * (max(eta, 1.0) + math.sqrt(max(eta * eta - 1.0, 0.0)))
            return min(self._v_touch, p_fast * max(e0, 0.0) / k_eq)
        k = min(max(k_touch, TOUCH_STIFFNESS_MIN * k_eq), max(self.pad_stiffness, k_eq))
        return entry_speed(e0, k, m.natural_frequency, m.damping_ratio, self._v_touch, ENTRY_OVERSHOOT)

    def _soft(self, k_eq: float | None) -> bool:
        """The boom is soft along the normal here: ``G = C_nn k_ee = k_ee / k_eq − 1`` above
        :attr:`SoftContact.loop_gain` (see :mod:`control.soft_contact`)."""
        return k_eq is not None and k_eq > 0 and self.pad_stiffness / k_eq - 1.0 > self.soft.loop_gain

    def _approach_speed(self, t: float, k_eq: float) -> float:
        """The approach speed [m/s]: ``approach_speed``, or :attr:`SoftContact.touch_speed` for the last
        :attr:`SoftContact.touch_distance` before the face (the latest vision estimate) where soft."""
        cfg, soft = self.config, self.soft
        v = cfg.approach_speed
        f = self.machine.monitor.value
        felt = min(cfg.release_fraction * self.stroke.force, FELT_FORCE)
        if self._felt is None and f is not None and f > felt:
            self._felt = t  # touched: once the impact has died out the boom winds up faster again
        h = self._tip_height
        near = h is not None and h < soft.touch_distance
        if soft.enabled and near and self._soft(k_eq) and self._slow_boom():
            ramp = 0.0 if self._felt is None else min(max((t - self._felt) / soft.wind_ramp, 0.0), 1.0)
            v = min(v, soft.touch_speed + ramp * (v - soft.touch_speed))
            if self._felt is None and soft.true_touch_speed:
                # the touch speed is the pad's, not the servos': the boom's own swing (0.03 m at 0.9
                # rad/s after the in-air look) would otherwise bring the pad in at 25 mm/s
                self._v_touch = v
                return v + self._bending_normal_rate()
        self._v_touch = v
        return v

    def _bending_normal_rate(self) -> float:
        """``n·(J_c δ̇)`` [m/s]: the bending's velocity of the pad away from the face (the observer's
        deflection rates); added to ``v_n`` it makes the servos cancel it."""
        boom, n = self.boom, self.frame.n
        (a0, a1, a2), (b0, b1, b2) = boom.jacobian()
        ry, rp = boom.rate
        return (ry * a0 + rp * b0) * n[0] + (ry * a1 + rp * b1) * n[1] + (ry * a2 + rp * b2) * n[2]

    def _slow_boom(self) -> bool:
        """The boom's free pitch bending mode is below :attr:`SoftContact.touch_mode` (a long boom)."""
        if self.boom is None or self.boom.t is None:
            return False
        k, inertia = self.boom.k[1], self.boom.inertia()[1]
        return math.sqrt(k / inertia) < self.soft.touch_mode

    def _settle_hold(self) -> tuple[float, float]:
        """In-plane hold of the pad on the stroke's (re)start point while settling, from the observer's
        pad position (:attr:`SoftContact.hold_gain`)."""
        if not self.soft.enabled:
            return 0.0, 0.0
        s, lat, _h = self.stroke.coordinates(self.boom.tip())
        s0 = self.tangential.resume_point
        cap = 2.0 * self.stroke.speed
        k = self.soft.hold_gain
        # only a drift backward is taken back: one forward is where the sweep will start (never pull the
        # pad back against its friction, which would have to reverse at the sweep start)
        return min(max(-k * min(s - s0, 0.0), -cap), cap), min(max(-k * lat, -cap), cap)

    def _liftoff_hold(self) -> tuple[float, float]:
        """In-plane hold of the pad where its lift-off began, from the observer's pad position, while a
        soft boom unloads: its bending relaxes along the face as well as off it, and friction lets go
        only as the force falls, so without a hold the pad slides along the face (7.2 m boom at the
        foot of a wall: 19 cm in 3 s, past the face's lower edge). Gain and cap as :meth:`_settle_hold`."""
        s, lat, _h = self.stroke.coordinates(self.boom.tip())
        if self._liftoff_at is None:
            self._liftoff_at = (float(s), float(lat))
        s0, l0 = self._liftoff_at
        cap = 2.0 * self.stroke.speed
        k = self.soft.hold_gain
        return min(max(-k * (s - s0), -cap), cap), min(max(-k * (lat - l0), -cap), cap)

    def _close_sweep(self, t: float) -> None:
        """Pause the tangential reference and close the current sweep segment."""
        if self.tangential.running:
            s_end = self.tangential.pause(t)
            self.sweep_segments[-1].update(t_end=float(t), s_end=float(s_end))

    def _on_leave(self, t: float, phase: Phase) -> None:
        to = self.machine.phase
        if phase == Phase.SWEEP and not (to == Phase.HOLD and self.hold_glide > 0):
            self._close_sweep(t)
        elif phase == Phase.HOLD and to != Phase.SWEEP:
            self._close_sweep(t)

    def _on_enter(self, t: float, phase: Phase) -> None:
        self._travel = 0.0
        self._liftoff_at = None  # (s, lateral) where a lift-off began (:meth:`_liftoff_hold`)
        if phase not in (Phase.SETTLE, Phase.SWEEP):
            self.shear.reset()  # out of contact (or force unknown): the next contact starts afresh
            self.push.reset()
        if phase == Phase.APPROACH:
            self._felt = None
            self.touch.reset()
        if phase == Phase.SETTLE:  # from rest (after a HOLD); from APPROACH see _contact_speed
            self.admittance.reset(0.0)
        elif phase == Phase.SWEEP:
            if self.tangential.running:  # back from a short HOLD it glided through: no restart
                return
            self.tangential.start(t)
            s0 = float(self.tangential.reference(t)[0])
            self.sweep_segments.append({"t_start": float(t), "s_start": s0, "t_end": None, "s_end": None})
        elif phase == Phase.HOLD:
            self.admittance.reset(0.0)
