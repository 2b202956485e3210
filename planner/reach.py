r"""Reachability stage: can the pad hold a face point from a base pose?

A point ``p`` on a face with outward normal ``n`` is reachable from base
pose ``(x, y, yaw)`` when the closed-form RRP inverse kinematics
(:func:`wbc.kinematics.inverse`) gives joints inside the limits, the boom
axis is within ``wrist_alignment`` of the inward normal ``-n``
(:func:`wbc.kinematics.alignment_angle`), and the spec's centre-of-pressure
margin (:func:`wbc.stability.stability_margin`) with the face pushing
``force · n`` on the pad is at least ``robot.stability_margin``. The planner
also asks for the same margin with no contact force (the boom's own weight,
during approach and lift-off), which the spec does not require but the
mission needs.

The plan's joints are those of the pad point (the boom as it actually sits);
the servos sit off them by the lumped compliances' static deflection under
the boom's weight and the contact force (``servo = q - τ/k``). A point also
needs the servo configuration that presses on it inside the joint limits, or
the mission could not execute it (:data:`SERVO`); the spec does not ask for
this, the simulated missions do.

Every check keeps a small safety distance :data:`SAFETY` inside its bound so
that numbers rounded for the plan file still satisfy the bound.

:meth:`ReachModel.check` returns a bit mask per point (0 = reachable); the
bits name the violated constraint so that the planner can explain what it
could not cover. The clearance bits (:data:`BOOM`, :data:`PAD`, :data:`ACCESS`)
belong to the same mask; the clearance stage sets them. Later stages may add
bits of their own in the same way.
"""

from __future__ import annotations

import numpy as np

from control.envelope import ForceEnvelope
from control.errors import ControlError
from wbc.kinematics import alignment_angle, inverse
from wbc.params import RobotParams
from wbc.stability import stability_margin

#: safety distance kept inside every bound (rad for angles, m for lengths)
SAFETY = 1e-5

EXT_MAX = 1  #: farther than the maximum extension
EXT_MIN = 2  #: closer than the minimum extension
PITCH_MAX = 4  #: above the upper pitch limit
PITCH_MIN = 8  #: below the lower pitch limit
YAW = 16  #: outside the boom yaw limits
ALIGN = 32  #: boom axis too far from the face's inward normal
STABILITY = 64  #: stability margin too small at the mission force
STABILITY_FREE = 128  #: stability margin too small with no contact force
SERVO = 256  #: the servos holding the deflected boom on the point (pressing) would leave the limits
FORCE = 4096  #: force control not proven there (control.envelope, the map measured for this robot)

#: clearance bits (``spec/plan.md``: a clear stroke), set by the planner's clearance stage
#: (:mod:`planner.strokeclear`, :mod:`planner.uncovered`), not by :meth:`ReachModel.check`
BOOM = 512  #: the boom would pass through (or within the clearance of) a solid
PAD = 1024  #: the pad would touch (or come within the clearance of) a solid other than its face
ACCESS = 2048  #: no clear boom move from stowed to the stroke (the ray move meets a solid)

#: room the servos keep inside the yaw and pitch limits while pressing [rad]: the admittance and the
#: approach move the boom along the face normal, and the controller's limit bounds slow it near a limit
SERVO_RESERVE = 0.05

#: the bits in the order used to explain failures (reach, force; then the clearance bits)
ALL_BITS = (EXT_MAX, EXT_MIN, PITCH_MAX, PITCH_MIN, YAW, ALIGN, STABILITY, STABILITY_FREE, SERVO, FORCE)
CLEAR_BITS = (BOOM, PAD, ACCESS)
#: the stroke directions of control.envelope each stroke axis may produce (a slope stroke runs up or down)
FORCE_DIRECTIONS = {
    "slope": ("up", "down"),
    "horizontal": ("horizontal",),
    None: ("up", "down", "horizontal"),
}


