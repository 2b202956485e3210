r"""The pad's contact law: the soft pad on the face it cleans (:class:`PadContactLaw`).

One contact point at the pad centre, ``ext`` from the pivot along the boom axis when the springs are
at rest. The wrist is an ideal self-aligning wrist: while the boom axis is within ``wrist_alignment``
of a face's inward normal, the pad seats flat on that face, so the contact force is along the face
normal and the sensor's pad axis is that normal. The normal force is the pad's own compliance,
exactly ``k_ee`` (``pad_stiffness``) times the penetration plus a small material damping, never
negative. Tangential friction is an elasto-plastic (reset-integrator) stiction law, because MuJoCo's
contacts have a single friction coefficient: a pre-sliding ("bristle") spring of stiffness
:attr:`sim.plant_config.PlantConfig.shear_stiffness` anchored where the pad stuck; while
``|F_t| <= μ_s N`` the pad sticks; beyond it the pad slides with ``|F_t| = μ_d N`` against its
velocity and the anchor is dragged along; it sticks again when the sliding speed falls below
``stick_speed``. ``μ_s > μ_d`` gives the break-away peak the paper saw at stroke start. The contact
wrench is applied to the pad body with ``xfrc_applied`` at every physics step.

**Which faces.** Without collision solids the law acts on every panel. With them (the plant's
MuJoCo geometry then makes every other contact a collision), it acts on the faces the plant names
(:meth:`PadContactLaw.set_active`): the one being cleaned and those just cleaned that the pad has not
cleared yet (:mod:`sim.exemption`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: depth behind a face plane beyond which the pad is inside the panel, not pressing its face [m]
PRESS_DEPTH = 0.25


class PadContactLaw:
    """State and per-step evaluation of the pad's contact law.

    Args:
        panels: the scenario's panels (their faces).
        pad_width: [m].
        wrist_alignment: the self-aligning wrist's range [rad].
        pad_stiffness: ``k_ee`` [N/m].
        config: the plant's :class:`sim.plant_config.PlantConfig` (damping, shear law).
        mu_s, mu_d: static and sliding friction coefficients [1].
        pad_xpos, pad_xmat, pad_xfrc: views of the pad body's position, orientation and applied wrench.
        pad_velocity: returns the pad's linear velocity (site frame) [m/s].
        external_force: (3,) array of an extra push at the pad [N] (tests), read every step.
        every_face: the law acts on every face (no collision solids) instead of the selected ones.
    """

    def __init__(
        self,
        panels,
        pad_width: float,
        wrist_alignment: float,
        pad_stiffness: float,
        config,
        mu_s: float,
        mu_d: float,
        pad_xpos,
        pad_xmat,
        pad_xfrc,
        pad_velocity: Callable[[], tuple[float, float, float]],
        external_force: np.ndarray,
        every_face: bool = True,
    ) -> None:
        self.config = config
        self.pad_stiffness = float(pad_stiffness)
        self.mu_s, self.mu_d = mu_s, mu_d
        self._pad_xpos, self._pad_xmat, self._pad_xfrc = pad_xpos, pad_xmat, pad_xfrc
        self._pad_velocity = pad_velocity
        self.external_force = external_force
        self._pad_r = 0.5 * float(pad_width)
        self._cos_wrist = math.cos(wrist_alignment)
        #: per face: centre, normal, u, v (floats), half width, half height, squared reach radius
        self.faces = []
        for p in panels:
            hw, hh = 0.5 * p.width, 0.5 * p.height
            rad = (math.hypot(hw, hh) + self._pad_r + 0.5) ** 2
            self.faces.append(
                (
                    *map(float, p.center),
                    *map(float, p.normal),
                    *map(float, p.u),
                    *map(float, p.v),
                    hw,
                    hh,
                    rad,
                )
            )
        self.normals = np.array([p.normal for p in panels], dtype=float).reshape(-1, 3)
        self._prev_dist = [1.0] * len(self.faces)
        self.every_face = bool(every_face)
        #: (index, face data) of the faces the law acts on now
        self.active = list(enumerate(self.faces)) if every_face else []
        #: times the pad reached the inside of a panel other than through its face (no force applied)
        self.intrusions = 0
        self.contact_panel = -1  # index of the panel in contact, -1 none
        self.last_panel = -1
        self.anchor = None  # stiction anchor (3,) on the face
        self.sliding = False
        self.normal_force = 0.0  # [N]
        self.tangential = (0.0, 0.0, 0.0)  # tangential contact force [N]

    # ------------------------------------------------------------------ faces
    def set_active(self, faces: set[int]) -> None:
        """Act on ``faces`` (indices) from now; ignored when the law acts on every face. A face taken up
        starts a contact only when the pad crosses it from the front from here on."""
        if self.every_face:
            return
        before = self.faces_in_use()
        self.active = [(i, self.faces[i]) for i in sorted(faces)]
        px, py, pz = self._pad_xpos.tolist()
        for i in set(faces) - before:
            cx, cy, cz, nx, ny, nz = self.faces[i][:6]
            dist = (px - cx) * nx + (py - cy) * ny + (pz - cz) * nz
            self._prev_dist[i] = dist if dist >= 0.0 else -1.5
        if self.contact_panel >= 0 and self.contact_panel not in faces:
            self.contact_panel, self.anchor, self.sliding = -1, None, False

    def faces_in_use(self) -> set[int]:
        """Indices of the faces the law acts on now."""
        return {i for i, _ in self.active}

    # -------------------------------------------------------------- the law
    def apply(self) -> None:
        """Pad contact force (normal spring + stiction law) into ``xfrc_applied`` of the pad.

        A contact starts only when the pad centre crosses a face plane from the front inside the
        face rectangle (grown by half the pad width); a pad that reaches the inside of a panel
        from its side or back is counted in :attr:`intrusions` and gets no force.
        """
        xf = self._pad_xfrc
        ex = self.external_force
        ex0, ex1, ex2 = float(ex[0]), float(ex[1]), float(ex[2])
        self.normal_force = 0.0
        if not self.active:
            xf[:] = (ex0, ex1, ex2, 0.0, 0.0, 0.0)
            return
        px, py, pz = self._pad_xpos.tolist()
        hit = -1
        best = -1e9
        r = self._pad_r
        prevs = self._prev_dist
        for k, (cx, cy, cz, nx, ny, nz, ux, uy, uz, vx, vy, vz, hw, hh, rad) in self.active:
            rx, ry, rz = px - cx, py - cy, pz - cz
            if rx * rx + ry * ry + rz * rz > rad:
                prevs[k] = 1.0  # far away (in front or not, it cannot jump into the slab in one step)
                continue
            dist = rx * nx + ry * ny + rz * nz
            inside = abs(rx * ux + ry * uy + rz * uz) <= hw + r and abs(rx * vx + ry * vy + rz * vz) <= hh + r
            prev = prevs[k]
            if dist >= 0.0:
                prevs[k] = dist
                continue
            if not inside:
                prevs[k] = -1.5  # behind the plane, beside the face
                continue
            if dist > -PRESS_DEPTH and (k == self.contact_panel or prev >= 0.0):
                prevs[k] = dist
                if dist > best:
                    best, hit = dist, k
                continue
            if prev != -2.0:
                self.intrusions += 1
            prevs[k] = -2.0  # inside the panel, not through its face: no force
        if hit < 0:
            self.contact_panel = -1
            self.anchor = None
            self.sliding = False
            xf[:] = (ex0, ex1, ex2, 0.0, 0.0, 0.0)
            return
        pd = self.faces[hit]
        nx, ny, nz = pd[3], pd[4], pd[5]
        vx, vy, vz = self._pad_velocity()
        # alignment of the boom axis with the inward normal (the self-aligning wrist's range)
        xm = self._pad_xmat
        cos_align = -(float(xm[0]) * nx + float(xm[3]) * ny + float(xm[6]) * nz)
        if cos_align < self._cos_wrist:
            self.contact_panel = -1
            self.anchor = None
            xf[:] = (ex0, ex1, ex2, 0.0, 0.0, 0.0)
            return
        pen = -best
        vn = vx * nx + vy * ny + vz * nz
        fn = self.pad_stiffness * pen - self.config.pad_damping * vn
        self.contact_panel = hit
        self.last_panel = hit
        if fn <= 0.0:
            self.anchor = None
            xf[:] = (ex0, ex1, ex2, 0.0, 0.0, 0.0)
            return
        if self.anchor is None:
            self.anchor = [px, py, pz]
            self.sliding = False
        cfg = self.config
        vtx, vty, vtz = vx - vn * nx, vy - vn * ny, vz - vn * nz
        zx, zy, zz = px - self.anchor[0], py - self.anchor[1], pz - self.anchor[2]
        zn = zx * nx + zy * ny + zz * nz
        zx, zy, zz = zx - zn * nx, zy - zn * ny, zz - zn * nz
        speed = math.sqrt(vtx * vtx + vty * vty + vtz * vtz)
        if self.sliding and speed < cfg.stick_speed:
            self.sliding = False
        if not self.sliding:
            ks, cs = cfg.shear_stiffness, cfg.shear_damping
            fx, fy, fz = -ks * zx - cs * vtx, -ks * zy - cs * vty, -ks * zz - cs * vtz
            if math.sqrt(fx * fx + fy * fy + fz * fz) > self.mu_s * fn:
                self.sliding = True
        if self.sliding:
            if speed > 1e-9:
                ex_, ey_, ez_ = vtx / speed, vty / speed, vtz / speed
            else:
                nzv = math.sqrt(zx * zx + zy * zy + zz * zz)
                ex_, ey_, ez_ = (zx / nzv, zy / nzv, zz / nzv) if nzv > 1e-12 else (0.0, 0.0, 0.0)
            f = self.mu_d * fn
            fx, fy, fz = -f * ex_, -f * ey_, -f * ez_
            ks = cfg.shear_stiffness
            self.anchor = [px + fx / ks, py + fy / ks, pz + fz / ks]
        self.normal_force = fn
        self.tangential = (fx, fy, fz)
        xf[:] = (ex0 + (fn * nx + fx), ex1 + (fn * ny + fy), ex2 + (fn * nz + fz), 0.0, 0.0, 0.0)


__all__ = ["PRESS_DEPTH", "PadContactLaw"]
