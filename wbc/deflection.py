r"""Static deflection of the compliant boom under gravity and the contact force.

The boom has a lumped spring in series with each servo: ``K_c = diag(k_yaw,
k_θ)`` [N·m/rad]. The encoders read the servo angles ``q_s``; the boom itself
sits at ``a = q_s + δ`` with the deflection ``δ = (δ_yaw, δ_pitch)`` solving
the statics

.. math::
    K_c\,\delta = \tau(q_s + \delta),\qquad
    \tau(a) = \tau_g(a) + J_c(a)^\top f

where ``τ_g`` is the gravity torque of the spec's mass model (deployed boom
``ρ e`` at ``e/2``, ``tip_mass`` at the pad) and ``J_c = ∂pad/∂(yaw, pitch)``.
With ``ψ = base heading + yaw``, ``θ`` the pitch, ``e`` the extension and
``A = ρ e²/2 + m_t e``:

.. math::
    \tau_\psi = e\cos\theta\,(-\sin\psi f_x + \cos\psi f_y),\qquad
    \tau_\theta = e\,(-\sin\theta(\cos\psi f_x + \sin\psi f_y) + \cos\theta f_z) - g A\cos\theta .

The equation is solved by Newton's method on ``R(δ) = K_c δ − τ(q_s + δ)``
(Jacobian ``K_c − H``, ``H = ∂τ/∂a``), not by the plain fixed point
``δ ← K_c⁻¹ τ``: a push along a long boom makes ``|H| > k`` and the fixed
point diverge although the equilibrium exists. The equilibrium is *stable*
only while ``K_c − H`` is positive definite; past that the boom buckles
(folds over) and :class:`Deflection` says so (``stable = False``). When
Newton from the warm start fails or lands on an unstable branch, the load is
ramped up from zero (continuation), which follows the physical branch. A
deflection beyond :data:`MAX_DEFLECTION` (45°) counts as a collapse: gravity
makes the buckling imperfect, so past the critical load ``≈ k/e`` the
statics still have a stable solution, with the boom folded far down.

The stability margin with the deflected geometry is never reported larger
than the spec's rigid margin (:func:`deflected_margin` takes the smaller of
the two; spec/plan.md requires that), and a boom that buckles or whose
statics do not converge has margin ``-inf``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc.params import RobotParams
from wbc.stability import centre_of_pressure, force_to_base, support_margin

#: Newton stops when ``|R| <= TOL * max(k_yaw, k_pitch)`` [N·m].
TOL = 1e-11
MAX_ITER = 40
MAX_STEP = 0.25  # [rad] per Newton step
CONTINUATION_STEPS = 16
#: beyond this deflection the boom has collapsed (the lumped-spring model no longer describes it) [rad]
MAX_DEFLECTION = math.radians(45.0)
_TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class Deflection:
    """Result of :func:`deflect`.

    Attributes:
        delta: ``(δ_yaw, δ_pitch)`` [rad] (actual minus servo angle).
        converged: Newton reached the tolerance.
        stable: ``K_c − ∂τ/∂a`` is positive definite at the solution (the boom
            does not buckle); meaningful only when ``converged``.
        iterations: Newton iterations used (all stages).
        residual: ``|K_c δ − τ|`` at the returned δ [N·m].
        excessive: ``|δ|`` exceeds :data:`MAX_DEFLECTION` (the boom has collapsed).
    """

    delta: tuple[float, float]
    converged: bool
    stable: bool
    iterations: int
    residual: float
    excessive: bool = False

    @property
    def ok(self) -> bool:
        """Converged to a stable equilibrium within :data:`MAX_DEFLECTION`."""
        return self.converged and self.stable and not self.excessive


def boom_torques(
    psi: float, theta: float, ext: float, f: np.ndarray | tuple, robot: RobotParams, gravity: float
) -> tuple[float, float, float, float, float, float, float]:
    r"""Joint torques of gravity + contact force and their derivatives at the boom angles.

    Args:
        psi: boom heading in the site frame (base heading + yaw) [rad].
        theta: boom elevation [rad].
        ext: extension [m].
        f: force of the face on the pad, site frame [N].

    Returns:
        ``(τ_ψ, τ_θ, H_ψψ, H_ψθ, H_θθ, ∂τ_ψ/∂e, ∂τ_θ/∂e)`` [N·m, N·m/rad, N].
    """
    fx, fy, fz = float(f[0]), float(f[1]), float(f[2])
    cp, sp = math.cos(psi), math.sin(psi)
    ct, st = math.cos(theta), math.sin(theta)
    rho, mt = robot.linear_density, robot.tip_mass
    a = rho * ext * ext * 0.5 + mt * ext  # [kg m]
    lat = -sp * fx + cp * fy  # force component along the horizontal normal to the boom [N]
    rad = cp * fx + sp * fy  # horizontal component along the boom heading [N]
    tau_psi = ext * ct * lat
    tau_th = ext * (-st * rad + ct * fz) - gravity * a * ct
    h_pp = -ext * ct * rad
    h_pt = -ext * st * lat
    h_tt = ext * (-ct * rad - st * fz) + gravity * a * st
    d_psi_e = ct * lat
    d_th_e = -st * rad + ct * fz - gravity * (rho * ext + mt) * ct
    return tau_psi, tau_th, h_pp, h_pt, h_tt, d_psi_e, d_th_e


def _newton(
    psi_s: float,
    th_s: float,
    ext: float,
    f: np.ndarray | tuple,
    robot: RobotParams,
    gravity: float,
    d0: tuple[float, float],
    max_iter: int,
) -> tuple[float, float, bool, int, float, tuple]:
    """Newton on K δ = τ(q_s + δ); returns (δ_yaw, δ_pitch, converged, iterations, residual, torques at δ).

    :func:`boom_torques` inlined (the same arithmetic, in the same order, so the iterates are
    bit-identical to calling it): this runs every control tick.
    """
    ky, kp = robot.yaw_stiffness, robot.pitch_stiffness
    tol = TOL * max(ky, kp)
    fx, fy, fz = float(f[0]), float(f[1]), float(f[2])
    rho, mt = robot.linear_density, robot.tip_mass
    ga = gravity * (rho * ext * ext * 0.5 + mt * ext)  # g A [N m]
    cos, sin, hypot, isfinite = math.cos, math.sin, math.hypot, math.isfinite
    dy, dp = d0
    res = math.inf
    t = ()
    it = 0
    for it in range(max_iter + 1):  # noqa: B007 - `it` is returned
        psi, theta = psi_s + dy, th_s + dp
        cp, sp = cos(psi), sin(psi)
        ct, st = cos(theta), sin(theta)
        lat = -sp * fx + cp * fy
        rad = cp * fx + sp * fy
        e_ct = ext * ct
        t_y = e_ct * lat
        t_p = ext * (-st * rad + ct * fz) - ga * ct
        h_yy = -e_ct * rad
        h_yp = -ext * st * lat
        h_pp = ext * (-ct * rad - st * fz) + ga * st
        r_y, r_p = ky * dy - t_y, kp * dp - t_p
        res = hypot(r_y, r_p)
        if res <= tol:
            d_th_e = -st * rad + ct * fz - gravity * (rho * ext + mt) * ct
            return dy, dp, True, it, res, (t_y, t_p, h_yy, h_yp, h_pp, ct * lat, d_th_e)
        if it == max_iter:
            t = (t_y, t_p, h_yy, h_yp, h_pp, ct * lat, -st * rad + ct * fz - gravity * (rho * ext + mt) * ct)
            break
        a11, a12, a22 = ky - h_yy, -h_yp, kp - h_pp
        det = a11 * a22 - a12 * a12
        if det == 0.0 or not isfinite(det):
            t = (t_y, t_p, h_yy, h_yp, h_pp, ct * lat, -st * rad + ct * fz - gravity * (rho * ext + mt) * ct)
            break
        sy = -(a22 * r_y - a12 * r_p) / det
        sp_ = -(-a12 * r_y + a11 * r_p) / det
        n = hypot(sy, sp_)
        if n > MAX_STEP:
            sy, sp_ = sy * MAX_STEP / n, sp_ * MAX_STEP / n
        dy, dp = dy + sy, dp + sp_
        if not (-_TWO_PI <= dp <= _TWO_PI and -_TWO_PI <= dy <= _TWO_PI):  # also false for NaN
            t = (t_y, t_p, h_yy, h_yp, h_pp, ct * lat, -st * rad + ct * fz - gravity * (rho * ext + mt) * ct)
            break
    return dy, dp, False, it, res, t


def _stable_torques(t: tuple[float, ...], robot: RobotParams) -> bool:
    """:func:`is_stable` from the torques :func:`boom_torques` (or a converged :func:`_newton`) gave."""
    _, _, h_yy, h_yp, h_pp, _, _ = t
    a11, a12, a22 = robot.yaw_stiffness - h_yy, -h_yp, robot.pitch_stiffness - h_pp
    return a11 > 0.0 and a11 * a22 - a12 * a12 > 0.0


def is_stable(
    psi: float, theta: float, ext: float, f: np.ndarray, robot: RobotParams, gravity: float
) -> bool:
    """``K_c − ∂τ/∂a`` positive definite at the actual boom angles (no buckling)."""
    _, _, h_yy, h_yp, h_pp, _, _ = boom_torques(psi, theta, ext, f, robot, gravity)
    a11, a12, a22 = robot.yaw_stiffness - h_yy, -h_yp, robot.pitch_stiffness - h_pp
    return a11 > 0.0 and a11 * a22 - a12 * a12 > 0.0


def deflect(
    base_yaw: float,
    q: np.ndarray,
    force_world: np.ndarray,
    robot: RobotParams,
    gravity: float,
    delta0: tuple[float, float] | None = None,
    max_iter: int = MAX_ITER,
) -> Deflection:
    """Static deflection of the boom at servo angles ``q = [yaw, pitch, ext]``.

    Args:
        base_yaw: base heading [rad].
        q: servo-side boom joints (encoders) [rad, rad, m].
        force_world: force of the face on the pad, site frame [N] (3,).
        robot: robot settings (``yaw_stiffness``, ``pitch_stiffness``).
        gravity: [m/s^2].
        delta0: warm start (e.g. the previous control tick's deflection).
        max_iter: Newton iterations from the warm start before falling
            back to the load continuation.
    """
    psi_s = float(base_yaw) + float(q[0])
    th_s, ext = float(q[1]), float(q[2])
    f = np.asarray(force_world, dtype=float)
    d0 = (0.0, 0.0) if delta0 is None else (float(delta0[0]), float(delta0[1]))
    # (a converged Newton returns the torques at its solution: is_stable's test on them, without
    # evaluating boom_torques again -- the same arithmetic, _newton inlines it)
    dy, dp, ok, it, res, t = _newton(psi_s, th_s, ext, f, robot, gravity, d0, max_iter)
    total = it
    if not (ok and _stable_torques(t, robot)):
        # Continuation: ramp gravity and force up from zero, following the physical branch.
        dy, dp = 0.0, 0.0
        for k in range(1, CONTINUATION_STEPS + 1):
            s = k / CONTINUATION_STEPS  # (the last stage, s = 1, is the full load exactly)
            dy, dp, ok, it, res, t = _newton(psi_s, th_s, ext, s * f, robot, s * gravity, (dy, dp), MAX_ITER)
            total += it
            if not ok:
                break
    stable = ok and _stable_torques(t, robot)
    excessive = max(abs(dy), abs(dp)) > MAX_DEFLECTION
    return Deflection((dy, dp), ok, stable, total, res, excessive)


def deflected_q(q: np.ndarray, d: Deflection) -> np.ndarray:
    """Actual boom joints ``[yaw + δ_yaw, pitch + δ_pitch, ext]``."""
    q = np.asarray(q, dtype=float)
    return np.array([q[0] + d.delta[0], q[1] + d.delta[1], q[2]])


def deflected_margin_force(
    base_yaw: float,
    q: np.ndarray,
    force_world: np.ndarray,
    robot: RobotParams,
    gravity: float,
    conservative: bool = True,
) -> float:
    """Centre-of-pressure margin [m] with the deflected boom, for a given contact force.

    Args:
        base_yaw: base heading [rad].
        q: servo-side boom joints [rad, rad, m].
        force_world: force of the face on the pad, site frame [N].
        conservative: return ``min(deflected, rigid spec margin)`` (spec/plan.md:
            a better model may never report a larger margin than the spec's).
            ``False`` gives the deflected model alone.

    Returns ``-inf`` when the statics do not converge or the boom buckles.
    """
    d = deflect(base_yaw, q, force_world, robot, gravity)
    f_base = force_to_base(np.asarray(force_world, dtype=float), base_yaw)
    if not d.ok:
        return -math.inf
    m_def = float(support_margin(centre_of_pressure(deflected_q(q, d), f_base, robot, gravity), robot))
    if not conservative:
        return m_def
    m_rigid = float(
        support_margin(centre_of_pressure(np.asarray(q, dtype=float), f_base, robot, gravity), robot)
    )
    return min(m_def, m_rigid)


def deflected_margin(
    base_yaw: float,
    q: np.ndarray,
    normal_world: np.ndarray,
    force: float,
    robot: RobotParams,
    gravity: float,
    conservative: bool = True,
) -> float:
    """Like :func:`wbc.stability.stability_margin` (the face pushes ``force * n``), deflected boom.

    Never larger than the spec margin when ``conservative`` (the default).
    """
    f = float(force) * np.asarray(normal_world, dtype=float)
    return deflected_margin_force(base_yaw, q, f, robot, gravity, conservative)


def tipping_force(
    base_yaw: float,
    q: np.ndarray,
    direction_world: np.ndarray,
    robot: RobotParams,
    gravity: float,
    deflected: bool = True,
    margin: float = 0.0,
    f_max: float = 500.0,
) -> float:
    """Smallest force magnitude [N] along ``direction_world`` at which the margin drops to ``margin``.

    With ``deflected`` the boom deflection is included (buckling also counts as
    tipping: the margin is ``-inf`` then). Found by a scan then bisection;
    ``inf`` when not reached below ``f_max``.
    """
    u = np.asarray(direction_world, dtype=float)

    def m_of(F: float) -> float:
        if deflected:
            return deflected_margin_force(base_yaw, q, F * u, robot, gravity, conservative=False)
        f_base = force_to_base(F * u, base_yaw)
        return float(
            support_margin(centre_of_pressure(np.asarray(q, dtype=float), f_base, robot, gravity), robot)
        )

    if m_of(0.0) <= margin:
        return 0.0
    lo, step = 0.0, 0.5
    hi = math.inf
    F = step
    while F <= f_max:
        if m_of(F) <= margin:
            hi = F
            break
        lo = F
        F += step
    if not math.isfinite(hi):
        return math.inf
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if m_of(mid) <= margin:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)
