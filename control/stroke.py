"""One straight stroke of the pad on a face (the plan's ``strokes[]`` entry plus its face normal)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from control.errors import ControlError
from control.taskframe import TaskFrame


@dataclass(frozen=True)
class Stroke:
    """A straight segment of the pad contact point on a face plane.

    Attributes:
        start: first point, site frame (3,) [m].
        end: last point, site frame (3,) [m].
        normal: the face's outward normal (3,) (normalised).
        speed: tangential pad speed along the stroke [m/s].
        force: desired normal force ``F_d`` [N].
    """

    start: np.ndarray
    end: np.ndarray
    normal: np.ndarray
    speed: float
    force: float
    frame: TaskFrame = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        start = np.asarray(self.start, dtype=float)
        end = np.asarray(self.end, dtype=float)
        for name, p in (("start", start), ("end", end)):
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise ControlError(f"stroke {name} must be a finite 3-vector [m], got {p!r}")
        if float(np.linalg.norm(end - start)) < 1e-6:
            raise ControlError(
                f"stroke start and end coincide ({start.tolist()}); a stroke needs a length > 0"
            )
        for name in ("speed", "force"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ControlError(f"stroke {name} must be finite and > 0, got {v!r}")
        frame = TaskFrame(self.normal, end - start)
        along_n = abs(float((end - start) @ frame.n))
        if along_n > 0.02 * float(np.linalg.norm(end - start)) + 1e-6:
            raise ControlError(
                f"stroke from {start.tolist()} to {end.tolist()} leaves the face plane "
                f"(moves {along_n:.4f} m along the normal {frame.n.tolist()})"
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        object.__setattr__(self, "normal", frame.n)
        object.__setattr__(self, "frame", frame)

    @classmethod
    def from_plan(cls, entry: dict, normal: np.ndarray) -> Stroke:
        """From a plan ``strokes[]`` entry (``start``, ``end``, ``speed``, ``force``) and its face normal."""
        try:
            return cls(
                start=entry["start"],
                end=entry["end"],
                normal=normal,
                speed=float(entry["speed"]),
                force=float(entry["force"]),
            )
        except KeyError as exc:
            raise ControlError(f"plan stroke {entry.get('id', '?')!r} lacks key {exc}") from None

    @property
    def length(self) -> float:
        """Stroke length ``L`` [m] (in the face plane)."""
        return float((self.end - self.start) @ self.frame.t)

    def coordinates(self, point: np.ndarray) -> np.ndarray:
        """Site point → ``(s, lateral, height)`` [m]: arc length from the start along ``t``,
        offset along ``l``, and height above the face plane along ``n`` (negative = pressed in)."""
        d = np.asarray(point, dtype=float) - self.start
        f = self.frame
        return np.array([d @ f.t, d @ f.l, d @ f.n])

    def point(self, s: float) -> np.ndarray:
        """Site point at arc length ``s`` [m], clipped to ``[0, L]``."""
        return self.start + min(max(s, 0.0), self.length) * self.frame.t
