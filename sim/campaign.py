r"""Monte Carlo campaigns: run one plan many times on perturbed plants and summarise.

``lunarsweep campaign PLAN --runs N -o DIR`` samples ``N`` plant perturbations
from a campaign (:mod:`sim.campaign_spec`), simulates the plan once per
perturbation on a local process pool (or a Ray cluster) and writes

- ``DIR/campaign.json``: the resolved campaign, the plan's digest and the
  nominal reference run (written once; ``--resume`` checks it);
- ``DIR/runs.jsonl``: one JSON record per finished run, appended and flushed
  as each run finishes (a run that raises is recorded with its error);
- ``DIR/summary.json`` and ``DIR/summary.png``: success rate, distributions,
  correlations of parameters with failure and with RMS force error.

A run succeeds when it passes the safety verdict of :mod:`sim.verdict` in every
phase (no tip-over, contact and wrist forces at or below ``mission.force_limit``,
no wheel load at zero, no collision, no mission ended early) and
``coverage_achieved >= 0.99 * coverage_planned``. The summary is computed from the records sorted by index;
everything that differs between reruns (wall times, worker count, backend) is
under its ``timing`` key only.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from control.errors import InputError, LunarsweepError
from sim.campaign_spec import (
    Campaign,
    CampaignError,
    default_campaign,
    load_campaign,
    make_perturbation,
    run_seed,
    sample_dropouts,
    sample_parameters,
)
from sim.verdict import safety_failures

SUMMARY_FORMAT = "lunarsweep.campaign-summary/1"
STATE_FORMAT = "lunarsweep.campaign-state/1"
COVERAGE_FRACTION = 0.99  # a run must achieve this share of the planned coverage [1]
PERCENTILES = (5, 25, 50, 75, 95)

#: metrics kept in each run record (the simulator's keys)
METRIC_KEYS = (
    "rms_force_error",
    "max_force",
    "coverage_planned",
    "coverage_achieved",
    "min_wheel_load",
    "min_stability_margin",
    "tipped",
    "mission_time",
    "sim_seconds",
    # the safety verdict's (sim.verdict)
    "max_wrist_force",
    "collision_count",
    "aborted",
)
#: metrics whose distribution the summary reports
SUMMARY_METRICS = (
    "rms_force_error",
    "max_force",
    "min_stability_margin",
    "min_wheel_load",
    "mission_time",
    "coverage_ratio",
)

RunFn = Callable[..., dict]


class MissingExtraError(LunarsweepError):
    """An optional package (extra) that the requested feature needs is not installed."""


RAY_INSTALL = "pip install 'lunarsweep[ray]'  (or: pip install 'ray[default]')"


# --------------------------------------------------------------------------- one run


@dataclass(frozen=True)
class RunSpec:
    """Inputs of one run: everything a worker needs besides the plan and scenario."""

    index: int  # run index, or -1 for the nominal reference run
    seed: int  # simulator seed
    params: dict  # campaign parameter values
    perturbation: dict  # PlantPerturbation.to_dict()
    max_strokes: int | None = None
    outdir: str | None = None  # per-run output directory (metrics.json, log.npz, plots), or None


def _metrics_subset(metrics: dict) -> dict:
    out = {k: _jsonable(metrics.get(k)) for k in METRIC_KEYS}
    strokes = metrics.get("strokes")
    out["strokes"] = len(strokes) if isinstance(strokes, list) else None
    if out["min_stability_margin"] is None:
        out["min_stability_margin"] = _jsonable(_margin_from_strokes(strokes))
    return out


def wheel_load_margin(loads: np.ndarray, wheelbase: float, track: float) -> np.ndarray:
    r"""Centre-of-pressure margin [m] of the ground reaction from four wheel loads.

    Wheels ``(fl, fr, rl, rr)`` at ``(±wheelbase/2, ±track/2)`` in the base frame (``x``
    forward, ``y`` left): ``c = Σ F_i p_i / Σ F_i`` and the margin is the signed distance
    from ``c`` to the nearest edge of the support rectangle,
    ``min(wheelbase/2 − |c_x|, track/2 − |c_y|)`` (0 when a pair of wheels is unloaded;
    ``nan`` when no wheel carries load).

    Args:
        loads: ``(..., 4)`` wheel normal forces [N].
    """
    f = np.asarray(loads, dtype=float)
    total = f.sum(axis=-1)
    hx, hy = 0.5 * wheelbase, 0.5 * track
    with np.errstate(invalid="ignore", divide="ignore"):
        cx = hx * (f[..., 0] + f[..., 1] - f[..., 2] - f[..., 3]) / total
        cy = hy * (f[..., 0] - f[..., 1] + f[..., 2] - f[..., 3]) / total
        m = np.minimum(hx - np.abs(cx), hy - np.abs(cy))
    return np.where(total > 0, m, np.nan)


def _margin_from_log(outdir: str, robot: dict) -> float | None:
    """Smallest wheel-load CoP margin over a run's ``log.npz`` (``None`` without the log)."""
    path = Path(outdir) / "log.npz"
    if not path.exists():
        return None
    with np.load(path) as log:
        if "wheel_loads" not in log:
            return None
        m = wheel_load_margin(log["wheel_loads"], float(robot["wheelbase"]), float(robot["track"]))
    m = m[np.isfinite(m)]
    return float(m.min()) if m.size else None


