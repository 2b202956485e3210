"""``lunarsweep validate``: every bad file is refused with a located, actionable message; every shipped
scenario validates with its panel count and face area recomputed from the raw YAML."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from planner.cli import main

ROOT = Path(__file__).resolve().parents[1]
BAD = sorted((ROOT / "tests" / "bad_scenarios").glob("*.yaml"))
GOOD = sorted((ROOT / "scenarios").glob("*.yaml"))
# FILE[:LINE]: KEY.PATH: what is wrong; expected ...
LINE_RE = re.compile(r"^(?P<file>.+?)(?::(?P<line>\d+))?: (?P<path>\S+): (?P<msg>.+; expected .+)$")


def _expectation(path: Path) -> tuple[str, int | None]:
    """The ``# expect: KEY`` header and the line marked ``# <-- here`` (if any)."""
    lines = path.read_bytes().decode("utf-8", errors="replace").splitlines()
    m = re.match(r"# expect: (\S+)\s*$", lines[0])
    if m is None:
        raise ValueError(f"{path} has no '# expect: KEY' first line")
    marked = [i + 1 for i, text in enumerate(lines) if text.rstrip().endswith("# <-- here")]
    return m.group(1), (marked[0] if marked else None)


def test_there_are_enough_bad_files():
    assert len(BAD) >= 25
    assert len(GOOD) >= 5


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_file_is_refused(path: Path, capsys):
    key, marked_line = _expectation(path)
    code = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in out + err
    assert out == ""
    lines = err.strip().splitlines()
    assert lines
    parsed = [LINE_RE.match(line) for line in lines]
    assert all(parsed), f"badly formatted error line(s): {err}"
    assert all(p.group("file") == str(path) for p in parsed)
    hits = [p for p in parsed if key in p.group("path")]
    assert hits, f"no problem names {key!r}: {err}"
    # the parser knows where every problem of a readable file is
    assert all(p.group("line") is not None for p in parsed), err
    if marked_line is not None:
        assert marked_line in [int(h.group("line")) for h in hits], err


def _independent_counts(path: Path) -> tuple[str, int, float]:
    raw = yaml.safe_load(path.read_text())
    n, area = 0, 0.0
    for p in raw.get("panels", []):
        n += 1
        area += p["width"] * p["height"]
    for r in raw.get("rows", []):
        n += r["count"]
        area += r["count"] * r["width"] * r["height"]
    return raw["name"], n, area


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_shipped_scenario_validates(path: Path, capsys):
    assert path.read_text().startswith("#"), "every shipped scenario starts with a comment header"
    name, n, area = _independent_counts(path)
    code = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert err == ""
    assert out.strip() == f"ok: {name} ({n} panels, face area {area:.2f} m²)"


def test_mixed_good_and_bad_files_report_each(capsys):
    bad = ROOT / "tests" / "bad_scenarios" / "tilt_out_of_range.yaml"
    code = main(["validate", str(GOOD[0]), str(bad), str(GOOD[1])])
    out, err = capsys.readouterr()
    assert code == 2
    assert out.count("ok: ") == 2
    assert str(bad) in err and "tilt_deg" in err


def test_all_problems_of_one_file_are_listed(tmp_path, capsys):
    text = (ROOT / "scenarios" / "vsat_pair.yaml").read_text()
    text = text.replace("tilt_deg: 90.0", "tilt_deg: 95", 1).replace("width: 4.0", "width: -4.0", 1)
    text = text.replace("gravity: 1.62", "gravity: .nan").replace("name: vsat-pair", "name: VSAT pair")
    f = tmp_path / "many.yaml"
    f.write_text(text)
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err
    paths = {LINE_RE.match(line).group("path") for line in err.strip().splitlines()}
    assert {"panels[0].tilt_deg", "panels[0].width", "site.gravity", "name"} <= paths


@pytest.mark.parametrize("kind", ["missing", "directory", "binary"])
def test_unreadable_inputs_exit_2_without_traceback(tmp_path, capsys, kind):
    if kind == "missing":
        target = tmp_path / "nope.yaml"
    elif kind == "directory":
        target = tmp_path
    else:
        target = tmp_path / "blob.yaml"
        target.write_bytes(bytes(range(256)) * 4)
    code = main(["validate", str(target)])
    out, err = capsys.readouterr()
    assert code == 2
    assert str(target) in err
    assert "Traceback" not in out + err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root reads any file")
def test_permission_denied_exits_2(tmp_path, capsys):
    target = tmp_path / "locked.yaml"
    target.write_text("format: lunarsweep.scenario/1\n")
    target.chmod(0)
    try:
        assert main(["validate", str(target)]) == 2
    finally:
        target.chmod(0o600)
    assert str(target) in capsys.readouterr().err


def test_no_arguments_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "validate" in capsys.readouterr().err


def test_help_of_every_subcommand_has_examples(capsys):
    assert main(["--help"]) == 0
    top = capsys.readouterr().out
    verbs = re.findall(r"^    (\w+)\s{2,}", top, flags=re.MULTILINE)
    assert "validate" in verbs
    for verb in verbs:
        assert main([verb, "--help"]) == 0
        text = capsys.readouterr().out
        assert "usage: lunarsweep " + verb in text
        assert "e.g." in text or "example" in text


def test_every_flag_help_has_an_example():
    import argparse

    from planner.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in [("lunarsweep", parser), *sub.choices.items()]:
        for action in p._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            assert action.help and "e.g." in action.help, f"{name} {action.dest}: help without an example"


def test_usage_error_exits_2(capsys):
    assert main(["validate"]) == 2
    assert main(["frobnicate"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_python_dash_m_planner_validate_all_scenarios():
    proc = subprocess.run(
        [sys.executable, "-m", "planner", "validate", *[str(p) for p in GOOD]],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("ok: ") == len(GOOD)
