r"""Mission metrics: per-stroke force tracking, coverage from the pad's real footprint.

``metrics.json`` (``lunarsweep.metrics/1``)::

    {"format", "plan_sha256",
     "strokes": [{"id", "rms_force_error", "rms_force_error_after_contact", "max_abs_force_error",
                  "sweep_start_peak_error", "first_touch_peak_force", "contact_losses",
                  "mean_force", "max_force", "contact_fraction", "events": [...]}],
     "rms_force_error", "rms_force_error_after_contact", "max_force", "coverage_planned", "coverage_achieved",
     "min_wheel_load", "tipped", "mission_time", "sim_seconds", "wall_seconds"}

Definitions (forces in N, all from the plant's true contact force, not the
noisy sensor):

* ``rms_force_error``: RMS of ``F − F_d`` over the sweep phase (which starts
  after the settle phase); the mission value pools every stroke's sweep ticks.
* ``rms_force_error_after_contact``: RMS of ``F − F_d`` after initial contact, the benchtop
  paper's definition: every tick from the first contact (the stroke's first SETTLE) to the
  start of its lift-off (or retract), settle, holds and re-approaches included; the mission
  value pools every stroke's ticks.
* ``contact_losses``: times the contact was lost after the first contact (re-approaches).
* ``first_touch_peak_force``: largest ``F`` from the first contact to the start of the first
  sweep (the impact at first touch and the settle).
* ``max_abs_force_error``: largest ``|F − F_d|`` during the sweep.
* ``sweep_start_peak_error``: largest ``|F − F_d|`` in the first
  :data:`SWEEP_START_WINDOW` seconds of the sweep (pad stiction breaks away there).
* ``mean_force``: mean force during the sweep; ``max_force``: largest force
  over the whole stroke (approach to lift-off).
* ``contact_fraction``: fraction of sweep ticks with ``F > F_d / 2``.
* ``coverage_achieved``: the pad's square footprint (``pad_width`` a side,
  aligned with the stroke), at every sample where ``F > F_d / 2``,
  rasterised on each face at :data:`RASTER_CELL` and clipped to the face,
  divided by the total face area. ``coverage_planned``: the planner's
  coverage of the strokes that were run (their exact rectangle union, as
  ``planner.coverage`` computes it); equal to the plan's
  ``summary.coverage`` when every stroke runs.
* ``min_wheel_load``: smallest wheel normal force in the plant, whole mission.
"""

from __future__ import annotations

import math

import numpy as np

#: seconds at the start of a sweep over which ``sweep_start_peak_error`` is taken [s]
SWEEP_START_WINDOW = 3.0
#: raster cell of the achieved-coverage grid [m]
RASTER_CELL = 0.01
METRICS_FORMAT = "lunarsweep.metrics/1"


class StrokeStats:
    """Running force statistics of one stroke."""

    def __init__(self, stroke_id: str, force_desired: float) -> None:
        self.id = stroke_id
        self.fd = float(force_desired)
        self.sweep_sq = 0.0
        self.sweep_n = 0
        self.sweep_sum = 0.0
        self.sweep_contact = 0
        self.max_abs_err = 0.0
        self.start_peak = 0.0
        self.max_force = 0.0
        self.sweep_t0: float | None = None
        self.events: list[dict] = []
        self.after_sq = 0.0  # [N^2] sum of (F - F_d)^2 after initial contact (see the module docstring)
        self.after_n = 0
        self.contact_losses = 0
        self.first_touch_peak = 0.0  # [N]
        self._after = False  # between the first contact and the lift-off
        self._first_touch = False  # between the first contact and the first sweep
        self._contacted = False

    def add(self, t: float, force: float, in_sweep: bool) -> None:
        """One control tick's true contact force [N] at mission time ``t`` [s]."""
        if force > self.max_force:  # (= max(self.max_force, force), cheaper: runs every tick)
            self.max_force = force
        if self._after:
            e = force - self.fd
            self.after_sq += e * e
            self.after_n += 1
            if self._first_touch and force > self.first_touch_peak:
                self.first_touch_peak = force
        if not in_sweep:
            return
        if self.sweep_t0 is None:
            self.sweep_t0 = t
        fd = self.fd
        e = force - fd
        self.sweep_sq += e * e
        self.sweep_n += 1
        self.sweep_sum += force
        self.sweep_contact += force > 0.5 * fd
        ae = abs(e)
        if ae > self.max_abs_err:
            self.max_abs_err = ae
        if ae > self.start_peak and t - self.sweep_t0 <= SWEEP_START_WINDOW:
            self.start_peak = ae

    def event(self, t: float, name: str, detail: str = "") -> None:
        """Log an event; the phase events open and close the after-contact window."""
        self.events.append({"t": round(float(t), 4), "event": name, "detail": detail})
        if name == "settle" and not self._contacted:
            self._contacted = self._after = self._first_touch = True
        elif name == "sweep":
            self._first_touch = False
        elif name in ("liftoff", "retract", "aborted", "done"):
            self._after = self._first_touch = False
        elif name == "approach" and detail.startswith("contact lost"):
            self.contact_losses += 1

    def to_dict(self) -> dict:
        n = max(self.sweep_n, 1)
        return {
            "id": self.id,
            "rms_force_error": math.sqrt(self.sweep_sq / n) if self.sweep_n else None,
            "rms_force_error_after_contact": (
                math.sqrt(self.after_sq / self.after_n) if self.after_n else None
            ),
            "first_touch_peak_force": self.first_touch_peak if self._contacted else None,
            "contact_losses": self.contact_losses,
            "max_abs_force_error": self.max_abs_err if self.sweep_n else None,
            "sweep_start_peak_error": self.start_peak if self.sweep_n else None,
            "mean_force": self.sweep_sum / n if self.sweep_n else None,
            "max_force": self.max_force,
            "contact_fraction": self.sweep_contact / n if self.sweep_n else 0.0,
            "sweep_ticks": self.sweep_n,
            "events": self.events,
        }


