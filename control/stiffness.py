r"""Task-space normal stiffness of the compliant boom in series with the pad.

The lumped joint compliances ``K_c = diag(k_yaw, k_pitch)`` [N·m/rad] map to
the tip through the Jacobian ``J_c`` (3×2) of the tip position with respect to
those two joints. A force ``F`` along the face normal ``n`` deflects the
joints by ``K_c⁻¹ J_cᵀ n F`` and the tip, along ``n``, by

.. math::
    \frac{1}{k_x} = n^\top J_c K_c^{-1} J_c^\top n ,
    \qquad
    k_{eq} = \left(\frac{1}{k_x} + \frac{1}{k_{ee}}\right)^{-1}.

In the paper's planar RP case (pitch ``θ₁``, extension ``d₂``, wall normal
``−x̂``) this is ``k_x = k_θ / (d₂² sin²θ₁)``. When ``nᵀ J_c ≈ 0`` (the boom
points straight into the face) the boom is infinitely stiff along ``n`` and
``k_eq = k_ee``: the formula is evaluated as a compliance sum, so this needs
no special case and never divides by zero. A joint stiffness of ``inf`` means
that joint is rigid.
"""

from __future__ import annotations

import numpy as np

from control.errors import ControlError


def _positive(name: str, value: np.ndarray | float, allow_inf: bool) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    bad = np.isnan(arr) | (arr <= 0)
    if not allow_inf:
        bad |= np.isinf(arr)
    if np.any(bad):
        want = "> 0 (inf = rigid)" if allow_inf else "finite and > 0"
        raise ControlError(f"{name} must be {want}, got {value!r}")
    return arr


def _check_jc(J_c: np.ndarray) -> np.ndarray:
    J = np.asarray(J_c, dtype=float)
    if J.shape[-2:] != (3, 2):
        raise ControlError(f"J_c must have shape (..., 3, 2) (tip xyz w.r.t. yaw, pitch), got {J.shape}")
    if not np.all(np.isfinite(J)):
        raise ControlError("J_c contains NaN or infinite entries")
    return J


def _unit_normal(normal: np.ndarray) -> np.ndarray:
    n = np.asarray(normal, dtype=float)
    if n.shape[-1:] != (3,):
        raise ControlError(f"normal must have shape (..., 3), got {n.shape}")
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm < 1e-12):
        raise ControlError(f"normal must be a finite non-zero vector, got {normal!r}")
    return n / norm


def _inverse_stiffness(k_yaw: float, k_pitch: float) -> np.ndarray:
    """``[1/k_yaw, 1/k_pitch]`` [rad/(N·m)] (``inf`` = rigid: 0), shape ``(..., 2)``."""
    c_yaw = 1.0 / _positive("k_yaw", k_yaw, allow_inf=True)  # [rad/(N·m)]
    c_pitch = 1.0 / _positive("k_pitch", k_pitch, allow_inf=True)
    return np.stack(np.broadcast_arrays(c_yaw, c_pitch), axis=-1)


def _normal_compliance(J: np.ndarray, inv_k: np.ndarray, n: np.ndarray) -> np.ndarray:
    g = np.einsum("...i,...ij->...j", n, J)  # nᵀ J_c, shape (..., 2) [m/rad]
    return np.sum(g * g * inv_k, axis=-1)


def tip_compliance(J_c: np.ndarray, k_yaw: float, k_pitch: float, normal: np.ndarray) -> np.ndarray:
    r"""Boom compliance along the face normal, ``nᵀ J_c K_c⁻¹ J_cᵀ n`` [m/N].

    Args:
        J_c: tip position Jacobian w.r.t. (yaw, pitch), shape ``(..., 3, 2)`` [m/rad].
        k_yaw: lumped yaw stiffness [N·m/rad] (``inf`` = rigid).
        k_pitch: lumped pitch stiffness [N·m/rad] (``inf`` = rigid).
        normal: face normal, shape ``(..., 3)``; normalised here (its sign does not matter).

    Returns:
        ``1/k_x`` [m/N], shape ``(...)``; 0 when the boom is rigid along ``n``.
    """
    J = _check_jc(J_c)
    n = _unit_normal(normal)
    return _normal_compliance(J, _inverse_stiffness(k_yaw, k_pitch), n)


def task_stiffness(
    J_c: np.ndarray, k_yaw: float, k_pitch: float, normal: np.ndarray, k_pad: float
) -> np.ndarray | float:
    r"""Equivalent normal stiffness ``k_eq`` of boom and pad in series [N/m].

    Args:
        J_c: tip position Jacobian w.r.t. (yaw, pitch), shape ``(..., 3, 2)`` [m/rad].
        k_yaw: lumped yaw stiffness [N·m/rad] (``inf`` = rigid).
        k_pitch: lumped pitch stiffness [N·m/rad] (``inf`` = rigid).
        normal: face normal ``(..., 3)`` (normalised here).
        k_pad: pad contact stiffness ``k_ee`` [N/m], finite and > 0.

    Returns:
        ``k_eq = (1/k_x + 1/k_ee)⁻¹`` [N/m]; a float for a single configuration.
        Equals ``k_pad`` when ``nᵀ J_c = 0``.
    """
    c = tip_compliance(J_c, k_yaw, k_pitch, normal)
    k = 1.0 / (c + 1.0 / _positive("k_pad", k_pad, allow_inf=False))
    return float(k) if np.ndim(k) == 0 else k


