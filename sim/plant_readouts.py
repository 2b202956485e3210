r"""The plant's read-outs (:class:`PlantReadouts`, a base of :class:`sim.plant.Plant`): joint values,
poses, the pad's position, velocity and axis, the wrist force sensor, the wheel loads, MuJoCo's
warnings. They read the MuJoCo state the plant keeps (views and plain ints made once, so that the
per-tick ones cost no binding calls); only :mod:`sim.sensors` and the metrics read them, never the
controller.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np


class PlantReadouts:
    """The read-outs of :class:`sim.plant.Plant` (its attributes ``model``, ``data``, the index and view
    attributes made in its constructor, and the pad contact law ``law``)."""

    def servo_q(self) -> np.ndarray:
        """Servo-side boom joints ``[yaw, pitch, ext]`` (what the encoders read)."""
        return self._qpos[self._servo_q_index]

    def deflection(self) -> np.ndarray:
        """Spring deflections ``(δ_yaw, δ_pitch)`` [rad]."""
        q = self.data.qpos
        return np.array([q[self.qadr["yaw_flex"]], q[self.qadr["pitch_flex"]]])

    def base_pose(self) -> np.ndarray:
        """Planar base pose ``(x, y, yaw)`` from the drive joints [m, m, rad]."""
        return self._qpos[self._base_q_index]

    def base_tilt(self) -> float:
        """Angle between the base ``z`` axis and the vertical [rad]."""
        zz = float(self._base_xmat[8])
        return math.acos(min(1.0, max(-1.0, zz)))

    def base_up_z(self) -> float:
        """``z`` component of the base's ``z`` axis, ``cos`` of :meth:`base_tilt` [1] (cheaper). Above
        :attr:`tilt_check_z` the tilt is certainly below ``config.tilt_tipped``."""
        return float(self._base_xmat[8])

    def pad_position(self) -> np.ndarray:
        """True pad contact point (site frame) [m]."""
        return self.data.xpos[self.body["pad"]].copy()

    def pad_velocity_xyz(self) -> tuple[float, float, float]:
        """Linear velocity of the pad body's origin, site frame [m/s] (as of the last forward pass).

        What ``mj_objectVelocity(body, world frame)`` returns (its last three), by its own operations
        (``mju_transformSpatial``: ``v = v_c - (x_pad - c_root) x w`` from ``cvel`` about the root's subtree
        CoM; equal bit for bit, ``tests/sim/test_plant.py``) without the binding's per-call cost.
        """
        wx, wy, wz, vx, vy, vz = self._pad_cvel.tolist()
        px, py, pz = self._pad_xpos.tolist()
        ox, oy, oz = self._root_com.tolist()
        dx, dy, dz = px - ox, py - oy, pz - oz
        return vx - (dy * wz - dz * wy), vy - (dz * wx - dx * wz), vz - (dx * wy - dy * wx)

    def pad_xyz(self) -> tuple[float, float, float]:
        """:meth:`pad_position` as three floats (no array: read at the control rate)."""
        x, y, z = self._pad_xpos.tolist()
        return x, y, z

    def pad_axis(self) -> np.ndarray:
        """Unit boom axis at the pad (site frame)."""
        return self.data.xmat[self.body["pad"]].reshape(3, 3)[:, 0].copy()

    def wrist_force_world(self) -> np.ndarray:
        """Force the tip exerts on the pad (MuJoCo ``force`` sensor), site frame [N]."""
        f = self.data.sensordata[self.sensor_adr : self.sensor_adr + 3]
        rot = self.data.site_xmat[self._wrist_site].reshape(3, 3)
        return rot @ f

    def wrist_force_norm(self) -> float:
        """Magnitude of the force the tip exerts on the pad (the wrist sensor, noise-free) [N]."""
        a = self.sensor_adr
        fx, fy, fz = self._sensordata[a : a + 3].tolist()
        return math.sqrt(fx * fx + fy * fy + fz * fz)

    def wrist_force_xyz(self) -> tuple[float, float, float]:
        """:meth:`wrist_force_world` as three floats [N] (no array: read at every control tick)."""
        a = self.sensor_adr
        f = self.data.sensordata
        fx, fy, fz = float(f[a]), float(f[a + 1]), float(f[a + 2])
        r = self.data.site_xmat[self._wrist_site].tolist()
        return (
            r[0] * fx + r[1] * fy + r[2] * fz,
            r[3] * fx + r[4] * fy + r[5] * fz,
            r[6] * fx + r[7] * fy + r[8] * fz,
        )

    def pad_normal_xyz(self) -> tuple[float, float, float]:
        """:meth:`pad_normal` as three floats."""
        k = self.contact_panel if self.contact_panel >= 0 else self.last_panel
        if k >= 0:
            pd = self.law.faces[k]
            return pd[3], pd[4], pd[5]
        r = self.data.xmat[self.body["pad"]]
        return -float(r[0]), -float(r[3]), -float(r[6])

    def pad_normal(self) -> np.ndarray:
        """The pad's axis with the ideal self-aligning wrist: the normal of the face it is
        seated on (or was last seated on), else the boom axis reversed."""
        k = self.contact_panel if self.contact_panel >= 0 else self.last_panel
        if k >= 0:
            return self._pn[k].copy()
        return -self.pad_axis()

    def sensor_normal_force(self) -> float:
        """Compressive force along the pad axis read by the wrist sensor (no noise) [N]."""
        a = self.sensor_adr
        f = self.data.sensordata
        fx, fy, fz = float(f[a]), float(f[a + 1]), float(f[a + 2])
        r = self.data.site_xmat[self._wrist_site]
        k = self.contact_panel if self.contact_panel >= 0 else self.last_panel
        if k >= 0:
            nx, ny, nz = self.law.faces[k][3:6]
        else:  # pad axis = boom axis reversed
            nx, ny, nz = -float(r[0]), -float(r[3]), -float(r[6])
        wx = float(r[0]) * fx + float(r[1]) * fy + float(r[2]) * fz
        wy = float(r[3]) * fx + float(r[4]) * fy + float(r[5]) * fz
        wz = float(r[6]) * fx + float(r[7]) * fy + float(r[8]) * fz
        return -(wx * nx + wy * ny + wz * nz)

    def wrist_readout(self) -> tuple[float, float, float, float, float, float, float]:
        """:meth:`wrist_force_xyz`, :meth:`sensor_normal_force` and :meth:`pad_normal_xyz` in one read-out
        (the same arithmetic; the control tick's sensor read).

        Returns:
            ``(w_x, w_y, w_z, f_n, n_x, n_y, n_z)``: the wrist force in the site frame [N], the
            compressive force along the pad axis [N] and the pad axis (unit).
        """
        a = self.sensor_adr
        fx, fy, fz = self._sensordata[a : a + 3].tolist()
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = self._wrist_xmat.tolist()
        wx = r0 * fx + r1 * fy + r2 * fz
        wy = r3 * fx + r4 * fy + r5 * fz
        wz = r6 * fx + r7 * fy + r8 * fz
        k = self.contact_panel if self.contact_panel >= 0 else self.last_panel
        if k >= 0:
            pd = self.law.faces[k]
            nx, ny, nz = pd[3], pd[4], pd[5]
            return wx, wy, wz, -(wx * nx + wy * ny + wz * nz), nx, ny, nz
        # pad axis = boom axis reversed (the sensor's frame for the force, the pad body's for the axis)
        fn = -(wx * -r0 + wy * -r3 + wz * -r6)
        pm = self._pad_xmat
        return wx, wy, wz, fn, -float(pm[0]), -float(pm[3]), -float(pm[6])

    def wheel_loads(self) -> np.ndarray:
        """Normal contact force on each wheel (fl, fr, rl, rr) [N]."""
        d, m = self.data, self.model
        out = [0.0, 0.0, 0.0, 0.0]
        if d.ncon:
            wheel_of = self._wheel_of_geom
            ground = self.ground_geom
            con = d.contact
            # a frictionless (condim 1) contact's normal force is its one constraint force, as
            # mj_contactForce reads it under the pyramidal cone; any other contact asks mj_contactForce
            direct = self._cone_pyramidal
            efc = d.efc_force
            rows = zip(
                con.geom1.tolist(),
                con.geom2.tolist(),
                con.dim.tolist(),
                con.efc_address.tolist(),
                strict=True,
            )
            for i, (g1, g2, dim, adr) in enumerate(rows):
                w = wheel_of.get(g1 if g2 == ground else g2)
                if w is None:
                    continue
                if direct and dim == 1:
                    out[w] += float(efc[adr]) if adr >= 0 else 0.0
                else:
                    f6 = np.zeros(6)
                    mujoco.mj_contactForce(m, d, i, f6)
                    out[w] += float(f6[0])
        return np.array(out)

    def com(self) -> np.ndarray:
        """Whole-robot centre of mass (site frame) [m]."""
        return self.data.subtree_com[self.body["base"]].copy()

    def total_mass(self) -> float:
        """Whole-robot mass [kg]."""
        return float(self.model.body_subtreemass[self.body["base"]])

    def warnings(self) -> dict[str, int]:
        """MuJoCo warning counters that fired (name -> count)."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number > 0:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out
