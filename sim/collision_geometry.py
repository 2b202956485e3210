r"""The plant's collision geometry: the site's solids against the rover's parts (``spec/scenario.md``,
*Solids*).

What collides with what is set by MuJoCo's bitmasks (a pair collides when ``contype₁ & conaffinity₂``
or ``contype₂ & conaffinity₁``); the world's geoms (ground, solids) carry only affinities, the rover's
only types, so no two world geoms and no two rover parts ever make a contact:

====================  ======================  =========================================================
geom                  contype / conaffinity   collides with
====================  ======================  =========================================================
ground (plane)        0 / WHEEL|BOOM|TIP      the wheels (the rover stands on them), the boom, the pad
solid (convex mesh)   0 / BODY|BOOM|TIP       the chassis, the wheels, the boom, the boom tip, the pad
wheel (sphere)        WHEEL|BODY / 0          the ground (wheel loads) and the solids
chassis (box)         BODY / 0                the solids only (it stands on the ground: no contact)
boom (sphere, cyl.)   BOOM / 0                the ground and every solid
boom tip, pad         TIP / 0                 the ground and every solid but the one being cleaned
====================  ======================  =========================================================

The **chassis** is the footprint rectangle from the ground to the pivot height. The **boom** is the
spec's capsule of ``boom_radius`` around the pivot--pad line, built of three convex pieces whose union
is exactly that capsule: a sphere at the pivot, a cylinder from the pivot to the *tail* short of the
pad (its length follows the extension, :class:`BoomCollider`), and the *boom tip*, a capsule over the
tail whose far cap is the capsule's end at the pad. The tail is the stretch of boom exempt from its
own face, :func:`planner.solids.own_face_tail` (at least :data:`TIP_LENGTH`, longer the more the boom
leans off the face's normal; set per stroke, :meth:`BoomCollider.set_tail`). The boom tip and the
**pad** (a square of ``pad_width``, 2 cm thick) may touch the face they clean: while a stroke runs
(from the move toward it to the end of its lift-off) the TIP bit is cleared from that panel's solid
(:func:`cleaning_affinity`), and the pad's own contact law acts there instead.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from planner.solids import OWN_FACE_TAIL

#: contype bit of the wheels (against the ground)
WHEEL = 1
#: contype bit of the rover body parts that collide with the solids only (chassis, wheels)
BODY = 2
#: contype bit of the boom (pivot sphere and cylinder)
BOOM = 4
#: contype bit of the boom tip and the pad (cleared on the face being cleaned)
TIP = 8
#: conaffinity of the ground plane
GROUND_AFFINITY = WHEEL | BOOM | TIP
#: conaffinity of every solid
SOLID_AFFINITY = BODY | BOOM | TIP
#: shortest boom tip, the spec's "last 0.05 m before the pad" (``spec/plan.md``) [m]
TIP_LENGTH = OWN_FACE_TAIL
#: shortest boom cylinder (the extension's lower limit is far above this) [m]
MIN_CYLINDER = 1e-3
#: solid colours: panels blue, keep-outs brown
_RGBA = {"panel": "0.2 0.3 0.8 0.6", "keep_out": "0.6 0.4 0.2 0.6"}


def _num(x: float) -> str:
    return f"{float(x):.9g}"


def _nums(a) -> str:
    return " ".join(_num(x) for x in np.ravel(a))


def solid_assets_xml(solids: Sequence) -> str:
    """``<mesh>`` assets of the solids (:class:`planner.solids.Solid`), one per convex piece."""
    return "\n".join(
        f'    <mesh name="solid{k}" vertex="{_nums(s.vertices)}" face="{_nums(s.faces)}"/>'
        for k, s in enumerate(solids)
    )


def solid_geoms_xml(solids: Sequence) -> str:
    """World ``<geom>`` elements of the solids: convex meshes that collide with the rover's parts."""
    return "\n".join(
        f'    <geom name="solid{k}" type="mesh" mesh="solid{k}" contype="0" conaffinity="{SOLID_AFFINITY}"'
        f' condim="3" rgba="{_RGBA.get(s.kind, "0.5 0.5 0.5 0.6")}"/>'
        for k, s in enumerate(solids)
    )


