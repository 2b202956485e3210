r"""Pinocchio model of the rover: differential-drive base and RRP boom.

Kinematic tree (every placement in the parent joint frame):

* ``base_planar``: planar joint (``x``, ``y``, heading ``θ``) on flat ground,
  body ``base`` with ``robot.mass`` at ``robot.com``;
* ``boom_yaw``: revolute about base ``z`` at ``robot.mount`` (body: massless);
* ``boom_pitch``: revolute about ``-y`` of the yaw frame, so that a positive
  angle is an elevation above the horizontal (a rotation about ``+y`` would
  lower the boom's ``x`` axis); body ``boom``: the deployed boom of mass
  ``linear_density * ext`` with its CoM at ``ext / 2`` along the boom axis
  ``x`` (a slender rod);
* ``boom_ext``: prismatic along the boom axis; body ``tip``: ``tip_mass`` at
  the pad contact point.

Frames ``base``, ``pivot`` (yaw/pitch axes intersection) and ``pad``
(contact point, ``ext`` from the pivot).

Pinocchio's inertias are constants, but the deployed boom's mass grows with
the extension. :class:`RobotModel` rewrites the ``boom`` inertia for the
current extension at every update, and :class:`RobotState` adds the
mass-growth term that ``pinocchio.jacobianCenterOfMass`` cannot see:

.. math::
    \frac{\partial c}{\partial e} = \underbrace{\frac{m_t\,d}{M}}_{\text{Pinocchio}}
        + \underbrace{\frac{\rho\,(p_{pad} - c)}{M}}_{\text{mass growth}}

with ``d`` the boom direction, ``ρ`` the linear density, ``M`` the total mass
(derivation: ``Σ m_i x_i`` gains ``ρ p_pad de`` and ``M`` gains ``ρ de``).

Velocity convention of the whole-body controller: ``q̇ = [v, ω, yaw_rate,
pitch_rate, ext_rate]`` with ``v`` the forward speed and ``ω`` the heading
rate of the base (a differential drive has no sideways velocity). The
Pinocchio velocity is ``[v_x, v_y, ω, ...]`` in the base frame; the selection
``v_x = v, v_y = 0`` maps one to the other.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from control.errors import LunarsweepError
from wbc.params import RobotParams

#: indices of the 5 whole-body velocities inside Pinocchio's ``nv = 6`` velocity.
QDOT_COLUMNS = [0, 2, 3, 4, 5]
#: names of the 5 whole-body velocities, in order.
QDOT_NAMES = ("v", "omega", "yaw_rate", "pitch_rate", "ext_rate")
#: name of each joint of the model, in order.
JOINT_NAMES = ("base_planar", "boom_yaw", "boom_pitch", "boom_ext")
#: the pitch axis in the yaw frame: positive pitch raises the boom.
PITCH_AXIS = np.array([0.0, -1.0, 0.0])


class ModelError(LunarsweepError):
    """The robot model cannot be built or evaluated with the values given."""


def base_inertia(robot: RobotParams) -> pin.Inertia:
    """Rover body inertia: ``robot.mass`` at ``robot.com``, a uniform box of the
    footprint's length and width and twice the CoM height (an assumption; only
    the mass and CoM matter to the statics)."""
    length, width = robot.footprint
    height = max(2.0 * robot.com[2], 1e-3)
    m = robot.mass
    inertia = np.diag(
        [
            m * (width**2 + height**2) / 12.0,
            m * (length**2 + height**2) / 12.0,
            m * (length**2 + width**2) / 12.0,
        ]
    )
    return pin.Inertia(m, np.asarray(robot.com, dtype=float), inertia)


def boom_inertia(robot: RobotParams, ext: float) -> pin.Inertia:
    r"""Deployed boom at extension ``ext`` [m]: mass ``ρ e``, CoM ``e/2`` on the boom
    axis, slender rod ``I = m e² / 12`` about the two axes normal to it."""
    m = robot.linear_density * ext  # [kg]
    i_perp = m * ext**2 / 12.0  # [kg m^2]
    return pin.Inertia(m, np.array([0.5 * ext, 0.0, 0.0]), np.diag([0.0, i_perp, i_perp]))


def tip_inertia(robot: RobotParams) -> pin.Inertia:
    """Wrist, sensor and pad: a point mass ``robot.tip_mass`` at the pad."""
    return pin.Inertia(robot.tip_mass, np.zeros(3), np.zeros((3, 3)))


def build_model(robot: RobotParams, gravity: float, ext: float | None = None) -> pin.Model:
    """The Pinocchio model, its ``boom`` inertia set for extension ``ext``.

    Args:
        robot: robot settings.
        gravity: site gravity [m/s^2] (positive; acts along ``-z``).
        ext: extension the boom inertia is built for [m]; default: the
            lower extension limit (stowed).
    """
    if not (math.isfinite(gravity) and gravity > 0.0):
        raise ModelError(f"gravity must be a positive finite number [m/s^2], got {gravity!r}")
    if ext is None:
        ext = robot.extension_limits[0]
    model = pin.Model()
    model.name = "lunarsweep_rover"
    model.gravity.linear = np.array([0.0, 0.0, -gravity])

    j_base = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "base_planar")
    model.appendBodyToJoint(j_base, base_inertia(robot), pin.SE3.Identity())
    f_base = model.addBodyFrame("base", j_base, pin.SE3.Identity(), 0)

    mount = pin.SE3(np.eye(3), np.asarray(robot.mount, dtype=float))
    j_yaw = model.addJoint(j_base, pin.JointModelRZ(), mount, "boom_yaw")
    model.appendBodyToJoint(j_yaw, pin.Inertia.Zero(), pin.SE3.Identity())
    f_yaw = model.addBodyFrame("boom_yaw_link", j_yaw, pin.SE3.Identity(), f_base)
    model.addFrame(pin.Frame("pivot", j_yaw, f_yaw, pin.SE3.Identity(), pin.FrameType.OP_FRAME))

    j_pitch = model.addJoint(
        j_yaw, pin.JointModelRevoluteUnaligned(*PITCH_AXIS), pin.SE3.Identity(), "boom_pitch"
    )
    model.appendBodyToJoint(j_pitch, boom_inertia(robot, ext), pin.SE3.Identity())
    f_boom = model.addBodyFrame("boom", j_pitch, pin.SE3.Identity(), f_yaw)

    j_ext = model.addJoint(j_pitch, pin.JointModelPX(), pin.SE3.Identity(), "boom_ext")
    model.appendBodyToJoint(j_ext, tip_inertia(robot), pin.SE3.Identity())
    f_tip = model.addBodyFrame("tip", j_ext, pin.SE3.Identity(), f_boom)
    model.addFrame(pin.Frame("pad", j_ext, f_tip, pin.SE3.Identity(), pin.FrameType.OP_FRAME))

    big = 1e6  # [m] the ground is not bounded by the model
    lo = np.array([-big, -big, -1.01, -1.01, *robot.joint_lower])
    hi = np.array([big, big, 1.01, 1.01, *robot.joint_upper])
    model.lowerPositionLimit = lo
    model.upperPositionLimit = hi
    # Planar joint: |v| on both axes bounded by max_speed (the drive has no sideways speed).
    model.velocityLimit = np.array([robot.max_speed, robot.max_speed, robot.max_yaw_rate, *robot.joint_rates])
    model.effortLimit = np.full(model.nv, 1e3)
    return model


def to_pinocchio_q(base_pose: np.ndarray, q_boom: np.ndarray) -> np.ndarray:
    """Pinocchio configuration ``[x, y, cos θ, sin θ, yaw, pitch, ext]`` (nq = 7)."""
    x, y, th = (float(v) for v in base_pose)
    return np.array([x, y, math.cos(th), math.sin(th), float(q_boom[0]), float(q_boom[1]), float(q_boom[2])])


class RobotModel:
    """The Pinocchio model and its data, kept consistent with the extension.

    Args:
        robot: robot settings.
        gravity: site gravity [m/s^2].
    """

    def __init__(self, robot: RobotParams, gravity: float) -> None:
        self.robot = robot
        self.gravity = float(gravity)
        self.model = build_model(robot, gravity)
        self.data = self.model.createData()
        self.joint_id = {name: self.model.getJointId(name) for name in JOINT_NAMES}
        self.frame_id = {name: self.model.getFrameId(name) for name in ("base", "pivot", "pad")}
        self._pad_id = self.frame_id["pad"]
        self._ext_joint = self.joint_id["boom_ext"]
        if not self.model.frames[self._pad_id].placement.isIdentity():
            raise ModelError("the pad frame must sit at the extension joint's origin")
        self._boom_joint = self.joint_id["boom_pitch"]
        self._ext = float("nan")
        # references into the model's boom inertia (the model's vector of inertias never grows)
        self._boom_body = self.model.inertias[self._boom_joint]
        self._boom_lever = self._boom_body.lever
        self._boom_rot = self._boom_body.inertia
        self._q = np.zeros(self.model.nq)

    def set_extension(self, ext: float) -> None:
        """Rewrite the boom body inertia for extension ``ext`` [m] (mass ``ρ e``), in place."""
        if ext != self._ext:
            m = self.robot.linear_density * ext  # [kg]
            self._boom_body.mass = m
            self._boom_lever[0] = 0.5 * ext  # views into the model's inertia
            i_perp = m * ext * ext / 12.0  # [kg m^2]
            self._boom_rot[1, 1] = i_perp
            self._boom_rot[2, 2] = i_perp
            self._ext = ext

    def state(self, base_pose: np.ndarray, q_boom: np.ndarray) -> RobotState:
        """Forward kinematics at ``(base_pose, q_boom)``: a :class:`RobotState`."""
        return RobotState(self, base_pose, q_boom)

    def closed_form_state(
        self, x: float, y: float, th: float, yaw: float, pitch: float, ext: float
    ) -> tuple[RobotState, list[list[float]], list[list[float]]]:
        r"""The :class:`RobotState` at finite floats ``(x, y, θ)``, ``(yaw, pitch, ext)``, in closed form.

        The control tick's kinematics: the same quantities as Pinocchio's (``RobotState(self, ...)``;
        equal to rounding, ``tests/wbc/test_fast_path.py``) from the RRP geometry, without
        Pinocchio's per-call overhead (the model is tiny; Python's overhead is the cost). With
        ``ψ = θ + yaw``, the boom direction ``d = (cos pitch cos ψ, cos pitch sin ψ, sin pitch)``,
        the pivot ``p_0 = b + R_WB mount``, the pad ``p = p_0 + e d`` and
        ``A = ρ e²/2 + m_t e`` (the boom's first moment about the pivot per unit of mass-weighted
        lever): the pad columns are ``[R x̂, ẑ × (p − b), e ∂d/∂ψ, e ∂d/∂pitch, d]``, the CoM
        columns ``[R x̂, ẑ × (c − b), A/M ∂d/∂ψ, A/M ∂d/∂pitch, (ρ (p − c) + m_t d)/M]``
        (mass growth included). Pinocchio's ``data`` is not touched.

        Returns:
            ``(state, tip_rows, com_rows)``: the state and its two Jacobians as lists of 3 rows of 5.
        """
        robot = self.robot
        c, s = math.cos(th), math.sin(th)
        mx, my, mz = robot.mount
        bx, by, bz = robot.com
        psi = th + yaw
        cp, sp = math.cos(psi), math.sin(psi)
        ct, st = math.cos(pitch), math.sin(pitch)
        dx, dy, dz = ct * cp, ct * sp, st
        ox, oy = x + c * mx - s * my, y + s * mx + c * my  # pivot
        px, py, pz = ox + ext * dx, oy + ext * dy, mz + ext * dz  # pad
        rho, mt, mb = robot.linear_density, robot.tip_mass, robot.mass
        m_boom = rho * ext
        mass = mb + m_boom + mt
        hb = 0.5 * ext
        cx = (mb * (x + c * bx - s * by) + m_boom * (ox + hb * dx) + mt * px) / mass
        cy = (mb * (y + s * bx + c * by) + m_boom * (oy + hb * dy) + mt * py) / mass
        cz = (mb * bz + m_boom * (mz + hb * dz) + mt * pz) / mass
        a = (m_boom * hb + mt * ext) / mass  # [m] CoM lever of the boom per unit of d
        sx, sy = -st * cp, -st * sp  # ∂d/∂pitch (x, y); z: ct
        gx, gy, gz = (
            (rho * (px - cx) + mt * dx) / mass,
            (rho * (py - cy) + mt * dy) / mass,
            (rho * (pz - cz) + mt * dz) / mass,
        )
        jt = [
            [c, y - py, -ext * dy, ext * sx, dx],
            [s, px - x, ext * dx, ext * sy, dy],
            [0.0, 0.0, 0.0, ext * ct, dz],
        ]
        jc = [
            [c, y - cy, -a * dy, a * sx, gx],
            [s, cx - x, a * dx, a * sy, gy],
            [0.0, 0.0, 0.0, a * ct, gz],
        ]
        st_ = _ClosedFormState.__new__(_ClosedFormState)
        st_._lists = ((px, py, pz), (cx, cy, cz), jt, jc)
        st_._pad = st_._com = st_._tip = st_._jcom = None
        st_.mass = mass
        st_._rho, st_._mount = rho, robot.mount
        st_.base_pose = (x, y, th)
        st_.q_boom = (yaw, pitch, ext)
        return st_, jt, jc


class RobotState:
    r"""Kinematics computed once at one configuration (read-only afterwards).

    All vectors in the site frame [m]; Jacobians w.r.t. the whole-body
    velocity ``q̇ = [v, ω, yaw_rate, pitch_rate, ext_rate]``.

    Attributes:
        base_pose: ``(x, y, θ)`` [m, m, rad] (tuple).
        q_boom: ``(yaw, pitch, ext)`` [rad, rad, m] (tuple).
        pad: pad contact point (3,).
        pivot: boom pivot (3,).
        com: centre of mass of the whole robot (3,).
        mass: total mass [kg].
        tip_jacobian: ``∂pad/∂q̇`` (3, 5) [m/s per unit of q̇].
        com_jacobian: ``∂com/∂q̇`` (3, 5), mass-growth term included.
        compliance_jacobian: ``J_c = ∂pad/∂(yaw, pitch)`` (3, 2) [m/rad].
        rotation: base heading as a rotation matrix ``R_WB`` (3, 3).
    """

    __slots__ = (
        "base_pose",
        "q_boom",
        "pad",
        "com",
        "mass",
        "tip_jacobian",
        "com_jacobian",
        "_rho",
        "_mount",
    )

    def __init__(self, robot_model: RobotModel, base_pose: np.ndarray, q_boom: np.ndarray) -> None:
        try:
            x, y, th = base_pose
            yaw, pitch, ext = q_boom
            x, y, th, yaw, pitch, ext = float(x), float(y), float(th), float(yaw), float(pitch), float(ext)
        except (TypeError, ValueError) as exc:
            raise ModelError(
                f"base_pose and q_boom must have 3 numbers each, got {base_pose!r}, {q_boom!r}"
            ) from exc
        if not all(map(math.isfinite, (x, y, th, yaw, pitch, ext))):
            raise ModelError(f"non-finite configuration: base_pose={base_pose!r}, q_boom={q_boom!r}")
        rm = robot_model
        rm.set_extension(ext)
        model, data, q = rm.model, rm.data, rm._q
        c, s = math.cos(th), math.sin(th)
        q[0], q[1], q[2], q[3], q[4], q[5], q[6] = x, y, c, s, yaw, pitch, ext
        j_com6 = pin.jacobianCenterOfMass(model, data, q, False)  # also runs FK and the joint Jacobians
        # The pad frame sits at the extension joint's origin (identity placement): use the joint directly.
        j_pad6 = pin.getJointJacobian(model, data, rm._ext_joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        pad = data.oMi[rm._ext_joint].translation.copy()  # Pinocchio returns views into data
        com = data.com[0].copy()
        mass = data.mass[0]
        # q̇ columns [v, ω, yaw, pitch, ext] = Pinocchio's [v_x, ω, ...]: drop column 1 (v_y) by a view.
        j_com6[:, 1] = j_com6[:, 0]
        # Mass growth: d(com)/d(ext) += rho (pad - com) / M.
        rho = rm.robot.linear_density
        j_com6[:, 5] += (rho / mass) * (pad - com)
        j_pad6[:3, 1] = j_pad6[:3, 0]
        pad.flags.writeable = com.flags.writeable = False
        j_com6.flags.writeable = j_pad6.flags.writeable = False  # views taken below inherit read-only
        j_com = j_com6[:, 1:]
        j_tip = j_pad6[:3, 1:]
        self.pad, self.com, self.mass = pad, com, mass
        self.com_jacobian, self.tip_jacobian = j_com, j_tip
        self._rho = rho
        self._mount = rm.robot.mount
        self.base_pose = (x, y, th)
        self.q_boom = (yaw, pitch, ext)

    @property
    def compliance_jacobian(self) -> np.ndarray:
        """``J_c = ∂pad/∂(yaw, pitch)`` (3, 2) [m/rad] (a read-only view of the tip Jacobian)."""
        return self.tip_jacobian[:, 2:4]

    @property
    def pivot(self) -> np.ndarray:
        """Boom pivot in the site frame [m] (3,)."""
        x, y, th = self.base_pose
        mx, my, mz = self._mount
        c, s = math.cos(th), math.sin(th)
        return np.array([x + c * mx - s * my, y + s * mx + c * my, mz])

    @property
    def rotation(self) -> np.ndarray:
        """Base heading as the rotation ``R_WB`` (3, 3)."""
        c, s = math.cos(self.base_pose[2]), math.sin(self.base_pose[2])
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def first_moment(self) -> np.ndarray:
        """``Σ m_i x_i`` [kg m] (3,)."""
        return self.mass * self.com

    def first_moment_jacobian(self) -> np.ndarray:
        """``∂(Σ m_i x_i)/∂q̇`` (3, 5) [kg m per unit of q̇], mass growth included."""
        j = self.mass * self.com_jacobian
        j[:, 4] += self._rho * self.com
        return j


def _read_only(a: list | tuple) -> np.ndarray:
    out = np.array(a)
    out.flags.writeable = False
    return out


class _ClosedFormState(RobotState):
    """A :class:`RobotState` from :meth:`RobotModel.closed_form_state`: its arrays are made on first use
    (a control tick reads a few of them; making a numpy array costs more than computing its values)."""

    __slots__ = ("_lists", "_pad", "_com", "_tip", "_jcom")

    @property
    def pad(self) -> np.ndarray:  # type: ignore[override]
        """Pad contact point (3,) [m]."""
        if self._pad is None:
            self._pad = _read_only(self._lists[0])
        return self._pad

    @property
    def com(self) -> np.ndarray:  # type: ignore[override]
        """Centre of mass of the whole robot (3,) [m]."""
        if self._com is None:
            self._com = _read_only(self._lists[1])
        return self._com

    @property
    def tip_jacobian(self) -> np.ndarray:  # type: ignore[override]
        """``∂pad/∂q̇`` (3, 5)."""
        if self._tip is None:
            self._tip = _read_only(self._lists[2])
        return self._tip

    @property
    def com_jacobian(self) -> np.ndarray:  # type: ignore[override]
        """``∂com/∂q̇`` (3, 5), mass-growth term included."""
        if self._jcom is None:
            self._jcom = _read_only(self._lists[3])
        return self._jcom
