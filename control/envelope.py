r"""The force-control envelope: where the contact controller has been shown to hold the force.

Derived from the measured map of ``benchmarks/force_envelope.py`` (short simulated strokes with the
real plant, sensors, whole-body controller and these control laws; the cell's stroke is 0.6 m at
the stroke's middle configuration) for the robot it was measured with (the default robot at lunar
gravity, ``control/envelope_map.json``; ``benchmarks/force_envelope.py --write-model`` rewrites it).

A measured cell is **proven** (force control holds there) when its stroke ran to its end, the contact
was never lost after the first touch, the first-touch peak stayed within ``F_d + 0.5 N`` and the RMS
force error over the sweep met its target. The packaged map, which the planner asks, stops there: the
RMS after initial contact (settle included, the paper's definition) of a 0.6 m cell is dominated by the
contact transient (its settle energy is 0.3-1.5 N²s against 0.05-0.3 N²s for the whole sweep), it is
printed by the benchmark against its target but not used to refuse a stroke. A map built with a stroke
length (:func:`build_map`) also asks the RMS after contact predicted for a stroke of that length; the
prediction keeps the cell's settle energy ``E_s = ∫(F − F_d)² dt`` outside the sweep (the first touch and
the settle, measured) and its sweep RMS ``r_s``:

.. math::  RMS_{after}(L) = \sqrt{\frac{E_s + r_s^2\,L/v}{T_s + L/v}}

(``T_s`` the cell's after-contact time outside the sweep, ``v`` the stroke speed). ``E_s`` has a floor:
with the mission's force dynamics (``ω_n``, ``η``) and the contact detected at an error ``e₀`` the settle
cannot have less than ``e₀²/(4ηω_n)`` (0.10 N²s for ``e₀`` 1.3 N at 4 rad/s; reached by the
least-error entry of :mod:`control.contact_entry` where the approach is faster than ``2ηω_n e₀/k``, the
1-5 m booms), so a stroke's after-contact RMS is at least ``sqrt(e₀²/(4ηω_n) / (T_s + L/v))``: 0.076 N
for the benchtop's 17.9 s, 0.083 N for a 15 s cell. Targets (issue 12):
at 2 N 0.1 N up to 5 m of extension and 0.15 N beyond; at the other forces ``max(0.05 F_d, 0.1 N)``.

A query point (extension, pitch, face tilt, stroke direction, force, boom stiffness against the assumed
one) is proven when **every** measured cell around it is: the grid values bracketing it on extension,
pitch and tilt (up to eight cells; the ones the planner cannot produce are not measured and do not
count, but at least one must be), on both bracketing forces (1, 2, 5, 10 N measured) and stiffness
scales. That is the margin: a point between a proven and an unproven cell is not proven. Outside the
measured ranges nothing is proven. The envelope only speaks for the robot it was measured with
(:meth:`ForceEnvelope.applies`); for another one the map must be measured again.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from control.errors import ControlError

#: the packaged map (benchmarks/force_envelope.py --write-model)
DEFAULT_MAP = Path(__file__).with_name("envelope_map.json")
MAP_FORMAT = "lunarsweep.force_envelope_map/1"
DIRECTIONS = ("up", "down", "horizontal")
#: robot keys that must match the measured robot for the map to apply (relative tolerance)
MATCH_KEYS = ("pitch_stiffness", "yaw_stiffness", "pad_stiffness", "linear_density", "tip_mass")
MATCH_TOL = 0.02
#: impact allowance at the first touch [N]
PEAK_ALLOWANCE = 0.5


def rms_target(force, extension):
    """The RMS target [N] for force ``F_d`` [N] at ``extension`` [m] (vectorised)."""
    force, extension = np.asarray(force, dtype=float), np.asarray(extension, dtype=float)
    at2 = np.where(extension <= 5.0, 0.1, 0.15)
    return np.where(np.isclose(force, 2.0), at2, np.maximum(0.05 * force, 0.1))


def cell_proven(cell: dict, length: float | None = None, speed: float = 0.05) -> bool:
    """Whether one measured cell (an ``envelope.json`` entry) is proven: it finished, never lost
    contact, kept the first-touch peak and met the sweep's RMS target, and, with ``length`` [m] given,
    the RMS after contact predicted for a stroke that long at ``speed`` [m/s] met it too (``length=0``:
    the cell's own stroke; ``None``: not asked)."""
    c = cell["cell"]
    if cell["outcome"] != "done" or cell["contact_losses"] or cell["rms_sweep"] is None:
        return False
    peak = cell["first_touch_peak"]
    if peak is None or peak > c["force"] + PEAK_ALLOWANCE:
        return False
    target = float(rms_target(c["force"], c["extension"]))
    if cell["rms_sweep"] > target:
        return False
    if length is None:
        return True
    return predicted_after_contact(cell, length or None, speed) <= target


def predicted_after_contact(cell: dict, length: float | None = None, speed: float = 0.05) -> float:
    """The RMS after initial contact [N] of the cell's configuration for a stroke of ``length`` [m]."""
    if length is None:
        return float(cell["rms_after_contact"])
    t_settle = max(cell["after_seconds"] - cell["sweep_seconds"], 0.0)
    t_sweep = length / speed
    return math.sqrt((cell["settle_energy"] + cell["rms_sweep"] ** 2 * t_sweep) / (t_settle + t_sweep))


class ForceEnvelope:
    """The measured map as a vectorised "force control proven here" test.

    Args:
        doc: the map (``lunarsweep.force_envelope_map/1``: ``robot``, ``gravity``, ``speed``,
            ``length`` [m] the RMS after contact was predicted for (``None``: not asked), and ``grids``:
            per force and stiffness
            scale the axes and, per direction, a proven array ``[extension][pitch][tilt]`` with 1
            proven, 0 not, -1 not measured).
    """

    def __init__(self, doc: dict) -> None:
        if doc.get("format") != MAP_FORMAT:
            raise ControlError(
                f"force envelope map: format must be {MAP_FORMAT!r}, got {doc.get('format')!r}"
            )
        self.robot = dict(doc["robot"])
        self.gravity = float(doc["gravity"])
        self.length = doc.get("length")  # [m] or None: the stroke length the RMS after contact was asked for
        self.grids = []
        for g in doc["grids"]:
            axes = tuple(np.asarray(g[k], dtype=float) for k in ("extension", "pitch", "tilt"))
            table = {d: np.asarray(g["proven"][d], dtype=np.int8) for d in DIRECTIONS if d in g["proven"]}
            self.grids.append((float(g["force"]), float(g["stiffness_scale"]), axes, table))

    @classmethod
    def load(cls, path: str | Path | None = None) -> ForceEnvelope:
        """Read a map file (default: the packaged one)."""
        p = Path(path) if path is not None else DEFAULT_MAP
        try:
            doc = json.loads(p.read_text())
        except (OSError, ValueError) as exc:
            raise ControlError(f"{p}: cannot read the force envelope map ({exc})") from None
        return cls(doc)

    def applies(self, robot, gravity: float) -> bool:
        """Whether the map speaks for this robot (:data:`MATCH_KEYS` within :data:`MATCH_TOL`) and gravity."""
        for key in MATCH_KEYS:
            a, b = float(getattr(robot, key)), float(self.robot[key])
            if abs(a - b) > MATCH_TOL * abs(b):
                return False
        return abs(float(gravity) - self.gravity) <= MATCH_TOL * self.gravity

    def _grid_proven(self, grid, ext, pitch, tilt, direction) -> np.ndarray:
        _, _, (ea, pa, ta), table = grid
        out = np.zeros(ext.shape, dtype=bool)
        inside = (ext >= ea[0]) & (ext <= ea[-1]) & (pitch >= pa[0]) & (pitch <= pa[-1])
        inside &= (tilt >= ta[0]) & (tilt <= ta[-1])
        brackets = []
        for axis, v in ((ea, ext), (pa, pitch), (ta, tilt)):
            hi = np.clip(np.searchsorted(axis, v, side="left"), 0, len(axis) - 1)
            lo = np.clip(np.where(axis[hi] > v, hi - 1, hi), 0, len(axis) - 1)
            brackets.append((lo, hi))
        for d in DIRECTIONS:
            if d not in table:
                continue
            sel = direction == d
            if not np.any(sel):
                continue
            t = table[d]
            ok = np.ones(ext.shape, dtype=bool)
            seen = np.zeros(ext.shape, dtype=bool)
            for i in brackets[0]:
                for j in brackets[1]:
                    for k in brackets[2]:
                        v = t[i, j, k]
                        ok &= v != 0
                        seen |= v >= 0
            out |= sel & ok & seen
        return out & inside

    def proven(self, extension, pitch, tilt, direction, force, stiffness_scale=1.0) -> np.ndarray:
        """Whether force control is proven (vectorised over broadcast arrays).

        Args:
            extension: pivot-to-pad distance [m].
            pitch: boom elevation [rad].
            tilt: face tilt (0 horizontal facing up, π/2 vertical) [rad].
            direction: ``"up"``, ``"down"`` (along the slope) or ``"horizontal"`` (array of those).
            force: ``F_d`` [N].
            stiffness_scale: the boom's stiffness against the controller's assumption [1].
        """
        ext, pit, til, drn, frc, stf = np.broadcast_arrays(
            np.asarray(extension, dtype=float),
            np.degrees(np.asarray(pitch, dtype=float)),
            np.degrees(np.asarray(tilt, dtype=float)),
            np.asarray(direction),
            np.asarray(force, dtype=float),
            np.asarray(stiffness_scale, dtype=float),
        )
        out = np.ones(ext.shape, dtype=bool)
        want = np.ones(ext.shape, dtype=int)
        brackets = []
        measured = (sorted({g[0] for g in self.grids}), sorted({g[1] for g in self.grids}))
        for values, v in zip(measured, (frc, stf), strict=True):
            axis = np.asarray(values)
            hi_i = np.clip(np.searchsorted(axis, v, side="left"), 0, len(axis) - 1)
            lo_i = np.where(axis[hi_i] > v, hi_i - 1, hi_i)
            inside = (v >= axis[0]) & (v <= axis[-1])
            out &= inside
            lo, hi = axis[np.clip(lo_i, 0, len(axis) - 1)], axis[hi_i]
            want *= np.where(lo == hi, 1, 2)
            brackets.append((lo, hi))
        (f_lo, f_hi), (s_lo, s_hi) = brackets
        found = np.zeros(ext.shape, dtype=int)
        for grid in self.grids:
            f, s = grid[0], grid[1]
            needed = ((f_lo == f) | (f_hi == f)) & ((s_lo == s) | (s_hi == s))
            if not np.any(needed & out):
                continue
            found += needed
            out &= ~needed | self._grid_proven(grid, ext, pit, til, drn)
        return out & (found == want)


def build_map(cells: list[dict], robot: dict, gravity: float, length: float | None, speed: float) -> dict:
    """The map document from ``envelope.json``'s cells, each judged by :func:`cell_proven` (``length``
    [m] of the stroke the RMS after contact is predicted for; ``None``: not asked)."""
    grids = []
    keys = sorted({(c["cell"]["force"], c["cell"]["stiffness_scale"]) for c in cells})
    for force, scale in keys:
        sub = [c for c in cells if c["cell"]["force"] == force and c["cell"]["stiffness_scale"] == scale]
        axes = {k: sorted({c["cell"][k] for c in sub}) for k in ("extension", "pitch", "tilt")}
        proven = {}
        for d in DIRECTIONS:
            t = -np.ones([len(axes[k]) for k in ("extension", "pitch", "tilt")], dtype=int)
            for c in sub:
                cc = c["cell"]
                if cc["direction"] != d:
                    continue
                idx = tuple(axes[k].index(cc[k]) for k in ("extension", "pitch", "tilt"))
                t[idx] = 1 if cell_proven(c, length, speed) else 0
            proven[d] = t.tolist()
        grids.append({"force": force, "stiffness_scale": scale, **axes, "proven": proven})
    return {"format": MAP_FORMAT, "robot": robot, "gravity": gravity, "length": length, "speed": speed,
            "grids": grids}
