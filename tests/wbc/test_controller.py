"""Whole-body controller: Jacobians, constraints, priority, failure handling, modes."""

import math

import numpy as np
import pytest

from tests.wbc.conftest import LUNAR_G
from wbc import stability
from wbc.controller import SensedState, WholeBodyController
from wbc.cop import linearise_cop
from wbc.deflection import deflect, deflected_q
from wbc.errors import WbcError
from wbc.model import RobotModel
from wbc.solvers import available, get_backend
from wbc.tasks import BaseHoldTask, BasePathTask, BoomJointTask, BoomPostureTask, TickContext, TipVelocityTask

DT = 1.0 / 500.0


def predicted_cop(robot, pose, q_s, f0, jf, qdot, h, deflected=True):
    """Nonlinear CoP (base frame) after moving by h*qdot, from the spec formula and the deflection solver."""
    th = pose[2] + h * qdot[1]
    q = np.asarray(q_s) + h * np.asarray(qdot[2:])
    f = f0 + h * (jf @ qdot)
    qa = deflected_q(q, deflect(th, q, f, robot, LUNAR_G)) if deflected else q
    # the support rectangle moves with the base: the CoP that matters is in the base frame after the step
    return stability.centre_of_pressure(qa, stability.force_to_base(f, th), robot, LUNAR_G)


def random_case(rng, robot):
    lo, hi = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    q = lo + (hi - lo) * rng.random(3)
    q[2] = rng.uniform(1.0, 8.0)
    q[1] = rng.uniform(-0.3, 1.0)
    pose = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi))
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    force = rng.uniform(0, 8) * n
    return pose, q, force, n


@pytest.mark.parametrize("deflected", [True, False])
def test_cop_jacobian_matches_finite_differences(robot, rng, deflected):
    rm = RobotModel(robot, LUNAR_G)
    checked = 0
    for _ in range(40):
        pose, q, f, n = random_case(rng, robot)
        d = deflect(pose[2], q, f, robot, LUNAR_G)
        if not d.ok:
            continue
        qa = deflected_q(q, d) if deflected else q
        lin = linearise_cop(rm.state(pose, qa), f, robot, LUNAR_G, n if checked % 2 else None, deflected)
        # the linearisation point is the spec CoP at the actual configuration
        assert np.allclose(
            predicted_cop(robot, pose, q, f, lin.force_jacobian, np.zeros(5), 0, deflected),
            lin.cop,
            atol=1e-10,
        )
        for _ in range(3):
            qdot = rng.normal(size=5)
            hh = 1e-6
            fd = (
                predicted_cop(robot, pose, q, f, lin.force_jacobian, qdot, hh, deflected)
                - predicted_cop(robot, pose, q, f, lin.force_jacobian, qdot, -hh, deflected)
            ) / (2 * hh)
            assert np.allclose(lin.jacobian @ qdot, fd, atol=2e-6), (lin.jacobian @ qdot, fd)
        checked += 1
    assert checked >= 30


def _pad_after(rm, pose, q, e, s):
    """Pad position after moving by s * e (e in q̇ coordinates, unicycle base)."""
    th = pose[2] + s * e[1]
    p = (pose[0] + s * e[0] * math.cos(pose[2]), pose[1] + s * e[0] * math.sin(pose[2]), th)
    return rm.state(p, q + s * e[2:]).pad


def test_tip_task_rows_match_finite_differences(robot, rng):
    """The task rows T J_tip: finite differences of the task-frame pad position (deflection held)."""
    rm = RobotModel(robot, LUNAR_G)
    for _ in range(20):
        pose, q, _, n = random_case(rng, robot)
        task = TipVelocityTask(n, rng.normal(size=3))
        a, _ = task.compute(TickContext(rm.state(pose, q), tuple(q), pose, robot, DT))
        for k in range(5):
            e = np.zeros(5)
            e[k] = 1.0
            h = 1e-6
            fd = (_pad_after(rm, pose, q, e, h) - _pad_after(rm, pose, q, e, -h)) / (2 * h)
            assert np.allclose(a @ e, task.frame @ fd, atol=1e-6)


def _constraints_hold(ctrl, robot, q, res, tol=1e-8):
    """Independent recomputation of the bounds; stability via the nonlinear predicted model."""
    x = res.qdot
    lim = np.array([robot.max_speed, robot.max_yaw_rate, *robot.joint_rates])
    assert np.all(np.abs(x) <= lim + tol)
    lo, hi = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    k = ctrl.joint_limits.k
    assert np.all(x[2:] >= np.minimum(k * (lo - q), lim[2:]) - tol)
    assert np.all(x[2:] <= np.maximum(k * (hi - q), -lim[2:]) + tol)


