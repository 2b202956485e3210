r"""The whole-body controller: one velocity-level QP cascade per control tick.

Every tick (500 Hz) :meth:`WholeBodyController.step` turns the top task
(the task-frame tip velocity while sweeping, the drive path while driving,
boom joint targets while deploying or stowing) and the secondary tasks into
``q̇ = [v, ω, yaw_rate, pitch_rate, ext_rate]``:

1. **Model update** from the sensed values only (encoders, odometry, wrist
   force): the boom deflection ``δ`` under gravity and the measured force
   (Newton, warm-started from the previous tick, :mod:`wbc.deflection`), then
   the kinematics at the actual configuration ``q_servo + δ``, in closed form
   (:meth:`wbc.model.RobotModel.closed_form_state`, equal to Pinocchio's to
   rounding; ``tests/wbc/test_fast_path.py``).
2. **Constraints**: speed limits and joint position limits (bounds), the
   stability rows (:class:`~wbc.constraints.StabilityConstraint`, deflected
   CoP of :mod:`wbc.cop`); no sideways velocity is structural.
3. **Strict priority** (lexicographic): first the QP "secondary objective
   subject to the top task as an equality". When that is feasible it *is*
   the lexicographic optimum (the top task is met exactly and the rest is
   optimised in what it leaves free), at the cost of one QP. Otherwise the
   cascade runs: (a) the top task in least squares under the constraints,
   then (b) the secondary objective with the top task held at what (a)
   achieved.
4. **Checks**: the solution must be finite and satisfy every constraint to
   ``1e-9``; otherwise (or when a solve fails) the result is zero velocity,
   ``ok = False`` and a reason naming the constraint(s) in conflict. The
   step never raises and never returns NaN.

Speed (``benchmarks/wbc_tick.py``): the tick is plain-float Python wherever
numpy's per-call overhead would cost more than the arithmetic (a 5-variable
QP), its QP data are written straight into DAQP's input arrays
(:class:`wbc.solvers.DaqpProblem`, the default backend), and the secondary
objective's Hessian is cached (the whole objective while the secondary tasks are constant ones,
:attr:`wbc.tasks.Task.constant`, as the runner's base hold is). The reference path (Pinocchio kinematics,
qpsolvers' DAQP interface) gives the same results to 1e-10.

The result carries the achieved top-task velocity (anti-windup: feed
``achieved_task_velocity[0]`` back to the admittance loop) and the
predicted stability margin after the step.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from wbc.constraints import BOUND_NAMES, EDGE_NAMES, JointPositionLimits, StabilityConstraint, VelocityLimits
from wbc.cop import CopLinearisation, linearise_rows
from wbc.deflection import MAX_DEFLECTION, _newton, deflect
from wbc.errors import WbcError
from wbc.model import QDOT_NAMES, RobotModel, RobotState
from wbc.params import RobotParams
from wbc.solvers import DEFAULT_SOLVER, DaqpProblem, get_backend
from wbc.tasks import BaseHoldTask, BoomPostureTask, Task, TickContext, TipVelocityTask

_concatenate = np.concatenate
#: ``_new(NT, values)`` is ``NT(*values)`` for a named tuple ``NT``, without namedtuple's Python-level
#: ``__new__`` (a third of the cost; several per tick)
_new = tuple.__new__
#: constraint tolerance of an accepted solution
FEASIBILITY_TOL = 1e-9
#: the top task counts as met below this residual [m/s or rad/s]
RESIDUAL_TOL = 1e-6
#: force magnitude above which its direction is taken as the contact normal [N]
CONTACT_FORCE = 0.5


class SensedState(NamedTuple):
    """Sensor-derived inputs of one tick (the controller never reads the plant).

    Attributes:
        base_pose: base pose estimate ``(x, y, θ)`` from odometry [m, m, rad].
        q_boom: encoder joint values ``(yaw, pitch, ext)``, servo side [rad, rad, m].
        wrist_force: measured force of the face on the pad, site frame [N]
            (the wrist sensor reading rotated by the runner; zeros in free space).
    """

    base_pose: tuple[float, float, float]
    q_boom: tuple[float, float, float]
    wrist_force: tuple[float, float, float] = (0.0, 0.0, 0.0)


class WbcResult(NamedTuple):
    """Output of one tick.

    Attributes:
        qdot: ``[v, ω, yaw_rate, pitch_rate, ext_rate]`` [m/s, rad/s, rad/s, rad/s, m/s] (5,).
        achieved_task_velocity: the top task's velocity the command achieves, in
            the task's own coordinates (e.g. ``[v_n, v_t, v_l]``) — anti-windup.
        ok: the QP solved and every constraint holds.
        reason: ``""`` when the top task is met; otherwise what clipped it or why
            the solve failed (names the constraints).
        predicted_margin: stability margin after the step, linearised deflected
            model [m] (``-inf`` when unknown).
        margin: stability margin now, deflected model [m].
        top_residual: ``|A_top q̇ − b_top|``.
        deflection: boom deflection ``(δ_yaw, δ_pitch)`` used [rad].
        active: names of the constraints active at the solution.
    """

    qdot: np.ndarray
    achieved_task_velocity: np.ndarray
    ok: bool
    reason: str
    predicted_margin: float
    margin: float
    top_residual: float
    deflection: tuple[float, float] = (0.0, 0.0)
    active: tuple[str, ...] = ()

    @property
    def base_twist(self) -> tuple[float, float, float]:
        """Base velocity in the base frame ``(v_x, v_y, ω)``; ``v_y`` is always 0 (differential drive)."""
        return float(self.qdot[0]), 0.0, float(self.qdot[1])

    @property
    def boom_rates(self) -> np.ndarray:
        """``[yaw_rate, pitch_rate, ext_rate]`` for the servos."""
        return self.qdot[2:5]


class WholeBodyController:
    """Velocity-level whole-body QP for the rover and its boom.

    Args:
        robot: robot settings (nominal; the controller never reads the plant).
        gravity: site gravity [m/s^2].
        solver: QP backend name (:data:`wbc.solvers.BACKENDS`).
        dt: control period [s] (1/500 by default).
        deflected: use the deflected boom in the stability constraint (the
            default); ``False`` is the rigid-model baseline, for comparison only.
        joint_limit_gain: see :class:`~wbc.constraints.JointPositionLimits`.
        default_secondary: secondary tasks when :meth:`step` gets none
            (default: base hold, boom posture).

    Raises:
        WbcError: bad settings or unknown solver.
    """

    def __init__(
        self,
        robot: RobotParams,
        gravity: float,
        solver: str = DEFAULT_SOLVER,
        dt: float = 1.0 / 500.0,
        deflected: bool = True,
        joint_limit_gain: float = 0.5,
        default_secondary: Sequence[Task] | None = None,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise WbcError(f"dt must be > 0 [s], got {dt!r}")
        if not (0 < joint_limit_gain <= 1):
            raise WbcError(f"joint_limit_gain must be in (0, 1], got {joint_limit_gain!r}")
        self.robot = robot
        self.gravity = float(gravity)
        self.dt = float(dt)
        self.deflected = bool(deflected)
        self.solver_name = solver
        self._solve = self._backend = get_backend(solver)
        self.model = RobotModel(robot, gravity)
        self.velocity_limits = VelocityLimits(robot)
        self.joint_limits = JointPositionLimits(robot, dt, joint_limit_gain)
        self.stability = StabilityConstraint(robot, dt)
        self.default_secondary = (
            [BaseHoldTask(), BoomPostureTask()] if default_secondary is None else list(default_secondary)
        )
        self.regularisation = 1e-6  # secondary objective damping
        self.regularisation_top = 1e-9  # least-squares stage damping
        self._delta = (0.0, 0.0)
        # preallocated QP data: G, h, lb, ub are views into the DAQP arrays for the top task's row count
        # (the default backend solves there directly, the others read them as plain arrays)
        self._qps: dict[int, DaqpProblem] = {}
        self._use_qp(3)
        self._eye = np.eye(5)
        self._reg2 = self.regularisation * self._eye
        self._reg1 = self.regularisation_top * self._eye
        self._p2 = self.regularisation * np.eye(5)
        self._p2_lin: list[np.ndarray] = []
        self._p2_rows: list[np.ndarray] = []
        self._p2_w: list[float] = []
        self._p2_lin_all = np.zeros((5, 0))
        self._p2_tasks: tuple[Task, ...] = ()
        self._p2_const = False  # every task of _p2_tasks is constant: P2 and q2 are kept as they are
        self._q2 = np.zeros(5)
        self._zeros5 = np.zeros(5)
        self.last_linearisation: CopLinearisation | None = None
        self.last_state: RobotState | None = None
        # kinematics in closed form (RobotModel.closed_form_state); False: Pinocchio's, the reference
        self._closed_form = True

    def _use_qp(self, m: int) -> DaqpProblem:
        """Switch the QP arrays to a top task of ``m`` rows (their contents are rewritten every tick)."""
        qp = self._qps.get(m)
        if qp is None:
            qp = self._qps[m] = DaqpProblem(5, 4, m)
        self._qp = qp
        self._G, self._h, self._lb, self._ub = qp.G, qp.h, qp.lb, qp.ub
        return qp

    def reset(self) -> None:
        """Forget the deflection warm start (e.g. after a jump in the sensed state)."""
        self._delta = (0.0, 0.0)

    def set_boom_stiffness(self, yaw: float, pitch: float) -> None:
        """Use these lumped boom stiffnesses [N·m/rad] from the next tick on (an identified boom).

        Only the statics read them (deflection, the deflected CoM and its linearisation); the
        kinematic and mass model is unchanged. The deflection warm start is kept: it is a guess.

        Raises:
            WbcError: a stiffness that is not finite and > 0.
        """
        for name, k in (("yaw", yaw), ("pitch", pitch)):
            if not (math.isfinite(k) and k > 0):
                raise WbcError(f"{name} stiffness must be finite and > 0 [N*m/rad], got {k!r}")
        self.robot = dataclasses.replace(self.robot, yaw_stiffness=float(yaw), pitch_stiffness=float(pitch))

    # ------------------------------------------------------------------ step
    def step(self, sensed: SensedState, top: Task, secondary: Sequence[Task] | None = None) -> WbcResult:
        """One control tick. Never raises; a failure returns zero velocity and ``ok = False``.

        Args:
            sensed: encoders, odometry and the measured wrist force.
            top: the priority-1 task (:class:`~wbc.tasks.TipVelocityTask` while
                sweeping, :class:`~wbc.tasks.BasePathTask` while driving,
                :class:`~wbc.tasks.BoomJointTask` for deploy/stow).
            secondary: priority-2 tasks (weighted); ``None`` = the defaults.
        """
        try:
            return self._step(sensed, top, self.default_secondary if secondary is None else secondary)
        except Exception as exc:  # noqa: BLE001 - never an exception in the loop
            return self._fail(f"internal error in the whole-body step: {type(exc).__name__}: {exc}", top)

    def _fail(self, reason: str, top: Task | None, margin: float = -math.inf, m: int = 3) -> WbcResult:
        return WbcResult(np.zeros(5), np.zeros(m), False, reason, -math.inf, margin, math.inf, self._delta)

    def _kinematics(
        self, x: float, y: float, th: float, ya: float, pa: float, ext: float
    ) -> tuple[RobotState, Sequence[float], Sequence[float], list, list]:
        """State at the actual configuration, with its pad, CoM and Jacobians as plain floats."""
        if self._closed_form:
            state, jt, jc = self.model.closed_form_state(x, y, th, ya, pa, ext)
            pad, com = state._lists[0], state._lists[1]
            return state, pad, com, jt, jc
        state = RobotState(self.model, (x, y, th), (ya, pa, ext))  # Pinocchio (the reference)
        return (
            state,
            state.pad.tolist(),
            state.com.tolist(),
            state.tip_jacobian.tolist(),
            state.com_jacobian.tolist(),
        )

    def _step(self, sensed: SensedState, top: Task, secondary: Sequence[Task]) -> WbcResult:
        # Plain floats and lists wherever numpy's per-call overhead would cost more than the arithmetic
        # (benchmarks/wbc_tick.py); numpy arrays only where the API hands them out or the solver reads them.
        robot, g, dt = self.robot, self.gravity, self.dt
        x, y, th = sensed.base_pose
        qy, qp, qe = sensed.q_boom
        fx, fy, fz = sensed.wrist_force
        x, y, th, qy, qp, qe = float(x), float(y), float(th), float(qy), float(qp), float(qe)
        fx, fy, fz = float(fx), float(fy), float(fz)
        # a finite sum has finite terms (a sum that overflows falls through to the term-wise check)
        if not math.isfinite(x + y + th + qy + qp + qe + fx + fy + fz) and not all(
            map(math.isfinite, (x, y, th, qy, qp, qe, fx, fy, fz))
        ):
            return self._fail(f"non-finite sensed state: {sensed!r}", top)
        f = (fx, fy, fz)
        pose = (x, y, th)
        q_servo = (qy, qp, qe)
        # 1. deflection (warm start), then kinematics at the actual configuration
        torques = None
        if self.deflected:
            dy, dp, conv, _, _, torques = _newton(th + qy, qp, qe, f, robot, g, self._delta, 8)
            if conv:
                _, _, h_yy, h_yp, h_pp, _, _ = torques
                a11 = robot.yaw_stiffness - h_yy
                conv = (
                    a11 > 0.0
                    and a11 * (robot.pitch_stiffness - h_pp) - h_yp * h_yp > 0.0
                    and abs(dy) <= MAX_DEFLECTION
                    and abs(dp) <= MAX_DEFLECTION
                )
            if not conv:
                d = deflect(th, q_servo, f, robot, g)
                dy, dp, conv, torques = d.delta[0], d.delta[1], d.ok, None
            if not conv:
                self._delta = (0.0, 0.0)
                return self._fail(
                    "stability: the boom statics have no stable equilibrium within "
                    f"{math.degrees(MAX_DEFLECTION):.0f} deg under the measured force |f| = "
                    f"{math.sqrt(fx * fx + fy * fy + fz * fz):.2f} N at extension {qe:.2f} m "
                    "(the boom buckles); retract",
                    top,
                )
            self._delta = (dy, dp)
        else:
            dy = dp = 0.0
        q_act = (qy + dy, qp + dp, qe)
        state, pad, com, jt, jc = self._kinematics(x, y, th, q_act[0], q_act[1], qe)
        self.last_state = state
        ctx = _new(TickContext, (state, q_servo, pose, robot, dt))  # = TickContext(...) (see _new)
        # 2. tasks
        a_top, b_top = top.compute(ctx)
        normal = getattr(top, "normal", None)
        if normal is None:
            fn = math.sqrt(fx * fx + fy * fy + fz * fz)
            normal = (fx / fn, fy / fn, fz / fn) if fn > CONTACT_FORCE else None
        # 3. constraints
        lin = linearise_rows(
            pose, q_act, state.mass, com, pad, jt, jc, f, robot, g, normal, self.deflected, torques
        )
        self.last_linearisation = lin
        if not lin.denominator > 0.0:
            return self._fail(
                f"stability: the measured force lifts the rover (g M - f_z = {lin.denominator:.2f} N <= 0)",
                top,
                m=len(b_top),
            )
        qp = self._qp
        if qp.me != a_top.shape[0]:
            qp = self._use_qp(a_top.shape[0])
        G, h, lb, ub = qp.G, qp.h, qp.lb, qp.ub
        stab = self.stability
        slack = stab.fill(lin, G, h)
        margin_now = stab.margin + min(slack)
        bounds = self.joint_limits.fill(q_servo, lb, ub, self.velocity_limits)
        # priority-2 objective; P2 is rebuilt only when a task's row matrix object or weight changes,
        # and P2, q2 are kept as they are while the same constant tasks (Task.constant) come back
        hit = self._p2_const and len(secondary) == len(self._p2_tasks)
        if hit:
            for task, task0, w0 in zip(secondary, self._p2_tasks, self._p2_w, strict=True):
                if task is not task0 or task.weight != w0:
                    hit = False
                    break
        if hit:
            p2, q2 = self._p2, self._q2
        else:
            p2, q2 = self._secondary_objective(secondary, ctx)
        # 4. lexicographic solve
        if self._solve is self._backend and self.solver_name == "daqp":
            try:  # DAQP on its own arrays, G, h, lb, ub already written there
                qp.A[:] = a_top
                qp.b[:] = b_top
            except ValueError:  # malformed task rows: the backend's general path fails them the same way
                xs = None
            else:
                xs = qp.solve(p2, q2)
        else:
            xs = self._solve(p2, q2, G, h, a_top, b_top, lb, ub)
        # the CoP change over the tick, dt J_cop q̇ (= the stability rows' G q̇), if xs is feasible
        dc = None if xs is None else self._feasible_fast(xs, lin, bounds)
        if dc is None:
            p1 = a_top.T @ a_top + self._reg1
            q1 = -(b_top @ a_top)
            x1 = self._solve(p1, q1, G, h, None, None, lb, ub)
            if x1 is None or not self._feasible(x1):
                return self._fail(self._diagnose(lin), top, margin_now, len(b_top))
            xs = self._solve(p2, q2, G, h, a_top, a_top @ x1, lb, ub)
            if xs is None or not self._feasible(xs):
                xs = x1
            dc = self._cop_change(xs, lin)
        achieved = a_top.dot(xs)  # (= np.dot(a_top, xs), without the __array_function__ dispatch)
        if len(b_top) == 3:  # |achieved - b_top| in floats: the same sum of squares as np.dot's (3 terms)
            r0, r1, r2 = achieved.tolist()
            b0, b1, b2 = b_top.tolist()
            r0, r1, r2 = r0 - b0, r1 - b1, r2 - b2
            resid = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        else:
            r = achieved - b_top
            resid = math.sqrt(np.dot(r, r))
        c0 = lin.cop
        cx1, cy1 = c0[0] + dc[0], c0[1] + dc[1]
        hx, hy = stab.hx, stab.hy
        pred = stab.margin + min(hx - cx1, hx + cx1, hy - cy1, hy + cy1)  # min(stab.slack((cx1, cy1)))
        reason, active = "", ()
        if resid > RESIDUAL_TOL or stab.violated:
            active = self._active(xs)
            if stab.violated:
                reason = (
                    f"stability margin violated now ({margin_now:.3f} m < {stab.margin:.3f} m): "
                    "motions that reduce it further are blocked; "
                )
            if resid > RESIDUAL_TOL:
                reason += f"{top.name} clipped by: {', '.join(active) or 'conditioning (singular task)'}"
        return _new(WbcResult, (xs, achieved, True, reason, pred, margin_now, resid, self._delta, active))

    # ------------------------------------------------------------ helpers
    def _secondary_objective(
        self, secondary: Sequence[Task], ctx: TickContext
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(P2, q2)`` of the weighted secondary tasks at this tick (P2 cached by row identity)."""
        rows_a, rows_b, weights = [], [], []
        for task in secondary:
            a, b = task.compute(ctx)
            rows_a.append(a)
            rows_b.append(b)
            weights.append(task.weight)
        if (
            weights != self._p2_w
            or len(rows_a) != len(self._p2_rows)
            or not all(map(operator.is_, rows_a, self._p2_rows))
        ):
            p2 = self.regularisation * self._eye
            self._p2_lin = []
            for a, w in zip(rows_a, weights, strict=True):
                p2 = p2 + w * (a.T @ a)
                self._p2_lin.append(-w * a.T)
            # q2 = sum_k -w_k A_k^T b_k as one product: [-w_1 A_1^T, ...] @ [b_1; ...]
            self._p2_lin_all = np.ascontiguousarray(
                np.hstack(self._p2_lin) if self._p2_lin else np.zeros((5, 0))
            )
            self._p2, self._p2_rows, self._p2_w = p2, rows_a, weights  # (keeps the arrays alive: ids stay)
        q2 = np.dot(self._p2_lin_all, _concatenate(rows_b)) if rows_b else self._zeros5
        self._p2_tasks = tuple(secondary)
        self._p2_const = all(task.constant for task in secondary)
        self._q2 = q2
        return self._p2, q2

    def _cop_change(self, x: np.ndarray, lin: CopLinearisation) -> tuple[float, float]:
        """``dt · J_cop x`` [m]: the stability rows ``G x`` are ``(+c, -c, +d, -d)`` of it."""
        x0, x1, x2, x3, x4 = x.tolist()
        (a0, a1, a2, a3, a4), (b0, b1, b2, b3, b4) = lin.rows
        dt = self.dt
        return (
            dt * (a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4),
            dt * (b0 * x0 + b1 * x1 + b2 * x2 + b3 * x3 + b4 * x4),
        )

    def _feasible_fast(
        self,
        x: np.ndarray,
        lin: CopLinearisation,
        bounds: tuple[list[float], list[float]] | None = None,
        tol: float = FEASIBILITY_TOL,
    ) -> tuple[float, float] | None:
        """:meth:`_feasible` from the stability rows' plain lists (the rows are ``±dt`` times them) and the
        bounds ``(lb, ub)`` as lists (default: read from the arrays).

        Returns:
            :meth:`_cop_change` of ``x`` when every constraint holds to ``tol``, else ``None``.
        """
        x0, x1, x2, x3, x4 = x.tolist()
        (a0, a1, a2, a3, a4), (b0, b1, b2, b3, b4) = lin.rows
        dt = self.dt
        sx = dt * (a0 * x0 + a1 * x1 + a2 * x2 + a3 * x3 + a4 * x4)
        sy = dt * (b0 * x0 + b1 * x1 + b2 * x2 + b3 * x3 + b4 * x4)
        h0, h1, h2, h3 = self._h.tolist()
        if sx > h0 + tol or -sx > h1 + tol or sy > h2 + tol or -sy > h3 + tol:
            return None
        (l0, l1, l2, l3, l4), (u0, u1, u2, u3, u4) = (
            (self._lb.tolist(), self._ub.tolist()) if bounds is None else bounds
        )
        if (
            l0 - tol <= x0 <= u0 + tol
            and l1 - tol <= x1 <= u1 + tol
            and l2 - tol <= x2 <= u2 + tol
            and l3 - tol <= x3 <= u3 + tol
            and l4 - tol <= x4 <= u4 + tol
        ):
            return sx, sy
        return None

    def _feasible(self, x: np.ndarray, tol: float = FEASIBILITY_TOL) -> bool:
        """Every constraint holds to ``tol`` (plain floats: cheaper than numpy reductions here)."""
        if max((self._G @ x - self._h).tolist()) > tol:
            return False
        xs, lb, ub = x.tolist(), self._lb.tolist(), self._ub.tolist()
        return all(lo - tol <= v <= hi + tol for v, lo, hi in zip(xs, lb, ub, strict=True))

    def _active(self, x: np.ndarray, tol: float = 1e-7) -> tuple[str, ...]:
        out = []
        gx = self._G @ x
        for k in range(4):
            if gx[k] >= self._h[k] - tol:
                out.append(f"stability ({EDGE_NAMES[k]})")
        for j in range(5):
            if x[j] <= self._lb[j] + tol or x[j] >= self._ub[j] - tol:
                side = "lower" if x[j] <= self._lb[j] + tol else "upper"
                vel = self.velocity_limits.upper[j]
                bound = self._lb[j] if side == "lower" else self._ub[j]
                kind = "speed limit" if abs(abs(bound) - vel) < 1e-12 else "position limit"
                out.append(f"{BOUND_NAMES[j]} {kind} ({side})")
        return tuple(out)

    def _diagnose(self, lin: CopLinearisation) -> str:
        """Which constraint groups cannot be met together (run only after a failed solve)."""
        lb, ub, G, h = self._lb, self._ub, self._G, self._h
        bad = [f"{BOUND_NAMES[j]} bounds [{lb[j]:.4g}, {ub[j]:.4g}] empty" for j in range(5) if lb[j] > ub[j]]
        if bad:
            return "infeasible: " + "; ".join(bad)
        if self._feasible(np.zeros(5)):
            return (
                f"QP solver {self.solver_name!r} failed on a feasible problem (q̇ = 0 is feasible); "
                "q̇ = 0 commanded"
            )
        x = self._solve(self._eye, np.zeros(5), G, h, None, None, lb, ub)
        if x is None or not self._feasible(x):
            rows = [EDGE_NAMES[k] for k in range(4) if h[k] <= 1e-12]
            return (
                "infeasible: stability rows ("
                + (", ".join(rows) or "all edges")
                + ") conflict with the speed and "
                f"joint limits (CoP [{lin.cop[0]:.3f}, {lin.cop[1]:.3f}] m, margin {self.stability.margin} m)"
            )
        return f"QP solver {self.solver_name!r} failed on a feasible problem; q̇ = 0 commanded"


def qdot_names() -> tuple[str, ...]:
    """Names of the 5 whole-body velocities, in order."""
    return QDOT_NAMES


__all__ = [
    "SensedState",
    "WbcResult",
    "WholeBodyController",
    "TipVelocityTask",
    "qdot_names",
]
