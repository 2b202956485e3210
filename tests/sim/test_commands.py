"""``simulate_command`` / ``demo_command``: exit codes, messages, outputs."""

from __future__ import annotations

import json
from pathlib import Path

from sim.commands import demo_command, simulate_command


def test_demo_plans_simulates_and_says_where(tmp_path, capsys):
    assert demo_command(tmp_path / "demo") == 0
    out = capsys.readouterr().out
    for name in (
        "plan.json",
        "plan.png",
        "scenario.yaml",
        "metrics.json",
        "log.npz",
        "force.png",
        "coverage.png",
    ):
        assert (tmp_path / "demo" / name).is_file(), name
    assert str((tmp_path / "demo").resolve()) in out
    m = json.loads((tmp_path / "demo" / "metrics.json").read_text())
    assert m["format"] == "lunarsweep.metrics/1"
    import hashlib

    assert m["plan_sha256"] == hashlib.sha256((tmp_path / "demo" / "plan.json").read_bytes()).hexdigest()
    # the same plan simulated again by path (scenario.yaml found next to it)
    assert simulate_command(tmp_path / "demo" / "plan.json", tmp_path / "again", max_strokes=1) == 0


def _one_line_error(capsys, *names: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for n in names:
        assert n in err[0], err[0]
    return err[0]


def test_bad_inputs_exit_2_with_a_message_naming_file_and_key(tmp_path, capsys):
    p = tmp_path / "plan.json"
    assert simulate_command(tmp_path / "nope.json", tmp_path / "o") == 2
    _one_line_error(capsys, "nope.json")
    p.write_text("{not json")
    assert simulate_command(p, tmp_path / "o") == 2
    _one_line_error(capsys, "plan.json", "line 1")
    p.write_text(json.dumps({"format": "lunarsweep.plan/0"}))
    assert simulate_command(p, tmp_path / "o") == 2
    _one_line_error(capsys, "plan.json", "format")
    base = {
        "format": "lunarsweep.plan/1",
        "robot": {},
        "mission": {},
        "stances": [],
        "drives": [],
        "scenario": {"name": "x", "sha256": "0" * 64},
    }
    p.write_text(json.dumps({**base, "strokes": [{"id": "K0001"}]}))
    assert simulate_command(p, tmp_path / "o") == 2
    _one_line_error(capsys, "plan.json", "strokes[0].panel")
    p.write_text(json.dumps({**base, "strokes": []}))
    assert simulate_command(p, tmp_path / "o") == 2  # no scenario.yaml next to it
    _one_line_error(capsys, "scenario.yaml")
    root = Path(__file__).resolve().parents[2]
    assert simulate_command(p, tmp_path / "o", scenario_path=root / "scenarios" / "benchtop.yaml") == 2
    _one_line_error(capsys, "plan.json", "scenario.sha256")