def test_random_states_constraints_stability_and_priority(robot, rng):
    ctrl = WholeBodyController(robot, LUNAR_G)
    n_in, n_clipped, n_conflict = 0, 0, 0
    for _ in range(150):
        pose, q, f, n = random_case(rng, robot)
        ctrl.reset()
        t = rng.normal(size=3)
        task = TipVelocityTask(n, t, rng.normal(0, 0.03, 3))
        # secondary tasks that conflict with the top task: hold the base hard, pull the boom elsewhere
        secondary = [BaseHoldTask(weight=1e6), BoomJointTask(q + rng.normal(0, 0.5, 3), gain=5.0, weight=1e3)]
        res = ctrl.step(SensedState(pose, tuple(q), tuple(f)), task, secondary)
        if not res.ok:
            assert "stability" in res.reason and np.all(res.qdot == 0)
            continue
        assert np.all(np.isfinite(res.qdot)) and res.base_twist[1] == 0.0
        _constraints_hold(ctrl, robot, q, res)
        lin = ctrl.last_linearisation
        if res.margin >= robot.stability_margin:
            n_in += 1
            c1 = predicted_cop(robot, pose, q, f, lin.force_jacobian, res.qdot, DT)
            m1 = float(stability.support_margin(c1, robot))
            assert m1 >= robot.stability_margin - 1e-6  # the integrated step keeps the CoP inside the margin
            assert res.predicted_margin >= robot.stability_margin - 1e-9
        # priority: is the top task feasible under the constraints? (independent check with another solver)
        if res.top_residual > 1e-6:
            n_clipped += 1
            assert res.active  # clipped => some constraint is active, and it is named
            assert "clipped by" in res.reason
        else:
            n_conflict += 1
            # the secondary tasks alone would have moved the base: the top task won
        assert res.top_residual < 1e-6 or _top_infeasible(ctrl, task, res)
    assert n_in > 50 and n_conflict > 50


def _top_infeasible(ctrl, task, res):
    """The least-squares top task under the same constraints (quadprog) cannot do better than we did."""
    a, b = task.frame @ ctrl.last_state.tip_jacobian, task.velocity
    x = get_backend("quadprog")(
        a.T @ a + 1e-12 * np.eye(5), -a.T @ b, ctrl._G, ctrl._h, None, None, ctrl._lb, ctrl._ub
    )
    best = np.linalg.norm(a @ x - b)
    return x is not None and best > 0.5e-6 and res.top_residual <= best + 1e-6


def test_a_big_weight_alone_is_not_priority(robot):
    """The cascade keeps the top task exact where one weighted QP would trade it off."""
    ctrl = WholeBodyController(robot, LUNAR_G)
    q = (0.0, 0.2, 5.0)
    task = TipVelocityTask([-1, 0, 0], [0, 0, 1], [0.02, 0.01, 0.0])
    secondary = [BaseHoldTask(weight=1e4), BoomJointTask((1.0, -0.2, 2.0), gain=5.0, weight=1e4)]
    res = ctrl.step(SensedState((0, 0, 0), q, (0, 0, 0)), task, secondary)
    assert res.ok and res.top_residual < 1e-9
    # the same tasks as one weighted QP (top weight 1e3, no constraints): visibly off
    ctx = TickContext(ctrl.last_state, q, (0, 0, 0), robot, DT)
    a, b = task.compute(ctx)
    p, qv = 1e3 * a.T @ a, -1e3 * a.T @ b
    for t in secondary:
        aa, bb = t.compute(ctx)
        p += t.weight * aa.T @ aa
        qv -= t.weight * aa.T @ bb
    x = np.linalg.solve(p + 1e-9 * np.eye(5), -qv)
    assert np.linalg.norm(a @ x - b) > 1e-4


def test_stability_clips_the_push_and_reports_it(robot):
    """Near the margin the stability rows clip v_n; the result reports what was achieved (anti-windup)."""
    ctrl = WholeBodyController(robot, LUNAR_G)
    q = (0.0, math.radians(30), 7.5)
    n = np.array([-1.0, 0.0, 0.0])
    task = TipVelocityTask(
        n, [0, 0, 1], [0.05, 0.0, 0.0]
    )  # the face's outward normal points back at the rover
    # find a force that puts the CoP right at the margin line, then push
    forces = np.linspace(12, 16, 4001)
    res = None
    for fmag in forces:
        ctrl.reset()
        res = ctrl.step(
            SensedState((0, 0, 0), q, tuple(fmag * n)), task, [BaseHoldTask(1e6), BoomPostureTask()]
        )
        if res.ok and res.top_residual > 1e-6:
            break
    assert res is not None and res.ok
    assert res.achieved_task_velocity[0] < 0.05 - 1e-6
    assert any("stability" in a for a in res.active) and "stability" in res.reason
    assert res.predicted_margin >= robot.stability_margin - 1e-9


