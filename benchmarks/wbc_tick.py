"""Whole-body controller tick time, per QP backend, side by side with Pink's ``solve_ik``.

One "tick" is what the mission runner pays every 2 ms: the model update
(boom deflection, Pinocchio kinematics at the deflected configuration), the
QP build (tasks, bounds, the stability rows) and the solve. The sequence of
sensed states is a sweep stroke up a vertical face at 5 m reach with a
2 N contact force plus sensor noise.

Pink (``pin-pink``, benchmark-only extra) gets the same robot model, the same
tasks (tip velocity as a frame task, base hold, boom posture), the same
limits (configuration, velocity, no sideways base velocity) and the same
stability rows (computed by our deflection and CoP code, as a Pink ``Limit``),
solved with the same backend (DAQP). Pink solves one weighted QP; ours is a
strict lexicographic cascade (usually one QP, see ``wbc/controller.py``).

Rows besides the backends: ``daqp-qpsolvers`` (the default backend called
through qpsolvers' DAQP interface instead of DAQP's own ``daqp.solve``) and
``reference`` (that, plus Pinocchio kinematics instead of the closed form: the
slow path the fast one is tested against).

Times are wall clock (``perf_counter_ns``) per tick; the CPU time of the
thread is printed too, since the machine may be shared. The backends and Pink
run in 5 interleaved rounds (each on a fifth of the stroke) so that
they share any background load alike. Usage::

    python benchmarks/wbc_tick.py [--ticks 3000] [--sections]

``--sections`` prints instead where the default backend's tick spends its
time (median per section, measured in context).

The last line is ``wbc_tick median_us=M p99_us=P pink_median_us=Q ratio=R``
(default backend vs Pink, ratio = M / Q).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

from wbc.controller import SensedState, WholeBodyController
from wbc.cop import linearise_cop
from wbc.deflection import _newton
from wbc.model import RobotState, to_pinocchio_q
from wbc.params import RobotParams
from wbc.solvers import DEFAULT_SOLVER, _qpsolvers_backend, available
from wbc.tasks import BaseHoldTask, BoomPostureTask, TipVelocityTask

GRAVITY = 1.62  # [m/s^2]
DT = 1.0 / 500.0  # [s]


def stroke_states(robot: RobotParams, n: int, seed: int = 0) -> list[tuple[SensedState, np.ndarray]]:
    """Sensed states along a vertical stroke on a face 5 m ahead, and the commanded task velocity."""
    rng = np.random.default_rng(seed)
    normal = np.array([-1.0, 0.0, 0.0])  # the face looks back at the rover
    out = []
    for k in range(n):
        s = k / max(n - 1, 1)
        pitch = -0.1 + 0.6 * s  # [rad]
        ext = 5.0 / math.cos(pitch)  # pad on the plane x = pivot + 5 m
        q = (0.05 * math.sin(6 * s), pitch, ext)
        force = (2.0 + rng.normal(0, robot.force_noise)) * normal + rng.normal(0, robot.force_noise, 3)
        v = np.array([0.01 * math.sin(20 * s), 0.05, 0.0])  # [v_n, v_t, v_l]
        out.append((SensedState((0.0, 0.0, 0.0), q, tuple(force)), v))
    return out


def percentile(a: list[float], p: float) -> float:
    return float(np.percentile(np.asarray(a), p))


#: rows besides the backends: the default backend through qpsolvers' DAQP interface (what the direct
#: DAQP call saves), and the reference path (Pinocchio kinematics + qpsolvers' DAQP; equal results to 1e-10,
#: tests/wbc/test_fast_path.py)
EXTRA_ROWS = ("daqp-qpsolvers", "reference")


def time_ours(robot, states, solver):
    ctrl = WholeBodyController(robot, GRAVITY, solver="daqp" if solver in EXTRA_ROWS else solver, dt=DT)
    if solver in EXTRA_ROWS:
        ctrl._solve = _qpsolvers_backend("daqp")
    if solver == "reference":
        ctrl._closed_form = False
    task = TipVelocityTask([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    secondary = [BaseHoldTask(), BoomPostureTask()]
    wall, cpu, worst, qdots = [], [], 0.0, []
    for sensed, v in states:
        task.set_velocity(v)
        t0, c0 = time.perf_counter_ns(), time.thread_time_ns()
        res = ctrl.step(sensed, task, secondary)
        c1, t1 = time.thread_time_ns(), time.perf_counter_ns()
        wall.append((t1 - t0) * 1e-3)
        cpu.append((c1 - c0) * 1e-3)
        if res.ok:
            x = res.qdot
            viol = max(
                float(np.max(ctrl._G @ x - ctrl._h)), float(np.max(ctrl._lb - x)), float(np.max(x - ctrl._ub))
            )
            worst = max(worst, viol)
        qdots.append(res.qdot)
    return wall, cpu, worst, np.array(qdots)


def time_pink(robot, states):
    import pink
    from pink.limits import ConfigurationLimit, Limit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    ctrl = WholeBodyController(robot, GRAVITY, dt=DT)  # only its model and constraint objects are used
    model = ctrl.model.model
    data = model.createData()
    cols = [0, 2, 3, 4, 5]

    class NoSideways(Limit):
        """v_y = 0 (differential drive) as two inequalities."""

        def __init__(self):
            self.G = np.zeros((2, model.nv))
            self.G[0, 1], self.G[1, 1] = 1.0, -1.0
            self.h = np.zeros(2)

        def compute_qp_inequalities(self, configuration, dt):
            return self.G, self.h

    class Stability(Limit):
        """The same deflected-CoP rows as ours (G q̇ ≤ h, q̇ = Δq[cols] / dt)."""

        def __init__(self):
            self.G = np.zeros((4, model.nv))
            self.h = np.zeros(4)

        def set(self, G, h):  # noqa: N803
            self.G[:, cols] = G / DT
            self.h[:] = h

        def compute_qp_inequalities(self, configuration, dt):
            return self.G, self.h

    stab = Stability()
    limits = [ConfigurationLimit(model), VelocityLimit(model), NoSideways(), stab]
    # Pink minimises sum ||c (J dq + gain e)||^2 with dq = v dt: cost c = sqrt(w) / dt gives our weights w;
    # the top task, strict in ours, gets a weight 1e4 times the base hold's.
    tip = FrameTask("pad", position_cost=100.0 / DT, orientation_cost=0.0)
    base = FrameTask("base", position_cost=1.0 / DT, orientation_cost=1.0 / DT)
    mid = 0.5 * (np.asarray(robot.joint_lower) + np.asarray(robot.joint_upper))
    posture = PostureTask(cost=0.1 / DT, gain=0.5 * DT)  # our BoomPostureTask: weight 1e-2, gain 0.5 /s
    q0 = to_pinocchio_q((0, 0, 0), mid)
    posture.set_target(q0)
    tasks = [tip, base, posture]
    normal = np.array([-1.0, 0.0, 0.0])
    tangent = np.array([0.0, 0.0, 1.0])
    frame = np.array([-normal, tangent, np.cross(normal, tangent)])
    configuration = pink.Configuration(model, data, q0)
    delta = (0.0, 0.0)
    wall, cpu, qdots = [], [], []
    G, h = ctrl._G, ctrl._h
    for sensed, v in states:
        t0, c0 = time.perf_counter_ns(), time.thread_time_ns()
        # same model update as ours: deflection, kinematics at the deflected configuration
        x, y, th = sensed.base_pose
        qy, qp, qe = sensed.q_boom
        f = np.array(sensed.wrist_force)
        dy, dp, _, _, _, torques = _newton(th + qy, qp, qe, f, robot, GRAVITY, delta, 8)
        delta = (dy, dp)
        qa = (qy + dy, qp + dp, qe)
        state = RobotState(ctrl.model, (x, y, th), qa)
        lin = linearise_cop(state, f, robot, GRAVITY, normal, True, torques)
        ctrl.stability.fill(lin, G, h)
        stab.set(G, h)
        configuration.update(to_pinocchio_q((x, y, th), qa))
        pad = configuration.get_transform_frame_to_world("pad").copy()
        pad.translation = pad.translation + DT * (frame.T @ v)
        tip.set_target(pad)
        base.set_target(configuration.get_transform_frame_to_world("base"))
        vel = pink.solve_ik(configuration, tasks, DT, solver="daqp", limits=limits, safety_break=False)
        c1, t1 = time.thread_time_ns(), time.perf_counter_ns()
        wall.append((t1 - t0) * 1e-3)
        cpu.append((c1 - c0) * 1e-3)
        qdots.append(vel[cols])
    return wall, cpu, np.array(qdots)


#: ``--sections``: (start of a line in ``WholeBodyController._step``, the section that ends there)
SECTION_MARKS = (
    ("        # 1. deflection", "parse inputs"),
    ("        q_act = (qy + dy", "deflection Newton"),
    ("        self.last_state = state", "kinematics"),
    ("        # 2. tasks", "(tick context)"),
    ("        # 3. constraints", "top task"),
    ("        self.last_linearisation = lin", "CoP linearisation"),
    ("        bounds = self.joint_limits", "stability rows"),
    ("        # priority-2", "bounds"),
    ("        # 4. lexicographic", "secondary tasks"),
    ("        # the CoP change", "QP solve"),
    ("        if dc is None:", "feasibility check"),
    ("        achieved = ", "(cascade)"),
    ("        reason, active = ", "achieved, residual, prediction"),
    ("        return WbcResult(xs", "reason"),
)


def time_sections(robot, states, rounds: int = 3) -> None:
    """Median time of each section of one tick, in context (a copy of ``wbc.controller`` with a timer
    read at each :data:`SECTION_MARKS` line; the reads cost about 0.1 us each)."""
    import collections
    import inspect
    import types

    import wbc.controller as wc

    lines, in_step = [], False
    for line in inspect.getsource(wc).split("\n"):
        in_step = line.startswith("    def _step(") or (in_step and not line.startswith("    def "))
        if in_step and line.startswith("        robot, g, dt = self.robot"):
            lines.append("        _T.clear(); _T.append(('', _pc()))")
        for mark, label in SECTION_MARKS if in_step else ():
            if line.startswith(mark):
                lines.append(" " * (len(line) - len(line.lstrip())) + f"_T.append(({label!r}, _pc()))")
        lines.append(line)
    mod = types.ModuleType("wbc_controller_timed")
    mod.__dict__.update(_T=[], _pc=time.perf_counter_ns)
    exec(compile("\n".join(lines), "wbc_controller_timed", "exec"), mod.__dict__)  # our own source, timed
    marks = mod.__dict__["_T"]
    ctrl = mod.WholeBodyController(robot, GRAVITY, dt=DT)
    task = TipVelocityTask([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    secondary = [BaseHoldTask(), BoomPostureTask()]
    per_label, whole, order = collections.defaultdict(list), [], []
    for k in range(rounds + 1):
        for sensed, v in states:
            task.set_velocity(v)
            t0 = time.perf_counter_ns()
            ctrl.step(sensed, task, secondary)
            t1 = time.perf_counter_ns()
            if k == 0:
                continue  # warm-up round
            whole.append((t1 - t0) * 1e-3)
            tick = collections.Counter()
            for (_, a), (label, b) in zip(marks, marks[1:], strict=False):
                tick[label] += (b - a) * 1e-3
                if label not in order:
                    order.append(label)
            for label in order:
                per_label[label].append(tick.get(label, 0.0))
    print(f"{'section of a tick (default backend)':<36}{'median_us':>10}")
    for label in order:
        print(f"{label:<36}{np.median(per_label[label]):>10.2f}")
    print(f"{'sum of the medians':<36}{sum(np.median(per_label[x]) for x in order):>10.2f}")
    print(f"{'whole tick (with the timer reads)':<36}{np.median(whole):>10.2f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ticks", type=int, default=3000, help="ticks per backend, e.g. 3000")
    parser.add_argument(
        "--sections", action="store_true", help="only the time of each section of a tick (profile)"
    )
    args = parser.parse_args(argv)
    robot = RobotParams()
    states = stroke_states(robot, args.ticks)
    if args.sections:
        time_sections(robot, states)
        return 0
    warm = stroke_states(robot, 300, seed=1)
    print(f"# load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores", file=sys.stderr)
    names = [*available(), *EXTRA_ROWS]
    for name in names:  # warm-up (imports, caches)
        time_ours(robot, warm, name)
    time_pink(robot, warm)
    # Interleaved rounds: every backend and Pink see the same share of the (shared) machine's load.
    rounds = 5
    size = -(-len(states) // rounds)
    chunks = [states[k * size : (k + 1) * size] for k in range(rounds)]  # consecutive ticks of the stroke
    rows = {name: ([], [], 0.0, []) for name in names}
    p_wall, p_cpu, p_q = [], [], []
    for k, chunk in enumerate(chunks):
        print(f"# round {k + 1}/{rounds}", file=sys.stderr)
        for name in names:
            w, c, worst, q = time_ours(robot, chunk, name)
            acc = rows[name]
            rows[name] = (acc[0] + w, acc[1] + c, max(acc[2], worst), acc[3] + [q])
        w, c, q = time_pink(robot, chunk)
        p_wall += w
        p_cpu += c
        p_q.append(q)
    rows = {n: (w, c, worst, np.vstack(q)) for n, (w, c, worst, q) in rows.items()}
    p_q = np.vstack(p_q)
    ref = rows[DEFAULT_SOLVER][3]
    print(
        f"{'backend':<16}{'median_us':>10}{'p99_us':>10}{'cpu_med_us':>11}{'max_viol':>11}{'|dq-daqp|':>11}"
    )
    for name, (wall, cpu, worst, q) in rows.items():
        diff = float(np.median(np.max(np.abs(q - ref), axis=1)))
        print(
            f"{name:<16}{np.median(wall):>10.1f}{percentile(wall, 99):>10.1f}{np.median(cpu):>11.1f}"
            f"{worst:>11.1e}{diff:>11.1e}"
        )
    print(
        f"{'pink solve_ik':<16}{np.median(p_wall):>10.1f}{percentile(p_wall, 99):>10.1f}"
        f"{np.median(p_cpu):>11.1f}"
        f"{'-':>11}{float(np.median(np.max(np.abs(p_q - ref), axis=1))):>11.1e}"
    )
    m = float(np.median(rows[DEFAULT_SOLVER][0]))
    p99 = percentile(rows[DEFAULT_SOLVER][0], 99)
    q = float(np.median(p_wall))
    print(f"wbc_tick median_us={m:.1f} p99_us={p99:.1f} pink_median_us={q:.1f} ratio={m / q:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
