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
  ``k_eq`` the task-space stiffness of boom and pad in series (DESIGN.md);
  applied only when a contact normal is given.

The result is ``c_B(q̇) ≈ c_B0 + dt · J_cop q̇``. The base's forward speed
moves everything together (no change in ``c_B`` except through the force);
its heading rate rotates the world-fixed force relative to the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc.deflection import boom_torques
from wbc.model import RobotState
from wbc.params import RobotParams


@dataclass(frozen=True)
class CopLinearisation:
    """The linearised centre of pressure at one tick.

    Attributes:
        cop: ``c_B`` now, base frame [m] (2,).
        jacobian: ``∂c_B/∂q̇`` (2, 5) [m per unit of q̇ · s]: ``c_B(t + dt) ≈ cop + dt · jacobian @ q̇``.
        force_jacobian: ``∂f/∂q̇`` (3, 5) [N per unit of q̇ · s] (zeros without a contact normal).
        deflection_jacobian: ``∂a/∂q̇`` (5, 5): actual-configuration rates from the commanded ones.
        denominator: ``g M − f_z`` [N]; ``<= 0`` means the force lifts the rover.
        k_eq: task-space normal stiffness used for the force prediction [N/m] (0 without contact normal).
    """

    cop: np.ndarray
    jacobian: np.ndarray
    force_jacobian: np.ndarray
    deflection_jacobian: np.ndarray
    denominator: float
    k_eq: float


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
    """
    f = force_world
    x, y, th = state.base_pose
    yaw, pitch, ext = state.q_boom
    j_tip = state.tip_jacobian
    # --- deflection sensitivity at constant force: D0 = I + E (K - H)^-1 [H_psi, H_psi, H_a, h_e] ---
    d0 = np.eye(5)
    kinv = None
    if deflected:
        _, _, h_yy, h_yp, h_pp, h_ye, h_pe = boom_torques(th + yaw, pitch, ext, f, robot, gravity)
        a11, a12, a22 = robot.yaw_stiffness - h_yy, -h_yp, robot.pitch_stiffness - h_pp
        det = a11 * a22 - a12 * a12
        kinv = np.array([[a22, -a12], [-a12, a11]]) / det  # (K - H)^-1
        hmat = np.array([[0.0, h_yy, h_yy, h_yp, h_ye], [0.0, h_yp, h_yp, h_pp, h_pe]])
        d0[2:4] += kinv @ hmat
    # --- force prediction ---
    jf = np.zeros((3, 5))
    k_eq = 0.0
    if contact_normal is not None:
        n = contact_normal
        k_eq = normal_stiffness(state.compliance_jacobian, n, robot)
        jf = np.outer(-k_eq * n, n @ (j_tip @ d0))
    dmat = d0
    if deflected and contact_normal is not None:
        dmat = d0.copy()
        dmat[2:4] += kinv @ (state.compliance_jacobian.T @ jf)
    # --- centre of pressure and its Jacobian (site frame, then base frame) ---
    m = state.mass
    s = m * state.com
    j_s = state.first_moment_jacobian() @ dmat
    p = state.pad
    j_p = j_tip @ dmat
    den = gravity * m - f[2]
    num = gravity * s[:2] + p[2] * f[:2] - p[:2] * f[2]
    c_w = num / den
    j_num = (
        gravity * j_s[:2] + np.outer(f[:2], j_p[2]) + p[2] * jf[:2] - j_p[:2] * f[2] - np.outer(p[:2], jf[2])
    )
    j_den = -jf[2]
    j_den[4] += gravity * robot.linear_density
    j_cw = (j_num - np.outer(c_w, j_den)) / den
    c, sn = math.cos(th), math.sin(th)
    rt = np.array([[c, sn], [-sn, c]])
    c_b = rt @ (c_w - (x, y))
    j_cb = rt @ j_cw
    j_cb[0, 0] -= 1.0  # the base moves forward under the CoP
    j_cb[0, 1] += c_b[1]  # the heading rate turns the base frame
    j_cb[1, 1] -= c_b[0]
    return CopLinearisation(c_b, j_cb, jf, dmat, float(den), float(k_eq))
