r"""The planning pipeline (``spec/plan.md``, ``lunarsweep.plan/1``).

Stages (``DESIGN.md``): coverage (:mod:`planner.coverage`) → reachability and clearance
(:mod:`planner.reach`, :mod:`planner.strokeclear`, :mod:`planner.reachtable`) → stances
(:mod:`planner.stances`, :mod:`planner.assign`) → order (:mod:`planner.order`) → drives
(:mod:`planner.drives`) → plan (:mod:`planner.planbuild`, :mod:`planner.planfile`). The plan is
verified from its own rounded numbers before it is returned (:func:`planner.planbuild.build_plan`).

Public entry points: :func:`plan_scenario`, :func:`write_plan`, :func:`plan_command` (for the CLI),
:class:`NoPlanError`, :func:`dumps_plan`, :func:`last_plan_info`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from control.errors import InputError
from planner.assign import assign_pieces, cover_elements
from planner.clearance import SiteModel
from planner.collision import plan_checker
from planner.coverage import face_lanes
from planner.drives import DriveError, plan_drive
from planner.field import Scenario
from planner.lattice import DriveLattice, Junction
from planner.order import order_stances
from planner.parallel import WorkerError, map_slices, ordered_map, resolve_workers
from planner.planbuild import NoPlanError, build_plan
from planner.planfile import dumps_plan, rnd, write_plan
from planner.reach import ReachModel
from planner.reachtable import build_reach_table
from planner.stances import cover_lower_bound, generate_candidates, set_cover
from planner.uncovered import UNDRIVABLE_TEXT, explain_uncovered

#: fields with at least this many panels report progress
PROGRESS_PANELS = 50
#: set cover is solved exactly (MILP) on fields with at most this many panels
EXACT_PANELS = 30
#: tile side of the heuristic set cover [m]: larger tiles (better covers, slower MILPs) on
#: instances with at most TILE_SMALL_ROWS elements
TILE_SMALL, TILE_LARGE, TILE_SMALL_ROWS = 20.0, 12.0, 3000
#: at most this many faces get second-round (dense) stance candidates; beyond, the first round stands
DENSE_MAX_PANELS = 40
#: fewer legs than this are driven in process
DRIVE_MIN_LEGS = 20
#: fewer poses than this join the lattice in process (forking costs more than it saves)
CONNECT_MIN_POSES = 2000


class _Timer:
    """Wall and CPU time per named stage [s] (``with timer("reach"): ...``), summed over repeats."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self._name = ""
        self._t = self._c = 0.0

    def __call__(self, name: str) -> _Timer:
        self._name = name
        return self

    def __enter__(self) -> None:
        self._t, self._c = time.perf_counter(), time.process_time()

    def __exit__(self, *exc) -> None:
        n = self._name
        self.seconds[n] = self.seconds.get(n, 0.0) + time.perf_counter() - self._t
        self.cpu[n] = self.cpu.get(n, 0.0) + time.process_time() - self._c


def _key(pose: np.ndarray) -> tuple:
    """A candidate pose as a dictionary key (the candidates are de-duplicated at 1e-4)."""
    return tuple(np.round(np.asarray(pose, dtype=float) * 1e4).astype(np.int64).tolist())


