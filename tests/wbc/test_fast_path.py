"""The control tick's fast path against its references: closed-form kinematics vs Pinocchio, the direct
DAQP call vs qpsolvers' DAQP interface, the inlined Newton vs one built on ``boom_torques``, the whole
step (closed form + direct DAQP) vs the reference step (Pinocchio + qpsolvers), over random states."""

import math

import numpy as np
import pytest

from tests.wbc.conftest import LUNAR_G
from wbc.constraints import StabilityConstraint
from wbc.controller import SensedState, WholeBodyController
from wbc.cop import CopLinearisation, linearise_cop, linearise_rows
from wbc.deflection import MAX_ITER, MAX_STEP, TOL, _newton, boom_torques
from wbc.model import RobotModel, RobotState
from wbc.solvers import _qpsolvers_backend, get_backend
from wbc.tasks import BaseHoldTask, BasePathTask, BoomJointTask, BoomPostureTask, TipVelocityTask

DT = 1.0 / 500.0


def _random_pose_q(rng):
    pose = (rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(-7, 7))
    q = (rng.uniform(-4, 4), rng.uniform(-1.5, 1.6), rng.uniform(0.2, 10.5))
    return pose, q


def test_closed_form_state_equals_pinocchio(robot, rng):
    rm = RobotModel(robot, LUNAR_G)
    for _ in range(300):
        pose, q = _random_pose_q(rng)
        ref = RobotState(rm, pose, q)
        fast, jt, jc = rm.closed_form_state(*pose, *q)
        assert isinstance(fast, RobotState)
        assert fast.base_pose == ref.base_pose and fast.q_boom == ref.q_boom
        assert fast.mass == pytest.approx(ref.mass, rel=1e-14)
        names = ("pad", "com", "tip_jacobian", "com_jacobian", "compliance_jacobian", "pivot", "rotation")
        for name in names:
            assert np.allclose(getattr(fast, name), getattr(ref, name), rtol=0, atol=1e-10), name
        assert np.allclose(fast.first_moment_jacobian(), ref.first_moment_jacobian(), rtol=0, atol=1e-9)
        assert np.allclose(fast.first_moment, ref.first_moment, rtol=0, atol=1e-9)
        assert np.array_equal(np.array(jt), fast.tip_jacobian)
        assert np.array_equal(np.array(jc), fast.com_jacobian)


def test_closed_form_state_is_read_only(robot):
    st, _, _ = RobotModel(robot, LUNAR_G).closed_form_state(0.0, 0.0, 0.0, 0.0, 0.0, 2.0)
    for a in (st.pad, st.com, st.tip_jacobian, st.com_jacobian, st.compliance_jacobian):
        with pytest.raises(ValueError):
            a[(0,) * a.ndim] = 1.0


