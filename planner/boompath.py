r"""Boom moves that keep the boom and pad clear of every solid: a joint-space planner.

The runner moves the boom's servos along straight lines in joint space between waypoints
(:class:`sim.motion.JointMove`); the boom itself sags under its weight (:mod:`planner.boomshape`).
:func:`boom_waypoints` returns the servo waypoints of a move (target last) whose every
configuration, with the sagging boom as a capsule of ``boom_radius`` and the pad square held square
to the boom, keeps ``mission.clearance`` from the site's solids and the ground
(:class:`planner.clearance.SiteModel`), trying in this order:

1. the straight joint line;
2. cheap detours, the quickest first (:func:`planner.timing.path_time`): turn aside in yaw and
   back (the benchtop board's lower edge), lift the boom first and lower it last, and the *ray
   move* (:func:`ray_moves`): retract along the boom's own ray to the shortest extension, turn
   there, extend along the target's ray. The planner assigns a stroke to a stance only when the
   ray move to both its ends is clear (:mod:`planner.strokeclear`), so a move between two planned
   strokes, or from and to stowed, always has this way;
3. RRT-Connect (OMPL, :mod:`planner.boomrrt`) in the 3-D real vector space ``[yaw, pitch, ext]``
   inside the joint limits, the collision model as validity checker, seeded and stopped after a
   fixed number of iterations (deterministic), then shortcut;
4. otherwise :class:`BoomPathError` (never the blocked direct line).

Checking a joint line: it is sampled so that no point of the boom or pad moves more than
:data:`SAMPLE_GAP` between two samples, and every sample is checked with the boom radius and the pad
grown by half that gap, so the motion between samples is covered too.

The faces a move leaves and goes to (a panel whose face is at most :data:`OWN_RANGE` in front of the
pad at either end) are its *own*: the pad may touch them (on the way to and from a stroke), and so
may the boom where it lies in front of their face plane (within ``boom_radius + clearance`` of the
plane: see :mod:`planner.strokeclear`); a boom or pad centre that goes behind an own face's plane is
checked against that panel like against any other.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from control.errors import LunarsweepError
from planner.boomrrt import rrt_connect
from planner.boomshape import air_actual, air_pad, air_servo, boom_points
from planner.clearance import SiteModel

#: largest displacement [m] of any point of the boom or pad between two checked samples of a move
SAMPLE_GAP = 0.04
#: a quick first pass over a move checks samples this far apart [m] as they are (no growth): one of
#: them blocked rejects the move at once (it is a configuration of the move)
COARSE_GAP = 0.3
#: largest deviation [m] of the pad from its ray during a ray move (waypoints are added until it holds)
RAY_DEVIATION = 0.01
#: an end of a move leaves or reaches a face when its pad is at most this far in front of it [m]
OWN_RANGE = 0.15
#: the faces a move leaves and reaches are its own only while the pad is this close to one of its ends
#: [m] (leaving and reaching them; in between they are solids like any other, the pad is not dragged
#: across them)
OWN_NEAR = 0.4
#: an access from above comes down onto its standoff from this much higher pitch [rad], staying this
#: far inside the upper pitch limit [rad]
ABOVE_ANGLE = 0.6
ABOVE_RESERVE = 0.05
#: :func:`moves_waypoints`: configurations per move of its quick hull test, and the largest spread
#: [m] of the boom between two of them for the test to apply
HULL_SAMPLES = 7
HULL_EPS = 0.05
#: yaw detours tried [rad] (turn aside by this, change pitch and extension, turn back)
DETOURS = (0.5, -0.5, 1.0, -1.0, 1.5, -1.5)
#: most samples of one joint move
MAX_MOVE_SAMPLES = 20_000


class BoomPathError(LunarsweepError):
    """No clear boom move was found between two configurations."""


class UnresolvedMove(BoomPathError):
    """A joint move along which the sagging boom cannot be sampled finely enough (it jumps)."""


def site_model(site) -> SiteModel:
    """A :class:`SiteModel` from a model or a scenario (one model per scenario, cached on it)."""
    if isinstance(site, SiteModel):
        return site
    cache = getattr(site, "__dict__", {}).get("_site_model")
    if cache is None:
        cache = SiteModel(site)
        object.__setattr__(site, "_site_model", cache)  # (frozen dataclass: a cache, not state)
    return cache


class MoveChecker:
    """Clearance of boom configurations and joint-space moves at one base pose.

    Args:
        site: the site's collision model.
        base_pose: ``(x, y, yaw)`` [m, m, rad].
        own: panel indices the move leaves or reaches (their faces may be touched by the pad).
    """

    def __init__(
        self,
        site: SiteModel,
        base_pose: Sequence[float],
        own: Sequence[int] = (),
        ends: Sequence[np.ndarray] = (),
    ) -> None:
        self.site = site
        sc = site.scenario
        self.robot = sc.robot
        self.gravity = float(sc.site.gravity)
        self.base = np.asarray(base_pose, dtype=float).reshape(3)
        self.own = np.array(sorted(set(int(o) for o in own)), dtype=np.int64)
        #: pad centres (E, 3) at the move's ends: the own faces are exempt only near them
        self.end_tips = self.tips(np.asarray(ends, dtype=float).reshape(-1, 3)) if len(ends) else None
        self.lo = np.asarray(self.robot.joint_lower, dtype=float)
        self.hi = np.asarray(self.robot.joint_upper, dtype=float)
        self.calls = 0

    def actual(self, q_servo: np.ndarray) -> np.ndarray:
        """Actual joints (N, 3) of servo joints (N, 3), in the air."""
        return air_actual(np.atleast_2d(q_servo), self.robot, self.gravity)

    def tips(self, q_servo: np.ndarray) -> np.ndarray:
        """Pad centres (N, 3) [m] of servo configurations (N, 3)."""
        q = self.actual(q_servo)
        return boom_points(np.broadcast_to(self.base, (len(q), 3)), q, self.robot)[1]

    def configs_clear(
        self,
        q_servo: np.ndarray,
        grow: float = 0.5 * SAMPLE_GAP,
        own: np.ndarray | None = None,
        ends: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(N,) bool and culprit codes: servo configurations (N, 3) whose boom and pad keep clear.

        ``grow`` [m] is added to the boom radius and given to the pad as a radius; ``own`` (N, m)
        panel indices per configuration (``-1`` padded; default: the checker's own panels), exempt only
        where the pad is within :data:`OWN_NEAR` of one of the move's ends (``ends``: (N, E, 3) pad
        centres; default: the checker's own; none given: everywhere).
        """
        q = self.actual(q_servo)
        n = len(q)
        self.calls += n
        if own is None:
            own = np.broadcast_to(self.own if len(self.own) else np.array([-1]), (n, max(1, len(self.own))))
        own = np.array(own, dtype=np.int64).reshape(n, -1)
        base = np.broadcast_to(self.base, (n, 3))
        piv, tip = boom_points(base, q, self.robot)
        if ends is None and self.end_tips is not None:
            ends = np.broadcast_to(self.end_tips, (n,) + self.end_tips.shape)
        if ends is not None:
            far = np.linalg.norm(tip[:, None, :] - ends, axis=2).min(axis=1) > OWN_NEAR
            own[far] = -1
        pad = air_pad(base, q, self.robot)
        r = self.robot.boom_radius + grow
        ok_b, cul_b = self.site.clear(np.stack([piv, tip], axis=1), r, own=own)
        ok_p, cul_p = self.site.clear(pad, grow, own=own)
        ok = ok_b & ok_p
        cul = np.where(ok_b, cul_p, cul_b)
        for k in np.unique(own[own >= 0]).tolist():
            rows = np.flatnonzero(np.any(own == k, axis=1) & ok)
            if len(rows):
                ok_o, cul_o = self._behind_own(k, piv[rows], tip[rows], pad[rows], r, grow)
                ok[rows] = ok_o
                cul[rows] = cul_o
        return ok, cul

    def _behind_own(self, k: int, piv, tip, pad, r, grow):
        """The parts of the boom (and the pad) behind own panel ``k``'s face plane, against that panel (every
        other solid is checked by :meth:`configs_clear` already)."""
        n = len(piv)
        ok = np.ones(n, dtype=bool)
        cul = np.full(n, -1, dtype=np.int64)
        p = self.site.scenario.panels[k]
        hp = (piv - p.center) @ p.normal
        ht = (tip - p.center) @ p.normal
        idx = np.flatnonzero((hp < 0.0) | (ht < 0.0))
        if not len(idx):
            return ok, cul
        a, b = piv[idx], tip[idx]
        ha, hb = hp[idx], ht[idx]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ha * hb < 0.0, ha / (ha - hb), 0.0)
        cross = a + t[:, None] * (b - a)
        start = np.where((ha < 0.0)[:, None], a, cross)
        end = np.where((hb < 0.0)[:, None], b, cross)
        o1, c1 = self.site.clear(np.stack([start, end], axis=1), r, ground=False, only=k)
        pad_behind = hb < 0.0
        o2, c2 = np.ones(len(idx), dtype=bool), np.full(len(idx), -1, dtype=np.int64)
        if pad_behind.any():
            o2[pad_behind], c2[pad_behind] = self.site.clear(pad[idx][pad_behind], grow, ground=False, only=k)
        ok[idx] = o1 & o2
        cul[idx] = np.where(o1, c2, c1)
        return ok, cul

    def samples(self, qa: np.ndarray, qb: np.ndarray, gap: float = SAMPLE_GAP) -> np.ndarray:
        """Servo samples (n + 1, 3) of the line ``qa -> qb``, no boom or pad point moving more than
        ``gap`` [m] between consecutive ones (first ``qa``, last ``qb``)."""
        qa, qb = np.asarray(qa, dtype=float), np.asarray(qb, dtype=float)
        e = max(qa[2], qb[2]) + self.robot.pad_width
        d = np.abs(qb - qa)
        n = max(1, math.ceil((e * (d[0] + 1.5 * d[1]) + 1.5 * d[2]) / gap))
        while True:
            s = np.linspace(0.0, 1.0, n + 1)[:, None]
            q = qa + s * (qb - qa)
            qa_ = self.actual(q)
            base = np.broadcast_to(self.base, (len(q), 3))
            pts = np.concatenate(
                [boom_points(base, qa_, self.robot)[1][:, None, :], air_pad(base, qa_, self.robot)], axis=1
            )
            step = np.linalg.norm(np.diff(pts, axis=0), axis=2).max() if n > 0 else 0.0
            if step <= gap:
                return q
            if n >= MAX_MOVE_SAMPLES:  # the sag jumps (a boom too soft for its weight): not a move to make
                raise UnresolvedMove(
                    f"the boom's sag cannot be followed along {qa.tolist()} -> {qb.tolist()}"
                )
            n = min(MAX_MOVE_SAMPLES, math.ceil(n * step / gap * 1.1))

    def path_clear(self, q_from: np.ndarray, waypoints: Sequence[np.ndarray]) -> bool:
        """The moves ``q_from -> waypoints[0] -> ...`` are clear (``q_from`` itself not checked) and
        inside the joint limits."""
        legs, q = [], np.asarray(q_from, dtype=float)
        for w in waypoints:
            w = np.asarray(w, dtype=float)
            if np.any(w < self.lo - 1e-9) or np.any(w > self.hi + 1e-9):
                return False
            legs.append((q, w))
            q = w
        if not legs:
            return True
        try:
            return self._legs_clear(legs)
        except UnresolvedMove:
            return False

    def _legs_clear(self, legs) -> bool:
        coarse = [self.samples(a, b, COARSE_GAP) for a, b in legs]
        if not self.configs_clear(np.vstack([c[1:] for c in coarse]), grow=0.0)[0].all():
            return False
        # pieces between the coarse samples, each decided at once by its hulls where it can be
        pieces = [(c[i], c[i + 1]) for c in coarse for i in range(len(c) - 1)]
        own = np.broadcast_to(
            self.own if len(self.own) else np.array([-1]), (len(pieces), max(1, len(self.own)))
        )
        done = _hull_clear(self, pieces, np.ascontiguousarray(own))
        rest = [pieces[i] for i in np.flatnonzero(~done)]
        if not rest:
            return True
        ok, _ = self.configs_clear(np.vstack([self.samples(a, b)[1:] for a, b in rest]))
        return bool(ok.all())