class NormalStiffness:
    """:func:`task_stiffness` of one face normal and fixed stiffnesses, as a function of ``J_c`` alone:
    the arguments are checked and the normal normalised once (the mission runner refreshes ``k_eq`` at
    10 Hz along a stroke); each call makes the same operations as :func:`task_stiffness`.

    Args: those of :func:`task_stiffness` but ``J_c``.
    """

    def __init__(self, k_yaw: float, k_pitch: float, normal: np.ndarray, k_pad: float) -> None:
        self._n = _unit_normal(normal)
        self._inv_k = _inverse_stiffness(k_yaw, k_pitch)
        self._inv_pad = 1.0 / _positive("k_pad", k_pad, allow_inf=False)

    def __call__(self, J_c: np.ndarray) -> np.ndarray | float:
        """``k_eq`` [N/m] at the tip Jacobian ``J_c`` (..., 3, 2); a float for a single configuration."""
        k = 1.0 / (_normal_compliance(_check_jc(J_c), self._inv_k, self._n) + self._inv_pad)
        return float(k) if np.ndim(k) == 0 else k


def rrp_tip_jacobian(
    yaw: np.ndarray | float, pitch: np.ndarray | float, extension: np.ndarray | float
) -> np.ndarray:
    r"""Jacobian of the RRP tip w.r.t. boom yaw and pitch, in the site frame [m/rad].

    For the tip ``p = p_pivot + e (cos θ cos ψ, cos θ sin ψ, sin θ)``
    (``ψ`` the boom heading in the site frame = base yaw + joint yaw, ``θ``
    the elevation, ``e`` the extension), columns ``∂p/∂ψ`` and ``∂p/∂θ``.
    A convenience for callers without a Pinocchio model; the whole-body
    controller may pass its own Jacobian to :func:`task_stiffness` instead.

    Args:
        yaw: boom heading ψ in the site frame [rad].
        pitch: elevation θ [rad].
        extension: pivot-to-pad distance e [m].

    Returns:
        shape ``(..., 3, 2)`` [m/rad].
    """
    psi, th, e = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (yaw, pitch, extension)))
    cp, sp, ct, st = np.cos(psi), np.sin(psi), np.cos(th), np.sin(th)
    d_yaw = np.stack([-e * ct * sp, e * ct * cp, np.zeros_like(e)], axis=-1)
    d_pitch = np.stack([-e * st * cp, -e * st * sp, e * ct], axis=-1)
    return np.stack([d_yaw, d_pitch], axis=-1)


def task_compliance(J_c: np.ndarray, k_yaw: float, k_pitch: float, R_WT: np.ndarray) -> np.ndarray:
    r"""Boom compliance matrix in a task frame, ``R_WTᵀ J_c K_c⁻¹ J_cᵀ R_WT`` [m/N], shape ``(..., 3, 3)``.

    Rows and columns follow the columns of ``R_WT`` (``(t, l, n)`` for
    ``TaskFrame.R_WT``). The ``(n, n)`` entry is :func:`tip_compliance`; the ``(n, t)``
    entry says how much a tangential pad force (friction, stiction at the start
    of a sweep) deflects the tip along the normal, i.e. how friction shows up
    as a normal force error.

    Args:
        J_c: tip position Jacobian w.r.t. (yaw, pitch), shape ``(..., 3, 2)`` [m/rad].
        k_yaw: lumped yaw stiffness [N·m/rad] (``inf`` = rigid).
        k_pitch: lumped pitch stiffness [N·m/rad] (``inf`` = rigid).
        R_WT: rotation task → site (columns are the task axes), e.g. ``TaskFrame.R_WT``.
    """
    J = np.asarray(J_c, dtype=float)
    if J.shape[-2:] != (3, 2):
        raise ControlError(f"J_c must have shape (..., 3, 2), got {J.shape}")
    R = np.asarray(R_WT, dtype=float)
    if R.shape[-2:] != (3, 3):
        raise ControlError(f"R_WT must have shape (..., 3, 3), got {R.shape}")
    return _task_compliance(J, _inverse_stiffness(k_yaw, k_pitch), R)


def _task_compliance(J: np.ndarray, inv_k: np.ndarray, R: np.ndarray) -> np.ndarray:
    G = np.einsum("...ji,...jk->...ik", R, J)  # task-frame Jacobian (..., 3, 2)
    return np.einsum("...ik,...k,...jk->...ij", G, inv_k, G)
