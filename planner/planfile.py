"""The plan file (``spec/plan.md``, ``lunarsweep.plan/1``): numbers as written, JSON text, atomic writes.

Public: :func:`rnd` (a number as the plan file holds it), :func:`dumps_plan`, :func:`write_plan`,
:func:`atomic_write`.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from planner.field import Scenario

FORMAT = "lunarsweep.plan/1"
#: decimals of every number in the plan file
DECIMALS = 6


def rnd(x: float) -> float:
    """Round a number for the plan file (no negative zero)."""
    return float(round(float(x), DECIMALS)) + 0.0


def rnd_vec(v) -> list[float]:
    """A vector as the plan file holds it."""
    return [rnd(x) for x in np.asarray(v, dtype=float).ravel()]


def clean_number(value):
    """Numbers of the resolved robot/mission blocks, rounded to 9 decimals (undo deg/rad noise)."""
    if isinstance(value, bool) or isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        return [clean_number(v) for v in value]
    if isinstance(value, (int, float)):
        return float(round(float(value), 9)) + 0.0
    return value


def make_ids(prefix: str, n: int, width: int) -> list[str]:
    """``n`` ids ``{prefix}{k}``, ``k`` from 1, zero padded to at least ``width`` digits."""
    w = max(width, len(str(n)))
    return [f"{prefix}{i + 1:0{w}d}" for i in range(n)]


def dumps_plan(plan: dict) -> str:
    """The plan as JSON text: top-level keys one per line, list items one per line (compact)."""
    lines = ["{"]
    keys = list(plan)
    for i, k in enumerate(keys):
        v = plan[k]
        comma = "," if i < len(keys) - 1 else ""
        if isinstance(v, list) and v:
            lines.append(f"  {json.dumps(k)}: [")
            for j, item in enumerate(v):
                sep = "," if j < len(v) - 1 else ""
                lines.append("    " + json.dumps(item, separators=(", ", ": ")) + sep)
            lines.append("  ]" + comma)
        else:
            lines.append(f"  {json.dumps(k)}: {json.dumps(v, separators=(', ', ': '))}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def file_mode() -> int:
    """Permissions of a new file under the current umask (mkstemp would make it 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=str(path.parent))
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_plan(plan: dict, scenario: Scenario, outdir: str | Path) -> dict[str, Path]:
    """Write ``plan.json`` (atomically), ``plan.png`` and ``scenario.yaml`` (a byte copy) into ``outdir``.

    Returns:
        ``{"plan": ..., "map": ..., "scenario": ...}`` paths (``scenario`` only when the
        scenario was loaded from a file).
    """
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    if scenario.path and Path(scenario.path).is_file():
        dst = out / "scenario.yaml"
        if Path(scenario.path).resolve() != dst.resolve():
            data = Path(scenario.path).read_bytes()
            atomic_write(dst, data)
        paths["scenario"] = dst
    from planner.planmap import draw_plan_map

    png = out / "plan.png"
    fd, tmp = tempfile.mkstemp(prefix=".plan.png.", suffix=".png", dir=str(out))
    os.close(fd)
    try:
        draw_plan_map(plan, scenario, tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, png)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    paths["map"] = png
    dst = out / "plan.json"
    atomic_write(dst, dumps_plan(plan).encode())
    paths["plan"] = dst
    return {k: paths[k] for k in ("plan", "map", "scenario") if k in paths}


__all__ = [
    "DECIMALS",
    "FORMAT",
    "atomic_write",
    "clean_number",
    "dumps_plan",
    "file_mode",
    "make_ids",
    "rnd",
    "rnd_vec",
    "write_plan",
]