def test_failures_return_zero_and_a_reason(robot, monkeypatch):
    ctrl = WholeBodyController(robot, LUNAR_G)
    task = TipVelocityTask([-1, 0, 0], [0, 0, 1], [0.01, 0, 0])
    # NaN input
    res = ctrl.step(SensedState((0, 0, float("nan")), (0, 0, 5), (0, 0, 0)), task)
    assert not res.ok and np.all(res.qdot == 0) and "non-finite" in res.reason
    # a force beyond the buckling load of the horizontal boom
    res = ctrl.step(SensedState((0, 0, 0), (0, 0, 7.5), (-60.0, 0, 0)), task)
    assert not res.ok and np.all(res.qdot == 0) and "buckles" in res.reason
    # a backend that fails on every problem
    monkeypatch.setattr(ctrl, "_solve", lambda *a: None)
    res = ctrl.step(SensedState((0, 0, 0), (0, 0.2, 5), (0, 0, 0)), task)
    assert not res.ok and np.all(res.qdot == 0) and "solver" in res.reason
    assert np.all(np.isfinite(res.achieved_task_velocity))


def test_infeasible_stability_is_named(robot):
    ctrl = WholeBodyController(robot, LUNAR_G)
    ctrl.step(SensedState((0, 0, 0), (0, 0.2, 5), (0, 0, 0)), TipVelocityTask([-1, 0, 0], [0, 0, 1]))
    # force the stability rows to demand an impossible recovery
    ctrl._G[:] = 0.0
    ctrl._G[1, 0] = 1.0
    ctrl._G[0, 0] = -1.0
    ctrl._h[:] = [-1.0, -1.0, 1, 1]
    msg = ctrl._diagnose(ctrl.last_linearisation)
    assert "stability" in msg and "front edge" in msg and "rear edge" in msg


def test_margin_violated_blocks_only_worsening(robot):
    ctrl = WholeBodyController(robot, LUNAR_G)
    q = (0.0, math.radians(30), 7.5)
    n = np.array([-1.0, 0.0, 0.0])
    res = ctrl.step(SensedState((0, 0, 0), q, (-15.0, 0, 0)), TipVelocityTask(n, [0, 0, 1], [0.05, 0, 0]))
    assert res.ok and res.margin < robot.stability_margin
    assert "violated" in res.reason
    assert res.predicted_margin >= res.margin - 1e-9
    assert res.achieved_task_velocity[0] < 0.05


@pytest.mark.parametrize("solver", available())
def test_backends_agree(robot, rng, solver):
    ref = WholeBodyController(robot, LUNAR_G, solver="daqp")
    other = WholeBodyController(robot, LUNAR_G, solver=solver)
    for _ in range(15):
        pose, q, f, n = random_case(rng, robot)
        task = TipVelocityTask(n, rng.normal(size=3), rng.normal(0, 0.03, 3))
        s = SensedState(pose, tuple(q), tuple(f))
        r1, r2 = ref.step(s, task), other.step(s, task)
        assert r1.ok == r2.ok
        if r1.ok:
            assert np.allclose(r1.qdot, r2.qdot, atol=1e-5)


def test_unknown_solver_is_refused(robot):
    from wbc.errors import WbcError

    with pytest.raises(WbcError, match="choose one of"):
        WholeBodyController(robot, LUNAR_G, solver="nope")


def _integrate(pose, q, qdot, dt):
    v, w = qdot[0], qdot[1]
    x, y, th = pose
    return (x + dt * v * math.cos(th), y + dt * v * math.sin(th), th + dt * w), tuple(
        np.asarray(q) + dt * qdot[2:]
    )


def test_drive_a_path_with_the_boom_stowed(robot):
    ctrl = WholeBodyController(robot, LUNAR_G, dt=0.02)
    s = np.linspace(0, 1, 30)
    path = np.column_stack([3 * s, 1.5 * s**2, np.arctan2(3.0 * s, 3.0)])
    task = BasePathTask(path, speed=0.25)
    stow = (0.0, 0.0, robot.extension_limits[0])
    pose, q = (0.0, 0.05, 0.0), stow
    for _ in range(3000):
        res = ctrl.step(SensedState(pose, q), task, [BoomJointTask(stow, weight=1.0)])
        assert res.ok and res.base_twist[1] == 0.0
        pose, q = _integrate(pose, q, res.qdot, ctrl.dt)
        if task.done(pose):
            break
    assert task.done(pose)
    assert np.allclose(q, stow, atol=1e-6)


