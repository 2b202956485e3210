"""Plots of a simulated mission: force against time (the paper's Fig. 3B) and coverage per face."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: phase colours as in the paper's Fig. 3B: approach blue, settle green, sweep orange; and grey for
#: the in-air alignment on vision before each approach (not in the paper)
PHASE_COLOURS = {"align": "0.55", "approach": "tab:blue", "settle": "tab:green", "sweep": "tab:orange"}


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Contiguous time spans where ``mask`` holds."""
    if not np.any(mask):
        return []
    m = mask.astype(np.int8)
    d = np.diff(np.concatenate([[0], m, [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends, strict=True)]


def force_plot(log: dict, path: str | Path, max_points: int = 200_000, collisions=()) -> None:
    """Measured/true/desired force and commanded normal velocity against time, phases shaded;
    collisions (``metrics["collisions"]``) as red bands over their duration, each labelled with the
    rover part and the solid it touched."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(log["t"])
    names = [str(n) for n in log["phase_names"]]
    phase = np.asarray(log["phase"])
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
    if len(t):
        step = max(1, len(t) // max_points)
        sl = slice(None, None, step)
        for name, colour in PHASE_COLOURS.items():
            if name in names:
                for a, b in _spans(t, phase == names.index(name)):
                    for ax in (ax1, ax2):
                        ax.axvspan(a, b, color=colour, alpha=0.15, lw=0)
        ax1.plot(t[sl], np.asarray(log["force"])[sl], lw=0.5, color="0.5", label="measured $F_n$")
        ax1.plot(t[sl], np.asarray(log["force_true"])[sl], lw=0.8, color="k", label="true contact force")
        ax1.plot(t[sl], np.asarray(log["force_desired"])[sl], lw=1.0, color="tab:red", ls="--", label="$F_d$")
        ax2.plot(t[sl], 1000.0 * np.asarray(log["vn_cmd"])[sl], lw=0.8, color="tab:purple")
    for name, colour in PHASE_COLOURS.items():
        ax1.axvspan(np.nan, np.nan, color=colour, alpha=0.3, label=name)
    for k, c in enumerate(collisions):
        t0, t1 = float(c["t"]), float(c["t"]) + max(float(c.get("duration", 0.0)), 0.05)
        for ax in (ax1, ax2):
            label = "collision" if (k == 0 and ax is ax1) else None
            ax.axvspan(t0, t1, color="tab:red", alpha=0.35, lw=0, label=label)
        ax1.annotate(
            f"{c['part']} / {c['solid']}",
            (t0, 1.0),
            xycoords=("data", "axes fraction"),
            rotation=90,
            va="top",
            ha="right",
            fontsize=7,
            color="tab:red",
        )
    if collisions:
        ax1.set_title(f"{len(collisions)} collision(s)", color="tab:red", fontsize=10)
    ax1.set_ylabel("normal force [N]")
    ax1.legend(loc="upper right", fontsize=8, ncol=2)
    ax2.set_ylabel("commanded $v_n$ [mm/s]")
    ax2.set_xlabel("mission time [s]")
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def coverage_plot(raster, panels, path: str | Path) -> None:
    """Achieved coverage of every face (face coordinates, one panel per subplot)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(panels))
    cols = min(n, 4)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.6 * rows), squeeze=False)
    fractions = raster.fractions() if panels else []
    for k, ax in enumerate(axes.flat):
        if k >= len(panels):
            ax.axis("off")
            continue
        p, g = panels[k], raster.grids[k]
        ax.imshow(
            g.T,
            origin="lower",
            extent=(-p.width / 2, p.width / 2, -p.height / 2, p.height / 2),
            cmap="Greens",
            vmin=0,
            vmax=1.3,
            interpolation="nearest",
        )
        ax.set_title(f"{p.id}: {100 * fractions[k]:.1f} %", fontsize=9)
        ax.set_xlabel("u [m]")
        ax.set_ylabel("v [m]")
        ax.set_aspect("equal")
    fig.suptitle("achieved coverage (pad footprint while F > F_d/2)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