def cleaning_affinity(cleaning: bool) -> int:
    """Conaffinity of a solid: without :data:`TIP` while its face is the one being cleaned."""
    return SOLID_AFFINITY & ~TIP if cleaning else SOLID_AFFINITY


def chassis_box(footprint: Sequence[float], pivot_height: float) -> tuple[tuple[float, float, float], float]:
    """``(half sizes, centre height)`` [m] of the chassis box: the footprint from the ground to the pivot."""
    h = max(float(pivot_height), 1e-3)
    return (0.5 * float(footprint[0]), 0.5 * float(footprint[1]), 0.5 * h), 0.5 * h


def cylinder_span(ext: float, tail: float = TIP_LENGTH) -> tuple[float, float]:
    """``(centre, half length)`` [m] along the boom axis of the boom cylinder at extension ``ext``:
    from the pivot to ``tail`` short of the pad."""
    length = max(float(ext) - float(tail), MIN_CYLINDER)
    return 0.5 * length, 0.5 * length


class BoomCollider:
    """Keeps the boom cylinder's geometry and MuJoCo's bounding data in step with the extension.

    MuJoCo takes a geom's size, position and bounding data (``geom_rbound``, ``geom_aabb``) from the
    model, and the boom body's bounding-volume hierarchy (``bvh_aabb``, one node: the body has this
    one geom; a box in the body's *inertial* frame, which moves with the boom's mass) from the model
    too: all of it is rewritten here when the extension changes (:meth:`update`), before the step's
    collision detection, so that the broadphase and midphase see the boom as long as it is.

    The boom tip (a capsule on the tip body, from the pad back along the boom) is sized the same way
    by :meth:`set_tail`, and the cylinder ends where it begins.

    Args:
        model: the compiled ``mujoco.MjModel``.
        geom: id of the boom cylinder (its axis along the body's ``x``).
        body: id of the body that carries it (and nothing else).
        radius: ``robot.boom_radius`` [m].
        tip_geom, tip_body: the boom tip capsule (axis along its body's ``x``, ending at the body's
            origin, the pad) and the body that carries it alone; ``None``: a fixed tip.
    """

    def __init__(self, model, geom: int, body: int, radius: float, tip_geom: int | None = None,
                 tip_body: int | None = None) -> None:
        for b in (body, tip_body):
            if b is not None and int(model.body_geomnum[b]) != 1:
                raise ValueError("the boom cylinder and the boom tip must each be alone on a body (BVH)")
        self.radius = float(radius)
        self._size = model.geom_size[geom]
        self._pos = model.geom_pos[geom]
        model.geom_sameframe[geom] = 0  # (its position moves at run time: never the body's frame)
        self._rbound = model.geom_rbound[geom : geom + 1]
        self._aabb = model.geom_aabb[geom]
        self._bvh = model.bvh_aabb[int(model.body_bvhadr[body])]
        self._ipos = model.body_ipos[body]
        iquat = np.asarray(model.body_iquat[body], dtype=float)
        if not np.allclose(np.abs(iquat), (1.0, 0.0, 0.0, 0.0)):
            raise ValueError("the boom body's inertial frame must be aligned with the body")
        self.ext = math.nan
        self.tail = TIP_LENGTH
        self._tip = None
        if tip_geom is not None and tip_body is not None:
            model.geom_sameframe[tip_geom] = 0
            self._tip = (model.geom_size[tip_geom], model.geom_pos[tip_geom],
                         model.geom_rbound[tip_geom : tip_geom + 1], model.geom_aabb[tip_geom],
                         model.bvh_aabb[int(model.body_bvhadr[tip_body])],
                         np.asarray(model.body_ipos[tip_body], dtype=float).copy())

    def set_tail(self, tail: float) -> None:
        """Make the boom tip ``tail`` [m] long (at least :data:`TIP_LENGTH`) and the cylinder end where
        it begins."""
        tail = max(float(tail), TIP_LENGTH)
        if self._tip is None or abs(tail - self.tail) < 1e-9:
            return
        size, pos, rbound, aabb, bvh, ipos = self._tip
        r, half = self.radius, 0.5 * tail
        size[0], size[1] = r, half
        pos[:] = (-half, 0.0, 0.0)
        rbound[0] = half + r
        aabb[:] = (0.0, 0.0, 0.0, r, r, half + r)  # capsule: its own frame, axis z
        bvh[:] = (-half - ipos[0], -ipos[1], -ipos[2], half + r, r, r)
        self.tail = tail
        if math.isfinite(self.ext):
            ext, self.ext = self.ext, math.nan
            self.update(ext)

    def update(self, ext: float) -> None:
        """Size the cylinder for extension ``ext`` [m] (call after the body's ``ipos`` was set)."""
        centre, half = cylinder_span(ext, self.tail)
        r = self.radius
        self._size[0], self._size[1] = r, half
        self._pos[:] = (centre, 0.0, 0.0)
        self._rbound[0] = math.sqrt(half * half + r * r)
        # local box of the geom (its own frame: the cylinder's axis is its z)
        self._aabb[:] = (0.0, 0.0, 0.0, r, r, half)
        # the body's one BVH node: the same box in the body's inertial frame (axes of the body)
        ix, iy, iz = self._ipos.tolist()
        self._bvh[:] = (centre - ix, -iy, -iz, half, r, r)
        self.ext = float(ext)


