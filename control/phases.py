r"""Contact phase machine of one stroke, with its safety monitors.

Phases (integer codes are what the simulator logs; :data:`PHASE_NAMES` maps
them back)::

    APPROACH --contact--> SETTLE --settled--> SWEEP --end of stroke--> LIFTOFF --released--> DONE
        ^                   |                   |
        +---- contact lost -+-------------------+   (re-approach, the sweep resumes where it stopped)

    any of APPROACH/SETTLE/SWEEP --force stale--> HOLD --fresh again--> back (or RETRACT after a timeout)
    any active phase --force above the limit / fault / timeout--> RETRACT --retracted--> ABORTED

Monitors, on every tick:

* **force limit**: one fresh reading above ``mission.force_limit`` → RETRACT
  (from every phase but RETRACT/ABORTED/DONE);
* **stale force**: no fresh reading (value ``None``/NaN, its timestamp not
  advancing, or older than ``stale_timeout``) for more than ``stale_after``
  (controller clock, so a constant sensor latency is fine) while pressing or approaching →
  HOLD (no normal motion; the stroke controller may let a sweep's tangential motion glide on for a
  short while, see :mod:`control.stroke_controller`); ``resume_samples`` fresh readings in a row bring the
  machine back to where it was; stale for more than ``stale_timeout`` →
  RETRACT. LIFTOFF and RETRACT move away from the face and ignore staleness;
* **contact lost** (SETTLE, SWEEP): ``loss_samples`` fresh readings in a row
  below ``loss_fraction · F_d`` → APPROACH;
* **timeouts**: no contact after ``max_approach_travel``; no settling within
  ``settle_timeout`` → RETRACT; still pressing after ``max_retract_travel``
  of LIFTOFF or RETRACT → ABORTED.

LIFTOFF and RETRACT move away from the face until the force has dropped
(released), then ``liftoff_distance`` / ``retract_distance`` further.

Every transition is appended to :attr:`ContactPhaseMachine.events` as
``{"t": s, "from": name, "to": name, "reason": text}``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import IntEnum

from control.errors import ControlError


class Phase(IntEnum):
    """Integer phase codes (stable: logs and plots use them)."""

    APPROACH = 0
    SETTLE = 1
    SWEEP = 2
    LIFTOFF = 3
    DONE = 4
    RETRACT = 5
    HOLD = 6
    ABORTED = 7


#: the members as module constants for the per-tick code (``Phase.X`` costs ~0.2 µs per look-up in
#: Python 3.11, a descriptor call; these are the same objects)
APPROACH, SETTLE, SWEEP, LIFTOFF, DONE, RETRACT, HOLD, ABORTED = Phase

#: ``PHASE_NAMES[code]`` is the phase's name.
PHASE_NAMES: tuple[str, ...] = tuple(p.name for p in sorted(Phase))

#: phases that end a stroke
TERMINAL = (Phase.DONE, Phase.ABORTED)
#: phases in which a stale force sensor means HOLD
_NEEDS_FORCE = (Phase.APPROACH, Phase.SETTLE, Phase.SWEEP)


@dataclass(frozen=True)
class PhaseConfig:
    """Thresholds and speeds of the phase machine (not scenario keys; SI units).

    Attributes:
        approach_speed: constant normal speed toward the face while approaching [m/s].
        contact_fraction: contact when the force reaches this fraction of ``F_d`` [1] ...
        contact_samples: ... for this many fresh readings in a row.
        settle_tolerance: settled when ``|F̄ − F_d| <=`` this [N] ...
        settle_dwell: ... continuously for this long [s].
        settle_filter: time constant of the first-order low-pass ``F̄`` of the fresh readings the
            settle check reads [s] (on raw readings a force noise of 0.09 N, 1.8x the datasheet's,
            made ``|F − F_d| <= 0.2 N`` for 250 readings in a row all but impossible: a Monte Carlo
            run retracted from both strokes after 20 s each, settled).
        settle_timeout: RETRACT when not settled this long after contact [s].
        loss_fraction: contact lost below this fraction of ``F_d`` [1] ...
        loss_samples: ... for this many fresh readings in a row.
        stale_after: HOLD when the newest fresh force reading is older than this [s].
        stale_timeout: RETRACT when it is older than this [s].
        resume_samples: fresh readings in a row that end a HOLD.
        liftoff_speed: normal speed away from the face at the end of a stroke [m/s].
        liftoff_distance: LIFTOFF ends (DONE) this far beyond the point of release [m].
        release_fraction: released below this fraction of ``F_d`` [1] ...
        release_samples: ... for this many readings in a row (stale readings count: moving away is safe).
        retract_speed: normal speed away from the face in RETRACT [m/s].
        retract_distance: RETRACT ends (ABORTED) this far beyond the point of release [m].
        max_retract_travel: LIFTOFF or RETRACT give up (ABORTED) when still pressing after this
            much travel away from the face [m].
        max_approach_travel: RETRACT if no contact after this much approach travel [m].
        max_normal_speed: clamp of the admittance velocity [m/s].
    """

    approach_speed: float = 0.01
    contact_fraction: float = 0.3
    contact_samples: int = 3
    settle_tolerance: float = 0.2
    settle_dwell: float = 0.5
    settle_timeout: float = 20.0
    settle_filter: float = 0.05
    loss_fraction: float = 0.25
    loss_samples: int = 10
    stale_after: float = 0.01
    stale_timeout: float = 0.5
    resume_samples: int = 3
    liftoff_speed: float = 0.02
    liftoff_distance: float = 0.03
    release_fraction: float = 0.1
    release_samples: int = 5
    retract_speed: float = 0.05
    retract_distance: float = 0.05
    max_retract_travel: float = 1.5
    max_approach_travel: float = 0.3
    max_normal_speed: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name.endswith("samples"):
                if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                    raise ControlError(f"phase config {f.name} must be an integer >= 1, got {v!r}")
            elif not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"phase config {f.name} must be finite and > 0, got {v!r}")
        if not self.loss_fraction < self.contact_fraction:
            raise ControlError(
                f"loss_fraction ({self.loss_fraction}) must be below "
                f"contact_fraction ({self.contact_fraction})"
            )
        if not self.stale_after < self.stale_timeout:
            raise ControlError(
                f"stale_after ({self.stale_after}) must be below stale_timeout ({self.stale_timeout})"
            )


class ForceMonitor:
    """Freshness of the force readings.

    A reading is fresh when its value is a finite number and its timestamp is
    finite, later than the previous fresh one and not older than ``max_latency``.
    The age used for HOLD is counted on the controller's clock from the tick the
    last fresh reading arrived, so a constant sensor latency does not look stale.
    """

    def __init__(self, max_latency: float = math.inf) -> None:
        self.max_latency = max_latency  # [s]
        self.value: float | None = None  # [N] latest fresh reading
        self.time: float | None = None  # [s] its timestamp
        self.arrived: float | None = None  # [s] controller time it arrived
        self.fresh = False  # whether this tick's reading was fresh
        self.fresh_run = 0  # fresh readings in a row

    def observe(self, t: float, force: float | None, force_time: float | None) -> bool:
        """Take this tick's reading at controller time ``t`` [s]; returns whether it is fresh."""
        ok = (
            force is not None
            and force_time is not None
            and math.isfinite(force)
            and math.isfinite(force_time)
            and (self.time is None or force_time > self.time)
            and t - force_time <= self.max_latency
        )
        self.fresh = bool(ok)
        if ok:
            self.value, self.time, self.arrived = float(force), float(force_time), float(t)
            self.fresh_run += 1
        else:
            self.fresh_run = 0
        return self.fresh

    def age(self, t: float, since: float) -> float:
        """Controller time since the newest fresh reading arrived [s] (since ``since`` if none did)."""
        return t - (self.arrived if self.arrived is not None else since)


