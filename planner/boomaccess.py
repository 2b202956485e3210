r"""Access moves and detours of the boom: the waypoint lists :mod:`planner.boompath` checks.

An access comes from the boom turned at its shortest extension to a standoff, along the standoff's own
ray (``"ray"``) or along a ray :data:`ABOVE_ANGLE` higher and then down onto it (``"above"``)
(:func:`access_in`); a *ray move* between two configurations leaves one the reverse way of its access,
turns at the shortest extension and comes in to the other (:func:`ray_moves`). :func:`detours` lists
the cheap detours :func:`planner.boompath.boom_waypoints` tries when a direct joint line is blocked.
Along a ray the actual boom direction is held by servo waypoints: the pitch servo follows the sag
(:mod:`planner.boomshape`), which grows with the extension.
"""

from __future__ import annotations

import math

import numpy as np

from planner.boomshape import air_actual, air_servo

#: largest deviation [m] of the pad from its ray during a ray move (waypoints are added until it holds)
RAY_DEVIATION = 0.01
#: an access from above comes down onto its standoff from this much higher pitch [rad], staying this
#: far inside the upper pitch limit [rad]
ABOVE_ANGLE = 0.6
ABOVE_RESERVE = 0.05
#: yaw detours tried [rad] (turn aside by this, change pitch and extension, turn back)
DETOURS = (0.5, -0.5, 1.0, -1.0, 1.5, -1.5)


def above_pitch(robot, pitch: float) -> float:
    """Actual pitch [rad] from which an access *from above* comes down onto a standoff at ``pitch``:
    :data:`ABOVE_ANGLE` higher, inside the pitch limit (less a small reserve)."""
    return min(float(pitch) + ABOVE_ANGLE, float(robot.pitch_limits[1]) - ABOVE_RESERVE)


def access_in(q_to: np.ndarray, robot, gravity: float, family: str) -> list[np.ndarray]:
    """Servo waypoints from the boom turned at its shortest extension to ``q_to`` (servo joints), the
    first being that turned configuration (the *stub*).

    ``family``: ``"ray"``: extend along the ray of ``q_to``'s actual boom; ``"above"``: extend along
    the ray :data:`ABOVE_ANGLE` higher, then lower the boom onto ``q_to`` at its extension. Along a
    ray the actual boom direction is held by servo waypoints (the pitch servo follows the sag, which
    grows with the extension), as many as keep the pad within :data:`RAY_DEVIATION` of the ray.
    """
    e_min = float(robot.extension_limits[0])
    qb = air_actual(np.asarray(q_to, dtype=float)[None], robot, gravity)[0]
    if family == "ray":
        out = _ray(qb, e_min, qb[2], robot, gravity, include_start=True)
        out[-1] = np.asarray(q_to, dtype=float)
    elif family == "above":
        top = np.array([qb[0], above_pitch(robot, qb[1]), qb[2]])
        out = _ray(top, e_min, qb[2], robot, gravity, include_start=True) + [np.asarray(q_to, dtype=float)]
    else:
        raise ValueError(f"family must be 'ray' or 'above', not {family!r}")
    lo, hi = np.asarray(robot.joint_lower, dtype=float), np.asarray(robot.joint_upper, dtype=float)
    return [np.clip(w, lo, hi) for w in out]  # as the runner clips its aim (a standoff at a limit)


def ray_moves(
    q_from: np.ndarray,
    q_to: np.ndarray,
    robot,
    gravity: float,
    via_stow: bool = False,
    out_family: str = "ray",
    in_family: str = "ray",
) -> list[np.ndarray]:
    """An access move ``q_from -> q_to`` (servo joints): leave ``q_from`` the reverse way of
    :func:`access_in` (``out_family``), turn at the shortest extension (``via_stow``: through the
    stowed boom, the way the planner checks when a solid stands near the pivot), come in to ``q_to``
    (``in_family``). Returns the waypoints (``q_to`` last)."""
    return _join_access(
        q_from, access_in(q_from, robot, gravity, out_family), access_in(q_to, robot, gravity, in_family),
        robot, via_stow,
    )


def _join_access(q_from, leave_in: list, come_in: list, robot, via_stow: bool) -> list[np.ndarray]:
    """:func:`ray_moves` from the :func:`access_in` waypoints of its two ends (``leave_in`` of ``q_from``,
    run backwards, then ``come_in``), copied (the same access may serve several detours)."""
    out = [np.array(w, dtype=float) for w in leave_in[::-1][1:]]  # from q_from back to its stub
    if via_stow:
        from planner.timing import stow_q

        out.append(stow_q(robot))
    out += [np.array(w, dtype=float) for w in come_in]
    return _dedupe([np.asarray(q_from, dtype=float)] + out)[1:]


