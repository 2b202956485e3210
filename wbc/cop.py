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
    fx, fy, fz = float(force_world[0]), float(force_world[1]), float(force_world[2])
    x, y, th = state.base_pose
    yaw, pitch, ext = state.q_boom
    jt = state.tip_jacobian.tolist()
    jc = state.com_jacobian.tolist()
    rho = robot.linear_density
    r5 = range(5)
    # deflection sensitivity at constant force: rows 2-3 of D0 = I + E kd,
    # kd = (K - H)^-1 [H_psi, H_psi, H_a, h_e]
    if deflected:
        t = boom_torques(th + yaw, pitch, ext, (fx, fy, fz), robot, gravity) if torques is None else torques
        _, _, h_yy, h_yp, h_pp, h_ye, h_pe = t
        a11, a12, a22 = robot.yaw_stiffness - h_yy, -h_yp, robot.pitch_stiffness - h_pp
        det = a11 * a22 - a12 * a12
        i00, i01, i11 = a22 / det, -a12 / det, a11 / det  # (K - H)^-1, symmetric
        h0 = (0.0, h_yy, h_yy, h_yp, h_ye)
        h1 = (0.0, h_yp, h_yp, h_pp, h_pe)
        kd0 = [i00 * h0[j] + i01 * h1[j] for j in r5]
        kd1 = [i01 * h0[j] + i11 * h1[j] for j in r5]
    else:
        i00 = i01 = i11 = 0.0
        kd0 = [0.0] * 5
        kd1 = [0.0] * 5
    # force prediction: df = -k_eq n (n^T J_tip D0) q̇ dt
    k_eq = 0.0
    jf = None
    if contact_normal is not None:
        n0, n1, n2 = float(contact_normal[0]), float(contact_normal[1]), float(contact_normal[2])
        n_j = [n0 * jt[0][j] + n1 * jt[1][j] + n2 * jt[2][j] for j in r5]
        g0, g1 = n_j[2], n_j[3]  # n^T J_c
        if deflected:  # loaded boom: geometric stiffness included, 1/k_x = g (K - H)^-1 g^T
            c_boom = i00 * g0 * g0 + 2.0 * i01 * g0 * g1 + i11 * g1 * g1
        else:  # DESIGN.md's unloaded boom, 1/k_x = g K^-1 g^T
            c_boom = g0 * g0 / robot.yaw_stiffness + g1 * g1 / robot.pitch_stiffness
        c_all = c_boom + 1.0 / robot.pad_stiffness  # [m/N]
        if abs(c_all) < 1e-12:  # at the snap-through point: any motion changes the force without bound
            c_all = 1e-12 if c_all >= 0 else -1e-12
        k_eq = 1.0 / c_all
        row = [n_j[j] + g0 * kd0[j] + g1 * kd1[j] for j in r5]  # n^T J_tip D0
        jf = (-k_eq * n0, -k_eq * n1, -k_eq * n2, row)  # J_f = outer(-k_eq n, row)
        # (K - H)^-1 J_c^T J_f = -k_eq ((K - H)^-1 J_c^T n) row
        u0, u1 = k_eq * (i00 * g0 + i01 * g1), k_eq * (i01 * g0 + i11 * g1)
        kd0 = [kd0[j] - u0 * row[j] for j in r5]
        kd1 = [kd1[j] - u1 * row[j] for j in r5]
    m = state.mass
    cx, cy, cz = state.com.tolist()
    px, py, pz = state.pad.tolist()
    g = gravity
    gm = g * m
    den = gm - fz
    cwx = (gm * cx + pz * fx - px * fz) / den
    cwy = (gm * cy + pz * fy - py * fz) / den
    c, sn = math.cos(th), math.sin(th)
    # d(c_W)/dq̇ * den = g dS_xy + f_xy dp_z - f_z dp_xy + p_z df_xy - p_xy df_z - c_W (g rho de - df_z),
    # the geometric part chained with the deflection (Z D = Z + Z[:, 2:4] kd), the force part not.
    jsx, jsy, _ = jc
    jpx, jpy, jpz = jt
    x2 = gm * jsx[2] + fx * jpz[2] - fz * jpx[2]
    x3 = gm * jsx[3] + fx * jpz[3] - fz * jpx[3]
    y2 = gm * jsy[2] + fy * jpz[2] - fz * jpy[2]
    y3 = gm * jsy[3] + fy * jpz[3] - fz * jpy[3]
    if jf is None:
        ax = ay = 0.0
        row = (0.0, 0.0, 0.0, 0.0, 0.0)
    else:
        ax = -k_eq * (pz * n0 + (cwx - px) * n2)  # p_z df_x - (p_x - c_Wx) df_z per unit of row
        ay = -k_eq * (pz * n1 + (cwy - py) * n2)
    a, b = c / den, sn / den  # R^T / den
    jbx, jby = [], []
    for j in r5:
        zx = gm * jsx[j] + fx * jpz[j] - fz * jpx[j] + x2 * kd0[j] + x3 * kd1[j] + ax * row[j]
        zy = gm * jsy[j] + fy * jpz[j] - fz * jpy[j] + y2 * kd0[j] + y3 * kd1[j] + ay * row[j]
        jbx.append(a * zx + b * zy)
        jby.append(a * zy - b * zx)
    # mass growth of S and of the denominator (ext column)
    mx, my = g * rho * (cx - cwx), g * rho * (cy - cwy)
    jbx[4] += a * mx + b * my
    jby[4] += a * my - b * mx
    dx, dy = cwx - x, cwy - y
    cbx, cby = c * dx + sn * dy, -sn * dx + c * dy
    jbx[0] -= 1.0  # the base moves forward under the CoP
    jbx[1] += cby  # the heading rate turns the base frame
    jby[1] -= cbx
    return CopLinearisation((cbx, cby), (jbx, jby), jf, (kd0, kd1), den, k_eq)
