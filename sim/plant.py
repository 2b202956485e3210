r"""The MuJoCo plant: rover, compliant RRP boom, pad contact with stiction, the site's solids.

Built at run time from the resolved robot settings, the scenario's panels and
the site gravity (possibly perturbed by :class:`sim.perturb.PlantPerturbation`).

Structure (site frame, ``z`` up; every body named):

* ``base``: the rover body, ``robot.mass`` at ``robot.com``. Its joints, in
  order: ``base_x``, ``base_y`` (slides), ``base_yaw`` (hinge about ``z``) --
  the *drive*: position servos whose references the plant integrates from the
  commanded ``(v, ω)`` of a differential drive (``ẋ = v cos ψ``, ``ẏ = v sin
  ψ``, ``ψ̇ = ω``); standing still they act as wheel brakes. Then
  ``base_z`` (slide), ``base_pitch``, ``base_roll`` (hinges): *passive*, so
  the rover rests on four frictionless wheel spheres touching the ground at
  ``(±wheelbase/2, ±track/2, 0)`` and can really tip over (nothing but
  gravity and the wheel contacts holds it down).
* ``yaw_servo`` (hinge ``z`` at ``robot.mount``) → ``yaw_flex`` (passive hinge
  ``z``, stiffness ``yaw_stiffness``) → ``pitch_servo`` (hinge ``-y``: positive
  = elevation) → ``pitch_flex`` (passive hinge ``-y``, stiffness
  ``pitch_stiffness``; this body carries the *deployed boom*: mass ``ρ e`` at
  ``e/2`` along the boom axis, rewritten from the extension ``e`` before
  every step, see :meth:`Plant.update_boom_mass`) → ``ext`` (prismatic along
  the boom axis, servo; body ``tip`` with ``tip_mass`` minus the pad) →
  ``pad`` (rigidly attached, mass :data:`PAD_MASS`, the wrist force sensor
  site ``wrist`` sits at its joint with the tip: the sensor sees the pad's own
  weight and inertia, as a real inline sensor does).
* Servos: a position actuator (``kp``) plus a velocity actuator (``kv``) per
  servo joint, driven with the integrated reference and the commanded rate
  (zero-lag tracking of ramps). The servo side has armature (motor inertia).
* Passive springs carry structural damping :attr:`PlantConfig.structural_damping`
  (fraction of critical for the boom's current inertia about the pivot).
* Collision geometry (:mod:`sim.collision_geometry`, :mod:`sim.mjcf`): the site's solids
  (:func:`planner.solids.site_solids`: panels with their structure and supports, tall keep-outs)
  as convex meshes and the ground as a plane, against the chassis (the footprint box up to the
  pivot), the wheels, the boom (the spec's capsule of ``boom_radius``: a pivot sphere, a cylinder
  resized with the extension before every step, a tip capsule) and the pad box. Every MuJoCo contact
  but a wheel on the ground is a collision episode (:mod:`sim.collisions`, :attr:`Plant.collisions`).
* The pad on the face it cleans is not a MuJoCo contact but the pad's own contact law
  (:mod:`sim.pad_contact`: the pad's compliance ``k_ee``, damping and elasto-plastic stiction): the
  runner names that face (:meth:`Plant.set_cleaning_face`), and :mod:`sim.exemption` hands it back to
  MuJoCo once the pad is clear of it. Without solids (``solids=None``) the law acts on every panel.

Wheel loads are MuJoCo's contact normal forces of the four wheel spheres.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from control.errors import LunarsweepError
from sim import collision_geometry as cg
from sim.collisions import CollisionMonitor
from sim.exemption import CleaningFaceExemption
from sim.mjcf import build_mjcf
from sim.pad_contact import PadContactLaw
from sim.perturb import PlantPerturbation
from sim.plant_config import BASE_JOINTS, LINK_MASS, PAD_MASS, WHEEL_RADIUS, WHEELS, PlantConfig
from sim.plant_readouts import PlantReadouts
from wbc.params import RobotParams

# re-exported: the plant's constants and its MJCF builder live in their own modules
__all__ = [
    "BASE_JOINTS",
    "LINK_MASS",
    "PAD_MASS",
    "WHEEL_RADIUS",
    "WHEELS",
    "Plant",
    "PlantConfig",
    "PlantError",
    "build_mjcf",
    "plant_robot",
]


#: physics steps between re-orientations of the pad box (its wrist holds it facing a face)
PAD_ORIENT_EVERY = 50
#: the boom counts as stowed for the pad's wrist within this of yaw 0, pitch 0 [rad], shortest extension [m]
PAD_SQUARE_TOL = 0.05


class PlantError(LunarsweepError):
    """The plant cannot be built or became numerically invalid."""


def plant_robot(robot: RobotParams, pert: PlantPerturbation) -> RobotParams:
    """The robot the plant is built with: the nominal one with the perturbation applied."""
    return robot.replace(
        pitch_stiffness=robot.pitch_stiffness * pert.pitch_stiffness_scale,
        yaw_stiffness=robot.yaw_stiffness * pert.yaw_stiffness_scale,
        pad_stiffness=robot.pad_stiffness * pert.pad_stiffness_scale,
        mass=robot.mass * pert.rover_mass_scale,
        force_noise=robot.force_noise if pert.force_noise is None else pert.force_noise,
        vision_noise=robot.vision_noise if pert.vision_noise is None else pert.vision_noise,
        vision_latency=robot.vision_latency if pert.vision_latency is None else pert.vision_latency,
    )


class Plant(PlantReadouts):
    """The MuJoCo plant and its pad contact law.

    Args:
        robot: nominal robot settings (the perturbation is applied here).
        panels: the scenario's panels (faces the pad can touch).
        gravity: nominal site gravity [m/s^2] (``perturbation.gravity`` overrides it).
        perturbation: plant differences; ``None`` = nominal.
        config: modelling constants.
        base_pose: initial ``(x, y, yaw)`` [m, m, rad].
        q0: initial servo joints ``[yaw, pitch, ext]``; default stowed ``[0, 0, ext_min]``.
        settle: seconds of heavily damped settling so the boom starts at rest under gravity.
        solids: the site's solids (:func:`planner.solids.site_solids`) as collision geometry for the
            chassis, wheels, boom and pad (:mod:`sim.collision_geometry`); every contact with them is
            a collision (:attr:`collisions`). With solids the pad's contact law acts only on the face
            being cleaned (:meth:`set_cleaning_face`); without (``None``) it acts on every panel and the
            rover touches nothing but the ground.
    """

    def __init__(
        self,
        robot: RobotParams,
        panels=(),
        gravity: float = 1.62,
        perturbation: PlantPerturbation | None = None,
        config: PlantConfig | None = None,
        base_pose=(0.0, 0.0, 0.0),
        q0=None,
        settle: float = 1.0,
        solids=None,
    ) -> None:
        self.pert = perturbation or PlantPerturbation()
        self.config = config or PlantConfig()
        self.robot_nominal = robot
        self.robot = plant_robot(robot, self.pert)
        self.gravity = float(self.pert.gravity if self.pert.gravity is not None else gravity)
        mu_s = (
            self.config.friction_static
            if self.pert.pad_friction_static is None
            else self.pert.pad_friction_static
        )
        mu_d = (
            self.config.friction_dynamic
            if self.pert.pad_friction_dynamic is None
            else self.pert.pad_friction_dynamic
        )
        self.mu_s = mu_s * self.pert.dust_friction_scale
        self.mu_d = min(mu_d * self.pert.dust_friction_scale, self.mu_s)
        self.panels = tuple(panels)
        self.solids = None if solids is None else tuple(solids)
        self.xml = build_mjcf(self.robot, self.panels, self.gravity, self.config, base_pose, self.solids)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as exc:  # mujoco raises ValueError on bad XML
            raise PlantError(f"MuJoCo could not compile the plant: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.jnt = {
            n: m.joint(n).id
            for n in (*BASE_JOINTS, "yaw_servo", "yaw_flex", "pitch_servo", "pitch_flex", "ext")
        }
        self.qadr = {n: int(m.jnt_qposadr[j]) for n, j in self.jnt.items()}
        self.dadr = {n: int(m.jnt_dofadr[j]) for n, j in self.jnt.items()}
        self.body = {n: m.body(n).id for n in ("base", "pitch_flex", "tip", "pad")}
        self.wheel_geoms = np.array([m.geom(n).id for n in WHEELS])
        self.ground_geom = m.geom("ground").id
        self.sensor_adr = int(m.sensor_adr[m.sensor("wrist_force").id])
        self._wrist_site = m.site("wrist").id
        # per-tick read-outs use these plain ints (no dict look-ups, no reshapes)
        qa = self.qadr
        self._servo_adr = [qa["yaw_servo"], qa["pitch_servo"], qa["ext"]]
        self._base_adr = [qa["base_x"], qa["base_y"], qa["base_yaw"]]
        self._base_body = self.body["base"]
        self._ext_adr = qa["ext"]
        self._wheel_of_geom = {int(g): i for i, g in enumerate(self.wheel_geoms)}
        self._ancestors = self._ancestor_chain(self.body["pitch_flex"])
        self._ext_mass = math.nan
        # Views into MuJoCo's fixed buffers and plain-float constants for the per-step code (a MuJoCo
        # attribute access or a dict look-up per step costs more than the arithmetic it feeds).
        d = self.data
        self._dt = float(m.opt.timestep)
        self._steps_of: dict[float, int] = {}  # step duration [s] -> MuJoCo steps (Plant.step)
        # wheel_loads: the model's friction cone is fixed once compiled (a pybind enum compare costs µs)
        self._cone_pyramidal = m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self._qpos = d.qpos
        self._ctrl = d.ctrl
        pad = self.body["pad"]
        self._pad = pad
        self._pad_xfrc = d.xfrc_applied[pad]
        self._pad_xpos = d.xpos[pad]
        self._pad_xmat = d.xmat[pad]
        self._base_xmat = d.xmat[self._base_body]
        self._wrist_xmat = d.site_xmat[self._wrist_site]
        self._sensordata = d.sensordata
        # the pad's spatial velocity (about its root's subtree CoM) and that CoM (pad_velocity_xyz)
        self._pad_cvel = d.cvel[pad]
        self._root_com = d.subtree_com[int(m.body_rootid[pad])]
        self._mj_step = mujoco.mj_step
        bf = self.body["pitch_flex"]
        self._boom_mass = m.body_mass[bf : bf + 1]
        self._boom_ipos = m.body_ipos[bf]
        self._boom_inertia = m.body_inertia[bf]
        # the boom body's ancestors and the world: their subtree masses follow the boom's
        self._subtree_ids = (*self._ancestors, 0)
        self._subtree = m.body_subtreemass
        self._damping = m.dof_damping
        self._flex_dofs = (self.dadr["pitch_flex"], self.dadr["yaw_flex"])
        cfg, r = self.config, self.robot
        # update_boom_mass's constants: (2 ζ), the extension servo's acceleration limit (no boom inertia)
        self._two_zeta = 2.0 * cfg.structural_damping
        self._ext_acc = min(cfg.servo_accel[2], cfg.servo_force_reserve / max(r.tip_mass, 1e-3))
        # integer index arrays: the fastest fancy index (returns a copy)
        self._servo_q_index = np.array(self._servo_adr, dtype=np.intp)
        self._base_q_index = np.array(self._base_adr, dtype=np.intp)
        # drive and servo references
        # (plain float lists: they are integrated at every physics step)
        self.base_ref = [float(v) for v in base_pose]  # drive position references (x, y, yaw)
        self.base_cmd = (0.0, 0.0)  # (v, ω) commanded
        self._base_vel = [0.0, 0.0]  # (v, ω) the drive realises (acceleration-limited)
        lo, hi = self.robot.joint_lower, self.robot.joint_upper
        self.q_lo, self.q_hi = np.array(lo), np.array(hi)
        self._q_lo_list, self._q_hi_list = self.q_lo.tolist(), self.q_hi.tolist()
        q0 = np.array([0.0, 0.0, lo[2]] if q0 is None else q0, dtype=float)
        self.q_ref = np.clip(q0, self.q_lo, self.q_hi).tolist()  # servo position references
        self.qdot_ref = [0.0, 0.0, 0.0]  # commanded servo rates
        self._qdot_eff = [0.0, 0.0, 0.0]  # servo rates realised (acceleration-limited)
        self._servo_acc = self.config.servo_accel
        # base_up_z below this: the tilt may exceed config.tilt_tipped (cos is decreasing; 1e-6 of margin)
        self.tilt_check_z = math.cos(self.config.tilt_tipped) + 1e-6
        d.qpos[self.qadr["yaw_servo"]] = self.q_ref[0]
        d.qpos[self.qadr["pitch_servo"]] = self.q_ref[1]
        d.qpos[self.qadr["ext"]] = self.q_ref[2]
        d.qpos[self.qadr["base_z"]] = 0.0
        self._preload_deflection()
        r = self.robot
        self.law = PadContactLaw(
            self.panels,
            r.pad_width,
            r.wrist_alignment,
            r.pad_stiffness,
            self.config,
            self.mu_s,
            self.mu_d,
            self._pad_xpos,
            self._pad_xmat,
            self._pad_xfrc,
            self.pad_velocity_xyz,
            np.zeros(3),
            every_face=self.solids is None,
        )
        self._pn = self.law.normals  # (per face: the unit normal, for pad_normal)
        self._setup_collisions()
        self.time = 0.0  # plant time [s] (excludes settling)
        self._apply_controls()
        mujoco.mj_forward(self.model, self.data)
        if settle > 0:
            self._settle(settle)

    # ----------------------------------------------------------- building blocks
    def _setup_collisions(self) -> None:
        """The boom cylinder's run-time sizing, the collision monitor and the solids of each panel."""
        m = self.model
        self.boom_collider = cg.BoomCollider(
            m, m.geom("boom").id, self.body["pitch_flex"], self.robot.boom_radius,
            tip_geom=m.geom("boom_tip").id, tip_body=self.body["tip"],
        )
        self.pad_orienter = cg.PadOrienter(m, m.geom("pad").id, self.body["pad"])
        self._pad_face, self._orient_steps = -1, 0  # the face the pad box is laid on (-1: square)
        # rover part of each collision geom (the pivot sphere and the cylinder are both the boom)
        parts = {n: n for n in ("chassis", *WHEELS, "boom_tip", "pad")}
        parts |= {"boom_pivot": "boom", "boom": "boom"}
        part_of = {m.geom(g).id: name for g, name in parts.items()}
        solid_of = {self.ground_geom: "ground"}
        #: panel index -> MuJoCo geom ids of its solid
        self.panel_geoms: dict[int, list[int]] = {}
        for k, s in enumerate(self.solids or ()):
            g = m.geom(f"solid{k}").id
            solid_of[g] = s.name
            if s.kind == "panel":
                self.panel_geoms.setdefault(int(s.index), []).append(g)
        #: the collision episodes (sim.collisions): every MuJoCo contact but a wheel on the ground
        self.collisions = CollisionMonitor(
            self.ground_geom, tuple(int(g) for g in self.wheel_geoms), part_of, solid_of
        )
        #: the panels the pad and the boom tip may overlap (the face being cleaned)
        self.exemption = CleaningFaceExemption(
            m,
            self.data,
            self.panel_geoms,
            {n: m.geom(n).id for n in ("pad", "boom_tip")},
            self.collisions,
            on_change=self.law.set_active,
        )

    def set_cleaning_face(self, k: int | None, tail: float | None = None) -> None:
        """Name the panel whose face the pad is cleaning (``None``: none), from the move toward a
        stroke to the end of its lift-off.

        ``tail`` [m]: the stretch of boom before the pad exempt from that face
        (:func:`planner.solids.own_face_tail` of the stroke's boom angles; default the spec's 0.05 m).

        With collision solids, the pad's contact law acts on that face (and on those cleaned just
        before, until the pad is clear of them: :mod:`sim.exemption`), and the pad and the boom tip
        get no MuJoCo contacts with those panels' solids; every other solid they touch is a
        collision. Without solids this only records the face.
        """
        if k is not None:
            self.boom_collider.set_tail(cg.TIP_LENGTH if tail is None else tail)
        self.exemption.select(k, self.time)

    @property
    def cleaning_face(self) -> int | None:
        """The panel named by :meth:`set_cleaning_face`."""
        return self.exemption.selected

    def _orient_pad(self) -> None:
        """The self-aligning wrist's hold of the pad box (:class:`sim.collision_geometry.PadOrienter`):
        flat on the face it is seated on; once it leaves it, still facing that face (as seen from the
        site) while the boom moves away, and square to the boom again once the boom is stowed."""
        self._orient_steps = 0
        seat = self.law.contact_panel
        if seat < 0 and self._pad_face >= 0:
            y, p, e = self._qpos[self._servo_q_index].tolist()
            if abs(y) < PAD_SQUARE_TOL and abs(p) < PAD_SQUARE_TOL and e < self.q_lo[2] + PAD_SQUARE_TOL:
                self._pad_face = -1
                self.pad_orienter.square()
                return
            seat = self._pad_face
        if seat >= 0:
            f = self.law.faces[seat]
            self._pad_face = seat
            self.pad_orienter.hold(self._pad_xmat, f[3:6], f[6:9], f[9:12])

    def _ancestor_chain(self, body: int) -> list[int]:
        chain = []
        b = body
        while b > 0:
            chain.append(b)
            b = int(self.model.body_parentid[b])
        return chain

    def update_boom_mass(self) -> None:
        """Set the deployed boom's mass ``ρ e`` at ``e/2`` (rod inertia) for the current extension.

        MuJoCo recomputes composite inertias from ``body_mass``/``body_ipos``/
        ``body_inertia`` at every step; only ``body_subtreemass`` (used for the
        subtree centres of mass) is a compile-time constant, so it is updated
        here too (``mj_setConst`` is not needed). The passive springs' damping
        follows the boom's inertia about the pivot.
        """
        ext = float(self._qpos[self._ext_adr])
        if abs(ext - self._ext_mass) < 1e-4:
            return
        r = self.robot
        rho = r.linear_density
        mass = max(rho * ext, LINK_MASS)
        bm = self._boom_mass
        dm = mass - float(bm[0])
        bm[0] = mass
        i_perp = mass * ext**2 / 12.0 + 1e-6
        self._boom_ipos[:] = (0.5 * ext, 0.0, 0.0)
        self._boom_inertia[:] = (1e-6, i_perp, i_perp)
        self.boom_collider.update(ext)  # the boom cylinder's length follows (after the ipos it is boxed in)
        # the subtree masses of the boom's ancestors and the world (added one by one, as MuJoCo's are)
        sub = self._subtree
        vals = sub.tolist()
        for a in self._subtree_ids:
            vals[a] += dm
        sub[:] = vals
        # structural damping of the lumped springs: zeta * 2 sqrt(k I), I about the pivot
        inertia = rho * ext**3 / 3.0 + r.tip_mass * ext**2
        dp, dy = self._flex_dofs
        dmp = self._damping
        dmp[dp] = self._two_zeta * math.sqrt(r.pitch_stiffness * inertia)
        dmp[dy] = self._two_zeta * math.sqrt(r.yaw_stiffness * inertia)
        cfg = self.config
        ang = cfg.servo_torque_reserve / max(inertia, 1e-9)
        a0, a1, _ = cfg.servo_accel
        self._servo_acc = (ang if ang < a0 else a0, ang if ang < a1 else a1, self._ext_acc)  # min(a, ang)
        self._ext_mass = ext

    def _preload_deflection(self) -> None:
        """Start the springs at their static deflection under gravity (no contact)."""
        from wbc.deflection import deflect

        d = deflect(float(self.base_ref[2]), self.q_ref, np.zeros(3), self.robot, self.gravity)
        if d.ok:
            self.data.qpos[self.qadr["yaw_flex"]] = d.delta[0]
            self.data.qpos[self.qadr["pitch_flex"]] = d.delta[1]

    def _settle(self, seconds: float) -> None:
        """Let the springs and wheels come to rest under gravity (heavy damping), then reset time."""
        m = self.model
        saved = m.dof_damping.copy()
        self.update_boom_mass()
        r = self.robot
        ext = float(self.data.qpos[self.qadr["ext"]])
        inertia = r.linear_density * ext**3 / 3.0 + r.tip_mass * ext**2
        for n, k in (("pitch_flex", r.pitch_stiffness), ("yaw_flex", r.yaw_stiffness)):
            m.dof_damping[self.dadr[n]] = 2.0 * math.sqrt(k * inertia)
        for n in ("base_z", "base_pitch", "base_roll"):
            m.dof_damping[self.dadr[n]] = 2e3
        n = max(1, int(round(seconds / m.opt.timestep)))
        for _ in range(n):
            self._apply_controls()
            mujoco.mj_step(m, self.data)
        m.dof_damping[:] = saved
        self._ext_mass = math.nan
        self.update_boom_mass()
        self.data.qvel[:] = 0.0
        self.data.time = 0.0
        mujoco.mj_forward(m, self.data)

    # ----------------------------------------------------------------- commands
    def command(self, v: float, omega: float, qdot_boom) -> None:
        """Command the drive ``(v [m/s], ω [rad/s])`` and the boom servo rates ``[rad/s, rad/s, m/s]``.

        Held until the next call. The servo references stop at the joint limits.
        """
        if isinstance(qdot_boom, np.ndarray):
            qdot_boom = qdot_boom.tolist()
        q0, q1, q2 = qdot_boom
        self.base_cmd = (float(v), float(omega))
        self.qdot_ref = [float(q0), float(q1), float(q2)]

    def _integrate_refs(self, dt: float) -> None:
        """Advance the drive and servo references by ``dt`` [s] and write the actuator controls."""
        bv = self._base_vel
        cv, cw = self.base_cmd
        v, w = bv
        br = self.base_ref
        bx, by, psi = br
        if v != 0.0 or w != 0.0 or cv != 0.0 or cw != 0.0:  # (standing still the references stay put)
            acc_v, acc_w = self.config.drive_accel
            dv, dw = cv - v, cw - w
            v += max(-acc_v * dt, min(acc_v * dt, dv))
            w += max(-acc_w * dt, min(acc_w * dt, dw))
            bv[0], bv[1] = v, w
            bx += dt * v * math.cos(psi)
            by += dt * v * math.sin(psi)
            psi += dt * w
            br[0], br[1], br[2] = bx, by, psi
        # the three servos, written out (acceleration-limited rate, reference stopped at the limits);
        # e += max(-a, min(a, d - e)) as comparisons, with min's and max's tie and NaN behaviour
        q0, q1, q2 = self.q_ref
        d0, d1, d2 = self.qdot_ref
        e0, e1, e2 = self._qdot_eff
        (l0, l1, l2), (h0, h1, h2) = self._q_lo_list, self._q_hi_list
        a0, a1, a2 = self._servo_acc
        a0, a1, a2 = a0 * dt, a1 * dt, a2 * dt
        x = d0 - e0
        x = x if x < a0 else a0
        e0 += x if x > -a0 else -a0
        x = d1 - e1
        x = x if x < a1 else a1
        e1 += x if x > -a1 else -a1
        x = d2 - e2
        x = x if x < a2 else a2
        e2 += x if x > -a2 else -a2
        q0, q1, q2 = q0 + dt * e0, q1 + dt * e1, q2 + dt * e2
        if q0 < l0:
            q0, e0 = l0, 0.0
        elif q0 > h0:
            q0, e0 = h0, 0.0
        if q1 < l1:
            q1, e1 = l1, 0.0
        elif q1 > h1:
            q1, e1 = h1, 0.0
        if q2 < l2:
            q2, e2 = l2, 0.0
        elif q2 > h2:
            q2, e2 = h2, 0.0
        self.q_ref = [q0, q1, q2]
        self._qdot_eff = [e0, e1, e2]
        # the controls (_apply_controls), from the floats at hand
        self._ctrl[:] = (bx, by, psi, v * math.cos(psi), v * math.sin(psi), w, q0, q1, q2, e0, e1, e2)

    def _apply_controls(self) -> None:
        psi = self.base_ref[2]
        v, w = self._base_vel
        vx, vy = v * math.cos(psi), v * math.sin(psi)
        self._ctrl[:] = (*self.base_ref, vx, vy, w, *self.q_ref, *self._qdot_eff)

    # ------------------------------------------------------------ contact law (sim.pad_contact)
    @property
    def contact_panel(self) -> int:
        """Index of the panel the pad is in contact with (its contact law), -1 none."""
        return self.law.contact_panel

    @property
    def last_panel(self) -> int:
        """Index of the panel the pad was last in contact with, -1 none."""
        return self.law.last_panel

    @last_panel.setter
    def last_panel(self, k: int) -> None:
        self.law.last_panel = k

    @property
    def contact_normal_force(self) -> float:
        """Normal force of the pad's contact law in the last step [N]."""
        return self.law.normal_force

    @property
    def external_tip_force(self) -> np.ndarray:
        """Extra push at the pad, site frame [N] (3,) (tests); assigning copies into the law's array."""
        return self.law.external_force

    @external_tip_force.setter
    def external_tip_force(self, f) -> None:
        self.law.external_force[:] = f

    @property
    def contact_tangential_force(self) -> np.ndarray:
        """Tangential (friction) force of the last contact on the pad, site frame [N] (3,)."""
        return np.array(self.law.tangential)

    @property
    def sliding(self) -> bool:
        """The pad slides on the face (else it sticks, or there is no contact)."""
        return self.law.sliding

    @property
    def intrusions(self) -> int:
        """Times the pad reached the inside of a panel other than through its face (no force applied)."""
        return self.law.intrusions

    # -------------------------------------------------------------- stepping
    def step(self, duration: float | None = None) -> None:
        """Advance the plant by ``duration`` [s] (default one MuJoCo step) under the held commands.

        The MuJoCo step is ``config.timestep``, read once at construction (the 2 ms default is one
        physics step per 500 Hz control tick).
        """
        dt = self._dt
        if duration is None:
            n = 1
        else:  # the same durations come back every tick: the count is cached per duration
            n = self._steps_of.get(duration)
            if n is None:
                n = self._steps_of[duration] = max(1, int(round(duration / dt)))
        m, d, qpos, ext_adr, mj_step = self.model, self.data, self._qpos, self._ext_adr, self._mj_step
        contact, scan, law, exemption = self.law.apply, self.collisions.scan, self.law, self.exemption
        for _ in range(n):
            if not abs(float(qpos[ext_adr]) - self._ext_mass) < 1e-4:  # update_boom_mass's own test
                self.update_boom_mass()
            self._integrate_refs(dt)  # (writes the controls)
            contact()
            self._orient_steps += 1
            seat = law.contact_panel
            if (seat >= 0 and seat != self._pad_face) or self._orient_steps >= PAD_ORIENT_EVERY:
                self._orient_pad()
            mj_step(m, d)
            self.time += dt
            scan(m, d, self.time)
            if exemption.pending:
                exemption.step(self.time)
        if not math.isfinite(sum(qpos.tolist())):  # a nan or inf anywhere makes the sum non-finite
            raise PlantError(f"the plant state became non-finite at t = {self.time:.3f} s")
