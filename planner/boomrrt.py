"""RRT-Connect (OMPL) for a boom move that no direct line or detour makes clear.

Called by :func:`planner.boompath.boom_waypoints`.

The search runs in the 3-D real vector space ``[yaw, pitch, ext]`` of the servo joints inside their
limits, with :meth:`planner.boompath.MoveChecker.configs_clear` as validity checker; it is seeded and
stopped after :data:`RRT_ITERATIONS` iterations, so the same move always gives the same path, then
shortcut greedily and every leg checked finely (:meth:`~planner.boompath.MoveChecker.path_clear`).
"""

from __future__ import annotations

import numpy as np

#: RRT-Connect: iteration cap, range [rad or m], motion validation step [rad or m]
RRT_ITERATIONS = 1000
RRT_RANGE = 0.5
RRT_RESOLUTION = 0.05
#: seed of the RRT-Connect search (the same move always gives the same path)
RRT_SEED = 12345


def rrt_connect(chk, qa: np.ndarray, qb: np.ndarray) -> list[np.ndarray] | None:
    """Seeded RRT-Connect in servo joint space, then a greedy shortcut; None when nothing is found."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(RRT_SEED)
    space = ob.RealVectorStateSpace(3)
    b = ob.RealVectorBounds(3)
    for i in range(3):
        b.setLow(i, float(chk.lo[i]))
        b.setHigh(i, float(chk.hi[i]))
    space.setBounds(b)
    si = ob.SpaceInformation(space)

    def valid(s) -> bool:
        return bool(chk.configs_clear(np.array([[s[0], s[1], s[2]]]))[0][0])

    si.setStateValidityChecker(valid)
    space.setup()
    space.setLongestValidSegmentFraction(min(1.0, RRT_RESOLUTION / space.getMaximumExtent()))
    si.setup()
    start, goal = space.allocState(), space.allocState()
    for i in range(3):
        start[i], goal[i] = float(qa[i]), float(qb[i])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal, 1e-9)
    planner = og.RRTConnect(si)
    planner.setRange(RRT_RANGE)
    planner.setProblemDefinition(pdef)
    planner.setup()
    count = [0]

    def stop() -> bool:
        count[0] += 1
        return count[0] > RRT_ITERATIONS

    planner.solve(ob.PlannerTerminationCondition(stop))
    if not pdef.hasExactSolution():
        return None
    path = pdef.getSolutionPath()
    pts = [np.array([path.getState(i)[j] for j in range(3)]) for i in range(path.getStateCount())]
    pts[0], pts[-1] = qa.copy(), qb.copy()
    # greedy shortcut, then the exact (fine) check of every leg
    out, i = [pts[0]], 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not chk.path_clear(pts[i], [pts[j]]):
            j -= 1
        out.append(pts[j])
        i = j
    if not chk.path_clear(qa, out[1:]):
        return None
    return out[1:]


__all__ = ["RRT_ITERATIONS", "RRT_RANGE", "RRT_RESOLUTION", "RRT_SEED", "rrt_connect"]
