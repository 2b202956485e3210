r"""The wrist-force guards of the executive's free-air motions.

* :class:`ForceZero`: the executive's zero of the wrist sensor (a site-frame offset found in free
  air and taken off every later reading: a sensor that drifted, or was knocked, reads its offset as a
  push otherwise).
* :class:`BumpDetector`: a push felt during a boom move (3-axis reading minus the pad's own weight
  and the zero, :data:`BUMP_SAMPLES` fresh readings in a row above :func:`bump_threshold`).
* :func:`free_the_pad`: what a stopped move does next. A push that persists after the boom stopped
  is the pad still pressed on a face (a long soft boom stores its deflection: at 9--10 m of reach
  with ``k = 200 N·m/rad`` a 1 N push is released only some 0.5 m away from the face) or a sensor
  offset. The pad backs off along the face's normal (the stroke's face when the push points away
  from it, else the direction of the push) until the reading is released, up to 1.5 times the
  release distance ``|F| / k_eq`` the controller's stiffnesses give plus :data:`BACKOFF_MARGIN`; then it
  holds still in free air and the zero is re-taken. A reading that did not drop while the pad moved
  (as the camera saw it: a boom held by something else does not follow its joints) well past where
  a contact would have let go is an offset: it is zeroed the same way. Anything else means the pad is
  still held: the function says so and the caller gives up
  what it was doing (a stroke) or ends the mission (a stow).

Nothing here reads the plant: only :class:`sim.sensors.Readings`, through the executive's
:class:`Executive` interface (its control tick and its event log), so that the code can move with the
mission executive.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from control.stiffness import rrp_tip_jacobian, task_stiffness
from sim.motion import boom_jacobian, inverse_jacobian
from sim.sensors import Readings

#: the pad's mass the executive takes off the wrist readings in free air (datasheet) [kg]
PAD_MASS = 0.02
#: fresh readings in a row above the threshold that make a push during a free-air move
BUMP_SAMPLES = 3
#: pad speed along the face normal while backing off [m/s]
BACKOFF_SPEED = 0.05
#: extra travel after the reading was released, and beyond 1.5 x the release distance [m]
BACKOFF_MARGIN = 0.1
#: the longest back-off [m]
BACKOFF_MAX = 2.0
#: the reading must stay released this long to count as free [s]
RELEASED_TIME = 0.2
#: free-air hold before the zero is taken, then the averaging window [s]
ZERO_SETTLE, ZERO_WINDOW = 0.5, 0.5
#: hold after the stop before the push is measured (the knock of the stop dies out), and its window [s]
STOP_SETTLE, PUSH_WINDOW = 0.3, 0.2
#: the push direction is taken as the hinted face's normal within this angle of it [deg]
NORMAL_HINT_DEG = 60.0
#: the back-off stops when the push (low-passed) grows beyond max(GROW_FACTOR x, + GROW_MARGIN) its start
GROW_FACTOR, GROW_MARGIN = 2.0, 1.0  # [1], [N]
#: time constant of the push's low-pass while backing off [s]
PUSH_LOWPASS = 0.05
#: the pad counts as free below this fraction of the bump threshold (hysteresis: a push that sits at
#: the threshold would stop every move on its noise and be called free between the stops)
FREE_FRACTION = 0.5
#: a reading that kept this fraction of itself over a full back-off is a sensor offset, not a contact ...
OFFSET_KEPT = 0.7
#: ... when the camera saw the pad go at least this fraction of the back-off (else something holds it)
OFFSET_SEEN = 0.5


class Executive(Protocol):
    """What :func:`free_the_pad` needs of the mission executive."""

    readings: Readings
    dt: float

    def step_boom(self, phase: str, qdot) -> Readings:
        """One control tick with the base still and the boom servos at ``qdot``."""

    def event(self, name: str, detail: str = "") -> None:
        """Log an event."""


def bump_threshold(force: float, force_noise: float) -> float:
    """Push [N] that stops a free-air move: ``max(0.3 F_d, 6 σ, 0.2 N)``."""
    return max(0.3 * float(force), 6.0 * float(force_noise), 0.2)


class ForceZero:
    """The executive's zero of the wrist sensor: a site-frame offset [N] taken off every reading."""

    def __init__(self) -> None:
        self.offset = np.zeros(3)
        self.active = False

    def add(self, delta: np.ndarray) -> None:
        """Shift the zero by ``delta`` [N] (the mean reading left in free air)."""
        self.offset = self.offset + np.asarray(delta, dtype=float)
        self.active = bool(np.any(self.offset != 0.0))

    def correct(self, r: Readings, normal) -> Readings:
        """``r`` with the offset taken off its 3-axis reading and, along ``normal`` (the pad axis, unit),
        off its normal reading (the normal reading is the 3-axis one along the pad axis)."""
        if not self.active or r.wrist_force is None:
            return r
        o = self.offset
        f_n = r.force - float(o @ np.asarray(normal, dtype=float)) if r.force is not None else None
        return r._replace(force=f_n, wrist_force=r.wrist_force - o)


