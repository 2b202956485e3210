"""Monte Carlo campaigns: campaign files, per-run sampling, the run records, the summary,
the local process pool, resume, Ray, and the real simulator on a one-stroke plan."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from sim import campaign as cp
from sim.campaign_spec import (
    PARAMETERS,
    CampaignError,
    Distribution,
    default_campaign,
    load_campaign,
    make_perturbation,
    parse_campaign,
    run_seed,
    sample_dropouts,
    sample_parameters,
)
from sim.perturb import PlantPerturbation

sys.path.insert(0, str(Path(__file__).parent))
from campaign_standin import standin_run  # noqa: E402  (spawned workers import it by this name)

HERE = Path(__file__).parent
TINY = HERE / "scenarios" / "campaign_tiny.yaml"
RAY_SKIP = "ray is not installed: pip install 'lunarsweep[ray]'  (or: pip install 'ray[default]')"

#: the small campaign shared with benchmarks/campaign_scaling.py
SMALL = (Path(__file__).parent / "scenarios" / "campaign_small.yaml").read_text()

# --------------------------------------------------------------------------- stand-in simulator

FAKE_PLAN = {
    "format": "lunarsweep.plan/1",
    "scenario": {"name": "fake", "sha256": "0" * 64},
    "robot": {"force_noise": 0.05, "vision_noise": 0.005},
    "mission": {"force_limit": 10.0},
    "strokes": [],
    "stances": [],
    "drives": [],
    "standin": {"crash_above": None, "raise_below": None},
}


def _stable(rec: dict) -> dict:
    """A record without the wall-clock figure."""
    return {k: v for k, v in rec.items() if k != "wall_seconds"}


def _lines(path: Path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def _summary(path: Path) -> dict:
    s = json.loads((path / "summary.json").read_text())
    s.pop("timing")
    return s


# --------------------------------------------------------------------------- campaign files


def test_default_campaign_varies_what_a_mission_engineer_does_not_know():
    c = default_campaign()
    assert c.runs >= 8 and c.force_dropout is not None
    assert c.force_dropout.duration == pytest.approx(0.1) and 0 < c.force_dropout.probability < 1
    p = c.parameters
    assert p["pitch_stiffness_scale"].args == {"low": 0.5, "high": 1.5}
    assert p["force_noise_scale"].args == {"low": 0.5, "high": 2.0}
    assert p["vision_latency"].args == {"low": 0.03, "high": 0.15}
    assert p["gravity_scale"].args["mean"] == pytest.approx(1.0)  # x site.gravity: Earth benchtops too
    for name in ("pad_friction_static", "dust_friction_scale"):
        assert name in p
    # every draw of the default campaign is a valid plant perturbation
    robot = {"force_noise": 0.05, "vision_noise": 0.005}
    for i in range(50):
        pert = make_perturbation(sample_parameters(c, i), (), robot, site_gravity=1.62)
        assert 1.58 < pert.gravity < 1.66


@pytest.mark.parametrize(
    "text, expected",
    [
        ("format: lunarsweep.campaign/1\nrunz: 3\n", "c.yaml:2: runz: unknown key (did you mean 'runs'?)"),
        ("format: lunarsweep.campaign/2\n", "c.yaml:1: format: 'lunarsweep.campaign/2' is not a supported"),
        ("format: lunarsweep.campaign/1\nseed: -1\n", "c.yaml:2: seed: -1 is not valid; expected an integer"),
        ("format: lunarsweep.campaign/1\nseed: 1.5\n", "c.yaml:2: seed: 1.5 is not valid"),
        ("format: lunarsweep.campaign/1\nruns: 0\n", "c.yaml:2: runs: 0 is not valid"),
        (
            "format: lunarsweep.campaign/1\nparameters:\n  gravty: {dist: uniform, low: 1, high: 2}\n",
            "c.yaml:3: parameters.gravty: unknown key (did you mean 'gravity'?)",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n  gravity: {dist: gamma, k: 2}\n",
            "c.yaml:3: parameters.gravity.dist: 'gamma' is not a distribution",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n  gravity:\n    dist: normal\n    mean: 1.62\n"
            "    std: -0.1\n",
            "c.yaml:6: parameters.gravity.std: -0.1 is not valid; expected a number > 0",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n"
            "  gravity: {dist: uniform, low: 1, high: 2, std: 1}\n",
            "c.yaml:3: parameters.gravity.std: unknown key for dist uniform",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n  gravity: {dist: uniform, low: 2, high: 1}\n",
            "parameters.gravity.high: 1.0 is below low 2.0",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n"
            "  force_noise: {dist: loguniform, low: 0, high: 1}\n",
            "parameters.force_noise.low: 0 is not valid; expected a number > 0",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n  gravity: {dist: choice, values: [1.62, 0]}\n",
            "parameters.gravity.values[1]: 0 is not valid; expected a number > 0",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n  gravity: {dist: uniform, low: .nan, high: 2}\n",
            "parameters.gravity.low: nan is not a finite number",
        ),
        (
            "format: lunarsweep.campaign/1\nparameters:\n"
            "  boom_stiffness_scale: {dist: uniform, low: 1, high: 2}\n"
            "  pitch_stiffness_scale: {dist: uniform, low: 1, high: 2}\n",
            "c.yaml:4: parameters.pitch_stiffness_scale: conflicts with parameters.boom_stiffness_scale",
        ),
        (
            "format: lunarsweep.campaign/1\nfaults:\n  force_dropout: {probability: 2, duration: 0.1}\n",
            "c.yaml:3: faults.force_dropout.probability: 2 is not valid; expected a number in [0, 1]",
        ),
        (
            "format: lunarsweep.campaign/1\nfaults:\n  force_dropout: {probability: 0.1}\n",
            "faults.force_dropout.duration: missing",
        ),
        (
            "format: lunarsweep.campaign/1\nfaults:\n  brownout: {probability: 0.1}\n",
            "c.yaml:3: faults.brownout: unknown key",
        ),
        ("format: lunarsweep.campaign/1\nseed: 1\nseed: 2\n", "c.yaml:3: seed: duplicate key"),
        ("format: [", "c.yaml:1: (document): not valid YAML"),
        ("", "c.yaml:1: (document): the file is empty"),
        ("- 1\n", "(document): a list is not a mapping"),
    ],
)
def test_bad_campaign_files_are_refused_naming_file_line_and_key(text, expected):
    with pytest.raises(CampaignError) as err:
        parse_campaign(text, "c.yaml")
    assert expected in str(err.value), str(err.value)


def test_every_problem_is_reported_once_per_line(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(
        "format: lunarsweep.campaign/1\nrunz: 3\nparameters:\n  gravty: {dist: uniform, low: 1, high: 2}\n"
        "  gravity: {dist: uniform, low: -1, high: 2}\n"
    )
    with pytest.raises(CampaignError) as err:
        load_campaign(f)
    lines = str(err.value).splitlines()
    assert len(lines) == 3 and all(line.startswith(f"{f}:") for line in lines), lines
    with pytest.raises(CampaignError, match="cannot read"):
        load_campaign(tmp_path / "missing.yaml")


def test_campaign_file_round_trips_and_accepts_every_parameter():
    lines = ["format: lunarsweep.campaign/1", "seed: 3", "runs: 5", "parameters:"]
    for name in PARAMETERS:
        if name in ("boom_stiffness_scale", "force_noise", "vision_noise", "gravity"):
            continue  # each conflicts with another name of the same plant quantity
        lines.append(f"  {name}: {{dist: uniform, low: 0.5, high: 0.6}}")
    c = parse_campaign("\n".join(lines) + "\n", "c.yaml")
    assert c.seed == 3 and c.runs == 5 and len(c.parameters) == len(PARAMETERS) - 4
    import yaml

    again = parse_campaign(yaml.safe_dump(c.to_dict()), "again.yaml")
    assert again.definition() == c.definition() and again.fingerprint() == c.fingerprint()


# --------------------------------------------------------------------------- sampling


def test_run_inputs_depend_only_on_seed_and_index():
    c = parse_campaign(SMALL, "small.yaml")
    first = [sample_parameters(c, i) for i in range(8)]
    assert first == [sample_parameters(c.replace(runs=100), i) for i in range(8)]
    assert first != [sample_parameters(c.replace(seed=12), i) for i in range(8)]
    # the simulator seed is SeedSequence(seed).spawn(n)[i]'s, whatever n
    kids = np.random.SeedSequence(11).spawn(20)
    assert [run_seed(11, i) for i in range(20)] == [int(k.generate_state(1)[0]) for k in kids]
    # adding a parameter leaves the draws of the others unchanged
    more = c.replace(
        parameters=dict(c.parameters, rover_mass_scale=Distribution("uniform", {"low": 0.9, "high": 1.1}))
    )
    for i in range(8):
        with_more = sample_parameters(more, i)
        assert "rover_mass_scale" in with_more
        assert {k: v for k, v in with_more.items() if k != "rover_mass_scale"} == first[i]
    # draws of different runs differ
    assert len({d["pitch_stiffness_scale"] for d in first}) == 8


@pytest.mark.parametrize(
    "dist, args, domain, check",
    [
        ("uniform", {"low": 0.5, "high": 1.5}, "positive", "uniform"),
        ("loguniform", {"low": 0.5, "high": 2.0}, "positive", "loguniform"),
        ("normal", {"mean": 1.62, "std": 0.01, "low": 1.6, "high": 1.65}, "positive", "truncnorm"),
        ("normal", {"mean": 0.01, "std": 0.05}, "nonneg", "truncnorm"),
        ("choice", {"values": [1.6, 1.62, 1.7], "weights": [1, 2, 1]}, "positive", "choice"),
    ],
)
def test_distributions_follow_their_law(dist, args, domain, check):
    d = Distribution(dist, args, domain)
    rng = np.random.default_rng(5)
    x = np.array([d.sample(rng) for _ in range(3000)])
    assert np.all(np.isfinite(x))
    if check == "uniform":
        assert x.min() >= 0.5 and x.max() <= 1.5
        assert stats.kstest(x, "uniform", args=(0.5, 1.0)).pvalue > 1e-3
    elif check == "loguniform":
        assert x.min() >= 0.5 and x.max() <= 2.0
        assert stats.kstest(np.log(x), "uniform", args=(math.log(0.5), math.log(4.0))).pvalue > 1e-3
    elif check == "truncnorm":
        lo = max(args.get("low", -np.inf), 0.0)
        hi = args.get("high", np.inf)
        assert x.min() >= lo and x.max() <= hi
        a, b = (lo - args["mean"]) / args["std"], (hi - args["mean"]) / args["std"]
        law = stats.truncnorm(a, b, loc=args["mean"], scale=args["std"])
        assert stats.kstest(x, law.cdf).pvalue > 1e-3
    else:
        values, counts = np.unique(x, return_counts=True)
        assert list(values) == [1.6, 1.62, 1.7]
        assert stats.chisquare(counts, 3000 * np.array([0.25, 0.5, 0.25])).pvalue > 1e-3


def test_force_dropouts_hit_their_probability_and_windows():
    c = parse_campaign(SMALL, "small.yaml")
    windows = [(10.0, 20.0), (40.0, 45.0)]
    drops = [sample_dropouts(c, i, windows) for i in range(2000)]
    hit = [d for d in drops if d]
    assert abs(len(hit) / 2000 - 0.5) < 4 * math.sqrt(0.25 / 2000)
    starts = np.array([d[0][0] for d in hit])
    assert all(len(d) == 1 and d[0][1] == pytest.approx(0.1) for d in hit)
    assert np.all(((starts >= 10) & (starts < 20)) | ((starts >= 40) & (starts < 45)))
    # uniform over the union: two thirds of the starts in the 10 s window, one third in the 5 s one
    share = np.mean(starts < 30)
    assert abs(share - 2 / 3) < 4 * math.sqrt((2 / 9) / len(hit))
    assert drops == [sample_dropouts(c, i, windows) for i in range(2000)]


def test_parameters_map_onto_the_plant_perturbation():
    robot = {"force_noise": 0.05, "vision_noise": 0.004}
    p = make_perturbation(
        {"boom_stiffness_scale": 0.7, "force_noise_scale": 2.0, "vision_noise_scale": 0.5, "gravity": 1.6},
        ((3.0, 0.1),),
        robot,
    )
    assert isinstance(p, PlantPerturbation)
    assert p.pitch_stiffness_scale == p.yaw_stiffness_scale == 0.7
    assert p.force_noise == pytest.approx(0.1) and p.vision_noise == pytest.approx(0.002)
    assert p.gravity == 1.6 and p.force_dropouts == ((3.0, 0.1),)
    assert PlantPerturbation.from_dict(p.to_dict()) == p
    assert make_perturbation({"gravity_scale": 1.01}, (), robot, site_gravity=9.81).gravity == pytest.approx(
        9.9081
    )
    with pytest.raises(CampaignError, match="gravity_scale: needs the scenario's site.gravity"):
        make_perturbation({"gravity_scale": 1.01}, (), robot)
    with pytest.raises(CampaignError, match=r"robot.force_noise: missing"):
        make_perturbation({"force_noise_scale": 2.0}, (), {})


# --------------------------------------------------------------------------- records and summary


def test_records_file_tolerates_a_torn_last_line(tmp_path):
    f = tmp_path / "runs.jsonl"
    recs = [{"index": i, "x": i * 0.5} for i in range(3)]
    body = "".join(json.dumps(r) + "\n" for r in recs)
    f.write_text(body + '{"index": 3, "x": 1.')
    assert cp.read_records(f) == recs
    assert f.read_text().endswith("1.")  # reading alone does not change the file
    assert cp.read_records(f, repair=True) == recs
    assert f.read_text() == body  # cut back to the last complete record
    f.write_text(body + '{"index": 3}')  # complete JSON but no newline: also torn
    assert cp.read_records(f, repair=True) == recs and f.read_text() == body
    f.write_text(json.dumps(recs[0]) + "\nnot json\n" + json.dumps(recs[1]) + "\n")
    with pytest.raises(CampaignError, match=r"runs.jsonl:2: run record: not valid"):
        cp.read_records(f)
    assert cp.read_records(tmp_path / "none.jsonl") == []


def test_judge_applies_the_success_criteria_at_their_boundaries():
    ok = {
        "tipped": False,
        "max_force": 10.0,
        "max_wrist_force": 10.0,
        "min_wheel_load": 1e-9,
        "collision_count": 0,
        "aborted": None,
        "coverage_achieved": 0.99,
        "coverage_planned": 1.0,
    }
    assert cp.judge(ok, 10.0) == (True, [])
    assert cp.judge(ok | {"max_force": 10.0001}, 10.0) == (False, ["force_over_limit"])
    assert cp.judge(ok | {"max_wrist_force": 10.0001}, 10.0) == (False, ["wrist_force_over_limit"])
    assert cp.judge(ok | {"min_wheel_load": 0.0}, 10.0) == (False, ["wheel_load_zero"])
    assert cp.judge(ok | {"collision_count": 1}, 10.0) == (False, ["collision"])
    assert cp.judge(ok | {"aborted": "the stow did not finish"}, 10.0) == (False, ["aborted"])
    assert cp.judge(ok | {"coverage_achieved": 0.9899}, 10.0) == (False, ["coverage_short"])
    assert cp.judge(ok | {"tipped": True}, 10.0) == (False, ["tipped"])
    assert cp.judge(ok | {"max_force": None}, 10.0) == (False, ["missing_metric"])
    for key in ("max_wrist_force", "min_wheel_load", "collision_count", "coverage_planned"):
        assert cp.judge({k: v for k, v in ok.items() if k != key}, 10.0) == (False, ["missing_metric"]), key
    assert cp.judge(None, 10.0) == (False, ["error"])


def test_summary_statistics_match_an_independent_computation():
    c = parse_campaign(SMALL, "small.yaml")
    rng = np.random.default_rng(2)
    recs = []
    for i in range(40):
        params = sample_parameters(c, i)
        m = {
            "rms_force_error": float(0.1 + 0.2 * params["pitch_stiffness_scale"] + 0.05 * rng.random()),
            "max_force": float(5 + 10 * rng.random()),
            "coverage_planned": 1.0,
            "coverage_achieved": 1.0,
            "min_wheel_load": 40.0,
            "min_stability_margin": float(0.2 * rng.random()),
            "tipped": bool(params["gravity"] < 1.612),
            "max_wrist_force": 3.0,
            "collision_count": 0,
            "aborted": None,
            "mission_time": 100.0,
            "sim_seconds": 100.0,
        }
        ok, reasons = cp.judge(m, 10.0)
        pert = make_perturbation(params, (), {"force_noise": 0.05, "vision_noise": 0.005}).to_dict()
        recs.append(
            {"index": i, "seed": 0, "params": params, "perturbation": pert, "metrics": m, "error": None}
            | {"success": ok, "failures": reasons}
        )
    first = list(recs)
    shuffled = [recs[i] for i in rng.permutation(40)]  # finish order
    shuffled.append(dict(recs[3], metrics={"rms_force_error": 99.0}))  # a duplicate index: the first counts
    s = cp.summarize(shuffled, c, FAKE_PLAN, 40)
    fail = np.array([not r["success"] for r in first], dtype=float)
    assert s["recorded"] == 40 and s["missing"] == []
    assert s["success"]["count"] == int(40 - fail.sum())
    assert s["success"]["rate"] == pytest.approx(1 - fail.mean())
    assert s["success"]["failed_runs"] == [r["index"] for r in first if not r["success"]]
    rms = np.array([r["metrics"]["rms_force_error"] for r in first])
    for q in (5, 50, 95):
        assert s["metrics"]["rms_force_error"][f"p{q}"] == pytest.approx(np.percentile(rms, q))
    x = np.array([r["params"]["gravity"] for r in first])
    r_pb = stats.pointbiserialr(fail.astype(bool), x).statistic
    assert s["correlations"]["gravity"]["failure_r"] == pytest.approx(r_pb)
    assert s["correlations"]["gravity"]["failure_r"] < -0.3  # low gravity tips, in this synthetic set
    k = np.array([r["params"]["pitch_stiffness_scale"] for r in first])
    rho = np.corrcoef(stats.rankdata(k), stats.rankdata(rms))[0, 1]  # Spearman = Pearson of ranks
    assert s["correlations"]["pitch_stiffness_scale"]["rms_rho"] == pytest.approx(rho)
    assert s["correlations"]["pitch_stiffness_scale"]["rms_rho"] > 0.8
    assert s["failure_correlates"][0] == "gravity"


# --------------------------------------------------------------------------- the pool (stand-in)


def _fake(crash_above=None, raise_below=None) -> dict:
    return FAKE_PLAN | {"standin": {"crash_above": crash_above, "raise_below": raise_below}}


def test_pool_campaign_records_every_run_once_reruns_identically_and_resumes(tmp_path):
    c = parse_campaign(SMALL, "small.yaml")
    plan = _fake(raise_below=0.72)
    a = cp.run_campaign(plan, None, c, tmp_path / "a", workers=2, run_fn=standin_run, progress=False)
    recs = _lines(tmp_path / "a" / "runs.jsonl")
    assert sorted(r["index"] for r in recs) == list(range(8)) and a.completed and a.new_runs == 8
    raising = [i for i in range(8) if sample_parameters(c, i)["yaw_stiffness_scale"] < 0.72]
    assert raising, "precondition: this campaign seed has at least one raising run"
    for r in recs:
        assert (r["error"] is not None) == (r["index"] in raising)
        assert r["seed"] == run_seed(11, r["index"])
        assert r["params"] == sample_parameters(c, r["index"])
    err = next(r for r in recs if r["error"])
    assert err["error"] == "RuntimeError: stand-in: yaw spring too soft" and err["failures"] == ["error"]
    assert a.summary["errors"] == len(raising)
    # the reference run gave the contact windows, and the dropouts fall inside them
    state = json.loads((tmp_path / "a" / "campaign.json").read_text())
    assert state["reference"]["contact_windows"] == [[10.0, 20.0], [40.0, 45.0]]
    starts = [r["perturbation"]["force_dropouts"][0][0] for r in recs if r["perturbation"]["force_dropouts"]]
    assert starts and all(10 <= t < 20 or 40 <= t < 45 for t in starts)

    # same seed, one worker: identical records and summary
    cp.run_campaign(plan, None, c, tmp_path / "b", workers=1, run_fn=standin_run, progress=False)
    by_index = {r["index"]: _stable(r) for r in recs}
    assert {r["index"]: _stable(r) for r in _lines(tmp_path / "b" / "runs.jsonl")} == by_index
    assert _summary(tmp_path / "b") == _summary(tmp_path / "a")

    # an interrupted campaign: three records and a torn fourth; resume runs only the missing ones
    d = tmp_path / "c"
    cp.run_campaign(plan, None, c, d, runs=3, workers=2, run_fn=standin_run, progress=False)
    kept = (d / "runs.jsonl").read_text()
    with open(d / "runs.jsonl", "a") as f:
        f.write(json.dumps(recs[0])[:40])
    with pytest.raises(CampaignError, match="pass --resume"):
        cp.run_campaign(plan, None, c, d, workers=2, run_fn=standin_run, progress=False)
    res = cp.run_campaign(plan, None, c, d, workers=2, resume=True, run_fn=standin_run, progress=False)
    assert res.new_runs == 5 and res.completed
    assert (d / "runs.jsonl").read_text().startswith(kept)
    assert sorted(r["index"] for r in _lines(d / "runs.jsonl")) == list(range(8))
    assert _summary(d) == _summary(tmp_path / "a")
    again = cp.run_campaign(plan, None, c, d, resume=True, run_fn=standin_run, progress=False)
    assert again.new_runs == 0 and _summary(d) == _summary(tmp_path / "a")
    # another campaign in the same directory is refused
    with pytest.raises(CampaignError, match="campaign.json: fingerprint"):
        cp.run_campaign(plan, None, c.replace(seed=12), d, resume=True, run_fn=standin_run, progress=False)
    png = (tmp_path / "a" / "summary.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_run_that_kills_its_worker_is_recorded_and_the_others_finish(tmp_path):
    c = parse_campaign(SMALL, "small.yaml").replace(force_dropout=None)
    crash = [i for i in range(8) if sample_parameters(c, i)["pitch_stiffness_scale"] > 1.35]
    assert crash and len(crash) < 8, "precondition: some but not all runs crash"
    res = cp.run_campaign(
        _fake(crash_above=1.35), None, c, tmp_path, workers=2, run_fn=standin_run, progress=False
    )
    recs = _lines(tmp_path / "runs.jsonl")
    assert sorted(r["index"] for r in recs) == list(range(8))
    assert sorted(r["index"] for r in recs if r["error"]) == crash
    assert all(r["error"].startswith("WorkerCrash") for r in recs if r["error"])
    assert res.summary["errors"] == len(crash)


def test_wheel_load_margin_is_the_support_margin_of_the_centre_of_pressure():
    from wbc.params import RobotParams
    from wbc.stability import support_margin

    robot = RobotParams()
    hx, hy = robot.wheelbase / 2, robot.track / 2
    corners = np.array([[hx, hy], [hx, -hy], [-hx, hy], [-hx, -hy]])  # fl, fr, rl, rr
    loads = np.random.default_rng(4).uniform(0, 100, (500, 4)) * (
        np.random.default_rng(5).random((500, 4)) > 0.2
    )
    loads[0] = 0.0
    lifted = loads.sum(axis=1) == 0  # no wheel on the ground
    cop = loads[~lifted] @ corners / loads[~lifted].sum(axis=1, keepdims=True)
    m = cp.wheel_load_margin(loads, robot.wheelbase, robot.track)
    assert np.all(np.isnan(m[lifted]))
    assert np.allclose(m[~lifted], support_margin(cop, robot))
    assert cp.wheel_load_margin(np.array([25.0] * 4), 1.2, 1.0) == pytest.approx(0.5)
    assert cp.wheel_load_margin(np.array([10.0, 10.0, 0.0, 0.0]), 1.2, 1.0) == pytest.approx(0.0)


def test_keep_runs_writes_each_run_and_takes_the_margin_from_the_wheel_loads(tmp_path):
    c = parse_campaign(SMALL, "small.yaml").replace(force_dropout=None)
    plan = _fake() | {
        "standin": {"crash_above": None, "raise_below": None, "margin": False},
        "robot": {"force_noise": 0.05, "vision_noise": 0.005, "wheelbase": 1.2, "track": 1.0},
    }
    res = cp.run_campaign(
        plan, None, c, tmp_path, runs=3, workers=1, run_fn=standin_run, progress=False, keep_runs=True
    )
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["0000", "0001", "0002", "nominal"]
    # second log row (45, 5, 40, 10) N: CoP x = 0.6 (50 - 50) / 100 = 0, y = 0.5 (85 - 15) / 100 = 0.35
    want = 0.5 - 0.35  # the nearer (side) edge
    for r in res.records:
        assert r["metrics"]["min_stability_margin"] == pytest.approx(want)
        assert r["metrics"]["min_stability_margin_source"] == "wheel loads (log.npz)"
    assert res.summary["metrics"]["min_stability_margin"]["p50"] == pytest.approx(want)


def test_progress_bar_reports_runs_failures_and_eta():
    import io

    out = io.StringIO()
    bar = cp.ProgressBar(4, done=1, stream=out)
    bar.update({"success": False, "error": None})
    bar.update({"success": True, "error": None})
    bar.update({"success": False, "error": "x"})
    bar.close()
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("campaign [") and "1/4 runs" in lines[0]
    assert "2/4 runs  1 failed  0 errors  ETA " in lines[1]
    assert lines[-1].endswith("4/4 runs  2 failed  1 errors  done")


def test_campaign_command_reports_bad_input_with_exit_2(tmp_path, capsys, monkeypatch):
    plan = tmp_path / "plan.json"
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2) == 2
    assert "plan.json: cannot read the plan" in capsys.readouterr().err
    plan.write_text("{")
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2) == 2
    assert "plan.json: not a JSON plan file (line 1)" in capsys.readouterr().err
    plan.write_text(json.dumps({"format": "lunarsweep.plan/0"}))
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2) == 2
    assert "plan.json: format: expected 'lunarsweep.plan/1'" in capsys.readouterr().err
    plan.write_text(json.dumps(FAKE_PLAN | {"mission": {}}))
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2) == 2
    assert "plan.json: mission.force_limit: missing" in capsys.readouterr().err
    plan.write_text(json.dumps(FAKE_PLAN))
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: lunarsweep.campaign/1\nparameters:\n  gravity: {dist: uniform, low: 1}\n")
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2, campaign_file=str(bad)) == 2
    assert "bad.yaml:3: parameters.gravity.high: missing" in capsys.readouterr().err
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=0) == 2
    assert "--runs: 0 is not valid" in capsys.readouterr().err
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2) == 2
    assert "scenario.yaml: (file): no such scenario file" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    (tmp_path / "scenario.yaml").write_bytes(TINY.read_bytes())
    sha = hashlib.sha256(TINY.read_bytes()).hexdigest()
    plan.write_text(json.dumps(FAKE_PLAN | {"scenario": {"name": "campaign-tiny", "sha256": sha}}))
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2, ray_address="local") == 2
    err = capsys.readouterr().err
    assert "pip install 'lunarsweep[ray]'" in err and "sha256" not in err


def test_a_ray_cluster_that_cannot_be_reached_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    import types

    def init(**kw):
        raise ConnectionError("Failed to connect to Ray cluster at 127.0.0.1:1\nmore detail")

    monkeypatch.setitem(sys.modules, "ray", types.SimpleNamespace(is_initialized=lambda: False, init=init))
    sha = hashlib.sha256(TINY.read_bytes()).hexdigest()
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(FAKE_PLAN | {"scenario": {"name": "campaign-tiny", "sha256": sha}}))
    (tmp_path / "scenario.yaml").write_bytes(TINY.read_bytes())
    assert cp.campaign_command(str(plan), str(tmp_path / "o"), runs=2, ray_address="127.0.0.1:1") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "--ray 127.0.0.1:1: cannot connect to a Ray cluster at 127.0.0.1:1 "
        "(ConnectionError: Failed to connect to Ray cluster at 127.0.0.1:1)"
    ]


# --------------------------------------------------------------------------- the real simulator


@pytest.fixture(scope="module")
def tiny_plan(tmp_path_factory):
    """``plan.json`` + ``scenario.yaml`` of the one-stroke scenario, and its 8-run pool campaign."""
    try:
        from planner.plan import plan_scenario, write_plan
        from sim.runner import simulate_plan  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"real-simulator campaign test: the plan pipeline or the simulator is missing ({exc})")
    from planner.scenario import load_scenario

    scenario = load_scenario(TINY)
    d = tmp_path_factory.mktemp("tiny")
    write_plan(plan_scenario(scenario, 0), scenario, d)
    camp = tmp_path_factory.mktemp("campaign") / "small.yaml"
    camp.write_text(SMALL)
    out = tmp_path_factory.mktemp("pool")
    rc = cp.campaign_command(str(d / "plan.json"), str(out), campaign_file=str(camp), workers=2)
    return {"plan": d / "plan.json", "campaign": camp, "pool": out, "rc": rc}


def test_real_campaign_on_the_pool_is_reproducible_and_resumable(tiny_plan, tmp_path):
    pool = tiny_plan["pool"]
    recs = _lines(pool / "runs.jsonl")
    assert sorted(r["index"] for r in recs) == list(range(8)), "every run recorded exactly once"
    errors = [(r["index"], r["error"]) for r in recs if r["error"]]
    assert not errors, f"simulator raised: {errors}"
    assert tiny_plan["rc"] == 0
    for r in recs:
        m = r["metrics"]
        assert m["strokes"] == 1 and m["rms_force_error"] >= 0 and m["max_force"] > 0
    # the perturbations reached the plant: different runs give different force errors
    assert len({r["metrics"]["rms_force_error"] for r in recs}) == 8
    state = json.loads((pool / "campaign.json").read_text())
    windows = state["reference"]["contact_windows"]
    assert windows, "the nominal run reports when the pad was in contact"
    drops = [r["perturbation"]["force_dropouts"] for r in recs if r["perturbation"]["force_dropouts"]]
    assert drops and all(any(a <= d[0][0] < b for a, b in windows) for d in drops)

    # the same campaign again, interrupted (SIGINT to the command while runs are in flight) ...
    out = tmp_path / "interrupted"
    code = (  # SIGINT as from a terminal, even when this test runs with SIGINT ignored (background job)
        "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
        "from sim.campaign import campaign_command; "
        f"sys.exit(campaign_command({str(tiny_plan['plan'])!r}, {str(out)!r}, "
        f"campaign_file={str(tiny_plan['campaign'])!r}, workers=2))"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True)
    runs = out / "runs.jsonl"
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        if runs.exists() and runs.read_text().count("\n") >= 2:
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.05)
    _, err = proc.communicate(timeout=120)
    before = runs.read_text()
    n_before = before.count("\n")
    if proc.returncode == 1:
        assert "rerun with --resume" in err and n_before < 8
    else:  # every run finished before the signal landed
        assert proc.returncode == 0, err
    # ... and resumed: only the missing runs are executed; every record (those before the
    # interruption and those after) and the summary equal the first campaign's
    rc = cp.campaign_command(
        str(tiny_plan["plan"]), str(out), campaign_file=str(tiny_plan["campaign"]), workers=2, resume=True
    )
    assert rc == 0
    assert runs.read_text().startswith(before)
    again = _lines(runs)
    assert sorted(r["index"] for r in again) == list(range(8))
    assert {r["index"]: _stable(r) for r in again} == {r["index"]: _stable(r) for r in recs}
    assert _summary(out) == _summary(pool)


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason=RAY_SKIP)
def test_real_campaign_on_local_ray_matches_the_pool(tiny_plan, tmp_path):
    out = tmp_path / "ray"
    rc = cp.campaign_command(
        str(tiny_plan["plan"]),
        str(out),
        campaign_file=str(tiny_plan["campaign"]),
        workers=2,
        ray_address="local",
    )
    assert rc == 0
    recs = {r["index"]: _stable(r) for r in _lines(tiny_plan["pool"] / "runs.jsonl")}
    assert {r["index"]: _stable(r) for r in _lines(out / "runs.jsonl")} == recs
    assert _summary(out) == _summary(tiny_plan["pool"])
    timing = json.loads((out / "summary.json").read_text())["timing"]
    assert timing["backend"] == "ray:local"