def own_panels(site: SiteModel, base_pose, q_servo: Sequence[np.ndarray]) -> list[int]:
    """Panels whose face is at most :data:`OWN_RANGE` in front of the pad (and not behind it) at any of
    the servo configurations ``q_servo``: the faces a move leaves or goes to."""
    sc = site.scenario
    q = air_actual(np.atleast_2d(np.asarray(q_servo, dtype=float)), sc.robot, float(sc.site.gravity))
    _, tips = boom_points(np.broadcast_to(np.asarray(base_pose, dtype=float), (len(q), 3)), q, sc.robot)
    grow = sc.robot.pad_width
    reach = OWN_RANGE + grow
    _, sj = site.near(tips - reach, tips + reach)
    out = set()
    for k in np.unique(site.panel_of[sj]).tolist():
        if k < 0:
            continue
        p = sc.panels[k]
        d = tips - p.center
        h = d @ p.normal
        inside = (np.abs(d @ p.u) <= 0.5 * p.width + grow) & (np.abs(d @ p.v) <= 0.5 * p.height + grow)
        if np.any(inside & (h >= -0.01) & (h <= OWN_RANGE)):
            out.add(int(k))
    return sorted(out)


def moves_waypoints(
    site, base_pose: Sequence[float], legs: Sequence[tuple[np.ndarray, np.ndarray]]
) -> list[list[np.ndarray]]:
    """:func:`boom_waypoints` of several moves at one base pose, their direct lines checked in one batch.

    Args:
        legs: ``(q_from, q_to)`` servo joint pairs.

    Raises:
        BoomPathError: as :func:`boom_waypoints`, for the first move that has no clear way.
    """
    model = site_model(site)
    chk = MoveChecker(model, base_pose)
    owns = [own_panels(model, base_pose, [qa, qb]) for qa, qb in legs]
    width = max([1] + [len(o) for o in owns])
    own_arr = np.array([o + [-1] * (width - len(o)) for o in owns], dtype=np.int64).reshape(len(legs), width)
    ends = chk.tips(np.array([q for leg in legs for q in leg], dtype=float).reshape(-1, 3)).reshape(-1, 2, 3)
    lo, hi = chk.lo - 1e-9, chk.hi + 1e-9
    inside = np.array([bool(np.all(np.asarray(qb) >= lo) and np.all(np.asarray(qb) <= hi)) for _, qb in legs])
    short = _hull_clear(chk, legs, own_arr, ends) & inside
    rows, own_rows, end_rows, ranges = [], [], [], []
    n = 0
    for m, (qa, qb) in enumerate(legs):
        if short[m] or not inside[m]:
            ranges.append((n, n))
            continue
        try:
            q = chk.samples(qa, qb)[1:]
        except UnresolvedMove:
            q = np.zeros((0, 3))
            inside[m] = False  # searched for below
        rows.append(q)
        own_rows.append(np.broadcast_to(own_arr[m], (len(q), width)))
        end_rows.append(np.broadcast_to(ends[m], (len(q), 2, 3)))
        ranges.append((n, n + len(q)))
        n += len(q)
    ok = np.zeros(0, dtype=bool)
    if n:
        ok, _ = chk.configs_clear(np.vstack(rows), own=np.vstack(own_rows), ends=np.concatenate(end_rows))
    out = []
    for m, ((qa, qb), o, (i0, i1)) in enumerate(zip(legs, owns, ranges, strict=True)):
        if inside[m] and (short[m] or bool(ok[i0:i1].all())):
            out.append([np.asarray(qb, dtype=float)])
        else:
            out.append(boom_waypoints(base_pose, qa, qb, model, own=o))
    return out


