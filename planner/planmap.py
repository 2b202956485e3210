"""Top-down PNG map of a plan: bounds, keep-outs, panels coloured by coverage, stances, drives, start.

Drawn headless (matplotlib's Agg backend) from the plan dict and its
scenario only.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from planner.coverage import coverage_areas, stroke_rect
from planner.field import Scenario


def _panel_coverage(plan: dict, scenario: Scenario) -> dict[str, float]:
    """Covered fraction of every face, from the plan's strokes."""
    axis = plan["mission"]["stroke_axis"]
    rects: dict[str, list] = {}
    by_id = {p.id: p for p in scenario.panels}
    for s in plan["strokes"]:
        panel = by_id[s["panel"]]
        fa, fb = panel.to_face(np.asarray(s["start"])), panel.to_face(np.asarray(s["end"]))
        if axis == "slope":
            off, a0, a1 = 0.5 * (fa[0] + fb[0]), fa[1], fb[1]
        else:
            off, a0, a1 = 0.5 * (fa[1] + fb[1]), fa[0], fb[0]
        rects.setdefault(panel.id, []).append(stroke_rect(panel, axis, s["width"], off, a0, a1))
    return {p.id: coverage_areas(p, rects.get(p.id, []))[0] / p.area for p in scenario.panels}


def draw_plan_map(plan: dict, scenario: Scenario, path: str | Path, dpi: int = 130) -> None:
    """Write the map to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import Normalize

    (xmin, xmax), (ymin, ymax) = scenario.site.bounds
    w, h = xmax - xmin, ymax - ymin
    scale = 9.0 / max(w, h)
    fig, ax = plt.subplots(figsize=(max(4.0, w * scale) + 1.6, max(3.5, h * scale) + 0.8))
    ax.add_patch(plt.Rectangle((xmin, ymin), w, h, fill=False, ec="0.3", lw=1.2, ls="--"))
    for k in scenario.site.keep_out:
        ax.add_patch(plt.Polygon(k.polygon, closed=True, fc="0.55", ec="0.25", alpha=0.6, hatch="//"))
        c = np.asarray(k.polygon).mean(axis=0)
        ax.text(c[0], c[1], k.name, ha="center", va="center", fontsize=7, color="0.1")
    cov = _panel_coverage(plan, scenario)
    cmap = colormaps["RdYlGn"]
    norm = Normalize(0.0, 1.0)
    polys = [p.footprint for p in scenario.panels]
    colours = [cmap(norm(cov[p.id])) for p in scenario.panels]
    ax.add_collection(PolyCollection(polys, facecolors=colours, edgecolors="0.2", linewidths=0.5))
    if len(scenario.panels) <= 40:
        for p in scenario.panels:
            c = p.footprint.mean(axis=0)
            ax.text(c[0], c[1], p.id, ha="center", va="center", fontsize=6)
    segs = [np.asarray(d["path"])[:, :2] for d in plan["drives"] if len(d["path"]) > 1]
    if segs:
        ax.add_collection(LineCollection(segs, colors="tab:blue", linewidths=0.9, alpha=0.8))
    fl, fw = scenario.robot.footprint
    arrow = 0.6 * fl
    for st in plan["stances"]:
        x, y, yaw = st["pose"]["x"], st["pose"]["y"], st["pose"]["yaw"]
        c, s = math.cos(yaw), math.sin(yaw)
        corners = np.array([[fl / 2, fw / 2], [-fl / 2, fw / 2], [-fl / 2, -fw / 2], [fl / 2, -fw / 2]])
        rot = corners @ np.array([[c, s], [-s, c]]) + [x, y]
        ax.add_patch(plt.Polygon(rot, closed=True, fill=False, ec="tab:purple", lw=0.8))
        ax.annotate("", xy=(x + arrow * c, y + arrow * s), xytext=(x, y),
                    arrowprops={"arrowstyle": "->", "color": "tab:purple", "lw": 1.0})
        if len(plan["stances"]) <= 60:
            ax.text(x, y, st["id"], fontsize=6, color="tab:purple", ha="right", va="top")
    sx, sy, syaw = scenario.site.start
    ax.plot([sx], [sy], marker="*", ms=12, color="k", zorder=5)
    ax.annotate("", xy=(sx + arrow * math.cos(syaw), sy + arrow * math.sin(syaw)), xytext=(sx, sy),
                arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.4})
    ax.text(sx, sy, "  start", fontsize=7, va="bottom")
    s = plan["summary"]
    ax.set_title(f"{plan['scenario']['name']}: {s['stances']} stances, {s['strokes']} strokes, "
                 f"coverage {100 * s['coverage']:.1f} %, drive {s['drive_length']:.0f} m", fontsize=9)
    ax.set_xlim(xmin - 0.02 * w, xmax + 0.02 * w)
    ax.set_ylim(ymin - 0.02 * h, ymax + 0.02 * h)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, fraction=0.04, pad=0.02, label="face coverage")
    fig.tight_layout()
    fig.savefig(str(path), dpi=dpi, format="png")
    plt.close(fig)
