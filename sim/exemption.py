r"""Which panels the pad and the boom tip may touch: the face being cleaned, handed back safely.

While a stroke runs (from the move toward it to the end of its lift-off) the pad and the boom's last
:data:`sim.collision_geometry.TIP_LENGTH` get no MuJoCo contacts with that panel's solid: the pad's
contact law acts there instead (:mod:`sim.pad_contact`). Making a panel exempt is immediate; handing
it back when the stroke is over is not (``spec/scenario.md``: the pad may touch its face "on the way
to and from it"):

* a long soft boom released from a face swings back toward it for a while (a boom of 9.5 m that the
  face's friction held up drops and swings some 0.2 m when it lets go); within :data:`GRACE` of the
  end of the stroke the panel stays exempt until the pad and the tip are :data:`HANDBACK_CLEARANCE`
  clear of its solid, and a touch meanwhile is the pad's contact law, not a collision;
* after that it is handed back as soon as they do not overlap it; an overlap then is a collision
  episode of its own (:meth:`sim.collisions.CollisionMonitor.note`, with the depth and no force): the
  panel is not handed back while it lasts, since MuJoCo would meet the overlap with a contact deep
  inside the solid and throw the boom out with thousands of newtons.

Distances are MuJoCo's signed geom distances, every :data:`CHECK_EVERY` physics steps.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import mujoco

from sim import collision_geometry as cg

#: physics steps between the checks of a panel waiting to be handed back
CHECK_EVERY = 10
#: how long after its stroke a panel waits for the pad to be clear by HANDBACK_CLEARANCE [s]
GRACE = 10.0
#: the clearance of the pad and tip from a panel's solid that hands it back within GRACE [m]
HANDBACK_CLEARANCE = 0.05


class CleaningFaceExemption:
    """The panels whose solids are exempt for the pad and the boom tip.

    Args:
        model, data: the plant's ``mujoco.MjModel`` and ``MjData``.
        panel_geoms: panel index -> geom ids of its solid.
        tip_geoms: rover part name -> geom id, of the parts that may touch the face (pad, boom tip).
        monitor: the plant's :class:`sim.collisions.CollisionMonitor`.
        on_change: called with the set of exempt panels whenever it changes (the pad's law acts there).
    """

    def __init__(
        self,
        model,
        data,
        panel_geoms: Mapping[int, list[int]],
        tip_geoms: Mapping[str, int],
        monitor,
        on_change: Callable[[set[int]], None] | None = None,
    ) -> None:
        self.model, self.data = model, data
        self.panel_geoms = panel_geoms
        self.tip_geoms = dict(tip_geoms)
        self.monitor = monitor
        self.on_change = on_change
        self.selected: int | None = None
        #: panel -> plant time [s] its stroke ended (waiting to be handed back)
        self.pending: dict[int, float] = {}
        self._steps = 0

    @property
    def exempt(self) -> set[int]:
        """The panels exempt now: the one being cleaned and those waiting to be handed back."""
        out = set(self.pending)
        if self.selected is not None:
            out.add(self.selected)
        return out

    def select(self, k: int | None, t: float) -> None:
        """Panel ``k`` is the one being cleaned from now (``None``: none) at plant time ``t`` [s]; the
        one before waits to be handed back."""
        k = None if k is None else int(k)
        if k == self.selected:
            return
        if self.selected is not None:
            self.pending[self.selected] = t
        self.selected = k
        if k is not None:
            self.pending.pop(k, None)
            for g in self.panel_geoms.get(k, ()):
                self.model.geom_conaffinity[g] = cg.cleaning_affinity(True)
        self._changed()

    def _changed(self) -> None:
        if self.on_change is not None:
            self.on_change(self.exempt)

    def _distance(self, k: int) -> tuple[float, list[tuple[int, int, float]]]:
        """Smallest signed distance [m] of the pad and tip to panel ``k``'s solid, and the overlaps."""
        m, d = self.model, self.data
        low, inside = HANDBACK_CLEARANCE + 1.0, []
        for part in self.tip_geoms.values():
            for g in self.panel_geoms.get(k, ()):
                dist = mujoco.mj_geomDistance(m, d, part, g, HANDBACK_CLEARANCE + 0.01, None)
                low = min(low, dist)
                if dist < 0.0:
                    inside.append((part, g, -dist))
        return low, inside

    def step(self, t: float) -> None:
        """After a physics step (plant time ``t`` [s]): check the panels waiting to be handed back."""
        self._steps += 1
        if self._steps < CHECK_EVERY:
            return
        self._steps = 0
        changed = False
        for k, t_end in sorted(self.pending.items()):
            low, inside = self._distance(k)
            late = t - t_end >= GRACE
            if low >= HANDBACK_CLEARANCE or (late and not inside):
                for g in self.panel_geoms.get(k, ()):
                    self.model.geom_conaffinity[g] = cg.SOLID_AFFINITY
                del self.pending[k]
                changed = True
            elif late:
                for part, g, depth in inside:
                    self.monitor.note(part, g, depth, t)
        if changed:
            self._changed()


__all__ = ["CHECK_EVERY", "GRACE", "HANDBACK_CLEARANCE", "CleaningFaceExemption"]
