"""``lunarsweep simulate`` and ``lunarsweep demo`` (wired into :mod:`planner.cli`).

Exit codes: 0 done, 1 the mission could not be run (the plant failed) or ended
early where it stood (a stow that could not finish, a tip-over: ``metrics.json``
is written and says why under ``aborted``), 2 bad input (a one-line message
naming the file and the key). Collisions are printed one line each and listed in
``metrics.json``. Progress goes to
stderr, the paths written and a one-line summary to stdout.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
from pathlib import Path

from control.errors import InputError, LunarsweepError


def _demo_scenario() -> Path:
    """``scenarios/benchtop.yaml`` of the checkout, else the copy installed with the package."""
    here = Path(__file__).resolve().parents[1] / "scenarios" / "benchtop.yaml"
    if here.is_file():
        return here
    try:
        from importlib.resources import files

        return Path(str(files("lunarsweep_scenarios") / "benchtop.yaml"))
    except (ImportError, TypeError):
        return here


#: the scenario ``lunarsweep demo`` plans and simulates (the paper's benchtop experiment)
DEMO_SCENARIO = _demo_scenario()


def _err(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _progress(prefix: str):
    t0 = time.perf_counter()

    def show(msg: str) -> None:
        _err(f"{prefix} [{time.perf_counter() - t0:6.1f} s] {msg}")

    return show


def load_plan(plan_path: str | Path) -> tuple[dict, str]:
    """Read ``plan.json``; returns ``(plan, sha256 of the file's bytes)``.

    Raises:
        InputError: unreadable file, bad JSON, wrong ``format``, missing top-level keys.
    """
    path = Path(plan_path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the plan ({exc.strerror or exc})") from exc
    try:
        plan = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        where = f" (line {exc.lineno})" if isinstance(exc, json.JSONDecodeError) else ""
        raise InputError(f"{path}: not a JSON plan file{where}: {exc}") from exc
    if not isinstance(plan, dict):
        raise InputError(f"{path}: the plan must be a JSON object, got {type(plan).__name__}")
    if plan.get("format") != "lunarsweep.plan/1":
        raise InputError(f"{path}: format: expected 'lunarsweep.plan/1', got {plan.get('format')!r}")
    for key, kind in (
        ("robot", dict),
        ("mission", dict),
        ("stances", list),
        ("strokes", list),
        ("drives", list),
        ("scenario", dict),
    ):
        if not isinstance(plan.get(key), kind):
            raise InputError(f"{path}: {key}: missing or not a {'mapping' if kind is dict else 'list'}")
    for i, s in enumerate(plan["strokes"]):
        for key in ("id", "panel", "start", "end", "q_start", "q_end"):
            if not isinstance(s, dict) or key not in s:
                raise InputError(f"{path}: strokes[{i}].{key}: missing")
    for i, s in enumerate(plan["stances"]):
        if not isinstance(s, dict) or "id" not in s or "strokes" not in s:
            raise InputError(f"{path}: stances[{i}]: needs 'id' and 'strokes'")
    for i, d in enumerate(plan["drives"]):
        if not isinstance(d, dict) or "path" not in d or "to" not in d:
            raise InputError(f"{path}: drives[{i}]: needs 'to' and 'path'")
    return plan, hashlib.sha256(data).hexdigest()


def simulate_command(
    plan_path: str | Path,
    outdir: str | Path,
    *,
    scenario_path: str | Path | None = None,
    seed: int = 0,
    max_strokes: int | None = None,
    wbc_every: int = 1,
) -> int:
    """``lunarsweep simulate PLAN -o DIR``.

    Args:
        plan_path: the ``plan.json`` written by ``lunarsweep plan``.
        outdir: where ``metrics.json``, ``log.npz``, ``force.png``, ``coverage.png`` go.
        scenario_path: the scenario the plan was made from; default ``scenario.yaml`` next to
            the plan (``lunarsweep plan`` copies it there). Its SHA-256 must be the plan's
            ``scenario.sha256``.
        seed: sensor noise seed.
        max_strokes: simulate only the first N strokes (``None``: all).
        wbc_every: whole-body QP every N control ticks (1 = every tick).

    Returns:
        0 done, 1 the simulation failed, 2 bad input.
    """
    from planner.scenario import load_scenario
    from sim.runner import simulate_plan

    try:
        plan, plan_sha = load_plan(plan_path)
        spath = Path(scenario_path) if scenario_path is not None else Path(plan_path).parent / "scenario.yaml"
        if not spath.is_file():
            raise InputError(
                f"{spath}: scenario file not found "
                f"(pass --scenario FILE, the scenario {plan_path} was made from)"
            )
        scenario = load_scenario(spath)
        want = plan["scenario"].get("sha256")
        if want and scenario.sha256 and want != scenario.sha256:
            raise InputError(
                f"{plan_path}: scenario.sha256 {want[:12]}... does not match {spath} "
                f"({scenario.sha256[:12]}...): the plan was made from another scenario file"
            )
        if max_strokes is not None and max_strokes < 1:
            raise InputError(f"--max-strokes must be >= 1, got {max_strokes}")
        plan = dict(plan)
        plan["_sha256"] = plan_sha
        metrics = simulate_plan(
            plan,
            scenario,
            seed=seed,
            outdir=str(outdir),
            progress=_progress("simulate"),
            max_strokes=max_strokes,
            wbc_every=wbc_every,
        )
    except InputError as exc:
        _err(str(exc))
        return 2
    except LunarsweepError as exc:
        _err(f"simulation failed: {exc}")
        return 1
    _report(metrics, Path(outdir))
    if metrics.get("aborted"):
        _err(f"simulate: the mission ended early: {metrics['aborted']}")
        return 1
    return 0


def _report(m: dict, out: Path) -> None:
    rms = m.get("rms_force_error")
    rms_s = "n/a" if rms is None else f"{rms:.3f} N"
    after = m.get("rms_force_error_after_contact")
    if after is not None:
        rms_s += f" over the sweeps, {after:.3f} N after initial contact"
    print(
        f"simulated {m['strokes_run']}/{m['strokes_planned']} strokes in {m['mission_time']:.0f} s "
        "of mission time "
        f"({m['wall_seconds']:.1f} s wall): RMS force error {rms_s}, max force {m['max_force']:.2f} N, "
        f"coverage {100 * m['coverage_achieved']:.1f} % (planned {100 * m['coverage_planned']:.1f} %), "
        f"min wheel load {m['min_wheel_load'] or 0:.1f} N, tipped: {'YES' if m['tipped'] else 'no'}, "
        f"collisions: {m.get('collision_count', 0)}"
    )
    for c in m.get("collisions") or []:
        print(
            f"collision at t = {c['t']:.1f} s (stroke {c['stroke']}, {c['phase']}): {c['part']} touched "
            f"{c['solid']}, {1000.0 * c['depth']:.1f} mm deep, {c['force']:.1f} N"
        )
    for name in ("metrics.json", "log.npz", "force.png", "coverage.png"):
        print(out / name)


def demo_command(outdir: str | Path) -> int:
    """``lunarsweep demo``: plan and simulate the benchtop scenario (about half a minute).

    Writes the plan (``plan.json``, ``plan.png``, ``scenario.yaml``) and the simulation outputs
    into ``outdir`` and prints where they are.
    """
    from planner.plan import NoPlanError, plan_scenario, write_plan
    from planner.scenario import load_scenario

    out = Path(outdir)
    show = _progress("demo")
    try:
        if not DEMO_SCENARIO.is_file():
            raise InputError(f"{DEMO_SCENARIO}: the demo scenario is missing (is the repository complete?)")
        scenario = load_scenario(DEMO_SCENARIO)
        show(f"planning {DEMO_SCENARIO.name} ({len(scenario.panels)} panel)")
        plan = plan_scenario(scenario, seed=0)
        paths = write_plan(plan, scenario, out)
        show(f"plan written: {paths['plan']}")
    except InputError as exc:
        _err(str(exc))
        return 2
    except NoPlanError as exc:
        _err(f"demo: no plan: {exc}")
        return 1
    except OSError as exc:
        _err(f"demo: cannot write into {str(out)!r}: {exc}")
        return 2
    code = simulate_command(paths["plan"], out, scenario_path=paths.get("scenario", DEMO_SCENARIO))
    if code == 0:
        print(
            f"demo outputs in {out.resolve()}: plan.json, plan.png, metrics.json, log.npz, force.png, "
            "coverage.png"
        )
    return code
