r"""Where to look at the boom's sag before the first deploy, while its stiffness is still unknown.

The planner routes every boom move clear of the solids for the boom's *nominal* sag. The executive
identifies the real compliance from the sag the vision sees (:mod:`control.compliance`), but its first
look comes at the first stroke's standoff, after the deploy: a boom half as stiff as assumed sags twice
as far on the way (1.0 m instead of 0.5 m at 6.4 m of extension on the VSAT strip), and its deploy,
clear for the nominal sag, ran the boom into the panel above the stroke (2.8 mm, 43 N) before anything
could be identified.

Until the compliance is identified, the first deploy is therefore checked for a boom
:data:`SOFTEST` times as compliant as assumed too (the robustness the product claims: stiffnesses
50 % off). When its route is clear for that boom as well, nothing changes. Otherwise
:func:`look_prefix` returns the route up to the last configuration up to which it is clear for both
booms: the executive moves there, looks (identifying the compliance), and routes the rest with the
identified boom. The look is taken at the last waypoint of the route the soft boom reaches clear (the
boom stops there anyway: no extra stop, the look's one bending period is all it costs); when it reaches
none, at the farthest clear point of the first leg, found by bisection (:data:`BISECTIONS` steps,
:class:`planner.boompath.MoveChecker` samples every leg at least every
:data:`planner.boompath.SAMPLE_GAP`). The planner's time model (:func:`planner.timing.stance_times`)
counts the look in the mission's first deploy, as the executive (``sim/runner.py``) takes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from planner.boompath import MoveChecker, own_panels, site_model

#: compliance, as a multiple of the assumed one, a deploy is checked for before any look [-]
SOFTEST = 2.0
#: bisection steps along the first leg the soft boom cannot follow
BISECTIONS = 12
#: shortest useful look: a prefix whose end lies within this of the route's start (joint-space norm)
#: says nothing new about the sag, the route is taken as planned [rad or m]
MIN_PREFIX = 0.05


def softened(scenario, scale: float):
    """The scenario with its robot's boom springs ``scale`` times as compliant (yaw and pitch)."""
    r = scenario.robot
    robot = replace(r, yaw_stiffness=r.yaw_stiffness / scale, pitch_stiffness=r.pitch_stiffness / scale)
    return replace(scenario, robot=robot)


def look_prefix(
    base_pose: Sequence[float], q_from: Sequence[float], route: Sequence[Sequence[float]], scenario,
    scale: float = SOFTEST,
) -> list[np.ndarray] | None:
    """The first part of ``route`` (from ``q_from``) that a boom ``scale`` times as compliant also
    follows clear, ending where the look is taken (its last waypoint reached clear, else the farthest
    clear point of the first leg); ``None`` when the whole route is clear for it (or
    the clear part is too short to be worth a look).

    Args:
        base_pose: ``(x, y, yaw)`` [m, m, rad].
        q_from: servo joints where the move starts [rad, rad, m].
        route: the move's servo waypoints (clear for the nominal boom), its end last.
        scenario: the scenario the route was planned in (its solids and robot).
        scale: the compliance checked, a multiple of the assumed one.
    """
    soft = site_model(softened(scenario, scale))
    q0 = np.asarray(q_from, dtype=float)
    wps = [np.asarray(w, dtype=float) for w in route]
    if not wps:
        return None
    ends = [q0, wps[-1]]
    chk = MoveChecker(soft, base_pose, own_panels(soft, base_pose, ends), ends=ends)
    if chk.path_clear(q0, wps):
        return None
    done: list[np.ndarray] = []
    a = q0
    for b in wps:
        if chk.path_clear(a, [b]):
            done.append(b)
            a = b
            continue
        lo, hi = 0.0, 1.0  # fraction of a -> b that is clear: lo is, hi is not
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            if chk.path_clear(a, [a + mid * (b - a)]):
                lo = mid
            else:
                hi = mid
        if lo > 0.0 and not done:
            done.append(a + lo * (b - a))
        break
    if not done or float(np.linalg.norm(done[-1] - q0)) < MIN_PREFIX:
        return None
    return done


__all__ = ["BISECTIONS", "MIN_PREFIX", "SOFTEST", "look_prefix", "softened"]
