r"""Centre of pressure of the deflected robot, linearised in the whole-body velocity.

The encoders read the servo angles ``q_s``; the boom sits at ``a = q_s + δ``
(:mod:`wbc.deflection`). At the actual configuration, Pinocchio gives the
first moment ``S = Σ m_i x_i`` (its Jacobian with the mass-growth term, see
:mod:`wbc.model`), the pad point ``p`` and the tip Jacobian. With the force
``f`` of the face on the pad (site frame) and ``M`` the total mass, the
centre of pressure on flat ground (site frame) is

.. math::
    c_W = \frac{g S_{xy} + p_z f_{xy} - p_{xy} f_z}{g M - f_z},\qquad
    c_B = R_{WB}^\top (c_W - b_{xy})

(the spec's formula of ``spec/plan.md``, in any horizontal frame). Over one
control tick ``dt`` the velocity ``q̇ = [v, ω, yaw_rate, pitch_rate,
ext_rate]`` changes

* the servo configuration (and through it the deflection: implicit function
  theorem on ``K_c δ = τ(q_s + δ, f)``, so ``dδ = (K_c − H)⁻¹ (H dq_s +
  h_e de + J_cᵀ df)`` with ``H = ∂τ/∂a``);
* the contact force: moving the servo-side tip into the face (``-n``) by
  ``dx`` raises it by ``k_eq`` per metre, ``df = -k_eq n nᵀ dx`` with
  ``k_eq`` the task-space stiffness of boom and pad in series,
  ``1/k_eq = g (K_c − H)⁻¹ gᵀ + 1/k_ee`` with ``g = nᵀ J_c``: DESIGN.md's
  formula with the loaded boom's geometric stiffness ``H`` (exactly the
  first-order response of the statics with the face as a spring; a long boom
  pushed hard softens, and past the peak load ``k_eq < 0``: pushing further
  *lowers* the force while the boom folds). Applied only when a contact
  normal is given.

The result is ``c_B(q̇) ≈ c_B0 + dt · J_cop q̇``. The base's forward speed
moves everything together (no change in ``c_B`` except through the force);
its heading rate rotates the world-fixed force relative to the robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from wbc.deflection import boom_torques
from wbc.model import RobotState
from wbc.params import RobotParams


class CopLinearisation:
    """The linearised centre of pressure at one tick.

    Attributes:
        cop: ``c_B`` now, base frame [m] ``(c_x, c_y)``.
        jacobian: ``∂c_B/∂q̇`` (2, 5) [m per unit of q̇ · s]: ``c_B(t + dt) ≈ cop + dt · jacobian @ q̇``.
        force_jacobian: ``∂f/∂q̇`` (3, 5) [N per unit of q̇ · s] (zeros without a contact normal).
        kd: rows 2-3 of the deflection Jacobian minus the identity (2, 5).
        denominator: ``g M − f_z`` [N]; ``<= 0`` means the force lifts the rover.
        k_eq: task-space normal stiffness used for the force prediction [N/m] (0 without contact normal).
    """

    __slots__ = ("cop", "rows", "_jf", "_kd", "denominator", "k_eq", "_jac")

    def __init__(self, cop, rows, jf, kd, denominator: float, k_eq: float) -> None:
        self.cop, self.rows, self._jf, self._kd = cop, rows, jf, kd  # rows: the Jacobian as two lists
        self.denominator, self.k_eq = denominator, k_eq
        self._jac = None

    @property
    def jacobian(self) -> np.ndarray:
        """``∂c_B/∂q̇`` (2, 5)."""
        if self._jac is None:
            self._jac = np.array(self.rows)
        return self._jac

    @property
    def force_jacobian(self) -> np.ndarray:
        """``∂f/∂q̇`` (3, 5) [N per unit of q̇ · s] (zeros without a contact normal)."""
        if self._jf is None:
            return np.zeros((3, 5))
        k0, k1, k2, row = self._jf
        return np.outer([k0, k1, k2], row)

    @property
    def kd(self) -> np.ndarray:
        """Rows 2-3 of the deflection Jacobian minus the identity (2, 5)."""
        return np.array(self._kd)

    @property
    def deflection_jacobian(self) -> np.ndarray:
        """``∂a/∂q̇`` (5, 5): actual-configuration rates from the commanded ones."""
        d = np.eye(5)
        d[2:4] += self.kd
        return d


def normal_stiffness(compliance_jacobian: np.ndarray, normal: np.ndarray, robot: RobotParams) -> float:
    """``k_eq = (nᵀ J_c K_c⁻¹ J_cᵀ n + 1/k_ee)⁻¹`` [N/m] (DESIGN.md, task-space stiffness)."""
    g = normal @ compliance_jacobian  # [m/rad] (2,)
    c = g[0] * g[0] / robot.yaw_stiffness + g[1] * g[1] / robot.pitch_stiffness + 1.0 / robot.pad_stiffness
    return 1.0 / c


def linearise_cop(
    state: RobotState,
    force_world: np.ndarray,
    robot: RobotParams,
    gravity: float,
    contact_normal: np.ndarray | None = None,
    deflected: bool = True,
    torques: tuple[float, ...] | None = None,
) -> CopLinearisation:
    """Linearise the centre of pressure at the actual (deflected) configuration ``state``.

    Args:
        state: kinematics at the actual boom angles (servo + deflection).
        force_world: measured force of the face on the pad, site frame [N] (3,).
        robot: robot settings.
        gravity: [m/s^2].
        contact_normal: the face's outward normal (site frame, unit); enables
            the force prediction. ``None``: the force is held constant.
        deflected: include the deflection sensitivity (``False`` = a rigid
            boom, the baseline the compliant model is compared with).
        torques: :func:`wbc.deflection.boom_torques` at ``state`` if already
            computed (saves its evaluation).
    """
    # Plain floats: on a 2x5 result, numpy's per-call overhead costs more than the arithmetic.
    return linearise_rows(
        state.base_pose,
        state.q_boom,
        state.mass,
        state.com.tolist(),
        state.pad.tolist(),
        state.tip_jacobian.tolist(),
        state.com_jacobian.tolist(),
        (float(force_world[0]), float(force_world[1]), float(force_world[2])),
        robot,
        gravity,
        contact_normal,
        deflected,
        torques,
    )


def linearise_rows(
    base_pose: tuple[float, float, float],
    q_boom: tuple[float, float, float],
    mass: float,
    com: Sequence[float],
    pad: Sequence[float],
    jt: Sequence[Sequence[float]],
    jc: Sequence[Sequence[float]],
    force: tuple[float, float, float],
    robot: RobotParams,
    gravity: float,
    contact_normal: np.ndarray | Sequence[float] | None = None,
    deflected: bool = True,
    torques: tuple[float, ...] | None = None,
) -> CopLinearisation:
    """:func:`linearise_cop` from plain floats: the state's mass [kg], CoM and pad [m] (3 each), its tip
    and CoM Jacobians as 3 rows of 5, the force [N] (3 floats). The control tick's entry point (its
    kinematics are plain floats already, :meth:`wbc.model.RobotModel.closed_form_state`)."""
    fx, fy, fz = force
    x, y, th = base_pose
    yaw, pitch, ext = q_boom
    rho = robot.linear_density
    # Unrolled over the 5 columns of q̇ = [v, ω, yaw, pitch, ext]: loops and comprehensions cost more
    # than the arithmetic at this size. Column 0 (the forward speed) moves no joint.
    (tx0, tx1, tx2, tx3, tx4), (ty0, ty1, ty2, ty3, ty4), (tz0, tz1, tz2, tz3, tz4) = jt
    (sx0, sx1, sx2, sx3, sx4), (sy0, sy1, sy2, sy3, sy4), _ = jc
    # deflection sensitivity at constant force: rows 2-3 of D0 = I + E kd,
    # kd = (K - H)^-1 [H_psi, H_psi, H_a, h_e]
    if deflected:
        t = boom_torques(th + yaw, pitch, ext, force, robot, gravity) if torques is None else torques
        _, _, h_yy, h_yp, h_pp, h_ye, h_pe = t
        a11, a12, a22 = robot.yaw_stiffness - h_yy, -h_yp, robot.pitch_stiffness - h_pp
        det = a11 * a22 - a12 * a12
        i00, i01, i11 = a22 / det, -a12 / det, a11 / det  # (K - H)^-1, symmetric
        a1 = b1 = i00 * h_yy + i01 * h_yp
        a3, a4 = i00 * h_yp + i01 * h_pp, i00 * h_ye + i01 * h_pe
        c1 = d1 = i01 * h_yy + i11 * h_yp
        c3, c4 = i01 * h_yp + i11 * h_pp, i01 * h_ye + i11 * h_pe
    else:
        i00 = i01 = i11 = 0.0
        a1 = b1 = a3 = a4 = c1 = d1 = c3 = c4 = 0.0
    # kd rows: (0, a1, b1, a3, a4) and (0, c1, d1, c3, c4); (a1, b1) and (c1, d1) part when a force
    # prediction is added
    a0 = c0 = 0.0
    # force prediction: df = -k_eq n (n^T J_tip D0) q̇ dt
    k_eq = 0.0
    jf = None
    if contact_normal is not None:
        n0, n1, n2 = float(contact_normal[0]), float(contact_normal[1]), float(contact_normal[2])
        m0 = n0 * tx0 + n1 * ty0 + n2 * tz0
        m1 = n0 * tx1 + n1 * ty1 + n2 * tz1
        m2 = n0 * tx2 + n1 * ty2 + n2 * tz2
        m3 = n0 * tx3 + n1 * ty3 + n2 * tz3
        m4 = n0 * tx4 + n1 * ty4 + n2 * tz4
        g0, g1 = m2, m3  # n^T J_c
        if deflected:  # loaded boom: geometric stiffness included, 1/k_x = g (K - H)^-1 g^T
            c_boom = i00 * g0 * g0 + 2.0 * i01 * g0 * g1 + i11 * g1 * g1
        else:  # DESIGN.md's unloaded boom, 1/k_x = g K^-1 g^T
            c_boom = g0 * g0 / robot.yaw_stiffness + g1 * g1 / robot.pitch_stiffness
        c_all = c_boom + 1.0 / robot.pad_stiffness  # [m/N]
        if abs(c_all) < 1e-12:  # at the snap-through point: any motion changes the force without bound
            c_all = 1e-12 if c_all >= 0 else -1e-12
        k_eq = 1.0 / c_all
        # n^T J_tip D0
        r0 = m0 + g0 * a0 + g1 * c0
        r1 = m1 + g0 * a1 + g1 * c1
        r2 = m2 + g0 * b1 + g1 * d1
        r3 = m3 + g0 * a3 + g1 * c3
        r4 = m4 + g0 * a4 + g1 * c4
        row = [r0, r1, r2, r3, r4]
        jf = (-k_eq * n0, -k_eq * n1, -k_eq * n2, row)  # J_f = outer(-k_eq n, row)
        # (K - H)^-1 J_c^T J_f = -k_eq ((K - H)^-1 J_c^T n) row
        u0, u1 = k_eq * (i00 * g0 + i01 * g1), k_eq * (i01 * g0 + i11 * g1)
        a0, a1, b1, a3, a4 = a0 - u0 * r0, a1 - u0 * r1, b1 - u0 * r2, a3 - u0 * r3, a4 - u0 * r4
        c0, c1, d1, c3, c4 = c0 - u1 * r0, c1 - u1 * r1, d1 - u1 * r2, c3 - u1 * r3, c4 - u1 * r4
    m = mass
    cx, cy, _ = com
    px, py, pz = pad
    g = gravity
    gm = g * m
    den = gm - fz
    cwx = (gm * cx + pz * fx - px * fz) / den
    cwy = (gm * cy + pz * fy - py * fz) / den
    c, sn = math.cos(th), math.sin(th)
    # d(c_W)/dq̇ * den = g dS_xy + f_xy dp_z - f_z dp_xy + p_z df_xy - p_xy df_z - c_W (g rho de - df_z),
    # the geometric part chained with the deflection (Z D = Z + Z[:, 2:4] kd), the force part not.
    x2 = gm * sx2 + fx * tz2 - fz * tx2
    x3 = gm * sx3 + fx * tz3 - fz * tx3
    y2 = gm * sy2 + fy * tz2 - fz * ty2
    y3 = gm * sy3 + fy * tz3 - fz * ty3
    if jf is None:
        ax = ay = r0 = r1 = r2 = r3 = r4 = 0.0
    else:
        ax = -k_eq * (pz * n0 + (cwx - px) * n2)  # p_z df_x - (p_x - c_Wx) df_z per unit of row
        ay = -k_eq * (pz * n1 + (cwy - py) * n2)
    a, b = c / den, sn / den  # R^T / den
    zx = gm * sx0 + fx * tz0 - fz * tx0 + x2 * a0 + x3 * c0 + ax * r0
    zy = gm * sy0 + fy * tz0 - fz * ty0 + y2 * a0 + y3 * c0 + ay * r0
    bx0, by0 = a * zx + b * zy, a * zy - b * zx
    zx = gm * sx1 + fx * tz1 - fz * tx1 + x2 * a1 + x3 * c1 + ax * r1
    zy = gm * sy1 + fy * tz1 - fz * ty1 + y2 * a1 + y3 * c1 + ay * r1
    bx1, by1 = a * zx + b * zy, a * zy - b * zx
    zx = gm * sx2 + fx * tz2 - fz * tx2 + x2 * b1 + x3 * d1 + ax * r2
    zy = gm * sy2 + fy * tz2 - fz * ty2 + y2 * b1 + y3 * d1 + ay * r2
    bx2, by2 = a * zx + b * zy, a * zy - b * zx
    zx = gm * sx3 + fx * tz3 - fz * tx3 + x2 * a3 + x3 * c3 + ax * r3
    zy = gm * sy3 + fy * tz3 - fz * ty3 + y2 * a3 + y3 * c3 + ay * r3
    bx3, by3 = a * zx + b * zy, a * zy - b * zx
    zx = gm * sx4 + fx * tz4 - fz * tx4 + x2 * a4 + x3 * c4 + ax * r4
    zy = gm * sy4 + fy * tz4 - fz * ty4 + y2 * a4 + y3 * c4 + ay * r4
    bx4, by4 = a * zx + b * zy, a * zy - b * zx
    # mass growth of S and of the denominator (ext column)
    mx, my = g * rho * (cx - cwx), g * rho * (cy - cwy)
    bx4 += a * mx + b * my
    by4 += a * my - b * mx
    dx, dy = cwx - x, cwy - y
    cbx, cby = c * dx + sn * dy, -sn * dx + c * dy
    bx0 -= 1.0  # the base moves forward under the CoP
    bx1 += cby  # the heading rate turns the base frame
    by1 -= cbx
    return CopLinearisation(
        (cbx, cby),
        ([bx0, bx1, bx2, bx3, bx4], [by0, by1, by2, by3, by4]),
        jf,
        ([a0, a1, b1, a3, a4], [c0, c1, d1, c3, c4]),
        den,
        k_eq,
    )