class PadOrienter:
    """Turns the pad's box the way the self-aligning wrist holds it.

    The pad starts square to the boom. Seated on a face, the wrist turns it flat onto that face (the
    box's thin axis along the face normal); the plant keeps it facing that face while the boom moves
    away and squares it again once the boom is stowed (:class:`sim.plant.Plant`).
    :meth:`hold` writes the box's orientation in its body and, since the box is the only geom of the
    pad body, that body's bounding box (MuJoCo takes both from the model).

    Args:
        model: the compiled ``mujoco.MjModel``.
        geom: id of the pad box (thin along its ``x``).
        body: id of the pad body (the box is its only geom, at its origin).
    """

    def __init__(self, model, geom: int, body: int) -> None:
        if int(model.body_geomnum[body]) != 1:
            raise ValueError("the pad box must be the only geom of its body (one BVH node)")
        self._quat = model.geom_quat[geom]
        # MuJoCo copies the body's frame to a geom compiled as sitting on it (``geom_sameframe``) and
        # would ignore a new ``geom_quat``: the box is made a geom with a frame of its own
        model.geom_sameframe[geom] = 0
        self._half = np.asarray(model.geom_size[geom], dtype=float).copy()
        self._bvh = model.bvh_aabb[int(model.body_bvhadr[body])]
        self._ipos = np.asarray(model.body_ipos[body], dtype=float).copy()
        self._q = np.zeros(4)

    def square(self) -> None:
        """Square to the boom again (the box's compiled pose)."""
        self._quat[:] = (1.0, 0.0, 0.0, 0.0)
        h = self._half
        self._bvh[:] = (-self._ipos[0], -self._ipos[1], -self._ipos[2], h[0], h[1], h[2])

    def hold(self, body_xmat, normal, u, v) -> None:
        """Lay the box flat on the face ``(normal, u, v)`` (unit, site frame), the pad body's
        orientation being ``body_xmat`` (9,) row-major."""
        import mujoco  # (local: this module's builders are plain text)

        r_body = np.asarray(body_xmat, dtype=float).reshape(3, 3)
        local = r_body.T @ np.column_stack([normal, u, v])
        mujoco.mju_mat2Quat(self._q, local.reshape(9))
        self._quat[:] = self._q
        half = np.abs(local) @ self._half
        self._bvh[:] = (-self._ipos[0], -self._ipos[1], -self._ipos[2], half[0], half[1], half[2])


__all__ = [
    "BODY",
    "PadOrienter",
    "BOOM",
    "BoomCollider",
    "GROUND_AFFINITY",
    "SOLID_AFFINITY",
    "TIP",
    "TIP_LENGTH",
    "WHEEL",
    "chassis_box",
    "cleaning_affinity",
    "cylinder_span",
    "solid_assets_xml",
    "solid_geoms_xml",
]