class ContactPhaseMachine:
    """Transitions of one stroke; the :class:`~control.stroke_controller.StrokeController` turns phases
    into velocities.

    Args:
        force_desired: ``F_d`` [N].
        force_limit: hard limit [N] (``mission.force_limit``).
        config: :class:`PhaseConfig`.
        t0: start time [s] (default: the time of the first :meth:`update`); the machine starts in APPROACH.
    """

    def __init__(
        self,
        force_desired: float,
        force_limit: float,
        config: PhaseConfig | None = None,
        t0: float | None = None,
    ) -> None:
        if not (
            math.isfinite(force_desired) and 0 < force_desired < force_limit and math.isfinite(force_limit)
        ):
            raise ControlError(
                f"need 0 < force ({force_desired} N) < force_limit ({force_limit} N), both finite"
            )
        self.force_desired, self.force_limit = force_desired, force_limit
        self.config = config or PhaseConfig()
        self.monitor = ForceMonitor(max_latency=self.config.stale_timeout)
        self.phase = Phase.APPROACH
        self.entered: float | None = t0  # [s] time the current phase began (None until the first update)
        self.t0: float | None = t0
        self.events: list[dict] = []
        self.resume_phase: Phase | None = None  # where HOLD returns to
        self._run = 0  # readings in a row meeting the current phase's count condition
        self._loss_run = 0
        self._settled_since: float | None = None
        self._settle_f: float | None = None  # [N] low-passed force in SETTLE (PhaseConfig.settle_filter)
        self._settle_t = 0.0  # [s] time of its last fresh reading
        self._released_travel: float | None = None  # [m] travel away from the face at release

    @property
    def finished(self) -> bool:
        return self.phase in TERMINAL

    def go(self, t: float, to: Phase, reason: str) -> None:
        """Enter phase ``to`` at ``t`` and log why."""
        self.events.append({"t": float(t), "from": self.phase.name, "to": to.name, "reason": reason})
        if to == Phase.HOLD:
            self.resume_phase = self.phase
        self.phase = to
        self.entered = t
        self._run = 0
        self._loss_run = 0
        self._settled_since = None
        self._settle_f = None
        self._released_travel = None

    def update(
        self,
        t: float,
        force: float | None,
        force_time: float | None,
        travel: float = 0.0,
        sweep_done: str | None = None,
    ) -> Phase:
        """One tick of the monitors and transitions.

        Args:
            t: controller time [s].
            force: compressive normal force reading [N] (``None``/NaN = missing).
            force_time: its timestamp [s].
            travel: normal travel since the current phase began [m], positive toward the face.
            sweep_done: reason the stroke's sweep is complete (SWEEP only), else ``None``.

        Returns:
            the phase after this tick.
        """
        cfg, mon, f_d = self.config, self.monitor, self.force_desired
        if self.t0 is None:
            self.t0 = float(t)
        if self.entered is None:
            self.entered = float(t)
        fresh = mon.observe(t, force, force_time)
        f = mon.value
        p = self.phase
        if p in TERMINAL:
            return p
        if fresh and f > self.force_limit and p != RETRACT:
            self.go(t, RETRACT, f"force {f:.2f} N above the limit {self.force_limit:.2f} N")
            return self.phase
        age = mon.age(t, self.t0)
        if p in _NEEDS_FORCE and age > cfg.stale_after:
            self.go(t, HOLD, f"force reading stale for {age * 1e3:.0f} ms")
            return self.phase
        if p == HOLD:
            if age > cfg.stale_timeout:
                self.go(
                    t, RETRACT, f"force reading stale for {age:.2f} s (> {cfg.stale_timeout:.2f} s)"
                )
            elif mon.fresh_run >= cfg.resume_samples:
                back = self.resume_phase or APPROACH
                self.go(t, back, f"force readings back after {t - self.entered:.3f} s")
            return self.phase
        if p in (SETTLE, SWEEP) and fresh:
            self._loss_run = self._loss_run + 1 if f < cfg.loss_fraction * f_d else 0
            if self._loss_run >= cfg.loss_samples:
                self.go(t, APPROACH, f"contact lost: force {f:.2f} N for {cfg.loss_samples} readings")
                return self.phase
        if p == APPROACH:
            if fresh:
                self._run = self._run + 1 if f >= cfg.contact_fraction * f_d else 0
            if self._run >= cfg.contact_samples:
                self.go(t, SETTLE, f"contact: force {f:.2f} N")
            elif travel > cfg.max_approach_travel:
                self.go(t, RETRACT, f"no contact after {travel:.3f} m of approach")
        elif p == SETTLE:
            if fresh:
                if self._settle_f is None:
                    self._settle_f = f
                else:
                    a = 1.0 - math.exp(-(t - self._settle_t) / cfg.settle_filter)
                    self._settle_f += a * (f - self._settle_f)
                self._settle_t = t
                if abs(self._settle_f - f_d) <= cfg.settle_tolerance:
                    self._settled_since = t if self._settled_since is None else self._settled_since
                else:
                    self._settled_since = None
            if self._settled_since is not None and t - self._settled_since >= cfg.settle_dwell:
                self.go(
                    t,
                    SWEEP,
                    f"settled: |F - F_d| <= {cfg.settle_tolerance:.2f} N for {cfg.settle_dwell:.2f} s "
                    f"(low-passed, {cfg.settle_filter:.2f} s)",
                )
            elif t - self.entered > cfg.settle_timeout:
                self.go(t, RETRACT, f"force did not settle within {cfg.settle_timeout:.1f} s")
        elif p == SWEEP:
            if sweep_done:
                self.go(t, LIFTOFF, sweep_done)
        elif p in (LIFTOFF, RETRACT):
            # moving away: released once the force stays below the release level (stale counts)
            released = (not fresh) or f < cfg.release_fraction * f_d
            self._run = self._run + 1 if released else 0
            if self._run >= cfg.release_samples and self._released_travel is None:
                self._released_travel = -travel
            elif self._run == 0:
                self._released_travel = None
            away = cfg.liftoff_distance if p == LIFTOFF else cfg.retract_distance
            done = DONE if p == LIFTOFF else ABORTED
            if self._released_travel is not None and -travel - self._released_travel >= away:
                self.go(t, done, f"released, then {-travel - self._released_travel:.3f} m off the face")
            elif -travel > cfg.max_retract_travel:
                self.go(t, ABORTED, f"force still {f:.2f} N after {-travel:.3f} m moving away")
        return self.phase