def _margin_from_strokes(strokes) -> float | None:
    """Smallest per-stroke stability margin when the simulator reports one per stroke."""
    if not isinstance(strokes, list):
        return None
    vals = [s.get("min_stability_margin") for s in strokes if isinstance(s, dict)]
    vals = [float(v) for v in vals if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return min(vals) if vals else None


def _jsonable(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(float(v)) else None
    return v


def judge(metrics: dict | None, force_limit: float) -> tuple[bool, list[str]]:
    """Success flag and failure reasons of one run's metrics subset.

    Reasons: ``error`` (the run raised); the safety verdict of :func:`sim.verdict.safety_failures`
    (``tipped``, ``force_over_limit``, ``wrist_force_over_limit``, ``wheel_load_zero``, ``collision``,
    ``aborted``, ``missing_metric``: in every phase of the mission, driving included);
    ``coverage_short`` (``coverage_achieved < 0.99 coverage_planned``; a missing coverage is
    ``missing_metric`` too).
    """
    if metrics is None:
        return False, ["error"]
    reasons = safety_failures(metrics, force_limit)
    cov, planned = metrics.get("coverage_achieved"), metrics.get("coverage_planned")
    if (cov is None or planned is None) and "missing_metric" not in reasons:
        reasons.insert(0, "missing_metric")
    if cov is not None and planned is not None and cov < COVERAGE_FRACTION * planned:
        reasons.append("coverage_short")
    return not reasons, reasons


def _default_run_fn() -> RunFn:
    from sim.runner import simulate_plan

    return simulate_plan


def execute_run(spec: RunSpec, plan: dict, scenario, run_fn: RunFn | None = None) -> dict:
    """Simulate one run and return its record (never raises for a failing simulation).

    Returns:
        ``{index, seed, params, perturbation, metrics, success, failures, error, wall_seconds}``;
        ``error`` is ``None`` or ``"ExceptionType: message"`` (then ``traceback`` holds the
        last frames and ``metrics`` is ``None``).
    """
    from sim.perturb import PlantPerturbation

    fn = run_fn or _default_run_fn()
    t0 = time.perf_counter()
    record = {
        "index": spec.index,
        "seed": spec.seed,
        "params": spec.params,
        "perturbation": spec.perturbation,
        "metrics": None,
        "error": None,
    }
    try:
        extra = {"outdir": spec.outdir} if spec.outdir else {}
        metrics = fn(
            plan,
            scenario,
            seed=spec.seed,
            perturbation=PlantPerturbation.from_dict(spec.perturbation),
            max_strokes=spec.max_strokes,
            **extra,
        )
        record["metrics"] = _metrics_subset(metrics)
        m = record["metrics"]
        if m["min_stability_margin"] is None and spec.outdir:
            m["min_stability_margin"] = _jsonable(_margin_from_log(spec.outdir, plan["robot"]))
            m["min_stability_margin_source"] = "wheel loads (log.npz)"
        if spec.index < 0:  # the reference run also keeps its contact intervals
            record["contact_windows"] = contact_windows(metrics)
    except Exception as exc:  # noqa: BLE001 - a failing run is a result, not a crash
        record["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:500]
        record["traceback"] = "".join(traceback.format_exception(exc)[-3:])[-2000:]
    ok, reasons = judge(record["metrics"], float(plan["mission"]["force_limit"]))
    record["success"], record["failures"] = ok, reasons
    record["wall_seconds"] = round(time.perf_counter() - t0, 3)
    return record


def contact_windows(metrics: dict) -> list[list[float]]:
    """Intervals [s] of mission time from first contact to lift-off of each stroke.

    Read from the per-stroke events of the metrics (``settle`` = contact detected,
    ``liftoff``/``retract``/``abandon``/``done`` = the pad leaves); ``[]`` when the
    simulator reports no such events.
    """
    ends = ("liftoff", "retract", "abandon", "done")
    out: list[list[float]] = []
    for s in metrics.get("strokes") or []:
        events = s.get("events") if isinstance(s, dict) else None
        t0 = None
        for e in events or []:
            name, t = e.get("event"), e.get("t")
            if not isinstance(t, (int, float)):
                continue
            if name == "settle" and t0 is None:
                t0 = float(t)
            elif name in ends and t0 is not None:
                if t > t0:
                    out.append([t0, float(t)])
                t0 = None
    return out


# worker-process state of the local pool (set once per worker by _init_worker)
_WORKER: dict = {}


def _init_worker(plan: dict, scenario, run_fn: RunFn | None) -> None:
    _WORKER.update(plan=plan, scenario=scenario, run_fn=run_fn)


def _pool_task(spec: RunSpec) -> dict:
    return execute_run(spec, _WORKER["plan"], _WORKER["scenario"], _WORKER["run_fn"])


# --------------------------------------------------------------------------- executors


def _terminate_pool(ex) -> None:
    term = getattr(ex, "terminate_workers", None)  # Python >= 3.14
    if term is not None:
        term()
        return
    for p in list((getattr(ex, "_processes", None) or {}).values()):
        p.terminate()


def _crash_record(spec: RunSpec, plan: dict, error: str | None = None) -> dict:
    rec = {
        "index": spec.index,
        "seed": spec.seed,
        "params": spec.params,
        "perturbation": spec.perturbation,
        "metrics": None,
        "error": error or "WorkerCrash: the worker process died during this run (a crash in native code?)",
    }
    rec["success"], rec["failures"] = judge(None, float(plan["mission"]["force_limit"]))
    rec["wall_seconds"] = None
    return rec


class PoolBackend:
    """A spawn-context process pool (MuJoCo and OMPL objects are not fork-safe), kept for a campaign.

    Each worker receives the plan, the scenario and the run function once (initializer).
    A worker that dies (a crash in native code, not a Python exception) breaks the pool:
    the runs that had not finished are then run one at a time on a single worker, so the
    run that kills its process is identified and recorded with a ``WorkerCrash`` error.
    """

    name = "pool"

    def __init__(self, plan: dict, scenario, run_fn: RunFn | None, workers: int):
        import multiprocessing

        self.plan, self.scenario, self.run_fn, self.workers = plan, scenario, run_fn, workers
        self.ctx = multiprocessing.get_context("spawn")
        self.ex = None

    def _make(self, n: int):
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(
            n, mp_context=self.ctx, initializer=_init_worker, initargs=(self.plan, self.scenario, self.run_fn)
        )

    def map(self, specs: list[RunSpec]) -> Iterator[dict]:
        """Run ``specs`` and yield their records as they finish."""
        from concurrent.futures import as_completed
        from concurrent.futures.process import BrokenProcessPool

        done: set[int] = set()
        broken = False
        if self.ex is None:
            self.ex = self._make(self.workers)
        try:
            futures = {}
            for s in specs:
                try:
                    futures[self.ex.submit(_pool_task, s)] = s
                except (BrokenProcessPool, OSError):
                    # a worker died while we were still submitting (the pool then fails either as
                    # broken or, replacing the dead worker, on its closed pipe)
                    broken = True
                    break
            for f in as_completed(futures):
                try:
                    rec = f.result()
                except BrokenProcessPool:
                    broken = True
                    continue
                done.add(futures[f].index)
                yield rec
        except BaseException:
            self.terminate()
            raise
        if not broken:
            return
        self.ex.shutdown(wait=False)
        self.ex = None
        try:
            for s in (s for s in specs if s.index not in done):
                self.ex = self.ex or self._make(1)
                try:
                    rec = self.ex.submit(_pool_task, s).result()
                except BrokenProcessPool:
                    rec = _crash_record(s, self.plan)
                    self.ex.shutdown(wait=False)
                    self.ex = None
                yield rec
        except BaseException:
            self.terminate()
            raise
        if self.ex is not None:  # back to the full pool for later calls
            self.ex.shutdown(wait=True)
            self.ex = None

    def terminate(self) -> None:
        if self.ex is not None:
            _terminate_pool(self.ex)
            self.ex.shutdown(wait=False, cancel_futures=True)
            self.ex = None

    def close(self) -> None:
        if self.ex is not None:
            self.ex.shutdown(wait=True)
            self.ex = None


def _import_ray():
    try:
        import ray
    except ImportError as exc:
        raise MissingExtraError(
            f"--ray needs the optional package 'ray', which is not installed: {RAY_INSTALL}"
        ) from exc
    return ray


class RayBackend:
    """Ray tasks (one CPU each); ``address`` ``local`` starts a local instance, otherwise connects.

    The plan and scenario go to the object store once. On a remote cluster every node needs
    lunarsweep installed (the same version).
    """

    def __init__(self, plan: dict, scenario, run_fn: RunFn | None, workers: int | None, address: str):
        self.ray = ray = _import_ray()
        self.plan, self.run_fn, self.workers, self.address = plan, run_fn, workers, address
        self.name = f"ray:{address}"
        self.started = False
        if not ray.is_initialized():
            try:
                if address == "local":
                    ray.init(  # address="local": a new instance, even when another cluster is known
                        address="local",
                        num_cpus=workers,
                        include_dashboard=False,
                        log_to_driver=False,
                        logging_level="ERROR",
                    )
                else:
                    ray.init(address=address, log_to_driver=False, logging_level="ERROR")
            except Exception as exc:  # noqa: BLE001 - Ray raises ConnectionError, RuntimeError, ValueError
                what = (
                    "start a local Ray instance"
                    if address == "local"
                    else f"connect to a Ray cluster at {address}"
                )
                text = str(exc).strip()
                first = text.splitlines()[0] if text else type(exc).__name__
                raise CampaignError(
                    [f"--ray {address}: cannot {what} ({type(exc).__name__}: {first})"]
                ) from exc
            self.started = True
        self.remote = ray.remote(num_cpus=1, max_retries=0)(execute_run)
        self.plan_ref, self.scen_ref = ray.put(plan), ray.put(scenario)
        self.inflight: dict = {}

    def map(self, specs: list[RunSpec]) -> Iterator[dict]:
        """Run ``specs`` (at most ``workers`` at a time) and yield their records as they finish."""
        ray = self.ray
        limit = self.workers or len(specs)
        queue = list(specs)
        try:
            while queue or self.inflight:
                while queue and len(self.inflight) < limit:
                    s = queue.pop(0)
                    self.inflight[self.remote.remote(s, self.plan_ref, self.scen_ref, self.run_fn)] = s
                ready, _ = ray.wait(list(self.inflight), num_returns=1)
                for ref in ready:
                    s = self.inflight.pop(ref)
                    try:
                        rec = ray.get(ref)
                    except ray.exceptions.RayError as exc:  # the task's worker died
                        msg = str(exc).splitlines()[0][:300] if str(exc) else ""
                        rec = _crash_record(s, self.plan, f"WorkerCrash: {type(exc).__name__}: {msg}")
                    yield rec
        except BaseException:
            self.terminate()
            raise

    def terminate(self) -> None:
        for ref in self.inflight:
            self.ray.cancel(ref, force=True)
        self.inflight = {}
        self.close()

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()
            self.started = False


# --------------------------------------------------------------------------- records file


def read_records(path: str | Path, repair: bool = False) -> list[dict]:
    """Records of ``runs.jsonl`` in file order, tolerating a truncated last line.

    Args:
        repair: cut the file back to its last complete record (so appends start on a
            fresh line); a damaged line other than the last is an error.

    Raises:
        CampaignError: a line before the last is not a JSON record.
    """
    p = Path(path)
    if not p.exists():
        return []
    data = p.read_bytes()
    records: list[dict] = []
    good_end = 0
    pos = 0
    lines = data.split(b"\n")
    for i, raw in enumerate(lines):
        end = pos + len(raw) + 1
        last = i == len(lines) - 1 or (i == len(lines) - 2 and lines[-1] == b"")
        if raw.strip():
            try:
                rec = json.loads(raw)
                if not isinstance(rec, dict) or not isinstance(rec.get("index"), int):
                    raise ValueError("not a run record")
                complete = i < len(lines) - 1  # newline-terminated
            except ValueError as exc:
                if last:
                    break
                raise CampaignError(
                    [
                        f"{p}:{i + 1}: run record: not valid ({exc}); the file is damaged "
                        "before its last line: move it away and rerun"
                    ]
                ) from exc
            if not complete:
                break
            records.append(rec)
        good_end = min(end, len(data))
        pos = end
    if repair and good_end < len(data):
        with open(p, "r+b") as f:
            f.truncate(good_end)
    return records


def unique_records(records: Iterable[dict], runs: int) -> list[dict]:
    """First record of each index in ``[0, runs)``, sorted by index."""
    seen: dict[int, dict] = {}
    for r in records:
        i = r["index"]
        if 0 <= i < runs and i not in seen:
            seen[i] = r
    return [seen[i] for i in sorted(seen)]


# --------------------------------------------------------------------------- summary


def _stats(values: list[float]) -> dict:
    a = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"n": 0}
    out = {"n": int(a.size), "mean": float(a.mean()), "std": float(a.std()), "min": float(a.min())}
    for q, v in zip(PERCENTILES, np.percentile(a, PERCENTILES), strict=True):
        out[f"p{q}"] = float(v)
    out["max"] = float(a.max())
    return out


def _pearson(x: np.ndarray, y: np.ndarray) -> tuple[float | None, float | None]:
    """Pearson r and two-sided p; ``(None, None)`` when either side is constant or n < 3."""
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None, None
    from scipy import stats

    r, p = stats.pearsonr(x, y)
    return float(r), float(p)


def _spearman(x: np.ndarray, y: np.ndarray) -> tuple[float | None, float | None]:
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None, None
    from scipy import stats

    r, p = stats.spearmanr(x, y)
    return float(r), float(p)


def _coverage_ratio(m: dict) -> float | None:
    cov, planned = m.get("coverage_achieved"), m.get("coverage_planned")
    if cov is None or planned is None or planned <= 0:
        return None
    return float(cov) / float(planned)


def summarize(
    records: list[dict], campaign: Campaign, plan: dict, runs: int, reference: dict | None = None
) -> dict:
    r"""The campaign summary from run records (sorted by index, one per index).

    Correlations per varied parameter (and the ``force_dropout`` indicator when the
    fault is enabled): ``failure_r`` is the point-biserial correlation (Pearson r of the
    value with the failure indicator, 1 = failed, errors count as failures),
    ``rms_rho`` the Spearman rank correlation with RMS force error and ``margin_rho``
    with the minimum stability margin, each with its two-sided p-value; ``null`` when
    either side is constant.
    """
    recs = unique_records(records, runs)
    force_limit = float(plan["mission"]["force_limit"])
    n = len(recs)
    ok = [bool(r["success"]) for r in recs]
    reasons: dict[str, int] = {}
    for r in recs:
        for reason in r["failures"]:
            reasons[reason] = reasons.get(reason, 0) + 1
    done = [r for r in recs if r["metrics"] is not None]
    metric_values: dict[str, list] = {k: [] for k in SUMMARY_METRICS}
    for r in done:
        m = r["metrics"]
        for k in SUMMARY_METRICS:
            metric_values[k].append(_coverage_ratio(m) if k == "coverage_ratio" else m.get(k))
    fail = np.array([0.0 if s else 1.0 for s in ok])
    names = sorted(campaign.parameters)
    columns = {name: np.array([float(r["params"][name]) for r in recs]) for name in names}
    if campaign.force_dropout is not None:
        columns["force_dropout"] = np.array(
            [1.0 if r["perturbation"]["force_dropouts"] else 0.0 for r in recs]
        )
    done_idx = np.array([r["metrics"] is not None for r in recs], dtype=bool)
    correlations: dict[str, dict] = {}
    for name, x in columns.items():
        entry: dict = {}
        entry["failure_r"], entry["failure_p"] = _pearson(x, fail)
        for key, metric in (("rms", "rms_force_error"), ("margin", "min_stability_margin")):
            vals = np.array([_num(r["metrics"].get(metric)) if r["metrics"] else np.nan for r in recs])
            sel = done_idx & np.isfinite(vals)
            entry[f"{key}_rho"], entry[f"{key}_p"] = _spearman(x[sel], vals[sel])
        if fail.any() and not fail.all():
            entry["mean_if_failed"] = float(x[fail == 1].mean())
            entry["mean_if_succeeded"] = float(x[fail == 0].mean())
        correlations[name] = entry
    ranked = sorted(
        (k for k, v in correlations.items() if v["failure_r"] is not None),
        key=lambda k: -abs(correlations[k]["failure_r"]),
    )
    summary = {
        "format": SUMMARY_FORMAT,
        "campaign": campaign.to_dict() | {"runs": runs, "fingerprint": campaign.fingerprint()},
        "plan": {"scenario": plan.get("scenario"), "sha256": plan_digest(plan)},
        "criteria": {
            "tipped": False,
            "max_force_at_most": force_limit,
            "max_wrist_force_at_most": force_limit,
            "min_wheel_load_above": 0.0,
            "collisions": 0,
            "aborted": False,
            "coverage_fraction_of_planned": COVERAGE_FRACTION,
        },
        "runs": runs,
        "recorded": n,
        "missing": sorted(set(range(runs)) - {r["index"] for r in recs}),
        "errors": sum(1 for r in recs if r["error"] is not None),
        "success": {
            "count": int(sum(ok)),
            "rate": (sum(ok) / n) if n else None,
            "failures_by_reason": dict(sorted(reasons.items())),
            "failed_runs": [r["index"] for r, s in zip(recs, ok, strict=True) if not s],
        },
        "metrics": {k: _stats([_num(v) for v in vals]) for k, vals in metric_values.items()},
        "correlations": correlations,
        "failure_correlates": ranked,
        "nominal": _reference_digest(reference),
    }
    return summary


def _num(v) -> float:
    if v is None or isinstance(v, bool):
        return float("nan") if v is None else float(v)
    return float(v)


def _reference_digest(reference: dict | None) -> dict | None:
    if not reference:
        return None
    return {k: reference.get(k) for k in ("seed", "metrics", "success", "failures", "error")}


def plan_digest(plan: dict) -> str:
    """The plan sha256 [hex]: ``plan["_sha256"]`` (of the file bytes) if set, else of its canonical JSON."""
    if isinstance(plan.get("_sha256"), str):
        return plan["_sha256"]
    text = json.dumps(plan, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def plot_summary(summary: dict, records: list[dict], path: str | Path) -> None:
    """Write ``summary.png``: metric histograms (failed runs stacked in red) and correlation bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    recs = unique_records(records, summary["runs"])
    panels = [
        ("rms_force_error", "RMS force error [N]"),
        ("max_force", "max contact force [N]"),
        ("min_stability_margin", "min stability margin [m]"),
        ("min_wheel_load", "min wheel load [N]"),
        ("mission_time", "mission time [s]"),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    axes = axes.ravel()
    for ax, (key, label) in zip(axes, panels, strict=False):
        good = [r["metrics"].get(key) for r in recs if r["metrics"] and r["success"]]
        bad = [r["metrics"].get(key) for r in recs if r["metrics"] and not r["success"]]
        good = [v for v in good if isinstance(v, (int, float)) and math.isfinite(v)]
        bad = [v for v in bad if isinstance(v, (int, float)) and math.isfinite(v)]
        if good or bad:
            ax.hist(
                [good, bad],
                bins=min(20, max(5, len(recs) // 3)),
                stacked=True,
                color=["tab:blue", "tab:red"],
                label=["success", "failed"],
            )
            ax.legend(fontsize=8)
            s = summary["metrics"].get(key, {})
            if s.get("n"):
                ax.axvline(s["p50"], color="k", lw=1, ls="--")
                ax.set_title(f"{label}\np50 {s['p50']:.3g}, p5 {s['p5']:.3g}, p95 {s['p95']:.3g}", fontsize=9)
            if key == "max_force":
                ax.axvline(summary["criteria"]["max_force_at_most"], color="tab:red", lw=1.5, label="limit")
        else:
            ax.text(
                0.5,
                0.5,
                "not reported by the simulator\n(--keep-runs takes it from the wheel loads)",
                ha="center",
                va="center",
                transform=ax.transAxes,
            )
            ax.set_title(label, fontsize=9)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
    ax = axes[-1]
    corr = summary["correlations"]
    names = list(corr)
    y = np.arange(len(names))
    fr = [corr[k]["failure_r"] or 0.0 for k in names]
    rr = [corr[k]["rms_rho"] or 0.0 for k in names]
    ax.barh(y - 0.2, fr, height=0.4, color="tab:red", label="failure (point-biserial r)")
    ax.barh(y + 0.2, rr, height=0.4, color="tab:blue", label="RMS force error (Spearman rho)")
    ax.set_yticks(y, names, fontsize=8)
    ax.set_xlim(-1, 1)
    ax.axvline(0, color="k", lw=0.8)
    ax.invert_yaxis()
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=1, frameon=False)
    title = "correlation with failure / RMS force error"
    if all(corr[k]["failure_r"] is None for k in names):
        title += "\n(no failure correlation: every run " + (
            "succeeded)" if summary["success"]["count"] == summary["recorded"] else "failed)"
        )
    ax.set_title(title, fontsize=9)
    succ = summary["success"]
    rate = "n/a" if succ["rate"] is None else f"{100 * succ['rate']:.1f} %"
    fig.suptitle(
        f"campaign seed {summary['campaign']['seed']}: {summary['recorded']}/{summary['runs']} runs, "
        f"success {succ['count']}/{summary['recorded']} ({rate}), errors {summary['errors']}; "
        "failures: " + (", ".join(f"{k} {v}" for k, v in succ["failures_by_reason"].items()) or "none"),
        fontsize=11,
    )
    fig.tight_layout()
    tmp = Path(path).with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=90)
    plt.close(fig)
    os.replace(tmp, path)


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


# --------------------------------------------------------------------------- progress


class ProgressBar:
    """A progress bar on stderr: runs done/total, failures, errors, ETA.

    On a terminal it redraws one line with ``\\r``; elsewhere (a log file, CI) it prints a
    line at every tenth of the campaign instead.
    """

    def __init__(self, total: int, done: int = 0, stream=None, width: int = 28):
        self.total, self.done, self.failed, self.errors = total, done, 0, 0
        self.start_done, self.t0 = done, time.monotonic()
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty and isatty())
        self.width = width
        self._last_tenth = -1
        self.draw()

    def update(self, record: dict) -> None:
        self.done += 1
        self.failed += 0 if record["success"] else 1
        self.errors += 0 if record["error"] is None else 1
        self.draw()

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(self.width * frac))
        new = self.done - self.start_done
        left = self.total - self.done
        if new > 0 and left > 0:
            eta = (time.monotonic() - self.t0) / new * left
            eta_s = f"ETA {int(eta // 60)}:{int(eta % 60):02d}"
        else:
            eta_s = "ETA --:--" if left else "done"
        return (
            f"campaign [{'#' * fill}{'.' * (self.width - fill)}] {self.done}/{self.total} runs  "
            f"{self.failed} failed  {self.errors} errors  {eta_s}"
        )

    def draw(self) -> None:
        if self.tty:
            self.stream.write("\r" + self.line() + "   ")
        else:
            tenth = int(10 * self.done / self.total) if self.total else 10
            if tenth == self._last_tenth:
                return
            self._last_tenth = tenth
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


# --------------------------------------------------------------------------- the campaign


@dataclass
class CampaignResult:
    """What :func:`run_campaign` produced."""

    summary: dict
    records: list[dict]  # one per index in [0, runs), sorted
    completed: bool  # every run of [0, runs) is recorded
    new_runs: int  # runs executed by this call


def _state(campaign: Campaign, plan: dict) -> dict:
    return {
        "format": STATE_FORMAT,
        "campaign": campaign.definition(),
        "fingerprint": campaign.fingerprint(),
        "plan_sha256": plan_digest(plan),
        "scenario": plan.get("scenario"),
    }


def _check_state(path: Path, want: dict) -> dict:
    try:
        have = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise CampaignError(
            [
                f"{path}: (file): cannot read the campaign state ({exc}); "
                "remove the directory or choose another -o"
            ]
        ) from exc
    problems = []
    for key in ("plan_sha256", "fingerprint"):
        if have.get(key) != want[key]:
            what = "plan" if key == "plan_sha256" else "campaign (seed, parameters, faults, max_strokes)"
            problems.append(
                f"{path}: {key}: this directory holds a campaign of another {what}; resume with the "
                "same plan and campaign, or choose another -o"
            )
    if problems:
        raise CampaignError(problems)
    return have


def _windows(campaign: Campaign, reference: dict) -> list[tuple[float, float]]:
    fault = campaign.force_dropout
    if fault is None:
        return []
    if isinstance(fault.window, tuple):
        return [fault.window]
    if fault.window == "contact" and reference.get("contact_windows"):
        return [tuple(w) for w in reference["contact_windows"]]
    m = reference.get("metrics") or {}
    t_end = m.get("sim_seconds") or m.get("mission_time") or 0.0
    return [(0.0, float(t_end))] if t_end else []


def run_specs(
    campaign: Campaign,
    plan: dict,
    indices: Iterable[int],
    reference: dict | None,
    runs_dir: str | Path | None = None,
    site_gravity: float | None = None,
) -> list[RunSpec]:
    """The inputs of the given runs (pure function of the campaign, the plan and the reference run).

    Args:
        runs_dir: when given, run ``i`` writes the simulator's outputs to ``runs_dir/iiii``.
        site_gravity: the scenario's ``site.gravity`` [m/s^2] (``gravity_scale`` multiplies it).
    """
    windows = _windows(campaign, reference or {})
    robot = plan["robot"]
    specs = []
    for i in indices:
        params = sample_parameters(campaign, i)
        drops = sample_dropouts(campaign, i, windows)
        pert = make_perturbation(params, drops, robot, site_gravity).to_dict()
        sub = str(Path(runs_dir) / f"{i:04d}") if runs_dir is not None else None
        specs.append(RunSpec(i, run_seed(campaign.seed, i), params, pert, campaign.max_strokes, sub))
    return specs


def reference_spec(campaign: Campaign, runs_dir: str | Path | None = None) -> RunSpec:
    """The nominal reference run (index -1): nominal plant, seed ``run_seed(seed, 2**31)``."""
    from sim.perturb import PlantPerturbation

    sub = str(Path(runs_dir) / "nominal") if runs_dir is not None else None
    nominal = PlantPerturbation().to_dict()
    return RunSpec(-1, run_seed(campaign.seed, 2**31), {}, nominal, campaign.max_strokes, sub)


def run_campaign(
    plan: dict,
    scenario,
    campaign: Campaign,
    outdir: str | Path,
    *,
    runs: int | None = None,
    workers: int | None = None,
    ray_address: str | None = None,
    resume: bool = False,
    run_fn: RunFn | None = None,
    progress: bool = True,
    keep_runs: bool = False,
) -> CampaignResult:
    """Run (or finish) a campaign and write ``campaign.json``, ``runs.jsonl``, ``summary.json/png``.

    Args:
        plan: a ``lunarsweep.plan/1`` mapping.
        scenario: the :class:`planner.field.Scenario` the plan was made from.
        campaign: what varies (:func:`sim.campaign_spec.load_campaign`).
        outdir: output directory (created).
        runs: number of runs (default ``campaign.runs``); run ``i`` is the same whatever ``runs`` is.
        workers: local pool size / Ray task concurrency (default ``os.cpu_count()``).
        ray_address: ``None`` for the local pool, ``"local"`` to start a local Ray instance,
            otherwise the address of a Ray cluster (``ray.init(address=...)``; its nodes need
            lunarsweep installed).
        resume: finish the campaign already in ``outdir`` (run only the missing indices).
        run_fn: the simulation function, ``run_fn(plan, scenario, *, seed, perturbation,
            max_strokes) -> metrics``; default :func:`sim.runner.simulate_plan`. For the
            local pool it must be picklable (a module-level function).
        progress: draw a progress bar on stderr.
        keep_runs: write each run's simulator outputs (``metrics.json``, ``log.npz``,
            plots) to ``outdir/runs/iiii/`` (``runs/nominal/`` for the reference run); the
            minimum stability margin is then taken from the logged wheel loads when the
            simulator does not report one. Slower (plots per run).

    Raises:
        CampaignError: ``outdir`` holds another campaign, or holds runs and ``resume`` is off.
        MissingExtraError: ``ray_address`` given and ``ray`` is not installed.
        KeyboardInterrupt: passed on after the finished runs were recorded.
    """
    runs = campaign.runs if runs is None else int(runs)
    if runs < 1:
        raise CampaignError([f"--runs: {runs} is not valid; expected an integer >= 1"])
    workers = workers or os.cpu_count() or 1
    if ray_address is not None:
        _import_ray()  # fail before any work when the extra is missing
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    state_path, runs_path = out / "campaign.json", out / "runs.jsonl"
    runs_dir = (out / "runs").resolve() if keep_runs else None
    want = _state(campaign, plan)
    existing: list[dict] = []
    if resume and state_path.exists():
        have = _check_state(state_path, want)
        reference = have.get("reference")
        existing = read_records(runs_path, repair=True)
    elif resume and runs_path.exists() and runs_path.stat().st_size > 0:
        raise CampaignError(
            [
                f"{state_path}: (file): missing, so the runs in {runs_path} cannot be checked "
                "against this campaign; choose another -o"
            ]
        )
    else:
        if runs_path.exists() and runs_path.stat().st_size > 0 or state_path.exists():
            raise CampaignError(
                [
                    f"{out}: (directory): already holds a campaign (campaign.json/runs.jsonl); "
                    "pass --resume to finish it, or choose another -o"
                ]
            )
        reference = None
    have_idx = {r["index"] for r in existing}
    todo = [i for i in range(runs) if i not in have_idx]

    bar = None
    t0 = time.monotonic()
    new = 0
    backend = None
    blas = _single_threaded_blas().__enter__()  # before any worker starts
    try:
        if reference is None or todo:
            backend = (
                PoolBackend(plan, scenario, run_fn, workers)
                if ray_address is None
                else RayBackend(plan, scenario, run_fn, workers, ray_address)
            )
        if reference is None:
            if progress:
                sys.stderr.write("campaign: nominal reference run ...\n")
            (reference,) = list(backend.map([reference_spec(campaign, runs_dir)]))
            _write_json(state_path, want | {"reference": reference})
        if todo:
            gravity = getattr(getattr(scenario, "site", None), "gravity", None)
            specs = run_specs(campaign, plan, todo, reference, runs_dir, gravity)
            bar = ProgressBar(runs, runs - len(todo)) if progress else None
            with open(runs_path, "a", encoding="utf-8") as f:
                for rec in backend.map(specs):
                    f.write(json.dumps(rec, allow_nan=False, default=_jsonable) + "\n")
                    f.flush()
                    existing.append(rec)
                    new += 1
                    if bar:
                        bar.update(rec)
        if backend is not None:
            backend.close()
    finally:
        blas.__exit__()
        if backend is not None:
            backend.terminate()  # no-op after close()
        if bar:
            bar.close()
        if reference is not None:
            recs = unique_records(existing, runs)
            summary = summarize(recs, campaign, plan, runs, reference)
            summary["timing"] = {
                "wall_seconds": round(time.monotonic() - t0, 3),
                "new_runs": new,
                "workers": workers,
                "backend": "pool" if ray_address is None else f"ray:{ray_address}",
                "run_wall_seconds": _stats(
                    [r.get("wall_seconds") for r in recs if r.get("wall_seconds") is not None]
                ),
            }
            _write_json(out / "summary.json", summary)
            plot_summary(summary, recs, out / "summary.png")
    return CampaignResult(summary, recs, completed=not summary["missing"], new_runs=new)


class _single_threaded_blas:
    """Ask spawned workers for single-threaded BLAS/OpenMP (one run per core)."""

    KEYS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

    def __enter__(self):
        self.saved = {k: os.environ.get(k) for k in self.KEYS}
        for k in self.KEYS:
            os.environ.setdefault(k, "1")
        return self

    def __exit__(self, *exc) -> bool:
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        return False


# --------------------------------------------------------------------------- CLI entry point


def load_plan(path: str | Path) -> dict:
    """Read a ``plan.json`` (format ``lunarsweep.plan/1``) with :func:`sim.commands.load_plan`.

    The file's sha256 is kept as ``plan["_sha256"]`` (the simulator reports it as
    ``plan_sha256``; the campaign state records it).

    Raises:
        InputError: unreadable file, bad JSON, wrong format or missing blocks.
    """
    from sim.commands import load_plan as read_plan

    plan, sha = read_plan(path)
    if "force_limit" not in plan["mission"]:
        raise CampaignError([f"{path}: mission.force_limit: missing; a plan needs it"])
    plan["_sha256"] = sha
    return plan


def load_plan_scenario(plan_path: str | Path, plan: dict, scenario_path: str | Path | None = None):
    """The scenario of a plan: ``scenario_path`` or ``scenario.yaml`` beside the plan, checked by digest.

    Raises:
        InputError: no scenario file, a scenario that fails validation, or one whose sha256
            differs from the plan's ``scenario.sha256``.
    """
    from planner.scenario import load_scenario

    sp = Path(scenario_path) if scenario_path else Path(plan_path).parent / "scenario.yaml"
    if not sp.exists():
        raise CampaignError(
            [f"{sp}: (file): no such scenario file; pass the scenario the plan was made from with --scenario"]
        )
    scenario = load_scenario(sp)
    want = (plan.get("scenario") or {}).get("sha256")
    if want and scenario.sha256 and want != scenario.sha256:
        raise CampaignError(
            [
                f"{sp}: sha256: {scenario.sha256[:12]}... differs from {plan_path} "
                f"scenario.sha256 {want[:12]}...; pass the scenario the plan was made from"
            ]
        )
    return scenario


def campaign_command(
    plan_path: str,
    outdir: str,
    *,
    runs: int | None = None,
    campaign_file: str | None = None,
    seed: int | None = None,
    workers: int | None = None,
    ray_address: str | None = None,
    resume: bool = False,
    scenario_path: str | None = None,
    max_strokes: int | None = None,
    keep_runs: bool = False,
    run_fn: RunFn | None = None,
) -> int:
    """``lunarsweep campaign``: run a Monte Carlo campaign of a plan; print a one-line result.

    Returns:
        0 when every run is recorded without error, 1 when the campaign was interrupted
        or a run raised (its error is in ``runs.jsonl``), 2 on bad input (one line per
        problem on stderr, naming the file and key).
    """
    try:
        plan = load_plan(plan_path)
        campaign = load_campaign(campaign_file) if campaign_file else default_campaign()
        changes: dict = {}
        if seed is not None:
            if seed < 0:
                raise CampaignError([f"--seed: {seed} is not valid; expected an integer >= 0"])
            changes["seed"] = int(seed)
        if max_strokes is not None:
            if max_strokes < 1:
                raise CampaignError([f"--max-strokes: {max_strokes} is not valid; expected an integer >= 1"])
            changes["max_strokes"] = int(max_strokes)
        if runs is not None and runs < 1:
            raise CampaignError([f"--runs: {runs} is not valid; expected an integer >= 1"])
        if workers is not None and workers < 1:
            raise CampaignError([f"--workers: {workers} is not valid; expected an integer >= 1"])
        campaign = campaign.replace(**changes) if changes else campaign
        if ray_address is not None:
            _import_ray()  # before any loading: a missing extra says so at once
        scenario = load_plan_scenario(plan_path, plan, scenario_path)
        result = run_campaign(
            plan,
            scenario,
            campaign,
            outdir,
            runs=runs,
            workers=workers,
            ray_address=ray_address,
            resume=resume,
            run_fn=run_fn,
            keep_runs=keep_runs,
        )
    except KeyboardInterrupt:
        print(
            f"campaign: interrupted; finished runs are in {Path(outdir) / 'runs.jsonl'}; "
            "rerun with --resume to finish",
            file=sys.stderr,
        )
        return 1
    except (InputError, MissingExtraError) as exc:
        print(str(exc), file=sys.stderr)
        return 2
    s = result.summary
    succ = s["success"]
    rate = 100.0 * succ["rate"] if succ["rate"] is not None else float("nan")
    rms = s["metrics"]["rms_force_error"]
    marg = s["metrics"]["min_stability_margin"]
    parts = [
        f"campaign: {s['recorded']}/{s['runs']} runs, success {succ['count']}/{s['recorded']} ({rate:.1f} %)"
    ]
    if rms.get("n"):
        parts.append(f"RMS force error p50 {rms['p50']:.3f} N p95 {rms['p95']:.3f} N")
    if marg.get("n"):
        parts.append(f"min stability margin p5 {marg['p5']:.3f} m")
    if s["errors"]:
        parts.append(f"{s['errors']} run(s) raised (see runs.jsonl)")
    print(", ".join(parts) + f" -> {Path(outdir) / 'summary.json'}")
    return 0 if result.completed and not s["errors"] else 1