def test_linearise_rows_is_linearise_cop(robot, rng):
    """The list entry point gives bit-identical rows to the array one (the same arithmetic)."""
    rm = RobotModel(robot, LUNAR_G)
    for k in range(200):
        pose, q = _random_pose_q(rng)
        st = rm.state(pose, q)
        f = rng.normal(0, 5, 3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        normal = n if k % 2 else None
        deflected = k % 3 != 0
        a = linearise_cop(st, f, robot, LUNAR_G, normal, deflected)
        b = linearise_rows(
            st.base_pose, st.q_boom, st.mass, st.com.tolist(), st.pad.tolist(), st.tip_jacobian.tolist(),
            st.com_jacobian.tolist(), tuple(f.tolist()), robot, LUNAR_G, normal, deflected,
        )  # fmt: skip
        assert a.cop == b.cop and a.rows == b.rows and a.denominator == b.denominator and a.k_eq == b.k_eq
        assert np.array_equal(a.force_jacobian, b.force_jacobian) and np.array_equal(a.kd, b.kd)


def _newton_reference(psi_s, th_s, ext, f, robot, gravity, d0, max_iter):
    """Newton on K δ = τ(q_s + δ) written plainly on top of boom_torques (the pre-inlining code)."""
    ky, kp = robot.yaw_stiffness, robot.pitch_stiffness
    tol = TOL * max(ky, kp)
    dy, dp = d0
    res, t = math.inf, ()
    for it in range(max_iter + 1):
        t = boom_torques(psi_s + dy, th_s + dp, ext, f, robot, gravity)
        t_y, t_p, h_yy, h_yp, h_pp, _, _ = t
        r_y, r_p = ky * dy - t_y, kp * dp - t_p
        res = math.hypot(r_y, r_p)
        if res <= tol:
            return dy, dp, True, it, res, t
        if it == max_iter:
            break
        a11, a12, a22 = ky - h_yy, -h_yp, kp - h_pp
        det = a11 * a22 - a12 * a12
        if det == 0.0 or not math.isfinite(det):
            break
        sy = -(a22 * r_y - a12 * r_p) / det
        sp = -(-a12 * r_y + a11 * r_p) / det
        n = math.hypot(sy, sp)
        if n > MAX_STEP:
            sy, sp = sy * MAX_STEP / n, sp * MAX_STEP / n
        dy, dp = dy + sy, dp + sp
        if not (math.isfinite(dy) and math.isfinite(dp)) or abs(dp) > 2 * math.pi or abs(dy) > 2 * math.pi:
            break
    return dy, dp, False, it, res, t


def test_inlined_newton_is_bit_identical(robot, rng):
    n_conv = 0
    for k in range(2000):
        psi, th, e = rng.uniform(-3, 3), rng.uniform(-0.5, 1.2), rng.uniform(0.3, 10)
        f = rng.normal(0, 10 ** rng.uniform(-1, 2), 3)
        d0 = (0.0, 0.0) if k % 2 else tuple(rng.normal(0, 0.2, 2))
        max_iter = MAX_ITER if k % 5 else int(rng.integers(0, 4))
        a = _newton(psi, th, e, f, robot, LUNAR_G, d0, max_iter)
        b = _newton_reference(psi, th, e, f, robot, LUNAR_G, d0, max_iter)
        assert a[:4] == b[:4] and a[5] == b[5]
        assert a[4] == b[4] or (math.isnan(a[4]) and math.isnan(b[4]))
        n_conv += a[2]
    assert n_conv > 1000


def _random_qp(rng, n_eq, with_g):
    m = rng.normal(size=(5, 5))
    p = m @ m.T + 1e-6 * np.eye(5)
    g = rng.normal(size=(4, 5)) if with_g else None
    h = rng.uniform(-0.1, 1.0, 4) if with_g else None
    a = rng.normal(size=(n_eq, 5)) if n_eq else None
    b = rng.normal(0, 0.1, n_eq) if n_eq else None
    return p, rng.normal(size=5), g, h, a, b, -rng.uniform(0, 1, 5), rng.uniform(0, 1, 5)


def test_direct_daqp_equals_qpsolvers_daqp(rng):
    """Same arrays into the same solver: bit-identical solutions (and the same failures)."""
    direct, reference = get_backend("daqp"), _qpsolvers_backend("daqp")
    n_found = 0
    for k in range(600):
        qp = _random_qp(rng, int(rng.integers(0, 4)), k % 3 != 0)
        x1, x2 = direct(*qp), reference(*qp)
        assert (x1 is None) == (x2 is None)
        if x1 is not None:
            n_found += 1
            assert np.array_equal(x1, x2)
    assert n_found > 400
    # a solution handed out is never overwritten by a later solve (the buffers are the inputs only)
    qp = _random_qp(rng, 0, True)
    qp = (*qp[:3], np.ones(4), *qp[4:6], -np.ones(5), np.ones(5))
    x = direct(*qp)
    keep = x.copy()
    direct(qp[0], -qp[1], *qp[2:])
    assert np.array_equal(x, keep)


def _reference_controller(robot, **kw):
    ctrl = WholeBodyController(robot, LUNAR_G, **kw)
    ctrl._closed_form = False  # Pinocchio kinematics
    ctrl._solve = _qpsolvers_backend("daqp")  # qpsolvers' DAQP interface
    return ctrl


def _same_result(r1, r2, tol=1e-10):
    """Equal to ``tol``; returns False when only the top task's achieved residual is (see below)."""
    assert r1.ok == r2.ok, (r1.reason, r2.reason)
    if not np.allclose(r1.qdot, r2.qdot, rtol=0, atol=tol):
        # A clipped top task whose least-squares optimum (cascade stage a) sits on a vertex of the
        # constraints: stage b (secondary objective, top task held at that optimum) is then feasible only
        # at that vertex, and rounding (1e-16 here) decides whether the solver accepts it; if not, the
        # stage-a solution is kept. Both are the lexicographic optimum of the top task.
        assert r1.top_residual > 1e-6 and abs(r1.top_residual - r2.top_residual) <= 1e-9
        return False
    assert np.allclose(r1.achieved_task_velocity, r2.achieved_task_velocity, rtol=0, atol=tol)
    for a, b in ((r1.margin, r2.margin), (r1.predicted_margin, r2.predicted_margin)):
        assert a == b or abs(a - b) <= tol
    assert r1.deflection == r2.deflection
    assert r1.active == r2.active
    assert r1.reason.split(":")[0] == r2.reason.split(":")[0]
    return True


@pytest.mark.parametrize("deflected", [True, False])
def test_fast_step_equals_reference_step(robot, rng, deflected):
    """The whole tick: fast path (closed form, direct DAQP) = reference path to 1e-10, random states."""
    fast = WholeBodyController(robot, LUNAR_G, deflected=deflected)
    ref = _reference_controller(robot, deflected=deflected)
    n_ok = n_clipped = n_same = 0
    for k in range(150):
        pose, q = _random_pose_q(rng)
        q = (q[0], q[1] * 0.7, q[2] * 0.8)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        f = rng.uniform(0, 10) * n
        kind = k % 4
        if kind == 0:
            top = TipVelocityTask(n, rng.normal(size=3), rng.normal(0, 0.05, 3))
        elif kind == 1:
            top = BoomJointTask(q + rng.normal(0, 0.5, 3), gain=5.0)
        elif kind == 2:
            path = np.array([pose, (pose[0] + 1.0, pose[1] + 0.5, pose[2] + 0.3)])
            top = BasePathTask(path, speed=0.3)
        else:
            top = TipVelocityTask(n, rng.normal(size=3), rng.normal(0, 0.05, 3))
            f = np.zeros(3)
        secondary = [BaseHoldTask(weight=10 ** rng.uniform(-2, 6)), BoomPostureTask()]
        if kind == 2:
            secondary = [BoomJointTask(q, weight=1.0)]
        sensed = SensedState(pose, q, tuple(f))
        # a few ticks of the same case: the deflection warm start carries over in both
        top_ref = BasePathTask(path, speed=0.3) if kind == 2 else top  # the path task has a state
        for _ in range(2):
            r1, r2 = fast.step(sensed, top, secondary), ref.step(sensed, top_ref, secondary)
            n_same += _same_result(r1, r2)
        n_ok += r1.ok
        n_clipped += r1.ok and r1.top_residual > 1e-6
    assert n_ok > 100 and n_clipped > 5
    assert n_same >= 290  # of 300 ticks: the vertex case above is rare


class _RowsTask(BoomJointTask):
    """A secondary task whose row matrix can be swapped for a new array (as the Task contract allows)."""

    def __init__(self, rows):
        super().__init__((0.3, 0.4, 4.0), gain=2.0, weight=5.0)
        self.rows = rows

    def compute(self, ctx):
        _, b = super().compute(ctx)
        return self.rows, b


def test_secondary_cache_follows_weights_and_new_row_arrays(robot):
    """The cached P2 is rebuilt when a weight or a returned row-matrix object changes: each tick equals
    the tick of a fresh controller given the same tasks."""
    sensed = SensedState((0.0, 0.0, 0.0), (0.1, 0.3, 5.0), (-2.0, 0.0, 0.0))
    top = TipVelocityTask([-1, 0, 0], [0, 0, 1], [0.01, 0.02, 0.0])
    ctrl = WholeBodyController(robot, LUNAR_G)
    hold = BaseHoldTask(weight=1.0)
    rows = _RowsTask(np.eye(5)[2:])
    seen = []
    for change in range(5):
        if change == 1:
            hold.weight = 1e5
        elif change == 2:
            rows.rows = np.array([[0, 0, 1.0, 0, 0], [0, 0, 0, 0, 1.0], [1.0, 0, 0, 0, 0]])
        elif change == 3:
            rows.weight = 0.01
        elif change == 4:
            rows.rows = np.eye(5)[2:]
        ctrl.reset()
        r1 = ctrl.step(sensed, top, [hold, rows])
        fresh = WholeBodyController(robot, LUNAR_G).step(sensed, top, [hold, rows])
        assert r1.ok and fresh.ok
        assert np.array_equal(r1.qdot, fresh.qdot)
        seen.append(r1.qdot)
    # the changes matter (otherwise the test could not see a stale cache)
    assert all(not np.allclose(seen[k], seen[k + 1], atol=1e-9) for k in range(4))


class _ConstantRates(BaseHoldTask):
    """A constant secondary task that competes with the base hold: fixed boom rates."""

    name = "constant rates"
    _A = np.array([[0, 0, 1.0, 0, 0], [0, 0, 0, 1.0, 0], [0, 0, 0, 0, 1.0]])
    _r = np.array([0.02, -0.01, 0.03])

    def compute(self, ctx):
        return self._A, self._r


class _VaryingHold(BaseHoldTask):
    """Base hold declared non-constant: the controller recomputes it every tick (the reference path)."""

    constant = False


class _VaryingRates(_ConstantRates):
    constant = False


def test_constant_secondary_tasks_equal_recomputed_ones(robot, rng):
    """Constant secondary tasks (P2, q2 kept between ticks) give bit-identical ticks to the same tasks
    recomputed every tick, through weight changes, swapped task objects and list changes."""
    fast, ref = WholeBodyController(robot, LUNAR_G), WholeBodyController(robot, LUNAR_G)
    top = TipVelocityTask([-1, 0, 0], [0, 0, 1])
    hold, hold_ref = BaseHoldTask(weight=1.0), _VaryingHold(weight=1.0)
    rates, rates_ref = _ConstantRates(weight=1.0), _VaryingRates(weight=1.0)
    assert hold.constant and rates.constant and not (hold_ref.constant or rates_ref.constant)
    pose, q, f = (0.2, -0.1, 0.3), (0.1, 0.4, 5.0), (-2.0, 0.1, 0.0)
    top.set_velocity((0.01, 0.02, 0.0))
    sensed = SensedState(pose, q, f)
    phases = []
    for k in range(100):
        if k == 20:
            rates.weight = rates_ref.weight = 1e3
        if k == 40:  # new constant task objects (same kind, other weights)
            hold, hold_ref = BaseHoldTask(weight=1e-3), _VaryingHold(weight=1e-3)
        if k == 60:  # a non-constant task joins
            posture = BoomPostureTask(weight=10.0)
        tasks = [hold, rates] if k < 60 else [hold, rates, posture]
        tasks_ref = [hold_ref, rates_ref] if k < 60 else [hold_ref, rates_ref, posture]
        if k >= 80:  # back to constant tasks only, the list shortened
            tasks, tasks_ref = [rates], [rates_ref]
        r1, r2 = fast.step(sensed, top, tasks), ref.step(sensed, top, tasks_ref)
        assert r1.ok and r2.ok
        assert np.array_equal(r1.qdot, r2.qdot) and r1.predicted_margin == r2.predicted_margin
        if k % 20 == 19:
            phases.append(r1.qdot)
    # every change mattered (a stale cache would show as a phase equal to the previous one)
    assert all(not np.allclose(phases[k], phases[k + 1], atol=1e-9) for k in range(4))


def test_base_hold_rows_are_read_only():
    a, b = BaseHoldTask().compute(None)
    for arr in (a, b):
        with pytest.raises(ValueError):
            arr[0] = 1.0


def test_stability_fill_flat_write_equals_strided(robot, rng):
    """The flat write of the stability rows (contiguous G) equals the row-wise one (a strided G)."""
    stab = StabilityConstraint(robot, DT)
    for _ in range(20):
        rows = (rng.normal(size=5).tolist(), rng.normal(size=5).tolist())
        lin = CopLinearisation(tuple(rng.normal(0, 0.2, 2).tolist()), rows, None, None, 10.0, 0.0)
        g1, h1 = np.zeros((4, 5)), np.zeros(4)
        g2, h2 = np.zeros((5, 4)).T, np.zeros(4)  # not C-contiguous
        s1, s2 = stab.fill(lin, g1, h1), stab.fill(lin, g2, h2)
        assert s1 == s2 and np.array_equal(h1, h2) and np.array_equal(g1, g2)
        assert np.array_equal(g1[0], DT * np.array(rows[0]))
        assert np.array_equal(g1[3], -DT * np.array(rows[1]))