def servo_joints(robot: RobotParams, gravity: float, qyaw, pitch, ext, fx, fy, fz):
    r"""Servo yaw and pitch [rad] that hold the compliant boom at ``(qyaw, pitch, ext)``.

    The lumped springs carry the static torque of the boom's weight and of the
    force ``f`` on the pad (base frame [N]) at the actual configuration, so
    ``servo = q - τ/k`` with

    .. math::
        τ_θ = e\,(-\sin θ\cos ψ f_x - \sin θ \sin ψ f_y + \cos θ f_z)
              - g \cos θ\,(ρ e^2/2 + m_t e),\qquad
        τ_ψ = e \cos θ\,(-\sin ψ f_x + \cos ψ f_y).
    """
    sp, cp = np.sin(pitch), np.cos(pitch)
    sy, cy = np.sin(qyaw), np.cos(qyaw)
    tau_p = ext * (-sp * cy * fx - sp * sy * fy + cp * fz) - gravity * cp * (
        0.5 * robot.linear_density * ext * ext + robot.tip_mass * ext
    )
    tau_y = ext * cp * (-sy * fx + cy * fy)
    return qyaw - tau_y / robot.yaw_stiffness, pitch - tau_p / robot.pitch_stiffness


_ENVELOPE: list = []


def _default_envelope() -> ForceEnvelope | None:
    """The packaged envelope, read once (``None`` when the map file is missing)."""
    if not _ENVELOPE:
        try:
            _ENVELOPE.append(ForceEnvelope.load())
        except ControlError:  # a missing or unreadable map: no envelope (the planner plans as before)
            _ENVELOPE.append(None)
    return _ENVELOPE[0]