def contact_push(r: Readings, weight_z: float) -> np.ndarray | None:
    """The 3-axis reading minus the pad's own weight (``weight_z`` [N] along ``z``), or ``None``."""
    w = r.wrist_force
    if w is None:
        return None
    return np.array([float(w[0]), float(w[1]), float(w[2]) - weight_z])


class BumpDetector:
    """Fed each tick's (zeroed) readings, returns the push [N] once :data:`BUMP_SAMPLES` fresh readings
    in a row were above ``threshold``, else ``None``.

    Args:
        threshold: [N] (:func:`bump_threshold`).
        weight_z: what the sensor reads of the pad's weight along ``z`` [N] (``-PAD_MASS g``).
    """

    def __init__(self, threshold: float, weight_z: float) -> None:
        self.threshold = float(threshold)
        self.weight_z = float(weight_z)
        self.count = 0
        self.last_t = -math.inf

    def __call__(self, r: Readings) -> float | None:
        w = r.wrist_force
        if w is None or r.t == self.last_t:
            return None
        self.last_t = r.t
        f = math.sqrt(float(w[0]) ** 2 + float(w[1]) ** 2 + (float(w[2]) - self.weight_z) ** 2)
        self.count = self.count + 1 if f > self.threshold else 0
        return f if self.count >= BUMP_SAMPLES else None


