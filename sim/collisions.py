r"""Contacts the rover must not make, found in MuJoCo's contact list after every physics step.

Every MuJoCo contact other than a wheel on the ground is a **collision** (``spec/scenario.md``,
*Solids*: the only contact allowed is the pad on the face it cleans, which is the pad's own contact
law, not a MuJoCo contact; :mod:`sim.collision_geometry` keeps the pad and the boom tip out of
MuJoCo's contacts with that face). A collision **episode** is one rover part touching one solid (or
the ground) from its first contact until :data:`EPISODE_GAP` without one; it is reported once, with
its start time, the part, the solid, the deepest penetration and the largest normal force the
contact carried while it lasted.

The same scan notes every step in which a wheel had no contact with the ground (its load is then
zero whatever the sampled wheel loads say).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np

#: a part that has not touched its solid for this long has ended its contact episode [s]
EPISODE_GAP = 0.5


@dataclass
class Collision:
    """One contact episode of a rover part with a solid.

    Attributes:
        t: plant time of the first contact [s].
        part: the rover part (``chassis``, ``wheel_fl`` ..., ``boom``, ``boom_tip``, ``pad``).
        solid: what it touched (``panel ID``, ``keep-out NAME`` or ``ground``).
        depth: deepest penetration seen [m].
        force: largest normal force the contacts of the episode carried [N].
        t_end: plant time of the last contact [s].
        stroke: the stroke under way when it started (set by the mission runner), or ``None``.
        phase: the runner's phase when it started, or ``None``.
    """

    t: float
    part: str
    solid: str
    depth: float
    force: float
    t_end: float
    stroke: str | None = None
    phase: str | None = None

    def to_dict(self) -> dict:
        return {
            "t": round(self.t, 4),
            "stroke": self.stroke,
            "phase": self.phase,
            "part": self.part,
            "solid": self.solid,
            "depth": round(self.depth, 6),
            "force": round(self.force, 4),
            "duration": round(self.t_end - self.t, 4),
        }

    def describe(self) -> str:
        return f"{self.part} touched {self.solid}: {1000.0 * self.depth:.1f} mm deep, {self.force:.2f} N"


@dataclass
class CollisionMonitor:
    """Scans MuJoCo's contacts after each step (:meth:`scan`) and keeps the collision episodes.

    Args:
        ground: geom id of the ground plane.
        wheels: geom ids of the four wheels.
        part_of: rover geom id -> part name.
        solid_of: world geom id -> solid name (the ground included).
    """

    ground: int
    wheels: tuple[int, ...]
    part_of: Mapping[int, str]
    solid_of: Mapping[int, str]
    #: every episode, in order of their start
    episodes: list[Collision] = field(default_factory=list)
    #: episodes started since the last :meth:`take_new`
    new: list[Collision] = field(default_factory=list)
    #: physics steps in which some wheel had no contact with the ground
    wheel_off_steps: int = 0

    def __post_init__(self) -> None:
        self._wheel_bit = {int(g): 1 << i for i, g in enumerate(self.wheels)}
        self._all_wheels = (1 << len(self.wheels)) - 1
        self._open: dict[tuple[int, int], Collision] = {}
        self._f6 = np.zeros(6)

    def scan(self, model, data, t: float) -> None:
        """Read the contacts of the step just taken (plant time ``t`` [s])."""
        ground, wheel_bit = self.ground, self._wheel_bit
        mask = 0
        others = None
        if data.ncon:
            for i, (g1, g2) in enumerate(data.contact.geom.tolist()):
                if g1 == ground:
                    b = wheel_bit.get(g2)
                    if b is not None:
                        mask |= b
                        continue
                if others is None:
                    others = []
                others.append((i, g1, g2))
        if mask != self._all_wheels:
            self.wheel_off_steps += 1
        if others is not None:
            self._record(model, data, t, others)
        if self._open:
            for key in [k for k, c in self._open.items() if t - c.t_end > EPISODE_GAP]:
                del self._open[key]

    def _record(self, model, data, t: float, contacts: list[tuple[int, int, int]]) -> None:
        dist = data.contact.dist
        depth: dict[tuple[int, int], float] = {}
        force: dict[tuple[int, int], float] = {}
        f6 = self._f6
        for i, g1, g2 in contacts:
            part, solid = (g1, g2) if g1 in self.part_of else (g2, g1)
            key = (part, solid)
            d = max(0.0, -float(dist[i]))
            mujoco.mj_contactForce(model, data, i, f6)
            depth[key] = max(depth.get(key, 0.0), d)
            force[key] = force.get(key, 0.0) + float(f6[0])
        for key, d in depth.items():
            c = self._open.get(key)
            if c is None:
                c = Collision(
                    t,
                    self.part_of.get(key[0], f"geom {key[0]}"),
                    self.solid_of.get(key[1], f"geom {key[1]}"),
                    d,
                    force[key],
                    t,
                )
                self._open[key] = c
                self.episodes.append(c)
                self.new.append(c)
            else:
                c.depth = max(c.depth, d)
                c.force = max(c.force, force[key])
                c.t_end = t

    def note(self, part: int, solid: int, depth: float, t: float) -> None:
        """A part found inside a solid without a MuJoCo contact (the pad inside a panel it was
        exempt from, :mod:`sim.exemption`): an episode like a contact's, with no force."""
        key = (int(part), int(solid))
        c = self._open.get(key)
        if c is None:
            c = Collision(
                t,
                self.part_of.get(key[0], f"geom {key[0]}"),
                self.solid_of.get(key[1], f"geom {key[1]}"),
                float(depth),
                0.0,
                t,
            )
            self._open[key] = c
            self.episodes.append(c)
            self.new.append(c)
        else:
            c.depth = max(c.depth, float(depth))
            c.t_end = t

    def take_new(self) -> list[Collision]:
        """The episodes started since the last call (the caller labels them with its context)."""
        out, self.new = self.new, []
        return out


__all__ = ["EPISODE_GAP", "Collision", "CollisionMonitor"]