def _hull_clear(chk: MoveChecker, legs, own: np.ndarray, ends: np.ndarray | None = None) -> np.ndarray:
    """(L,) bool: moves proven clear at once by the hulls of a few of their configurations.

    Each move is sampled at :data:`HULL_SAMPLES` configurations; every point of the boom and pad moves
    between two of them by at most twice ``eps``, so the move stays within ``eps`` of the hull of the
    samples' booms (the pivot and their tips) and of the hull of their pad corners. Where ``eps`` is
    small (:data:`HULL_EPS`), those two hulls, grown by it, decide the move; where a sample lies behind
    an own face's plane, or ``eps`` is larger, the move is checked sample by sample. ``ends`` (L, E, 3):
    the pad centres at the ends of the move each piece belongs to; a piece that strays farther than
    :data:`OWN_NEAR` from them has no own faces.
    """
    n_legs = len(legs)
    out = np.zeros(n_legs, dtype=bool)
    if not n_legs:
        return out
    r = chk.robot
    s = np.linspace(0.0, 1.0, HULL_SAMPLES)[None, :, None]
    qa = np.array([a for a, _ in legs], dtype=float)[:, None, :]
    qb = np.array([b for _, b in legs], dtype=float)[:, None, :]
    q = chk.actual((qa + s * (qb - qa)).reshape(-1, 3))
    base = np.broadcast_to(chk.base, (len(q), 3))
    piv, tip = boom_points(base, q, r)
    pad = air_pad(base, q, r).reshape(n_legs, HULL_SAMPLES, 4, 3)
    tip = tip.reshape(n_legs, HULL_SAMPLES, 3)
    step = np.maximum(
        np.linalg.norm(np.diff(tip, axis=1), axis=2).max(axis=1),
        np.linalg.norm(np.diff(pad, axis=1), axis=3).max(axis=(1, 2)),
    )
    eps = 0.5 * step + 1e-6
    cand = eps <= HULL_EPS
    own = np.array(own, dtype=np.int64)
    if ends is None and chk.end_tips is not None:
        ends = np.broadcast_to(chk.end_tips, (n_legs,) + chk.end_tips.shape)
    if ends is not None:
        reach = np.linalg.norm(tip[:, :, None, :] - np.asarray(ends)[:, None, :, :], axis=3).min(axis=2)
        own[reach.max(axis=1) > OWN_NEAR] = -1
    for k in np.unique(own[own >= 0]).tolist():
        p = chk.site.scenario.panels[k]
        rows = np.any(own == k, axis=1)
        behind = (((tip - p.center) @ p.normal).min(axis=1) < 0.0) | ((piv[0] - p.center) @ p.normal < 0.0)
        cand &= ~(rows & behind)
    idx = np.flatnonzero(cand)
    if not len(idx):
        return out
    boom = np.concatenate([np.broadcast_to(piv[0], (len(idx), 1, 3)), tip[idx]], axis=1)
    ok, _ = chk.site.clear(boom, r.boom_radius + eps[idx], own=own[idx])
    idx = idx[ok]
    if len(idx):
        ok, _ = chk.site.clear(pad[idx].reshape(len(idx), -1, 3), eps[idx], own=own[idx])
        out[idx[ok]] = True
    return out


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
    leave = access_in(q_from, robot, gravity, out_family)[::-1][1:]  # from q_from back to its stub
    out = list(leave)
    if via_stow:
        from planner.timing import stow_q

        out.append(stow_q(robot))
    out += access_in(q_to, robot, gravity, in_family)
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


