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
from planner.boomaccess import (  # the access moves live there; re-exported here for the callers
    ABOVE_ANGLE,
    ABOVE_RESERVE,
    RAY_DEVIATION,
    above_pitch,
    access_in,
    detours,
    ray_moves,
)
from planner.boomrrt import rrt_connect
from planner.boomshape import air_actual, air_pad, boom_points
from planner.clearance import SiteModel

#: largest displacement [m] of any point of the boom or pad between two checked samples of a move
SAMPLE_GAP = 0.04
#: a quick first pass over a move checks samples this far apart [m] as they are (no growth): one of
#: them blocked rejects the move at once (it is a configuration of the move)
COARSE_GAP = 0.3
#: an end of a move leaves or reaches a face when its pad is at most this far in front of it [m]
OWN_RANGE = 0.15
#: the faces a move leaves and reaches are its own only while the pad is this close to one of its ends
#: [m] (leaving and reaching them; in between they are solids like any other, the pad is not dragged
#: across them)
OWN_NEAR = 0.4
#: :func:`moves_waypoints`: configurations per move of its quick hull test, and the largest spread
#: [m] of the boom between two of them for the test to apply
HULL_SAMPLES = 7
HULL_EPS = 0.05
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
        self._leg_cache: dict[tuple[bytes, bytes], bool] = {}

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
        # a leg's verdict depends on its two ends only: legs that several candidate paths share (the
        # detours' accesses) are decided once per checker
        keys = [(a.tobytes(), b.tobytes()) for a, b in legs]
        if any(self._leg_cache.get(k) is False for k in keys):
            return False
        todo = list(dict.fromkeys(k for k in keys if k not in self._leg_cache))
        if not todo:
            return True
        first = {k: leg for k, leg in zip(keys, legs, strict=True)}
        verdict = self._legs_clear([first[k] for k in todo])
        for k, ok in zip(todo, verdict, strict=True):
            if ok is not None:
                self._leg_cache[k] = ok
        return all(v is True for v in verdict)

    def _legs_clear(self, legs) -> list[bool | None]:
        """Per leg: clear (True), not (False), or not decided (None: another leg failed first)."""
        coarse = []
        for a, b in legs:
            try:
                coarse.append(self.samples(a, b, COARSE_GAP))
            except UnresolvedMove:
                return [None] * len(coarse) + [False] + [None] * (len(legs) - len(coarse) - 1)
        ok_c = self.configs_clear(np.vstack([c[1:] for c in coarse]), grow=0.0)[0]
        cut = np.cumsum([0] + [len(c) - 1 for c in coarse])
        leg_ok = [bool(ok_c[cut[i] : cut[i + 1]].all()) for i in range(len(legs))]
        if not all(leg_ok):
            return [None if ok else False for ok in leg_ok]
        # pieces between the coarse samples, each decided at once by its hulls where it can be
        pieces = [(c[i], c[i + 1]) for c in coarse for i in range(len(c) - 1)]
        owner = np.repeat(np.arange(len(legs)), [len(c) - 1 for c in coarse])
        own = np.broadcast_to(
            self.own if len(self.own) else np.array([-1]), (len(pieces), max(1, len(self.own)))
        )
        done = _hull_clear(self, pieces, np.ascontiguousarray(own))
        rest = np.flatnonzero(~done)
        if not len(rest):
            return [True] * len(legs)
        fine, rows = [], []
        for i in rest.tolist():
            try:
                smp = self.samples(*pieces[i])[1:]
            except UnresolvedMove:
                return [False if m == owner[i] else None for m in range(len(legs))]
            fine.append(smp)
            rows.append(np.full(len(smp), owner[i]))
        ok, _ = self.configs_clear(np.vstack(fine))
        rows = np.concatenate(rows)
        bad = np.zeros(len(legs), dtype=bool)
        bad[rows[~ok]] = True
        return [not b for b in bad.tolist()]


def own_panels(site: SiteModel, base_pose, q_servo: Sequence[np.ndarray]) -> list[int]:
    """Panels whose face is at most :data:`OWN_RANGE` in front of the pad (and not behind it) at any of
    the servo configurations ``q_servo``: the faces a move leaves or goes to."""
    q = np.atleast_2d(np.asarray(q_servo, dtype=float))
    return own_panels_groups(site, base_pose, q[None])[0]


def own_panels_groups(site: SiteModel, base_pose, q_groups: np.ndarray) -> list[list[int]]:
    """:func:`own_panels` of several groups of servo configurations (G, n, 3) at once (one per move)."""
    sc = site.scenario
    q_groups = np.asarray(q_groups, dtype=float)
    n_g, n_q = q_groups.shape[:2]
    q = air_actual(q_groups.reshape(-1, 3), sc.robot, float(sc.site.gravity))
    _, tips = boom_points(np.broadcast_to(np.asarray(base_pose, dtype=float), (len(q), 3)), q, sc.robot)
    grow = sc.robot.pad_width
    reach = OWN_RANGE + grow
    ti, sj = site.near(tips - reach, tips + reach)
    k = site.panel_of[sj]
    g = ti // n_q
    pair = np.unique(np.column_stack([g[k >= 0], k[k >= 0]]).reshape(-1, 2), axis=0)  # (group, panel)
    out: list[list[int]] = [[] for _ in range(n_g)]
    if not len(pair):
        return out
    pg, pk = pair[:, 0], pair[:, 1]
    center = np.array([p.center for p in sc.panels])[pk]
    normal = np.array([p.normal for p in sc.panels])[pk]
    u = np.array([p.u for p in sc.panels])[pk]
    v = np.array([p.v for p in sc.panels])[pk]
    half_w = np.array([0.5 * p.width for p in sc.panels])[pk]
    half_h = np.array([0.5 * p.height for p in sc.panels])[pk]
    hit = np.zeros(len(pair), dtype=bool)
    tips = tips.reshape(n_g, n_q, 3)
    for i in range(n_q):
        d = tips[pg, i] - center
        h = np.einsum("ij,ij->i", d, normal)
        inside = (np.abs(np.einsum("ij,ij->i", d, u)) <= half_w + grow) & (
            np.abs(np.einsum("ij,ij->i", d, v)) <= half_h + grow
        )
        hit |= inside & (h >= -0.01) & (h <= OWN_RANGE)
    for gi, ki in zip(pg[hit].tolist(), pk[hit].tolist(), strict=True):
        out[gi].append(int(ki))
    return out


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
    ends_q = np.array([[qa, qb] for qa, qb in legs], dtype=float).reshape(-1, 2, 3)
    owns = own_panels_groups(model, base_pose, ends_q)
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

    cands = sorted(detours(qa, qb, robot, gravity), key=lambda w: path_time(qa, w, robot))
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
    "own_panels_groups",
    "ray_moves",
    "site_model",
]