def test_deploy_to_a_joint_target(robot):
    ctrl = WholeBodyController(robot, LUNAR_G, dt=0.02)
    target = BoomJointTask((0.4, 0.5, 5.0), gain=2.0)
    pose, q = (1.0, 2.0, 0.3), (0.0, 0.0, robot.extension_limits[0])
    for _ in range(3000):
        res = ctrl.step(SensedState(pose, q), target, [BaseHoldTask()])
        assert res.ok
        pose, q = _integrate(pose, q, res.qdot, ctrl.dt)
        if target.done(q, robot):
            break
    assert target.done(q, robot)
    assert np.allclose(pose, (1.0, 2.0, 0.3), atol=1e-6)


def test_never_raises_never_nan(robot, rng):
    """Garbage in (joints beyond limits, huge or NaN forces, odd poses): finite out, no exception."""
    ctrl = WholeBodyController(robot, LUNAR_G)
    tasks = [
        TipVelocityTask([-1, 0, 0], [0, 0, 1], [0.05, 0.0, 0.0]),
        BoomJointTask((3.0, 2.0, 12.0), gain=10.0),
        BasePathTask(np.array([[0, 0, 0], [1, 0, 0]]), speed=0.3),
    ]
    for k in range(200):
        q = rng.uniform([-4, -2, -1], [4, 2, 15])
        f = rng.normal(0, 10 ** rng.uniform(-1, 3), 3)
        if k % 17 == 0:
            f[k % 3] = np.nan
        pose = (rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-10, 10))
        res = ctrl.step(SensedState(pose, tuple(q), tuple(f)), tasks[k % 3])
        assert np.all(np.isfinite(res.qdot)) and np.all(np.isfinite(res.achieved_task_velocity))
        if not res.ok:
            assert np.all(res.qdot == 0) and res.reason
        else:
            lim = np.array([robot.max_speed, robot.max_yaw_rate, *robot.joint_rates])
            assert np.all(np.abs(res.qdot) <= lim + 1e-8)


def test_drive_a_reeds_shepp_style_path_with_a_reversal(robot):
    """Forward, then a cusp and backward (heading kept): the tracker drives the reverse leg backward."""
    ctrl = WholeBodyController(robot, LUNAR_G, dt=0.02)
    fwd = np.column_stack([np.linspace(0, 2, 11), np.zeros(11), np.zeros(11)])
    back = np.column_stack(
        [np.linspace(2, 1, 6)[1:], np.zeros(5), np.zeros(5)]
    )  # straight back, same heading
    path = np.vstack([fwd, back])
    task = BasePathTask(path, speed=0.2)
    stow = (0.0, 0.0, robot.extension_limits[0])
    pose, q = (0.0, 0.0, 0.0), stow
    went_backward = False
    for _ in range(4000):
        res = ctrl.step(SensedState(pose, q), task, [BoomJointTask(stow)])
        assert res.ok and res.base_twist[1] == 0.0
        went_backward |= res.qdot[0] < -0.05
        pose, q = _integrate(pose, q, res.qdot, ctrl.dt)
        if task.done(pose):
            break
    assert went_backward
    assert task.done(pose)
    assert math.hypot(pose[0] - 1.0, pose[1]) < 0.05 and abs(pose[2]) < 0.05


def test_an_identified_softer_boom_sags_more_in_the_qp(robot):
    """set_boom_stiffness: the statics use the new springs from the next tick on (twice the
    compliance, about twice the sag), the kinematic model stays; bad values are refused."""
    ctrl = WholeBodyController(robot, LUNAR_G)
    sensed = SensedState((0, 0, 0), (0.0, 0.2, 6.0), (0.0, 0.0, 0.0))
    task = BoomJointTask((0.0, 0.2, 6.0))
    before = ctrl.step(sensed, task)
    ctrl.set_boom_stiffness(robot.yaw_stiffness / 2.0, robot.pitch_stiffness / 2.0)
    after = ctrl.step(sensed, task)
    assert before.ok and after.ok
    assert after.deflection[1] < 0.0 and before.deflection[1] < 0.0  # the boom sags downward
    assert after.deflection[1] / before.deflection[1] == pytest.approx(2.0, rel=0.15)
    assert ctrl.robot.pitch_stiffness == robot.pitch_stiffness / 2.0
    assert ctrl.robot.mass == robot.mass
    with pytest.raises(WbcError, match="pitch stiffness"):
        ctrl.set_boom_stiffness(100.0, 0.0)