def _ray(
    q_actual: np.ndarray, e0: float, e1: float, robot, gravity: float, include_start: bool = False
) -> list[np.ndarray]:
    """Servo waypoints along the actual ray of ``q_actual`` from extension ``e0`` to ``e1``."""
    if abs(e1 - e0) < 1e-12:
        q = np.array([q_actual[0], q_actual[1], e0])
        return [air_servo(q, robot, gravity)] if include_start else []
    # the servo pitch follows the sag, a quadratic in the extension: a linear interpolation between
    # waypoints de apart errs by g rho cos(pitch) de^2 / (8 k) (the pad by that times the extension)
    e_far = max(e0, e1)
    ga = gravity * _moment_of(robot, e_far)
    gain = 1.0 / max(1e-3, 1.0 - ga / robot.pitch_stiffness)
    curv = gravity * robot.linear_density * abs(math.cos(q_actual[1])) * gain * e_far
    n = (
        1
        if curv <= 0.0
        else max(
            1, math.ceil(abs(e1 - e0) / math.sqrt(8.0 * robot.pitch_stiffness * 0.8 * RAY_DEVIATION / curv))
        )
    )
    while True:
        es = np.linspace(e0, e1, n + 1)
        wp = air_servo(
            np.column_stack([np.full(n + 1, q_actual[0]), np.full(n + 1, q_actual[1]), es]), robot, gravity
        )
        if n >= 64 or _ray_deviation(wp, q_actual[1], robot, gravity) <= RAY_DEVIATION:
            break
        n *= 2
    out = list(wp) if include_start else list(wp[1:])
    return out


def _ray_deviation(wp: np.ndarray, pitch: float, robot, gravity: float) -> float:
    """Largest distance [m] of the pad from the ray of pitch ``pitch`` between servo waypoints ``wp``."""
    s = np.linspace(0.0, 1.0, 17)[1:-1, None, None]
    q = air_actual(wp[:-1][None] + s * (wp[1:] - wp[:-1])[None], robot, gravity)
    return float(np.max(np.abs(np.sin(q[..., 1] - pitch)) * q[..., 2]))


def _moment_of(robot, ext: float) -> float:
    """:math:`\\rho e^2/2 + m_t e` [kg m] of the boom at extension ``ext``."""
    return 0.5 * robot.linear_density * ext * ext + robot.tip_mass * ext


def _dedupe(path: list[np.ndarray]) -> list[np.ndarray]:
    out = [path[0]]
    for w in path[1:]:
        if not np.allclose(w, out[-1], atol=1e-12, rtol=0.0):
            out.append(w)
    return out


def detours(qa: np.ndarray, qb: np.ndarray, robot, gravity: float) -> list[list[np.ndarray]]:
    """Cheap detours ``qa -> qb`` (waypoint lists, ``qb`` last), in no particular order."""
    lo, hi = np.asarray(robot.joint_lower, dtype=float), np.asarray(robot.joint_upper, dtype=float)
    out = []
    for dy in DETOURS:
        w1 = np.array([qa[0] + dy, qa[1], qa[2]])
        w2 = np.array([qb[0] + dy, qb[1], qb[2]])
        if lo[0] <= w1[0] <= hi[0] and lo[0] <= w2[0] <= hi[0]:
            out.append([w1, w2, qb])
    top = min(hi[1], max(qa[1], qb[1]) + 0.6)
    if top > max(qa[1], qb[1]) + 1e-6:
        out.append([np.array([qa[0], top, qa[2]]), np.array([qb[0], top, qb[2]]), qb])
    fams = ("ray", "above")
    leave = {f: access_in(qa, robot, gravity, f) for f in fams}  # each access once, not once per detour
    come = {f: access_in(qb, robot, gravity, f) for f in fams}
    for fa in fams:
        for fb in fams:
            for via in (False, True):
                out.append(_join_access(qa, leave[fa], come[fb], robot, via))
    return out


__all__ = ["ABOVE_ANGLE", "ABOVE_RESERVE", "DETOURS", "RAY_DEVIATION", "above_pitch", "access_in", "detours",
           "ray_moves"]
