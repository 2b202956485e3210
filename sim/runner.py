"""Mission runner: executes a plan on the MuJoCo plant and measures how it went."""

from __future__ import annotations

from collections.abc import Callable

from sim.perturb import PlantPerturbation


def simulate_plan(
    plan: dict,
    scenario,
    *,
    seed: int = 0,
    perturbation: PlantPerturbation | None = None,
    outdir: str | None = None,
    progress: Callable[[str], None] | None = None,
    max_strokes: int | None = None,
) -> dict:
    """Run a plan end to end on the physics plant.

    Args:
        plan: a ``lunarsweep.plan/1`` mapping (``json.load`` of ``plan.json``).
        scenario: the :class:`planner.field.Scenario` the plan was made from
            (panels for the plant's faces, the site gravity).
        seed: seeds every sensor noise source.
        perturbation: plant differences (the controller keeps the nominal settings);
            ``None`` = nominal plant.
        outdir: when given, ``metrics.json``, ``log.npz``, ``force.png`` and
            ``coverage.png`` are written there.
        progress: called with one-line progress messages (e.g. ``print`` to stderr).
        max_strokes: run at most this many strokes (drives to skipped stances are
            skipped as well); ``None`` = the whole plan.

    Returns:
        The metrics mapping (``format: lunarsweep.metrics/1``, see ``sim/metrics.py``).
    """
    raise NotImplementedError("sim.runner.simulate_plan: the plant and runner are being written (issue 6)")