def pooled_after_contact(stats: list[StrokeStats]) -> float | None:
    """The mission's RMS force error after initial contact [N]: every stroke's after-contact ticks pooled."""
    n = sum(s.after_n for s in stats)
    return math.sqrt(sum(s.after_sq for s in stats) / n) if n else None


class CoverageRaster:
    """Boolean raster of every face, marked with the pad's square footprint."""

    def __init__(self, panels, pad_width: float, cell: float = RASTER_CELL) -> None:
        self.panels = tuple(panels)
        self.w = float(pad_width)
        self.cell = cell
        self.grids = []
        for p in self.panels:
            nu = max(1, int(math.ceil(p.width / cell)))
            nv = max(1, int(math.ceil(p.height / cell)))
            self.grids.append(np.zeros((nu, nv), dtype=bool))

    def mark(self, k: int, su: float, sv: float, tangent_uv: np.ndarray) -> None:
        """Mark the footprint centred at face coordinates ``(su, sv)`` of panel ``k``."""
        p, g, c = self.panels[k], self.grids[k], self.cell
        t = np.asarray(tangent_uv, dtype=float)
        nt = float(np.hypot(t[0], t[1]))
        t = np.array([1.0, 0.0]) if nt < 1e-9 else t / nt
        lat = np.array([-t[1], t[0]])
        half = 0.5 * self.w
        r = half * (abs(t[0]) + abs(t[1]))  # bounding half extent of the rotated square
        i0 = max(0, int(math.floor((su - r + 0.5 * p.width) / c)))
        i1 = min(g.shape[0], int(math.ceil((su + r + 0.5 * p.width) / c)))
        j0 = max(0, int(math.floor((sv - r + 0.5 * p.height) / c)))
        j1 = min(g.shape[1], int(math.ceil((sv + r + 0.5 * p.height) / c)))
        if i1 <= i0 or j1 <= j0:
            return
        cu = (np.arange(i0, i1) + 0.5) * c - 0.5 * p.width - su
        cv = (np.arange(j0, j1) + 0.5) * c - 0.5 * p.height - sv
        if t[0] == 0.0 or t[1] == 0.0:
            # along u or v (t = ±e_u or ±e_v exactly): |a| and |b| are |du| and |dv| exactly, the
            # footprint is the product of two 1-D masks (the general test below, without the grids)
            g[i0:i1, j0:j1] |= (np.abs(cu) <= half)[:, None] & (np.abs(cv) <= half)[None, :]
            return
        du, dv = np.meshgrid(cu, cv, indexing="ij")
        a = du * t[0] + dv * t[1]
        b = du * lat[0] + dv * lat[1]
        g[i0:i1, j0:j1] |= (np.abs(a) <= half) & (np.abs(b) <= half)

    def covered_area(self, k: int) -> float:
        """Covered area of panel ``k`` [m^2] (cells clipped to the face)."""
        p, g, c = self.panels[k], self.grids[k], self.cell
        wu = np.minimum(c, p.width - np.arange(g.shape[0]) * c)
        wv = np.minimum(c, p.height - np.arange(g.shape[1]) * c)
        return float(np.sum(g * np.outer(wu, wv)))

    def fractions(self) -> list[float]:
        return [self.covered_area(k) / p.area for k, p in enumerate(self.panels)]

    def total(self) -> float:
        area = sum(p.area for p in self.panels)
        return sum(self.covered_area(k) for k in range(len(self.panels))) / area if area > 0 else 0.0