def _detours(qa: np.ndarray, qb: np.ndarray, robot, gravity: float) -> list[list[np.ndarray]]:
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
    for fa in ("ray", "above"):
        for fb in ("ray", "above"):
            for via in (False, True):
                out.append(ray_moves(qa, qb, robot, gravity, via_stow=via, out_family=fa, in_family=fb))
    return out


def boom_waypoints(
    base_pose: Sequence[float],
    q_from: Sequence[float],
    q_to: Sequence[float],
    site,
    own: Sequence[int] | None = None,
) -> list[np.ndarray]:
    """Servo waypoints of a clear boom move from ``q_from`` to ``q_to`` (``q_to`` last, ``q_from`` not
    included).

    Args:
        base_pose: ``(x, y, yaw)`` [m, m, rad].
        q_from, q_to: servo joints ``[yaw, pitch, ext]`` [rad, rad, m] (the encoders' side).
        site: the :class:`planner.clearance.SiteModel`, or the scenario (its model is built once).
        own: the panels the move leaves or reaches (default: found from the ends, :func:`own_panels`).

    Raises:
        BoomPathError: no clear move was found (the message names what blocks the direct line).
    """
    model = site_model(site)
    robot = model.scenario.robot
    gravity = float(model.scenario.site.gravity)
    qa, qb = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    if own is None:
        own = own_panels(model, base_pose, [qa, qb])
    chk = MoveChecker(model, base_pose, own, ends=[qa, qb])
    if chk.path_clear(qa, [qb]):
        return [qb]
    from planner.timing import path_time

    cands = sorted(_detours(qa, qb, robot, gravity), key=lambda w: path_time(qa, w, robot))
    for wp in cands:
        if chk.path_clear(qa, wp):
            return [np.asarray(w, dtype=float) for w in wp]
    wp = rrt_connect(chk, qa, qb)
    if wp is not None:
        return wp
    try:
        ok, cul = chk.configs_clear(chk.samples(qa, qb)[1:])
        what = model.culprit_name(int(cul[np.argmin(ok)])) if not ok.all() else "a joint limit"
    except UnresolvedMove:
        what = "a sag the boom model cannot follow"
    raise BoomPathError(
        f"no clear boom move from {np.round(qa, 4).tolist()} to {np.round(qb, 4).tolist()} at "
        f"base pose {np.round(np.asarray(base_pose, float), 3).tolist()}: the direct move "
        f"meets {what}, and no detour or searched path is clear"
    )


__all__ = [
    "ABOVE_ANGLE",
    "ABOVE_RESERVE",
    "BoomPathError",
    "MoveChecker",
    "OWN_RANGE",
    "RAY_DEVIATION",
    "SAMPLE_GAP",
    "above_pitch",
    "access_in",
    "boom_waypoints",
    "moves_waypoints",
    "own_panels",
    "ray_moves",
    "site_model",
]