def _hold(ex: Executive, phase: str, seconds: float, weight_z: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Hold the boom still for ``seconds`` [s]: the mean push reading (zeros if none came) and the mean
    of the vision frames of the pad that arrived meanwhile (``None`` if none)."""
    acc, n, tips = np.zeros(3), 0, []
    for _ in range(max(1, int(round(seconds / ex.dt)))):
        r = ex.step_boom(phase, (0.0, 0.0, 0.0))
        p = contact_push(r, weight_z)
        if p is not None:
            acc += p
            n += 1
        if r.tip_fresh and r.tip is not None:
            tips.append(r.tip)
    return (acc / n if n else acc), (np.mean(tips, axis=0) if tips else None)


def release_distance(push: float, normal: np.ndarray, base_yaw: float, q: np.ndarray, robot) -> float:
    """``|F| / k_eq`` [m]: how far along ``normal`` a pad pressed with ``push`` [N] must back off to let
    go (the boom's springs, as the controller believes them, and the pad in series)."""
    jac = rrp_tip_jacobian(float(base_yaw) + float(q[0]), float(q[1]), float(q[2]))
    k_eq = task_stiffness(jac, robot.yaw_stiffness, robot.pitch_stiffness, normal, robot.pad_stiffness)
    return float(push) / max(float(k_eq), 1e-6)


def free_the_pad(
    ex: Executive,
    phase: str,
    zero: ForceZero,
    robot,
    threshold: float,
    weight_z: float,
    face_normal=None,
) -> bool:
    """After a stopped move: back the pad off along the face normal until the push is released, then
    take the zero in free air (see the module docstring).

    Args:
        ex: the executive (its tick and its log).
        phase: the phase name the ticks are logged under.
        zero: the executive's sensor zero (re-taken here).
        robot: the robot as the controller believes it (rates, stiffnesses).
        threshold: the push [N] that counts as contact (:func:`bump_threshold`); the pad is free below
            :data:`FREE_FRACTION` of it.
        weight_z: what the sensor reads of the pad's weight along ``z`` [N].
        face_normal: outward normal of the face the pad was meant for or last worked on (``None``:
            none); the pad backs off along it when the push points within :data:`NORMAL_HINT_DEG` of
            it (friction tilts the push off the normal), else along the push.

    Returns:
        False when the pad is still held after the longest back-off (the caller gives up).
    """
    _, tip0 = _hold(ex, phase, STOP_SETTLE, weight_z)
    push, _ = _hold(ex, phase, PUSH_WINDOW, weight_z)
    f0 = float(np.linalg.norm(push))
    free = FREE_FRACTION * threshold
    if f0 <= free:
        ex.event("backoff", f"push {f0:.2f} N after the stop: the pad is free")
        return True
    n = push / f0  # the face pushes the pad along its outward normal
    if face_normal is not None and float(np.asarray(face_normal) @ n) > math.cos(
        math.radians(NORMAL_HINT_DEG)
    ):
        n = np.asarray(face_normal, dtype=float)
    r = ex.readings
    release = release_distance(f0, n, float(r.base[2]), r.q, robot)
    limit = min(BACKOFF_MAX, 1.5 * release + BACKOFF_MARGIN)
    rates = np.asarray(robot.joint_rates, dtype=float)
    lo, hi = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    travel, released_for, extra, f_lp = 0.0, 0.0, 0.0, f0
    a_lp = min(1.0, ex.dt / PUSH_LOWPASS)
    grown = max(GROW_FACTOR * f0, f0 + GROW_MARGIN)
    while travel < limit and extra < BACKOFF_MARGIN:
        r = ex.readings
        jac = boom_jacobian(float(r.base[2]), r.q)
        want = BACKOFF_SPEED * n
        qd = inverse_jacobian(jac) @ want
        # a joint at its limit keeps still; the others go on if they still move the pad away
        qd[((r.q <= lo + 1e-4) & (qd < -1e-9)) | ((r.q >= hi - 1e-4) & (qd > 1e-9))] = 0.0
        scale = min(1.0, float(np.min(rates / np.maximum(np.abs(qd), 1e-12))))
        qd = qd * scale
        along = float((jac @ qd) @ n)  # [m/s] away from the face
        if along < 0.2 * BACKOFF_SPEED * min(scale, 1.0):
            ex.event("backoff", "the joint limits stop the back-off")
            break
        r = ex.step_boom(phase, qd)
        travel += along * ex.dt
        p = contact_push(r, weight_z)
        if p is not None:
            f_now = float(np.linalg.norm(p))
            f_lp += a_lp * (f_now - f_lp)
            if f_lp > grown:  # pushing into something else: not this way
                ex.event("backoff", f"the push grows to {f_lp:.2f} N while backing off: stopped")
                break
            released_for = released_for + ex.dt if f_now <= free else 0.0
        if released_for >= RELEASED_TIME:
            extra += along * ex.dt
    _hold(ex, phase, ZERO_SETTLE, weight_z)
    residual, tip1 = _hold(ex, phase, ZERO_WINDOW, weight_z)
    f_res = float(np.linalg.norm(residual))
    # how far the pad really went along the normal, as the camera saw it (a boom held by something
    # else does not follow its joints)
    seen = float((tip1 - tip0) @ n) if tip0 is not None and tip1 is not None else math.nan
    if released_for >= RELEASED_TIME or f_res <= free:
        zero.add(residual)
        ex.event(
            "backoff",
            f"pad freed {travel:.2f} m along the face normal from {f0:.2f} N; "
            f"zero re-taken in free air ({f_res:.3f} N)",
        )
        return True
    if f_res >= OFFSET_KEPT * f0 and travel >= 1.5 * release and seen >= OFFSET_SEEN * travel:
        zero.add(residual)
        ex.event(
            "rezero",
            f"a push of {f_res:.2f} N stayed while the pad went {seen:.2f} m back (a contact would "
            f"have let go within {release:.2f} m): the sensor's offset, zeroed",
        )
        return True
    ex.event(
        "backoff",
        f"the pad is still held after {travel:.2f} m of back-off ({seen:.2f} m seen by the camera): "
        f"{f_res:.2f} N",
    )
    return False


__all__ = [
    "BACKOFF_MARGIN",
    "NORMAL_HINT_DEG",
    "STOP_SETTLE",
    "BACKOFF_SPEED",
    "BUMP_SAMPLES",
    "BumpDetector",
    "Executive",
    "ForceZero",
    "PAD_MASS",
    "bump_threshold",
    "contact_push",
    "free_the_pad",
    "release_distance",
]
