"""Diagnosis figures of issue 12: single envelope cells with the plant's truth recorded every tick.

For each case the stroke of :mod:`sim.stroke_trial` runs twice: with the issue-12 additions switched off
(no bending observer, hence no damping, stuck-pad correction, extension channel or soft touch; the
shear feedforward on as before: the controller the issue was filed against) and with them on (today's
defaults). The plant's truth (contact force, friction along the stroke, stick or slip, spring
deflection, pad position) is read for the figure only; the controller sees its sensors. Cases:

* ``sprag``: 5 m, 10° pitch, vertical face, upward stroke: friction jams the sliding pad into the face;
* ``mode``: 5 m, 0°, upward, pad friction x0.01: the vision loop against the 2 rad/s bending mode;
* ``stuck``: 5 m, 10°, downward: the stuck pad's wind-up pulls the pad off through the extension;
* ``touch``: 9 m, 45°, upward: the first touch of a long soft boom.

Writes ``docs/figures/issue12_<case>.png`` (``--out DIR`` to change) and prints one line per run and
last ``force_diagnose cases=N``.

    python benchmarks/force_diagnose.py [--cases sprag mode stuck touch] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from control.shear import ShearGains
from sim.stroke_trial import Cell, cell_runner

CASES = {
    "sprag": (Cell(5.0, math.radians(10), math.radians(90), "up"), 1.0),
    "mode": (Cell(5.0, 0.0, math.radians(90), "up"), 0.01),
    "stuck": (Cell(5.0, math.radians(10), math.radians(90), "down"), 1.0),
    "touch": (Cell(9.0, math.radians(45), math.radians(90), "up"), 1.0),
}


def record(cell: Cell, dust: float, issue12: bool) -> dict:
    """Run the cell; returns the per-tick truth and the stroke's figures."""
    runner, entry = cell_runner(cell, dust_friction_scale=dust)
    if not issue12:
        runner.damping_gains = False  # no observer: none of the issue-12 corrections
        runner.shear_gains = ShearGains(enabled=True)
    rec = {k: [] for k in ("t", "normal", "friction", "sliding", "deflection", "s", "penetration", "phase")}
    stroke_axis = np.asarray(entry["end"]) - np.asarray(entry["start"])
    t_hat = stroke_axis / np.linalg.norm(stroke_axis)
    n_hat = runner.scenario.panels[0].normal
    start = np.asarray(entry["start"])

    def probe(r) -> None:
        p = r.plant
        pad = p.pad_position()
        rec["t"].append(r.t)
        rec["normal"].append(p.contact_normal_force)
        rec["friction"].append(float(p.contact_tangential_force @ t_hat))
        rec["sliding"].append(bool(p.sliding) and p.contact_normal_force > 0)
        rec["deflection"].append(float(np.degrees(p.deflection()[1])))
        rec["s"].append(float((pad - start) @ t_hat))
        rec["penetration"].append(float(-(pad - start) @ n_hat) * 1000.0)

    runner.tick_probe = probe
    d = runner.run_stroke(entry, time_limit=150.0).to_dict()
    out = {k: np.asarray(v) for k, v in rec.items() if k != "phase"}
    out["stats"] = d
    return out


def plot(case: str, runs: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(13, 8), sharex="col", squeeze=False)
    for j, (label, r) in enumerate(runs.items()):
        t = r["t"]
        contact = np.flatnonzero(r["normal"] > 0.05)
        t0 = t[contact[0]] - 1.0 if len(contact) else t[0]
        sel = t >= t0
        d = r["stats"]
        ax = axes[0][j]
        ax.plot(t[sel], r["normal"][sel], lw=0.7, label="normal force [N]")
        ax.plot(t[sel], r["friction"][sel], lw=0.7, label="friction along the stroke [N]")
        ax.axhline(2.0, color="k", lw=0.5, ls="--")
        ax.set_title(
            f"{label}: RMS after contact {d['rms_force_error_after_contact'] or float('nan'):.2f} N, "
            f"sweep {d['rms_force_error'] or float('nan'):.2f} N, {d['contact_losses']} losses",
            fontsize=9,
        )
        ax.legend(fontsize=7, loc="upper right")
        ax = axes[1][j]
        ax.plot(t[sel], r["s"][sel], lw=0.8, label="pad along the stroke [m]")
        ax.fill_between(t[sel], 0, r["sliding"][sel] * 0.1, color="tab:orange", alpha=0.3, label="sliding")
        ax.legend(fontsize=7, loc="upper left")
        ax = axes[2][j]
        ax.plot(t[sel], r["penetration"][sel], lw=0.8, color="tab:red", label="pad penetration [mm]")
        ax2 = ax.twinx()
        ax2.plot(t[sel], r["deflection"][sel], lw=0.8, color="tab:green", label="pitch spring [deg]")
        ax.legend(fontsize=7, loc="upper left")
        ax2.legend(fontsize=7, loc="upper right")
        ax.set_xlabel("mission time [s]")
    fig.suptitle(f"issue 12, {case}: {CASES[case][0].key()} (pad friction x{CASES[case][1]:g})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), help="e.g. --cases sprag touch")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "figures"),
                    help="output directory, e.g. --out /tmp/fig")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for case in args.cases:
        cell, dust = CASES[case]
        runs = {}
        for label, on in (("before (issue-12 additions off)", False), ("after", True)):
            r = record(cell, dust, on)
            d = r["stats"]
            print(f"{case:6s} {label:32s} rms_after={d['rms_force_error_after_contact'] or float('nan'):.3f} "
                  f"rms_sweep={d['rms_force_error'] or float('nan'):.3f} losses={d['contact_losses']} "
                  f"max={d['max_force']:.2f} end={d['events'][-1]['event']}", flush=True)
            runs[label] = r
        plot(case, runs, out / f"issue12_{case}.png")
    print(f"force_diagnose cases={len(args.cases)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