def _drivable(poses: np.ndarray, checker, lattice: DriveLattice, start: np.ndarray, junction: dict,
              timer: _Timer, workers: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """De-duplicated candidate poses and their ``free`` and ``drivable`` masks.

    Junctions to the lattice (:meth:`planner.lattice.DriveLattice.connect`) are found for the free poses
    not in ``junction`` yet and stored in it by :func:`_key`; the start pose joins at the lattice's root.
    """
    key = np.round(poses * 1e4).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    poses = poses[np.sort(first)]
    free = checker.free(poses)
    with timer("drivability"):
        todo = [i for i in np.flatnonzero(free).tolist() if _key(poses[i]) not in junction]
        at_start = [i for i in todo if np.array_equal(poses[i], start)]
        for i in at_start:
            junction[_key(poses[i])] = lattice.start_junction()
        rest = [i for i in todo if i not in at_start]
        rest_poses = poses[rest]
        joined = map_slices(lambda a, b: lattice.connect(rest_poses[a:b]), len(rest), workers,
                            min_items=CONNECT_MIN_POSES)
        for i, j in zip(rest, joined, strict=True):
            junction[_key(poses[i])] = j
    drivable = np.array([bool(free[i]) and junction.get(_key(p)) is not None for i, p in enumerate(poses)])
    return poses, free, drivable


def plan_scenario(scenario: Scenario, seed: int = 0,
                  progress: Callable[[str], None] | None = None, *, with_bound: bool = False,
                  workers: int | None = 1) -> dict:
    """Plan a scenario and return the plan (``spec/plan.md``) as a JSON-ready dict.

    Args:
        scenario: a validated scenario (:func:`planner.scenario.load_scenario`).
        seed: seed of every random choice (drive searches).
        progress: called with one-line status messages (stderr in the CLI).
        with_bound: on fields solved heuristically (more than :data:`EXACT_PANELS`
            panels), also compute a lower bound on the stance count (LP relaxation or
            Lagrangian), reported through ``progress`` and :func:`last_plan_info`.
        workers: processes for the stages that split by panel, pose, leg or stance (reach table,
            lattice junctions, drives, plan build; :mod:`planner.parallel`); 1 plans in this process,
            None takes :func:`planner.parallel.default_workers`. The plan does not depend on it.

    Raises:
        NoPlanError: nothing can be cleaned, or no stance can be driven to.
    """
    t0 = time.perf_counter()
    workers = resolve_workers(workers)
    say = progress or (lambda _msg: None)
    robot, mission, site = scenario.robot, scenario.mission, scenario.site
    n_panels = len(scenario.panels)
    loud = n_panels >= PROGRESS_PANELS
    timer = _Timer()
    model = ReachModel(robot, site.gravity, mission.force)
    site_model = SiteModel(scenario)
    lanes = face_lanes(scenario.panels, robot.pad_width, mission.overlap, mission.stroke_axis)
    checker = plan_checker(scenario)
    start = np.array(site.start, dtype=float)
    with timer("drivability"):
        lattice = DriveLattice(checker, robot, start)
    if loud:
        say(f"drives: {lattice.reached} lattice states reachable from the start")
    poses, _owner = generate_candidates(scenario)
    poses = np.vstack([poses, start[None]])  # cleaning from where the rover stands is allowed
    junction: dict[tuple, Junction] = {}
    # drivability before reachability and the set cover: a candidate is evaluated (and offered) only with
    # a checked drive from the start (the same drive reversed brings the rover back)
    all_poses, free, drivable = _drivable(poses, checker, lattice, start, junction, timer, workers)
    start_txt = tuple(round(v, 3) for v in site.start)
    if not drivable.any():
        raise NoPlanError(
            f"scenario {scenario.name!r}: the start pose {start_txt} cannot reach "
            f"any stance: none of the {int(free.sum())} collision-free candidate stances can be driven to "
            "(walled off by keep-outs, panels or the site bounds: the rover footprint, keeping "
            f"{mission.clearance:g} m from panels and tall keep-outs, cannot pass)")
    fposes = all_poses[drivable]
    if loud:
        say(f"stances: {int(free.sum())}/{len(all_poses)} candidate poses are collision-free, "
            f"{len(fposes)} can be driven to; {len(lanes)} strokes on {n_panels} panels")
    with timer("reach"):
        table = build_reach_table(scenario, lanes, fposes, model, say if loud else None, site=site_model,
                                  workers=workers)
    # second round: faces with a lane no first-round stance reaches whole get dense candidates
    # (oblique approaches, more headings, finer distances)
    whole = np.zeros(len(lanes), dtype=bool)
    whole[table.whole_lane] = True
    short = sorted({lanes[i].panel for i in np.nonzero(~whole)[0].tolist()})
    if short and len(short) <= DENSE_MAX_PANELS:
        extra, _ = generate_candidates(scenario, short, dense=True)
        all_poses, free, drivable = _drivable(
            np.vstack([all_poses, extra]), checker, lattice, start, junction, timer, workers
        )
        fposes = all_poses[drivable]
        if loud:
            say(f"stances: {len(short)} faces not reached whole, {len(fposes)} drivable candidates "
                "with dense ones")
        with timer("reach"):
            table = build_reach_table(scenario, lanes, fposes, model, say if loud else None, site=site_model,
                                  workers=workers)
    banned: set[int] = set()  # (every candidate of the table can be driven to)
    # tie-breaker between minimum covers: the smallest stability margin over what a candidate reaches
    preference = np.full(len(fposes), 0.0)
    if len(table.whole_cand):
        worst = np.full(len(fposes), np.inf)
        np.minimum.at(worst, table.whole_cand, table.whole_margin)
        preference = np.where(np.isfinite(worst), worst, 0.0)
    mat, lanes_whole, runs = cover_elements(table, len(lanes), len(fposes), banned)
    if mat.shape[0] == 0:
        reasons = explain_uncovered(scenario, lanes, table, [], all_poses, free, drivable, model,
                                    site=site_model)
        lines = "; ".join(f"{p['panel']}: {p['reason']}" for p in reasons)
        if reasons and all(UNDRIVABLE_TEXT in p["reason"] for p in reasons):
            raise NoPlanError(
                f"scenario {scenario.name!r}: the start pose {start_txt} cannot "
                "reach any stance that reaches a face: they are walled off by keep-outs, panels or the site "
                f"bounds (the rover footprint, keeping {mission.clearance:g} m from panels and tall "
                f"keep-outs, cannot pass) ({lines})")
        raise NoPlanError(f"scenario {scenario.name!r}: no stroke can be reached and kept clear from any "
                          f"stance the rover can drive to, nothing to plan ({lines})")
    if loud:
        say(f"set cover: {mat.shape[0]} elements, {mat.shape[1]} candidates")
    row_lane = np.concatenate([lanes_whole, np.array([r[0] for r in runs], dtype=np.int64)])
    positions = np.array([scenario.panels[lanes[i].panel].center[:2] for i in row_lane]).reshape(-1, 2)
    tc = time.perf_counter()
    tile = TILE_SMALL if mat.shape[0] <= TILE_SMALL_ROWS else TILE_LARGE
    with timer("cover"):
        cover = set_cover(mat, exact=n_panels <= EXACT_PANELS, with_bound=False, positions=positions,
                          tile=tile, preference=preference)
    cover_seconds = time.perf_counter() - tc
    bound_seconds = 0.0
    if with_bound and not cover.optimal:
        tb = time.perf_counter()
        cover.lower_bound = cover_lower_bound(mat)
        bound_seconds = time.perf_counter() - tb
    lower_bound = cover.lower_bound
    if loud:
        bound = f"lower bound {cover.lower_bound:g}" if (cover.optimal or with_bound) else "no bound"
        kind = "optimal" if cover.optimal else "tiled MILP"
        say(f"set cover: {len(cover.chosen)} stances ({bound}, {kind})")
    pieces = assign_pieces(table, lanes, cover.chosen, lanes_whole, banned)
    used = sorted({p.cand for p in pieces})
    with timer("order"):
        order = order_stances(tuple(start), fposes[used], robot.turning_radius, mission.return_to_start, seed)
    seq = [used[i] for i in order]
    legs = [(-1, seq[0])] + list(zip(seq[:-1], seq[1:], strict=True))
    if mission.return_to_start:
        legs.append((seq[-1], -1))
    with timer("drives"):
        def drive(leg: tuple[int, int]):
            a, b = leg
            pa = start if a < 0 else fposes[a]
            pb = start if b < 0 else fposes[b]
            ja = lattice.start_junction() if a < 0 else junction[_key(fposes[a])]
            jb = lattice.start_junction() if b < 0 else junction[_key(fposes[b])]
            try:
                return plan_drive(pa, pb, checker, robot, site.bounds, seed, fallback=lattice.leg(ja, jb))
            except DriveError as exc:  # the lattice's own path failed its re-check: a bug
                raise NoPlanError(f"internal check failed: {exc}; this is a planner bug, please report it "
                                  "with the scenario") from exc

        def leg_done(li: int) -> None:
            if loud and (li % max(1, len(legs) // 10) == 0):
                say(f"drives: leg {li + 1}/{len(legs)}")

        drives = ordered_map(drive, legs, workers, min_items=DRIVE_MIN_LEGS, on_result=leg_done)
    with timer("build"):
        plan = build_plan(scenario, lanes, table, fposes, seq, pieces, drives, legs, checker, site_model,
                          workers=workers)
        plan["uncovered"] = explain_uncovered(scenario, lanes, table, plan.pop("_pieces_kept"), all_poses,
                                              free, drivable, model, covered=plan.pop("_covered"),
                                              site=site_model)
    plan["summary"]["planning_time"] = rnd(time.perf_counter() - t0)
    plan["summary"] = plan.pop("summary")  # keep "summary" last
    if not (with_bound or n_panels <= EXACT_PANELS):
        lower_bound = None
    if lower_bound is not None and loud:
        say(f"stances: {len(seq)} chosen, set-cover lower bound {lower_bound:g} "
            f"(gap {len(seq) - lower_bound:g})")
    plan_info = {"lower_bound": lower_bound, "candidates": len(fposes), "cover_seconds": cover_seconds,
                 "bound_seconds": bound_seconds, "cover_matrix": mat, "seconds": dict(timer.seconds),
                 "cpu_seconds": dict(timer.cpu),
                 "clearance_seconds": site_model.stats["seconds"], "drivable": int(drivable.sum()),
                 "free": int(free.sum()), "lattice_states": lattice.reached, "workers": workers,
                 "reach_whole_pairs": table.reach_whole, "clear_whole_pairs": len(table.whole_cand)}
    _LAST_INFO.clear()
    _LAST_INFO.update(plan_info)
    return plan


#: facts about the last :func:`plan_scenario` call that the plan format has no room for
#: (``lower_bound``: the set-cover lower bound; ``candidates``: collision-free candidates;
#: ``cover_seconds``/``bound_seconds``: wall time of the set cover and of the bound;
#: ``cover_matrix``: the final set-cover incidence, elements x collision-free candidates)
_LAST_INFO: dict[str, object] = {}


def last_plan_info() -> dict[str, object]:
    """Set-cover lower bound and candidate count of the last :func:`plan_scenario` call."""
    return dict(_LAST_INFO)


def plan_command(scenario_path: str | Path, outdir: str | Path, seed: int = 0,
                 workers: int | None = None) -> int:
    """``lunarsweep plan SCENARIO -o DIR``: exit 0 (plan written), 1 (no plan possible or a worker
    process died), 2 (bad input).

    Messages go to stderr (progress for large fields, errors); the paths written go to stdout.
    ``workers``: as :func:`plan_scenario`'s, None taking :func:`planner.parallel.default_workers`.
    """
    from planner.scenario import load_scenario

    def err(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        scenario = load_scenario(scenario_path)
    except InputError as exc:
        err(str(exc))
        return 2
    try:
        plan = plan_scenario(scenario, seed=seed, progress=lambda m: err(f"plan: {m}"), workers=workers)
    except NoPlanError as exc:
        err(f"no plan: {exc}")
        return 1
    except WorkerError as exc:
        err(f"plan: {exc}")
        return 1
    try:
        paths = write_plan(plan, scenario, outdir)
    except OSError as exc:
        err(f"cannot write the plan into {str(outdir)!r}: {exc}")
        return 2
    s = plan["summary"]
    print(f"{paths['plan']}  ({s['stances']} stances, {s['strokes']} strokes, coverage "
          f"{100 * s['coverage']:.2f} %, {len(plan['uncovered'])} panels not fully covered)")
    print(paths["map"])
    if plan["uncovered"]:
        for u in plan["uncovered"]:
            err(f"plan: uncovered {u['panel']}: {u['area']:.3f} m^2, {u['reason']}")
    return 0


__all__ = ["NoPlanError", "dumps_plan", "last_plan_info", "plan_command", "plan_scenario", "write_plan"]
