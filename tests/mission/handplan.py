"""Plans written by hand for the executive's tests: one stance, chosen strokes, then an optional drive.

The planner makes the plan's ``robot``/``mission`` blocks and the scenario's digest (so that
``lunarsweep simulate`` accepts it); the stances, strokes and drives are replaced by the ones given
here, so a test does not depend on which stances the planner picks. Strokes are given in face
coordinates (``u`` along the face's horizontal edge, ``v`` up the slope, from the face centre).
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np

from planner.plan import plan_scenario
from wbc.kinematics import inverse


def _leg(frm: str, to: str, a, b) -> dict:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = max(1, math.ceil(float(np.hypot(*(b[:2] - a[:2]))) / 0.2))
    path = [(a + (b - a) * k / n).tolist() for k in range(n + 1)]
    return {"from": frm, "to": to, "length": float(np.hypot(*(b[:2] - a[:2]))), "path": path}


def hand_plan(scenario, strokes, pose=None, drive_back: float | None = None) -> dict:
    """A plan: one stance at ``pose`` (default the start pose: no drive to it) doing ``strokes``, each
    ``(panel_id, (u0, v0), (u1, v1))`` [m]; then, with ``drive_back``, a drive of that many metres
    straight back to a second stance with nothing to do."""
    plan = plan_scenario(scenario, seed=0)
    pose = tuple(float(v) for v in (pose if pose is not None else scenario.site.start))
    base = np.array(pose)
    out_strokes, ids = [], []
    for k, (pid, a, b) in enumerate(strokes):
        panel = scenario.panel(pid)
        start, end = panel.from_face(a[0], a[1]), panel.from_face(b[0], b[1])
        sid = f"H{k + 1:03d}"
        ids.append(sid)
        out_strokes.append(
            {
                "id": sid,
                "panel": pid,
                "stance": "S001",
                "start": np.asarray(start, dtype=float).tolist(),
                "end": np.asarray(end, dtype=float).tolist(),
                "width": scenario.robot.pad_width,
                "force": scenario.mission.force,
                "speed": scenario.mission.sweep_speed,
                "q_start": inverse(base, np.asarray(start, dtype=float), scenario.robot).tolist(),
                "q_end": inverse(base, np.asarray(end, dtype=float), scenario.robot).tolist(),
            }
        )
    stances = [{"id": "S001", "pose": {"x": pose[0], "y": pose[1], "yaw": pose[2]}, "strokes": ids}]
    drives = []
    if pose != tuple(float(v) for v in scenario.site.start):
        drives.append(_leg("start", "S001", scenario.site.start, pose))
    if drive_back is not None:
        back = (pose[0] - drive_back * math.cos(pose[2]), pose[1] - drive_back * math.sin(pose[2]), pose[2])
        stances.append({"id": "S002", "pose": {"x": back[0], "y": back[1], "yaw": back[2]}, "strokes": []})
        drives.append(_leg("S001", "S002", pose, back))
    plan.update(stances=stances, strokes=out_strokes, drives=drives, uncovered=[])
    return plan


def write_plan(plan: dict, scenario_path: Path, outdir: Path) -> Path:
    """``outdir/plan.json`` and the scenario beside it (``lunarsweep simulate`` reads both)."""
    outdir.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(scenario_path, outdir / "scenario.yaml")
    path = outdir / "plan.json"
    path.write_text(json.dumps(plan, indent=1))
    return path