class ReachModel:
    """Vectorised point reachability for one robot, gravity and contact force.

    Args:
        robot: robot settings.
        gravity: [m/s^2].
        force: commanded normal contact force [N].
        safety: distance kept inside every bound.
    """

    def __init__(
        self,
        robot: RobotParams,
        gravity: float,
        force: float,
        safety: float = SAFETY,
        envelope: ForceEnvelope | None | str = "default",
        stroke_axis: str | None = None,
    ):
        self.robot = robot
        # the controller's force envelope (control.envelope), where it speaks for this robot and gravity;
        # stroke_axis (the mission's) says which stroke directions a point may be swept in (None: all)
        if isinstance(envelope, str):
            envelope = _default_envelope()
        self.envelope = envelope if envelope is not None and envelope.applies(robot, gravity) else None
        self.force_directions = FORCE_DIRECTIONS[stroke_axis]
        self.gravity = float(gravity)
        self.force = float(force)
        self.safety = float(safety)
        self.lower = np.asarray(robot.joint_lower, dtype=float) + safety
        self.upper = np.asarray(robot.joint_upper, dtype=float) - safety
        self.max_align = robot.wrist_alignment - safety
        self.min_margin = robot.stability_margin + safety

    def joints(self, base: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Boom joints ``[yaw, pitch, ext]`` (..., 3) for pad points, relative to the base."""
        return inverse(base, points, self.robot)

    def margin(
        self, base: np.ndarray, q: np.ndarray, normals: np.ndarray, force: float | None = None
    ) -> np.ndarray:
        """Spec stability margin [m] at ``force`` (default: the mission force)."""
        f = self.force if force is None else float(force)
        return stability_margin(
            np.asarray(base, dtype=float)[..., 2], q, normals, f, self.robot, self.gravity
        )

    def check(self, base: np.ndarray, points: np.ndarray, normals: np.ndarray, with_margin: bool = False):
        """Failure bits per point (0 where reachable), fast path.

        Same result as :meth:`check_reference` (which calls the shared
        :mod:`wbc.kinematics` and :mod:`wbc.stability` functions), with the
        algebra fused: limits on pitch are compared through ``sin``, the
        alignment through ``cos``, and both margins share their terms.

        Args:
            base: base poses ``(..., 3)`` [m, m, rad], broadcast against ``points``.
            points: pad points on faces ``(..., 3)`` [m].
            normals: the faces' outward normals at those points ``(..., 3)``.
            with_margin: also return the margin at the mission force [m]
                (meaningful where the code is 0).

        Returns:
            ``codes`` (int array), and ``margin`` when ``with_margin``.
        """
        r = self.robot
        base = np.asarray(base, dtype=float)
        points = np.asarray(points, dtype=float)
        normals = np.asarray(normals, dtype=float)
        x, y, yaw = base[..., 0], base[..., 1], base[..., 2]
        c, s = np.cos(yaw), np.sin(yaw)
        mx, my, mz = r.mount
        # point relative to the base origin, in the base frame
        dx, dy = points[..., 0] - x, points[..., 1] - y
        bx, by, bz = c * dx + s * dy, -s * dx + c * dy, points[..., 2]
        rx, ry, rz = bx - mx, by - my, bz - mz  # pivot -> point, base frame
        horiz2 = rx * rx + ry * ry
        ext = np.sqrt(horiz2 + rz * rz)
        code = np.where(ext > self.upper[2], EXT_MAX, 0)
        code |= np.where(ext < self.lower[2], EXT_MIN, 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            sin_p = np.where(ext > 0, rz / ext, 0.0)
        code |= np.where(sin_p > np.sin(self.upper[1]), PITCH_MAX, 0)
        code |= np.where(sin_p < np.sin(self.lower[1]), PITCH_MIN, 0)
        qyaw = np.arctan2(ry, rx)
        code |= np.where((qyaw > self.upper[0]) | (qyaw < self.lower[0]), YAW, 0)
        # normal in the base frame
        nx, ny, nz = normals[..., 0], normals[..., 1], normals[..., 2]
        nbx, nby = c * nx + s * ny, -s * nx + c * ny
        with np.errstate(divide="ignore", invalid="ignore"):
            cos_a = np.where(ext > 0, -(rx * nbx + ry * nby + rz * nz) / ext, 1.0)
        code |= np.where(cos_a < np.cos(self.max_align), ALIGN, 0)
        # stability: pad at (bx, by, bz), boom mid-point halfway from the pivot
        rho, mt, m0 = r.linear_density, r.tip_mass, r.mass
        m_boom = rho * ext
        m_all = m0 + m_boom + mt
        cx0, cy0, _ = r.com
        sx = m0 * cx0 + m_boom * 0.5 * (mx + bx) + mt * bx
        sy = m0 * cy0 + m_boom * 0.5 * (my + by) + mt * by
        g = self.gravity
        f = self.force
        fx, fy, fz = f * nbx, f * nby, f * nz
        den = g * m_all - fz
        with np.errstate(divide="ignore", invalid="ignore"):
            cx = (g * sx + bz * fx - bx * fz) / den
            cy = (g * sy + bz * fy - by * fz) / den
        hx, hy = 0.5 * r.wheelbase, 0.5 * r.track
        margin = np.minimum(hx - np.abs(cx), hy - np.abs(cy))
        code |= np.where((den > 0) & (margin >= self.min_margin), 0, STABILITY)
        margin0 = np.minimum(hx - np.abs(sx / m_all), hy - np.abs(sy / m_all))
        code |= np.where(margin0 >= self.min_margin, 0, STABILITY_FREE)
        with np.errstate(divide="ignore", invalid="ignore"):
            pitch = np.arctan2(rz, np.sqrt(horiz2))
            code |= self._servo_bits(qyaw, pitch, ext, fx, fy, fz)
        code |= self._force_bits(ext, pitch, nz)
        code = code.astype(np.int32)
        if with_margin:
            return code, margin
        return code

    def _servo_bits(self, qyaw, pitch, ext, fx, fy, fz):
        """:data:`SERVO` where the servo configuration holding ``(qyaw, pitch, ext)`` leaves the limits."""
        ys, ps = servo_joints(self.robot, self.gravity, qyaw, pitch, ext, fx, fy, fz)
        lo, hi = self.lower[:2] + SERVO_RESERVE, self.upper[:2] - SERVO_RESERVE
        bad = (ys > hi[0]) | (ys < lo[0]) | (ps > hi[1]) | (ps < lo[1])
        bad |= (ext > self.upper[2]) | (ext < self.lower[2])
        return np.where(bad, SERVO, 0)

    def _force_bits(self, ext, pitch, nz):
        """:data:`FORCE` where the envelope does not prove force control for every stroke direction."""
        if self.envelope is None:
            return 0
        tilt = np.arccos(np.clip(nz, -1.0, 1.0))
        ok = np.ones(np.shape(ext), dtype=bool)
        for d in self.force_directions:
            ok &= self.envelope.proven(ext, pitch, tilt, d, self.force)
        return np.where(ok, 0, FORCE)

    def force_text(self, bases: np.ndarray, points: np.ndarray, normals: np.ndarray) -> str:
        """The reason text of :data:`FORCE` for these stances and points: where (median extension and pitch
        of the points it flags), e.g. "force control not proven at 5.1 m and 8 deg pitch"."""
        bases, points = np.asarray(bases, dtype=float), np.asarray(points, dtype=float)
        code = self.check(bases, points, normals)
        q = self.joints(np.broadcast_to(bases, np.broadcast_shapes(bases.shape, points.shape)), points)
        hit = (np.broadcast_to(code, q.shape[:-1]) & FORCE) != 0
        if not hit.any():
            return "force control not proven (control/envelope.py)"
        ext, pitch = np.median(q[..., 2][hit]), np.degrees(np.median(q[..., 1][hit]))
        return f"force control not proven at {ext:.1f} m and {pitch:.0f} deg pitch"

    def check_reference(
        self, base: np.ndarray, points: np.ndarray, normals: np.ndarray, with_margin: bool = False
    ):
        """Failure bits per point with the shared kinematics and stability functions.

        Slower than :meth:`check`; used to verify the final plan. Arguments as there.
        """
        base = np.asarray(base, dtype=float)
        points = np.asarray(points, dtype=float)
        normals = np.asarray(normals, dtype=float)
        q = self.joints(base, points)
        normals = np.broadcast_to(normals, q.shape)
        base = np.broadcast_to(base, q.shape)
        code = np.zeros(q.shape[:-1], dtype=np.int32)
        code |= np.where(q[..., 2] > self.upper[2], EXT_MAX, 0).astype(np.int32)
        code |= np.where(q[..., 2] < self.lower[2], EXT_MIN, 0).astype(np.int32)
        code |= np.where(q[..., 1] > self.upper[1], PITCH_MAX, 0).astype(np.int32)
        code |= np.where(q[..., 1] < self.lower[1], PITCH_MIN, 0).astype(np.int32)
        code |= np.where((q[..., 0] > self.upper[0]) | (q[..., 0] < self.lower[0]), YAW, 0).astype(np.int32)
        ang = alignment_angle(base, q, normals)
        code |= np.where(ang > self.max_align, ALIGN, 0).astype(np.int32)
        m = self.margin(base, q, normals)
        code |= np.where(~(m >= self.min_margin), STABILITY, 0).astype(np.int32)
        m0 = self.margin(base, q, normals, force=0.0)
        code |= np.where(~(m0 >= self.min_margin), STABILITY_FREE, 0).astype(np.int32)
        c, s = np.cos(base[..., 2]), np.sin(base[..., 2])
        nx, ny, nz = normals[..., 0], normals[..., 1], normals[..., 2]
        nbx, nby = c * nx + s * ny, -s * nx + c * ny
        f = self.force
        code |= self._servo_bits(q[..., 0], q[..., 1], q[..., 2], f * nbx, f * nby, f * nz).astype(np.int32)
        code |= np.asarray(self._force_bits(q[..., 2], q[..., 1], nz), dtype=np.int32)
        if with_margin:
            return code, m
        return code
