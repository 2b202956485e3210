r"""Mission runner: executes a plan on the MuJoCo plant and measures how it went.

Flow (``spec/plan.md`` order): for each drive leg the base follows the
plan's path (pure pursuit on odometry, boom stowed); at each stance, for each
of its strokes:

1. **move** (``deploy`` for the first stroke of a stance): coordinated joint
   move to the stroke start held :data:`planner.timing.APPROACH_STANDOFF` off
   the face, aimed with the nominal sag model so the *sagging* boom lands there;
   then **align** in the air: look at the pad with the vision sensor for one bending period
   (the mean over a period cancels the boom's swing), correct the servos by the measured error
   through the sag model's Jacobian with a ramped move, and look again (:meth:`MissionRunner._align`);
   this absorbs the sag model's and the odometry's errors before the pad goes near the face;
2. **approach** along the inward normal at ``APPROACH_SPEED`` until the
   measured force exceeds the contact threshold;
3. **settle**: force admittance (:class:`control.admittance.NormalAdmittance`,
   gains scheduled on ``k_eq`` from :func:`control.stiffness.task_stiffness`
   with the stiffnesses the controller *assumes*) for ``SETTLE_TIME``;
4. **sweep**: admittance on the normal axis, the vision-based tangential loop
   (:class:`control.tangential.TangentialLoop`) along the stroke;
5. **lift off** at ``LIFT_SPEED`` back to the standoff.

Then the boom stows and the next leg starts. Safety: a measured force above
``force_limit`` retracts and re-approaches; a lost contact re-approaches; a
missing force reading holds, and after :data:`FORCE_STALE` retracts; the base
stability margin (deflected-boom model of :mod:`wbc.deflection` with the
measured force) below ``robot.stability_margin`` stops pushing and retracts.
Boom moves come from :func:`sim.boom_route.boom_route` (a stroke without a clear
move to it is skipped); a push felt during a move stops it, frees the pad along
the face normal and re-zeroes the wrist sensor (:mod:`sim.force_guard`); the
rover drives only with the boom stowed on the encoders, and a stow that cannot
finish ends the mission where it stands (:mod:`sim.stow_guard`). The plant's
collision episodes (:mod:`sim.collisions`) are events and metrics.

The controller sees only :class:`sim.sensors.Readings`; the plant's true
state goes only into the log and the metrics.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from control.boom_observer import BoomObserver
from control.compliance import ComplianceEstimator
from control.errors import ControlError, InputError, LunarsweepError
from control.params import MissionParams
from control.phases import Phase, PhaseConfig
from control.stiffness import NormalStiffness
from control.stroke import Stroke
from control.stroke_controller import StrokeController
from control.tangential import TangentialGains
from planner import timing
from planner.boompath import BoomPathError
from planner.boomshape import air_servo
from planner.coverage import coverage_areas
from planner.deploylook import SOFTEST, look_prefix, softened
from planner.solids import own_face_tail, site_solids
from sim import force_guard
from sim.boom_route import boom_route, stow_route
from sim.force_guard import PAD_MASS, BumpDetector, ForceZero, bump_threshold, free_the_pad
from sim.metrics import METRICS_FORMAT, CoverageRaster, StrokeStats, pooled_after_contact
from sim.motion import JointMove, PathFollower, SagModel, boom_jacobian, inverse_jacobian
from sim.perturb import PlantPerturbation
from sim.plant import Plant, PlantConfig
from sim.sensors import Readings, SensorSuite
from sim.stow_guard import STOW_ATTEMPTS, boom_stowed, stow_error
from wbc.controller import SensedState, WholeBodyController
from wbc.deflection import deflect, deflected_margin_force, deflected_q
from wbc.kinematics import forward, inverse, pivot_position
from wbc.params import RobotParams
from wbc.tasks import BaseHoldTask, Task, TickContext, TipVelocityTask

#: phase names; the log's ``phase`` array holds indices into this tuple
PHASES = (
    "idle",
    "drive",
    "deploy",
    "approach",
    "settle",
    "sweep",
    "liftoff",
    "move",
    "stow",
    "hold",
    "retract",
    "align",
)
PH = {name: i for i, name in enumerate(PHASES)}
#: control.phases.Phase code -> our phase name
PHASE_OF = {int(p): p.name.lower() for p in Phase}
#: a force reading older than this retracts [s]
FORCE_STALE = 0.5
#: contact counts as lost after this long below 10 % of F_d during a sweep [s]
LOSS_TIME = 0.3
#: log decimation: one log row every this many control ticks
LOG_EVERY = 5
_new = tuple.__new__  # _new(SensedState, values) = SensedState(*values), without namedtuple's __new__
#: gain of the in-plane position hold during approach and settle [1/s]
HOLD_GAIN = 1.0
#: extra approach distance beyond the standoff before giving up [m]
APPROACH_EXTRA = 0.25
MAX_RETRIES = 3
#: a boom move stopped by a push is tried again (after the pad was freed) this many times in all
MOVE_ATTEMPTS = 2
#: in-air alignment before each approach (vision, see :meth:`MissionRunner._align`): the pad's mean
#: position over one bending period must be this close to the standoff point along the face normal ...
ALIGN_NORMAL_TOL = 0.02  # [m]
#: ... and in the face plane ...
ALIGN_PLANE_TOL = 0.03  # [m]
#: ... and its swing about that mean (largest deviation in the window) at most this [m]
ALIGN_SWING_TOL = 0.03
#: at most this many looks (one bending period each) and corrective moves per stroke
ALIGN_MAX_LOOKS = 5
#: a compliance estimate is put to use when it moved by more than this fraction from the one in use
COMPLIANCE_APPLY_STEP = 0.1
#: ... and by more than this many of its standard deviations (3: at 2, a 2.4-sigma look on the 1.2 m
#: boom with a camera 4x noisier than assumed was put to use, x0.40 for a true x1.0)
COMPLIANCE_APPLY_SIGMAS = 3.0


class SimulationError(LunarsweepError):
    """The mission could not be run (the plan and the scenario disagree, the plant failed...)."""


class MissionAbort(Exception):
    """Internal: stop the mission where it stands (tip-over, a stow that cannot finish); the message is
    the reason."""


def _plan_robot_mission(plan: dict, scenario) -> tuple[RobotParams, MissionParams]:
    try:
        robot = RobotParams.from_scenario(plan["robot"])
        mission = MissionParams.from_scenario(plan["mission"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"plan: 'robot' or 'mission' block missing or invalid ({exc})") from exc
    return robot, mission


class MissionRunner:
    """One simulated mission (see :func:`simulate_plan`)."""

    def __init__(
        self,
        plan: dict,
        scenario,
        *,
        seed: int = 0,
        perturbation: PlantPerturbation | None = None,
        progress: Callable[[str], None] | None = None,
        max_strokes: int | None = None,
        config: PlantConfig | None = None,
        controller: str = "wbc",
        wbc_every: int = 1,
        tangential_gains: TangentialGains | None = None,
        boom_q0=None,
    ) -> None:
        # boom_q0: the plant's initial servo joints [yaw, pitch, ext] (None: stowed), for single-stroke
        # trials that start deployed (sim.stroke_trial)
        self.plan = plan
        #: the whole-body QP runs every ``wbc_every`` control ticks (1 = every tick)
        self.wbc_every = max(1, int(wbc_every))
        self.scenario = scenario
        self.robot, self.mission = _plan_robot_mission(plan, scenario)
        self.gravity = float(scenario.site.gravity)
        self.pert = perturbation or PlantPerturbation()
        self.progress = progress or (lambda msg: None)
        self.max_strokes = max_strokes
        self.dt = 1.0 / self.mission.admittance_rate
        self._jac_every = max(1, int(0.1 / self.dt))  # ticks between refreshes of the joint map (10 Hz)
        self.strokes = {s["id"]: s for s in plan.get("strokes", [])}
        self.stance_of = {st["id"]: st["pose"] for st in plan.get("stances", []) if isinstance(st, dict)}
        start = scenario.site.start
        self.plant = Plant(
            self.robot,
            scenario.panels,
            self.gravity,
            self.pert,
            config or PlantConfig(),
            base_pose=start,
            solids=site_solids(scenario),
            q0=timing.stow_q(self.robot) if boom_q0 is None else boom_q0,
        )
        self.sensors = SensorSuite(self.plant, self.mission.tangential_rate, seed)
        self.sag = SagModel(self.robot, self.gravity)  # nominal: what the controller assumes
        #: servo joints the plan routes the next boom move from (the stowed boom, then the last stroke's
        #: end standoff; sim.boom_route), None when unknown
        self._route_ref = timing.stow_q(self.robot) if boom_q0 is None else None
        self._routed_for: tuple = (1.0, scenario)  # (compliance scale, the scenario routed in)
        self._q_pre = None
        self._accounted = False  # a stance's time has been added to planned_time (the first one has the look)
        #: the robot as the controller currently believes it: the nominal one with the boom stiffnesses
        #: identified from the sag the in-air looks see (control.compliance, :meth:`_identify`)
        self.ctrl_robot = self.robot
        self.compliance = ComplianceEstimator(self.robot.vision_noise)
        self._applied_scale = 1.0
        self._aim_rigid: np.ndarray | None = None
        self.rates = np.asarray(self.robot.joint_rates, dtype=float)
        self.t = 0.0
        self.tick = 0
        self.tipped = False
        self.min_wheel = math.inf
        self.max_force = 0.0
        self.sweep_sq, self.sweep_n = 0.0, 0
        self.stats: list[StrokeStats] = []
        self.cur: StrokeStats | None = None
        self.stroke_index = -1
        self.events: list[dict] = []
        self.raster = CoverageRaster(scenario.panels, self.robot.pad_width)
        self.panel_index = {p.id: k for k, p in enumerate(scenario.panels)}
        self._last_mark: tuple[int, tuple[float, float]] | None = None
        self._tangent_uv = np.array([0.0, 1.0])
        # (centre, u, v) of each panel as floats, for the per-tick coverage mark
        self._panel_axes = [(p.center.tolist(), p.u.tolist(), p.v.tolist()) for p in scenario.panels]
        #: servo offset [yaw, pitch, ext] the in-air alignment found at this stance (sag model and
        #: odometry errors), applied to the next stroke's aim; reset at every stance
        self._aim_bias = np.zeros(3)
        self.log: dict[str, list] = {
            k: []
            for k in (
                "t",
                "force",
                "force_true",
                "force_desired",
                "phase",
                "stroke",
                "q",
                "qdot_cmd",
                "tip",
                "base",
                "wheel_loads",
                "vn_cmd",
                "tilt",
            )
        }
        self.readings: Readings = self.sensors.read(0.0)
        #: the executive's zero of the wrist sensor (re-taken in free air after a stopped move)
        self.zero = ForceZero()
        self._bump_thr = bump_threshold(self.mission.force, self.robot.force_noise)
        self._weight_z = -PAD_MASS * self.gravity  # what the sensor reads of the pad's weight (along z) [N]
        #: outward normal of the face of the stroke under way (the pad axis once seated), else None
        self.face_normal: np.ndarray | None = None
        #: that of the last stroke's face (a push after a stroke is most likely from it)
        self.last_face_normal: np.ndarray | None = None
        #: why the mission ended early (``None``: it did not)
        self.aborted: str | None = None
        #: largest true wrist force over the mission and per phase [N]; smallest sampled wheel load per phase
        self.max_wrist_force = 0.0
        self.max_wrist_by_phase: dict[str, float] = {}
        self.min_wheel_by_phase: dict[str, float] = {}
        #: (collision, its event, the stroke's copy of the event) in order
        self._collision_events: list = []
        self.executed_strokes: list[dict] = []
        self.executed_drives: list[dict] = []
        self.planned_time = 0.0
        self.sweep_segments: list[dict] = []
        #: "wbc" (the whole-body QP every tick) or "resolved_rate" (inverse Jacobian, no stability rows)
        self.controller = controller
        if controller not in ("wbc", "resolved_rate"):
            raise InputError(f"controller must be 'wbc' or 'resolved_rate', got {controller!r}")
        self.wbc = WholeBodyController(self.robot, self.gravity, dt=self.dt) if controller == "wbc" else None
        self.wbc_failures = 0
        # while the pad works the base holds still: the boom alone realises the tip task (the
        # default posture task would trade base motion for boom posture in the task's null space)
        self._secondary = [BaseHoldTask(weight=1.0)]
        # the planner's time model (planner.timing) sets the approach and lift-off speeds
        self.tangential_gains = tangential_gains
        self._deadline = math.inf  # [s] run_stroke's time limit
        #: called with the runner after every control tick (diagnosis scripts record the plant there)
        self.tick_probe: Callable[[MissionRunner], None] | None = None
        #: friction decoupling settings of the stroke controllers (None: control.shear's defaults)
        self.shear_gains = None
        #: bending damping settings of the stroke controllers (None: control.boom_damping's defaults;
        #: False: no observer and no damping)
        self.damping_gains = None
        # The release threshold of LIFTOFF/RETRACT sits at least 5 sigma of the force noise above
        # zero: at 0.1 F_d = 0.1 N (F_d = 1 N, sigma = 0.05 N) a single noisy sample resets the
        # "released" count and the lift-off never ends (it aborts after 1.5 m).
        # Contact counts as lost below the same threshold: a force that dips to 0.4 N while it builds up
        # at 2 N (the soft boom's bending mode rings after the touch) is still contact, which the
        # admittance handles; only a real separation re-approaches.
        release = min(0.25, max(0.1, 5.0 * self.robot.force_noise / self.mission.force))
        self.phase_config = PhaseConfig(
            approach_speed=timing.APPROACH_SPEED,
            liftoff_speed=timing.LIFT_SPEED,
            liftoff_distance=timing.APPROACH_STANDOFF,
            release_fraction=release,
            loss_fraction=release,
        )

    # ------------------------------------------------------------------ ticking
    def _step(self, phase: str, v: float, w: float, qdot, fd: float = math.nan, vn: float = 0.0) -> Readings:
        """Command, advance the plant one control tick, read the sensors, log and measure."""
        p = self.plant
        p.command(v, w, qdot)
        p.step(self.dt)
        self.t = t = self.t + self.dt
        self.tick = tick = self.tick + 1
        r = self.sensors.read(t)
        if self.zero.active:
            r = self.zero.correct(r, self._pad_axis(r))
        self.readings = r
        f_wrist = p.wrist_force_norm()
        if f_wrist > self.max_wrist_force:
            self.max_wrist_force = f_wrist
        if f_wrist > self.max_wrist_by_phase.get(phase, -1.0):
            self.max_wrist_by_phase[phase] = f_wrist
        if p.collisions.new:
            self._collided(phase)
        f_true = p.contact_normal_force
        if f_true > self.max_force:
            self.max_force = f_true
        in_sweep = phase == "sweep"
        cur = self.cur
        if cur is not None:
            cur.add(t, f_true, in_sweep)
            if in_sweep:
                e = f_true - cur.fd
                self.sweep_sq += e * e
                self.sweep_n += 1
            if p.contact_panel >= 0 and f_true > 0.5 * cur.fd and tick % 5 == 0:
                self._mark_coverage(p)
        # the tilt (an acos) only where it is logged or could exceed the tip-over limit
        tilt = p.base_tilt() if p.base_up_z() < p.tilt_check_z else 0.0
        if tick % LOG_EVERY == 0:
            wl = p.wheel_loads()
            loads = wl.tolist()
            lo = min(loads) if not math.isnan(sum(loads)) else math.nan  # = float(wl.min()), cheaper
            self.min_wheel = min(self.min_wheel, lo)
            if not lo >= self.min_wheel_by_phase.get(phase, math.inf):
                self.min_wheel_by_phase[phase] = lo
            tilt = p.base_tilt()
            L = self.log
            L["t"].append(t)
            L["force"].append(math.nan if r.force is None else r.force)
            L["force_true"].append(f_true)
            L["force_desired"].append(fd)
            L["phase"].append(PH[phase])
            L["stroke"].append(self.stroke_index)
            L["q"].append(r.q)
            L["qdot_cmd"].append(np.array([v, w, *qdot], dtype=float))  # [v, ω, boom rates]
            L["tip"].append(np.full(3, math.nan) if r.tip is None else r.tip)
            L["base"].append(p.base_pose())
            L["wheel_loads"].append(wl)
            L["vn_cmd"].append(vn)
            L["tilt"].append(tilt)
        if tilt > p.config.tilt_tipped and not self.tipped:
            self.tipped = True
            self._event("tipped", f"base tilt {math.degrees(tilt):.1f} deg")
            raise MissionAbort("the rover tipped over")
        if t > self._deadline:
            self._event("time_limit", "the stroke was still running at its time limit: cut off")
            raise MissionAbort("the stroke's time limit")
        if self.tick_probe is not None:
            self.tick_probe(self)
        return r

    def step_boom(self, phase: str, qdot) -> Readings:
        """One control tick with the base still and the boom servos at ``qdot`` [rad/s, rad/s, m/s]."""
        return self._step(phase, 0.0, 0.0, qdot)

    def event(self, name: str, detail: str = "") -> None:
        """Log an event of the mission (and of the stroke under way)."""
        self._event(name, detail)

    def _pad_axis(self, r: Readings) -> np.ndarray:
        """The pad axis the normal reading is taken along: the stroke's face normal, else the boom axis
        reversed (encoders)."""
        if self.face_normal is not None:
            return self.face_normal
        psi, th = float(r.base[2]) + float(r.q[0]), float(r.q[1])
        return -np.array([math.cos(psi) * math.cos(th), math.sin(psi) * math.cos(th), math.sin(th)])

    def _collided(self, phase: str) -> None:
        """Label the plant's new collision episodes with the stroke and phase, and log them."""
        for c in self.plant.collisions.take_new():
            c.stroke = self.cur.id if self.cur else None
            c.phase = phase
            self._event("collision", c.describe())
            stroke_ev = self.cur.events[-1] if self.cur is not None else None
            self._collision_events.append((c, self.events[-1], stroke_ev))
    def _mark_coverage(self, p: Plant) -> None:
        k = p.contact_panel
        (cx, cy, cz), (ux, uy, uz), (vx, vy, vz) = self._panel_axes[k]
        px, py, pz = p.pad_xyz()
        dx, dy, dz = px - cx, py - cy, pz - cz
        # the face coordinates (d @ u, d @ v) in floats: numpy's 3-term dot sums in this order
        su, sv = dx * ux + dy * uy + dz * uz, dx * vx + dy * vy + dz * vz
        last = self._last_mark
        if last is not None and last[0] == k and np.hypot(su - last[1][0], sv - last[1][1]) < 0.005:
            return
        self._last_mark = (k, (su, sv))
        self.raster.mark(k, su, sv, self._tangent_uv)

    def _event(self, name: str, detail: str = "") -> None:
        ev = {
            "t": round(self.t, 4),
            "stroke": self.cur.id if self.cur else None,
            "event": name,
            "detail": detail,
        }
        self.events.append(ev)
        if self.cur is not None:
            self.cur.event(self.t, name, detail)

    # --------------------------------------------------------------- motions
    def _bump_detector(self) -> Callable[[Readings], float | None]:
        """A fresh free-air push detector (:class:`sim.force_guard.BumpDetector`): the 3-axis wrist
        reading (zeroed) minus the pad's own weight (:data:`sim.force_guard.PAD_MASS`, the payload
        compensation of a wrist sensor: on Earth the pad's 0.2 N would otherwise read as a push once
        the boom points up) above ``max(0.3 F_d, 6 σ, 0.2 N)``."""
        return BumpDetector(self._bump_thr, self._weight_z)

    def _free_the_pad(self, phase: str) -> bool:
        """After a stopped move: back off along the face normal, re-zero in free air
        (:func:`sim.force_guard.free_the_pad`)."""
        hint = self.face_normal if self.face_normal is not None else self.last_face_normal
        return free_the_pad(self, phase, self.zero, self.ctrl_robot, self._bump_thr, self._weight_z, hint)

    def _joint_move(self, phase: str, q_target: np.ndarray) -> bool:
        """Coordinated joint move; a push felt on the way stops it, and the pad is freed along the face
        normal and the sensor re-zeroed (:meth:`_free_the_pad`).

        Returns:
            False when the move was stopped by a push.
        """
        if not self._free_before_move(phase):
            return False
        r = self.readings
        # ramps of one bending period at the start and at the target extension (no residual ringing)
        ta = timing.move_ramp_time(self.robot, float(r.q[2]))
        td = timing.move_ramp_time(self.robot, float(q_target[2]))
        mv = JointMove(self.t, r.q, q_target, self.rates, accel_time=ta, decel_time=td)
        t_end = self.t + mv.duration
        bumped = self._bump_detector()
        while self.t < t_end:
            rate = mv.rate(self.t)
            f = bumped(self.readings)
            if f is not None:
                self._event("bump", f"force {f:.2f} N during {phase}: move stopped, freeing the pad")
                self._free_the_pad(phase)
                return False
            if self.wbc is not None:
                res = self._wbc_step(BoomRateTask(rate), force_world=np.zeros(3))
                if not res.ok:
                    self._event("wbc_refused", f"{phase}: {res.reason}")
                    for _ in range(int(0.5 / self.dt)):
                        self._step(phase, 0.0, 0.0, np.zeros(3))
                    return False
                q0, q1, q2, q3, q4 = res.qdot.tolist()
                self._step(phase, q0, q1, (q2, q3, q4))
            else:
                self._step(phase, 0.0, 0.0, rate)
        # servo error correction: close the remaining gap on the encoders
        for _ in range(int(timing.MOVE_OVERHEAD / self.dt)):
            e = np.asarray(q_target) - self.readings.q
            if np.all(np.abs(e) < 1e-4):
                break
            self._step(phase, 0.0, 0.0, np.clip(5.0 * e, -self.rates, self.rates))
        return True

    def _free_before_move(self, phase: str) -> bool:
        """A push that persists before a boom move starts (the pad left resting on a face after a
        lift-off, a sensor offset) is resolved first (:meth:`_free_the_pad`); False when it could not be."""
        p = force_guard.contact_push(self.readings, self._weight_z)
        if p is None or float(np.linalg.norm(p)) <= self._bump_thr:
            return True
        self._event("bump", f"force {float(np.linalg.norm(p)):.2f} N before the {phase}: freeing the pad")
        return self._free_the_pad(phase)

    def _move_around(self, phase: str, q_target: np.ndarray, waypoints=None) -> bool:
        """Joint moves to ``q_target`` along ``waypoints`` (a clear route of
        :func:`sim.boom_route.boom_route`, ``q_target`` last; ``None``: the direct line)."""
        if waypoints is None:
            waypoints = [np.asarray(q_target, dtype=float)]
        y0, y1 = float(self.readings.q[0]), float(q_target[0])
        aside = [float(w[0]) for w in waypoints[:-1] if abs(w[0] - y0) > 1e-9 and abs(w[0] - y1) > 1e-9]
        if aside:
            self._event("detour", f"{phase}: around a face, boom turned aside to yaw {aside[0]:+.2f} rad")
        for w in waypoints:
            if not self._joint_move(phase, np.asarray(w, dtype=float)):
                return False
        return True

    def _drive(self, leg: dict) -> None:
        path = np.asarray(leg.get("path", []), dtype=float)
        if path.ndim != 2 or path.shape[1] != 3 or len(path) < 1:
            raise InputError(
                f"plan: drives[{leg.get('from')}->{leg.get('to')}].path must be a list of [x, y, yaw]"
            )
        follower = PathFollower(path, self.robot.max_speed, self.robot.max_yaw_rate)
        t_plan = float(leg.get("length", 0.0)) / self.robot.max_speed
        t_end = self.t + 3.0 * t_plan + 30.0
        self.progress(f"drive {leg.get('from')} -> {leg.get('to')} ({float(leg.get('length', 0.0)):.1f} m)")
        while True:
            if not boom_stowed(self.readings.q, self.robot):
                self._step("drive", 0.0, 0.0, np.zeros(3))
                where = stow_error(self.readings.q, self.robot)
                raise MissionAbort(f"the boom left its stowed pose while driving ({where})")
            v, w, done = follower.command(self.readings.base)
            if done:
                break
            if self.t > t_end:
                self._event("drive_timeout", f"leg {leg.get('from')}->{leg.get('to')} not finished")
                break
            self._step("drive", v, w, np.zeros(3))
        # brake: a few ticks at rest
        for _ in range(int(0.2 / self.dt)):
            self._step("drive", 0.0, 0.0, np.zeros(3))
        err = np.hypot(*(self.readings.base[:2] - path[-1, :2]))
        self._event("arrived", f"at {leg.get('to')}, position error {err:.3f} m")

    def _aim(self, point: np.ndarray, force_world=None) -> np.ndarray:
        """Servo joints that put the sagging boom's pad on ``point`` (nominal sag model).

        A point out of reach is aimed at the nearest joint limits; :attr:`_aim_point` is then the
        point the aim reaches (where the in-air alignment looks for the pad)."""
        base = self.readings.base
        q_rigid = inverse(base, point, self.robot)
        q_rigid = np.clip(q_rigid, self.robot.joint_lower, self.robot.joint_upper)
        self._aim_point = forward(base, q_rigid, self.robot)
        self._aim_rigid = q_rigid
        return np.clip(
            self.sag.servo_for(float(base[2]), q_rigid, force_world) + self._aim_bias,
            self.robot.joint_lower,
            self.robot.joint_upper,
        )

    def _look(self, window: float) -> tuple[np.ndarray, float, int, float] | str:
        """Hold the boom still and average the vision estimates over ``window`` [s] of capture time.

        Returns:
            ``(mean pad position (3,) [m], swing [m], frames, scatter [m])`` with the swing the largest
            deviation from the mean and the scatter the frames' standard deviation per axis (RMS over
            the axes; noise and swing); ``"collision"`` when the force sensor felt one meanwhile;
            ``"blind"`` when fewer than two vision frames came.
        """
        bumped = self._bump_detector()
        frames: list[np.ndarray] = []
        t_first = None
        hold = np.zeros(3)
        t_end = self.t + window + 2.0 * self.robot.vision_latency + 1.0  # no frames at all: give up
        while self.t < t_end:
            r = self._step("align", 0.0, 0.0, hold)
            f = bumped(r)
            if f is not None:
                self._event("bump", f"force {f:.2f} N while aligning: freeing the pad")
                self._free_the_pad("align")
                return "collision"
            if r.tip_fresh and r.tip is not None:
                t_first = r.tip_time if t_first is None else t_first
                frames.append(r.tip)
                if r.tip_time - t_first >= window:
                    break
        if len(frames) < 2:
            return "blind"
        pts = np.asarray(frames)
        mean = pts.mean(axis=0)
        scatter = math.sqrt(float(np.var(pts, axis=0, ddof=1).mean()))
        return mean, float(np.max(np.linalg.norm(pts - mean, axis=1))), len(frames), scatter

    def _identify(self, mean: np.ndarray, frames: int, scatter: float) -> None:
        """Update the boom compliance estimate from one look (:mod:`control.compliance`).

        The measured sag is the look's mean pad position minus the rigid forward kinematics of the
        encoders (held still during the look), weighted by the frames' own scatter where that is above
        the vision noise the controller assumes (a noisier camera or a swinging boom says less); the
        model's is the sag model's deflection at the same joints with the stiffnesses divided by the
        trial scale. A new estimate is put to use (sag model, ``k_eq`` and shear coupling, stability
        guard, whole-body QP) when it differs from the one in use by more than
        :data:`COMPLIANCE_APPLY_STEP` and by more than :data:`COMPLIANCE_APPLY_SIGMAS` of its own
        standard deviations; the aim offset of the stance is shifted so that the servo command at the
        current aim point stays what it was (the offset had absorbed the old model's error there).
        """
        base, q = self.readings.base, np.array(self.readings.q, dtype=float)
        yaw, nominal, g = float(base[2]), self.robot, self.gravity
        p_rigid = forward(base, q, nominal)

        def predict(scale: float) -> np.ndarray:
            d = deflect(yaw, q, np.zeros(3), self._scaled_robot(scale), g)
            if not d.converged:  # no equilibrium: the look says nothing
                return np.full(3, math.nan)
            return forward(base, deflected_q(q, d), nominal) - p_rigid

        s = self.compliance.add(np.asarray(mean, dtype=float) - p_rigid, predict, frames, scatter)
        sigma = self.compliance.sigma
        step = abs(s - self._applied_scale)
        if step <= COMPLIANCE_APPLY_STEP * self._applied_scale or step <= COMPLIANCE_APPLY_SIGMAS * sigma:
            return
        robot = self._scaled_robot(s)
        sag = SagModel(robot, g)
        if self._aim_rigid is not None:
            self._aim_bias -= sag.servo_for(yaw, self._aim_rigid) - self.sag.servo_for(yaw, self._aim_rigid)
        self.sag, self.ctrl_robot, self._applied_scale = sag, robot, s
        if self.wbc is not None:
            self.wbc.set_boom_stiffness(robot.yaw_stiffness, robot.pitch_stiffness)
        self._event(
            "identify",
            f"boom compliance x{s:.2f} (+-{sigma:.2f}) of the assumed after {self.compliance.looks} "
            f"look(s): stiffnesses now yaw {robot.yaw_stiffness:.0f}, "
            f"pitch {robot.pitch_stiffness:.0f} N*m/rad",
        )

    def _scaled_robot(self, scale: float) -> RobotParams:
        """The nominal robot with both boom springs' compliance times ``scale``."""
        r = self.robot
        return replace(r, yaw_stiffness=r.yaw_stiffness / scale, pitch_stiffness=r.pitch_stiffness / scale)

    def _align(self, target: np.ndarray, q_servo: np.ndarray, frame) -> bool:
        """In-air alignment on vision before the approach: look, correct, look again.

        Each look averages the vision estimates over one bending period of the boom (the average
        over a period cancels that mode's swing, and the noise by the number of frames). When the
        swing is within :data:`ALIGN_SWING_TOL` and the mean is within :data:`ALIGN_NORMAL_TOL`
        of ``target`` along the face normal and :data:`ALIGN_PLANE_TOL` in the face plane, the
        approach may start. When the mean is off (swinging or not: the mean over a period is
        still the rest position), the servos move by ``J_eff⁻¹ e`` (the sag model's effective
        Jacobian, ``e`` the error) with ramps of one bending period (no new swing); when only the
        swing is too large, the runner waits; then it looks again, at most
        :data:`ALIGN_MAX_LOOKS` times. The total correction
        is kept for the next strokes of the stance (``_aim_bias``): it is the sag model's and the
        odometry's error there. Not aligned after the last look: the approach starts anyway (it
        has its own travel limit) and an event says so.

        Returns:
            False when a collision stopped the alignment (the stroke is abandoned).
        """
        window = timing.align_time(self.robot, float(q_servo[2]))
        q_cmd = np.asarray(q_servo, dtype=float).copy()
        lo, hi = np.asarray(self.robot.joint_lower), np.asarray(self.robot.joint_upper)
        n = frame.n
        corrections = 0
        for look in range(ALIGN_MAX_LOOKS):
            seen = self._look(window)
            if seen == "collision":
                return False
            if seen == "blind":
                self._event("align", "no vision frames: approaching on the sag model alone")
                return True
            mean, swing, frames, scatter = seen
            self._identify(mean, frames, scatter)
            err = target - mean
            e_n = float(err @ n)
            e_p = float(np.linalg.norm(err - e_n * n))
            on_target = abs(e_n) <= ALIGN_NORMAL_TOL and e_p <= ALIGN_PLANE_TOL
            if swing > ALIGN_SWING_TOL and (on_target or look == ALIGN_MAX_LOOKS - 1):
                self._event("align", f"look {look + 1}: swing {swing:.3f} m, waiting")
                continue
            if on_target:
                if look > 0:
                    self._event("align", f"aligned after {corrections} correction(s) and {look + 1} looks: "
                                f"normal {e_n:+.3f} m, "
                                f"in plane {e_p:.3f} m, swing {swing:.3f} m")
                return True
            if look == ALIGN_MAX_LOOKS - 1:
                break
            base_yaw = float(self.readings.base[2])
            jac, _ = self.sag.effective_jacobian(base_yaw, self.readings.q, np.zeros(3))
            dq = inverse_jacobian(jac) @ err
            q_new = np.clip(q_cmd + dq, lo, hi)
            if np.all(np.abs(q_new - q_cmd) < 1e-4):
                self._event("align", f"pad off by {e_n:+.3f} m along the normal, {e_p:.3f} m in plane, "
                            "the correction is at the joint limits: approaching anyway")
                return True
            self._event("align", f"look {look + 1}: pad off by {e_n:+.3f} m along the normal, "
                        f"{e_p:.3f} m in plane; servos {np.round(q_new - q_cmd, 4).tolist()}")
            self._aim_bias += q_new - q_cmd
            q_cmd = q_new
            corrections += 1
            if not self._joint_move("align", q_cmd):
                return False
        self._event("align", f"not aligned after {ALIGN_MAX_LOOKS} looks (normal {e_n:+.3f} m, in plane "
                    f"{e_p:.3f} m, swing {swing:.3f} m): approaching anyway")
        return True

    # ------------------------------------------------------------------- stroke
    def _own_face_tail(self, entry: dict, panel) -> float:
        """The boom's stretch before the pad exempt from the stroke's face (planner.solids.own_face_tail),
        at the largest lean off the face's normal along the planned stroke."""
        stance = self.stance_of.get(entry.get("stance"))
        if stance is None:
            return own_face_tail(1.0, self.robot.boom_radius, self.mission.clearance).item()
        pose = np.array([stance["x"], stance["y"], stance["yaw"]], dtype=float)
        a, b = np.asarray(entry["start"], dtype=float), np.asarray(entry["end"], dtype=float)
        pts = a + np.linspace(0.0, 1.0, 11)[:, None] * (b - a)
        d = pts - pivot_position(pose, self.robot)
        cos_beta = -(d @ np.asarray(panel.normal, dtype=float)) / np.linalg.norm(d, axis=1)
        return float(own_face_tail(cos_beta, self.robot.boom_radius, self.mission.clearance).max())

    def _stroke(self, entry: dict, first: bool) -> None:
        """Move to the stroke's standoff, then run :class:`control.stroke_controller.StrokeController`."""
        sid = entry["id"]
        try:
            panel = self.scenario.panel(entry["panel"])
        except KeyError as exc:
            raise InputError(
                f"plan: strokes[{sid}].panel {entry.get('panel')!r} is not in the scenario"
            ) from exc
        try:
            stroke = Stroke.from_plan(entry, panel.normal)
        except ControlError as exc:
            raise InputError(f"plan: strokes[{sid}]: {exc}") from exc
        fd = stroke.force
        frame = stroke.frame
        self.cur = StrokeStats(sid, fd)
        self.stats.append(self.cur)
        self._tangent_uv = np.array([frame.t @ panel.u, frame.t @ panel.v])
        self._last_mark = None
        n = frame.n
        q_pre = self._aim(stroke.start + timing.APPROACH_STANDOFF * n)
        phase = "deploy" if first else "move"
        self.plant.set_cleaning_face(self.panel_index[panel.id], tail=self._own_face_tail(entry, panel))
        self.face_normal = np.asarray(panel.normal, dtype=float)
        reached = self._move_to_stroke(phase, q_pre, stroke.start + timing.APPROACH_STANDOFF * n)
        q_pre = self._q_pre  # re-aimed when a look before the deploy identified the boom's compliance
        if reached is None:
            self._end_stroke(entry)
            return
        if not reached or not self._align(self._aim_point, q_pre, frame):
            self._event("abandon", "the boom met an obstacle on its way to the stroke")
            self._end_stroke(entry)
            return
        rb = self.ctrl_robot
        base = self.readings.base
        boom = BoomObserver(pivot_position(base, rb), float(base[2]), rb.yaw_stiffness, rb.pitch_stiffness,
                            rb.linear_density, rb.tip_mass, self.gravity, dt=self.dt,
                            vision_noise=rb.vision_noise)
        boom.start(self.t, self.readings.q, self.sag.delta(float(base[2]), self.readings.q))
        ctrl = StrokeController(
            stroke, self.mission, self.phase_config, gains=self.tangential_gains, t0=self.t,
            shear_gains=self.shear_gains, boom=boom if self.damping_gains is not False else None,
            damping_gains=self.damping_gains or None, pad_stiffness=rb.pad_stiffness,
        )
        ctx = _StrokeCtx(frame)
        ctx.shear_gains = ctrl.shear.gains  # (see control.shear)
        ctx.coupling = None
        (tx, ty, tz), (lx, ly, lz) = frame.t.tolist(), frame.l.tolist()
        ctx.task = TipVelocityTask(frame.n, frame.t)
        ctx.contact_threshold = max(0.1 * fd, 4.0 * self.robot.force_noise)
        n_ev = 0
        while not ctrl.finished:
            r = self.readings
            f = r.force
            _, k_eq = self._jac(ctx, f if f is not None else 0.0)
            wf = r.wrist_force
            # the shear of the face on the pad in the task frame, for the friction decoupling (only
            # where that is on: the coupling is None on the long booms)
            if wf is None or ctx.coupling is None:
                shear = None
            else:
                w0, w1, w2 = wf.tolist()
                shear = (w0 * tx + w1 * ty + w2 * tz, w0 * lx + w1 * ly + w2 * lz)
            cmd = ctrl.step(
                self.t,
                f,
                r.t if f is not None else None,
                k_eq,
                r.tip,
                r.tip_time if r.tip is not None else None,
                shear=shear,
                coupling=ctx.coupling,
                q=r.q,
                wrist=wf,
            )
            for ev in ctrl.events[n_ev:]:
                self._event(ev["to"].lower(), ev["reason"])
            n_ev = len(ctrl.events)
            name = PHASE_OF[cmd.phase]
            if ctrl.finished:
                break
            v_task = cmd.vector
            if self.wbc is not None:
                # the WBC gets the 6-axis reading (friction included), the admittance its normal part
                # (in free space, below the contact threshold, no force: the WBC would read noise as a push)
                touching = f is not None and f > ctx.contact_threshold
                f_world = r.wrist_force if (r.wrist_force is not None and touching) else np.zeros(3)
                if (
                    ctx.wbc_res is None
                    or self.tick >= ctx.wbc_tick + self.wbc_every
                    or ctrl.phase != ctx.wbc_phase
                ):
                    ctx.task.set_velocity(v_task)
                    res = self._wbc_step(ctx.task, f_world)
                    ctx.wbc_res, ctx.wbc_tick, ctx.wbc_phase = res, self.tick, ctrl.phase
                    ctx.wbc_v = v_task  # (cmd.vector is a new array every tick, never written to)
                    if not res.ok:
                        self.wbc_failures += 1
                        ctrl.abort(self.t, f"whole-body controller: {res.reason}")
                    qd = res.qdot  # (only read: its values go to the plant as floats)
                    ach = res.achieved_task_velocity
                    clipped = res.top_residual > 1e-6
                else:
                    # between QP solves: the QP's solution plus the boom-only correction for the
                    # change of the commanded task velocity since (first-order hold of its map)
                    res = ctx.wbc_res
                    self._jac(ctx, f if f is not None else 0.0)
                    dv = v_task - ctx.wbc_v
                    fr = ctx.frame
                    qd = res.qdot.copy()
                    qd[2:5] += ctx.jac_inv @ (-dv[0] * fr.n + dv[1] * fr.t + dv[2] * fr.l)
                    rt = self.rates
                    qd[2:5] = np.clip(qd[2:5], -rt, rt)
                    clipped = res.top_residual > 1e-6
                    ach = res.achieved_task_velocity + dv
                if clipped:
                    ctrl.take_achieved(ach)
                q0, q1, q2, q3, q4 = qd.tolist()
                self._step(
                    name,
                    q0,
                    q1,
                    (q2, q3, q4),
                    fd=fd if name in ("settle", "sweep", "hold") else math.nan,
                    vn=float(ach[0]),
                )
                continue
            if name in ("settle", "sweep") and f is not None:
                reason = self._stability_guard(ctx, f)
                if reason:
                    ctrl.abort(self.t, reason)
                    continue
            scale = self._command_task(name, ctx, v_task, f if f is not None else 0.0, fd)
            if scale < 1.0:  # anti-windup (an unclipped command was achieved as sent)
                ctrl.take_achieved(v_task * scale)
        self.sweep_segments.extend(ctrl.sweep_segments)
        self._route_ref = self._planned_standoff(stroke.end, n)
        self._end_stroke(entry)

    def _planned_standoff(self, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """The servo joints the planner's time model puts the boom at,
        :data:`planner.timing.APPROACH_STANDOFF` off the face at ``point``
        (where it routes the next move from; :mod:`sim.boom_route`)."""
        r = self.robot
        q = timing.standoff_joints(self.readings.base, point, normal, r)
        return np.clip(air_servo(q, r, self.gravity), r.joint_lower, r.joint_upper)

    def _move_to_stroke(self, phase: str, q_pre: np.ndarray, point: np.ndarray) -> bool | None:
        """Boom move to a stroke's standoff ``point`` (servo joints ``q_pre``) by a clear route
        (:func:`sim.boom_route.boom_route`), tried again from where it stopped after a push
        (:data:`MOVE_ATTEMPTS` in all). Before the boom's compliance is identified, a deploy that a boom
        twice as compliant could not follow clear stops on the way for a look at the sag first
        (:mod:`planner.deploylook`) and is re-aimed and re-routed with what it saw; :attr:`_q_pre` is
        the standoff's servo joints in the end.

        Returns:
            True when there, False when pushes stopped every attempt, ``None`` when no clear route
            exists (the stroke is skipped, the boom has not moved).
        """
        self._q_pre = q_pre
        for attempt in range(MOVE_ATTEMPTS):
            # a pad still pressing on a face (a cut lift-off, a sensor offset) is freed first: the route
            # is asked from where the boom is once it is clear
            if not self._free_before_move(phase):
                continue
            route = self._route(self._q_pre)
            if route is not None and phase == "deploy" and self.compliance.looks == 0:
                route = self._look_before_deploy(route, point)
                if route is False:
                    continue
            if route is None:
                self._event("skip", "no clear boom move to the stroke: skipped")
                return None
            self._event(phase, f"to {np.round(self._q_pre, 4).tolist()}" + (" (again)" if attempt else ""))
            if self._move_around(phase, self._q_pre, route):
                return True
        return False

    def _route(self, q_to: np.ndarray) -> list[np.ndarray] | None:
        """A clear route from where the boom stands to ``q_to`` for the boom as identified so far."""
        return boom_route(self.readings.base, self.readings.q, q_to, self._route_scenario(), self.robot,
                          q_ref=self._route_ref)

    def _route_scenario(self):
        """The scenario the boom moves are routed in: its robot's boom springs as identified so far."""
        scale = self._applied_scale
        if scale == 1.0:
            return self.scenario
        if self._routed_for[0] != scale:
            self._routed_for = (scale, softened(self.scenario, scale))
        return self._routed_for[1]

    def _look_before_deploy(self, route: list[np.ndarray], point: np.ndarray):
        """The deploy ``route`` as it stands when a boom :data:`planner.deploylook.SOFTEST` times as
        compliant follows it clear; otherwise move to where it still does, look at the sag (identify
        the compliance), re-aim the standoff ``point`` and route the rest with the boom as seen.

        Returns:
            the route (from where the boom then stands), ``None`` when none is clear, False when a
            push stopped the way to the look.
        """
        prefix = look_prefix(self.readings.base, self.readings.q, route, self._route_scenario())
        if prefix is None:
            return route
        self._event("deploy", f"to {np.round(prefix[-1], 4).tolist()} first: the route is not clear for a "
                    f"boom x{SOFTEST:g} as compliant as assumed, the sag is looked at there")
        if not self._move_around("deploy", prefix[-1], prefix):
            return False
        seen = self._look(timing.align_time(self.robot, float(self.readings.q[2])))
        if seen == "collision":
            return False
        if seen != "blind":
            mean, _, frames, scatter = seen
            self._aim_rigid = None  # no aim to keep: the standoff is aimed again below
            self._identify(mean, frames, scatter)
        if self._applied_scale == 1.0:  # the boom is as assumed: the rest of the route as planned
            whole = len(prefix) <= len(route) and np.array_equal(prefix[-1], route[len(prefix) - 1])
            return route[len(prefix):] if whole else route
        self._q_pre = self._aim(point)
        return self._route(self._q_pre)

    def _end_stroke(self, entry: dict) -> None:
        """The stroke is over (done, abandoned or skipped): its face is no longer the one being cleaned."""
        self.executed_strokes.append(entry)
        self.plant.set_cleaning_face(None)
        self.last_face_normal, self.face_normal = self.face_normal, None

    def _wbc_step(self, task: Task, force_world: np.ndarray):
        """One whole-body QP from the sensed values (odometry, encoders, measured force)."""
        r = self.readings
        fx, fy, fz = np.asarray(force_world).tolist()
        x, y, th = r.base.tolist()
        qy, qp, qe = r.q.tolist()
        sensed = _new(SensedState, ((x, y, th), (qy, qp, qe), (fx, fy, fz)))  # = SensedState(...), cheaper
        return self.wbc.step(sensed, task, self._secondary)

    def _stability_guard(self, ctx, force: float) -> str | None:
        """Deflected-boom stability margin with the measured force, at 50 Hz (fallback until the WBC)."""
        if self.tick < ctx.guard_tick + max(1, int(0.02 / self.dt)):
            return None
        ctx.guard_tick = self.tick
        base = self.readings.base
        m = deflected_margin_force(
            float(base[2]), self.readings.q, force * ctx.frame.n, self.ctrl_robot, self.gravity
        )
        if m < self.robot.stability_margin:
            return f"stability margin {m:.3f} m below {self.robot.stability_margin:.3f} m"
        return None

    def _jac(self, ctx, force: float) -> tuple[np.ndarray, float]:
        """Jacobian, k_eq and the shear coupling at the estimated deflected boom (refreshed at 10 Hz)."""
        if ctx.jac is None or self.tick >= ctx.jac_tick + self._jac_every:
            # the stroke's normal and frame and the stiffnesses the controller believes in (nominal or
            # identified: the identification runs in the in-air looks, before this stroke's contact):
            # checked once per stroke
            if ctx.stiffness is None:
                from control.shear import ShearCoupling  # (local: outside the runner's import block)

                rb = self.ctrl_robot
                ky, kp, kpad = rb.yaw_stiffness, rb.pitch_stiffness, rb.pad_stiffness
                ctx.stiffness = NormalStiffness(ky, kp, ctx.frame.n, kpad)
                sg = ctx.shear_gains
                ctx.shear_map = ShearCoupling(ky, kp, ctx.frame.R_WT, kpad, sg.max_loop_gain, sg.max_coupling)
            base_yaw = float(self.readings.base[2])
            ctx.jac, q_act = self.sag.effective_jacobian(
                base_yaw, self.readings.q, max(force, 0.0) * ctx.frame.n
            )
            J_c = boom_jacobian(base_yaw, q_act)[:, :2]
            ctx.k_eq = ctx.stiffness(J_c)  # = task_stiffness(J_c, k_yaw, k_pitch, n, k_pad)
            # friction-to-normal coupling of the believed compliances, where its loop gain is low
            ctx.coupling = ctx.shear_map(J_c)  # = shear_coupling(J_c, k_yaw, k_pitch, R_WT, k_pad, gain)
            ctx.jac_inv = inverse_jacobian(ctx.jac)
            ctx.jac_tick = self.tick
        return ctx.jac, ctx.k_eq

    def _command_task(self, phase: str, ctx, v_task: np.ndarray, force: float, fd: float) -> float:
        """Map ``[v_n, v_t, v_l]`` to joint rates and step; returns the uniform scale achieved."""
        self._jac(ctx, force)
        fr = ctx.frame
        v_world = -v_task[0] * fr.n + v_task[1] * fr.t + v_task[2] * fr.l
        qd = ctx.jac_inv @ v_world
        rt = self.rates
        ratio = max(abs(qd[0]) / rt[0], abs(qd[1]) / rt[1], abs(qd[2]) / rt[2])
        scale = 1.0 if ratio <= 1.0 else 1.0 / ratio
        qd = qd * scale
        self._step(
            phase,
            0.0,
            0.0,
            qd,
            fd=fd if phase in ("settle", "sweep", "hold") else math.nan,
            vn=float(v_task[0]) * scale,
        )
        return scale

    def run_stroke(self, entry: dict, first: bool = True, time_limit: float = math.inf) -> StrokeStats:
        """Run one plan stroke from where the boom is now (move, align, approach, settle, sweep, lift-off);
        no drive, no stow. A stroke still running after ``time_limit`` [s] is cut off (event
        ``time_limit``). Returns its statistics."""
        self._deadline = self.t + time_limit
        try:
            self._stroke(entry, first)
        except MissionAbort:
            pass
        finally:
            self._deadline = math.inf
        stats, self.cur = self.cur, None
        return stats

    # ------------------------------------------------------------------ mission
    def run(self) -> None:
        plan = self.plan
        stances = plan.get("stances", [])
        drives = plan.get("drives", [])
        by_to = {d.get("to"): d for d in drives}
        budget = math.inf if self.max_strokes is None else int(self.max_strokes)
        done_strokes = 0
        r = self.robot
        try:
            for si, stance in enumerate(stances):
                if done_strokes >= budget:
                    break
                leg = by_to.get(stance["id"])
                if leg is not None:
                    self._drive_stowed(leg)
                self._aim_bias = np.zeros(3)
                ids = [s for s in stance.get("strokes", []) if s in self.strokes]
                ids = ids[: max(0, int(min(budget - done_strokes, len(ids))))]
                todo = []
                for k, sid in enumerate(ids):
                    self.stroke_index = list(self.strokes).index(sid)
                    self.progress(
                        f"stance {stance['id']} ({si + 1}/{len(stances)}) stroke {sid} "
                        f"({k + 1}/{len(ids)}) t = {self.t:.0f} s"
                    )
                    self._stroke(self.strokes[sid], first=(k == 0))
                    todo.append(self.strokes[sid])
                    done_strokes += 1
                self.cur = None
                self.stroke_index = -1
                self._account(todo, stance["pose"])
                self._stow()
            last = next((d for d in drives if d.get("to") == "start"), None)
            if last is not None and self.max_strokes is None:
                self._drive_stowed(last)
        except MissionAbort as exc:
            self.aborted = str(exc)
            self._event("mission_ended", f"{exc}: the mission ends where the rover stands")
            self.progress(f"mission ended at t = {self.t:.1f} s: {exc}")
        self.planned_time += sum(float(d.get("length", 0.0)) for d in self.executed_drives) / r.max_speed

    def _stow(self) -> None:
        """Stow the boom (retract, then yaw and pitch, :func:`sim.boom_route.stow_route`), tried again
        after a stop (the pad freed, the sensor re-zeroed) up to :data:`sim.stow_guard.STOW_ATTEMPTS`
        times; still not stowed on the encoders: :class:`MissionAbort` (never a drive)."""
        stow = timing.stow_q(self.robot)
        for attempt in range(STOW_ATTEMPTS):
            legs, clear = stow_route(self.readings.base, self.readings.q, self._route_scenario(), self.robot,
                                     q_ref=self._route_ref)
            note = "" if clear else " (no clear route found: straight)"
            again = " (again)" if attempt else ""
            self._event("stow", f"retract the extension, then yaw and pitch{note}{again}")
            if self._move_around("stow", stow, legs) and boom_stowed(self.readings.q, self.robot):
                self._route_ref = stow
                return
        raise MissionAbort(f"the stow did not finish after {STOW_ATTEMPTS} tries "
                           f"({stow_error(self.readings.q, self.robot)})")

    def _drive_stowed(self, leg: dict) -> None:
        """Drive a leg, only with the boom stowed on the encoders (stowing it first if it is not)."""
        if not boom_stowed(self.readings.q, self.robot):
            where = stow_error(self.readings.q, self.robot)
            self._event("interlock", f"boom not stowed before the drive ({where})")
            self._stow()
        self._drive(leg)
        self.executed_drives.append(leg)

    def _account(self, strokes: list[dict], pose: dict) -> None:
        """Add the planner's time model of these strokes (one stance at ``pose``, the plan's
        ``{x, y, yaw}``) to ``planned_time``."""
        base = np.array([float(pose["x"]), float(pose["y"]), float(pose["yaw"])])
        items = []
        for s in strokes:
            ln = float(np.linalg.norm(np.asarray(s["end"]) - np.asarray(s["start"])))
            normal = self.scenario.panel(s["panel"]).normal
            force = float(s.get("force", self.mission.force))
            release = timing.release_distance(base[2], s["q_end"], normal, force, self.robot)
            items.append((ln, float(s.get("speed", self.mission.sweep_speed)), s["q_start"], s["q_end"],
                          release, timing.standoff_joints(base, s["start"], normal, self.robot),
                          timing.standoff_joints(base, s["end"], normal, self.robot)))
        first, self._accounted = not self._accounted, True
        try:
            sweep, deploy = timing.stance_times(items, self.robot, base, self.scenario, first_deploy=first)
        except BoomPathError:  # a hand-made plan's stroke with no clear move: the direct moves' time
            sweep, deploy = timing.stance_times(items, self.robot)
        self.planned_time += sweep + deploy

    # ------------------------------------------------------------------ results
    def planned_coverage(self) -> float:
        """Planner coverage (exact rectangle union) of the strokes that were run."""
        rects: dict[int, list] = {}
        w = self.robot.pad_width
        for s in self.executed_strokes:
            k = self.panel_index[s["panel"]]
            p = self.scenario.panels[k]
            a, b = p.to_face(np.asarray(s["start"])), p.to_face(np.asarray(s["end"]))
            if abs(a[0] - b[0]) <= abs(a[1] - b[1]):  # along v
                c = 0.5 * (a[0] + b[0])
                rects.setdefault(k, []).append((c - w / 2, c + w / 2, min(a[1], b[1]), max(a[1], b[1])))
            else:
                c = 0.5 * (a[1] + b[1])
                rects.setdefault(k, []).append((min(a[0], b[0]), max(a[0], b[0]), c - w / 2, c + w / 2))
        area = sum(p.area for p in self.scenario.panels)
        cov = sum(coverage_areas(self.scenario.panels[k], rs)[0] for k, rs in rects.items())
        return cov / area if area > 0 else 0.0

    def metrics(self, wall: float) -> dict:
        out = {
            "format": METRICS_FORMAT,
            "plan_sha256": self.plan.get("_sha256", ""),
            "strokes": [s.to_dict() for s in self.stats],
            "rms_force_error": math.sqrt(self.sweep_sq / self.sweep_n) if self.sweep_n else None,
            "rms_force_error_after_contact": pooled_after_contact(self.stats),
            "max_force": self.max_force,
            "coverage_planned": self.planned_coverage(),
            "coverage_achieved": self.raster.total(),
            "coverage_per_face": {
                p.id: f for p, f in zip(self.scenario.panels, self.raster.fractions(), strict=True)
            },
            "min_wheel_load": self._min_wheel_load(),
            "tipped": self.tipped,
            "mission_time": self.t,
            "mission_time_planned": self.planned_time,
            "sim_seconds": self.plant.time,
            "wall_seconds": wall,
            "strokes_run": len(self.stats),
            "strokes_planned": len(self.strokes),
            "perturbation": self.pert.to_dict(),
            "events": self.events,
            "mujoco_warnings": self.plant.warnings(),
            "pad_intrusions": self.plant.intrusions,
            "controller": self.controller,
            "wbc_every": self.wbc_every,
            "wbc_failures": self.wbc_failures,
            # the boom compliance scale identified from the sag (control.compliance): the latest
            # estimate, its standard deviation, the looks it rests on, and the scale in use
            "boom_compliance": {
                "estimate": self.compliance.scale,
                "sigma": self.compliance.sigma,
                "looks": self.compliance.looks,
                "applied": self._applied_scale,
            },
        }
        out.update(self._safety_metrics())
        return out

    def _min_wheel_load(self) -> float | None:
        """The smallest sampled wheel load [N], or 0 when a wheel left the ground in some physics step
        (the plant's contact scan sees every step; the loads are sampled at the log rate)."""
        if self.plant.collisions.wheel_off_steps:
            return 0.0
        return self.min_wheel if math.isfinite(self.min_wheel) else None

    def _safety_metrics(self) -> dict:
        """The collisions, the wrist force and wheel loads per phase, the forced end (``aborted``)."""
        for c, ev, stroke_ev in self._collision_events:  # the events with the episodes' final figures
            for e in (ev, stroke_ev):
                if e is not None:
                    e["detail"] = c.describe()
        cols = [c.to_dict() for c in self.plant.collisions.episodes]
        return {
            "collisions": cols,
            "collision_count": len(cols),
            "max_wrist_force": self.max_wrist_force,
            "max_wrist_force_by_phase": dict(sorted(self.max_wrist_by_phase.items())),
            "min_wheel_load_by_phase": dict(sorted(self.min_wheel_by_phase.items())),
            "wheel_off_steps": self.plant.collisions.wheel_off_steps,
            "aborted": self.aborted,
        }

    def log_arrays(self) -> dict[str, np.ndarray]:
        L = self.log
        out = {}
        for k, v in L.items():
            if k in ("phase", "stroke"):
                out[k] = np.asarray(v, dtype=np.int16)
            elif k in ("q", "qdot_cmd", "tip", "base", "wheel_loads"):
                width = {"q": 3, "qdot_cmd": 5, "tip": 3, "base": 3, "wheel_loads": 4}[k]
                out[k] = np.asarray(v, dtype=np.float32).reshape(-1, width)
            elif k == "t":
                out[k] = np.asarray(v, dtype=np.float64)
            else:
                out[k] = np.asarray(v, dtype=np.float32)
        out["phase_names"] = np.asarray(PHASES)
        out["stroke_ids"] = np.asarray(list(self.strokes) or [""])
        return out


class BoomRateTask(Task):
    """Top task of a joint move: the boom servo rates ``[yaw, pitch, ext]`` of a trapezoid profile."""

    name = "boom rates"
    _A = np.array([[0, 0, 1.0, 0, 0], [0, 0, 0, 1.0, 0], [0, 0, 0, 0, 1.0]])

    def __init__(self, rates) -> None:
        self.rates = np.asarray(rates, dtype=float)

    def compute(self, ctx: TickContext) -> tuple[np.ndarray, np.ndarray]:
        return self._A, self.rates


class _StrokeCtx:
    """Mutable per-stroke state of the joint mapping."""

    def __init__(self, frame) -> None:
        self.frame = frame
        self.task = None
        self.contact_threshold = 0.0
        self.wbc_res = None
        self.wbc_tick = -(10**9)
        self.wbc_phase = None
        self.wbc_v = np.zeros(3)
        self.jac = None
        self.jac_inv = None
        self.k_eq = 1.0
        self.jac_tick = -(10**9)
        self.stiffness = None  # control.stiffness.NormalStiffness of the stroke (MissionRunner._jac)
        self.shear_map = None  # control.shear.ShearCoupling of the stroke
        self.guard_tick = -(10**9)


def plan_sha256(plan: dict) -> str:
    """SHA-256 of the plan's canonical JSON (used when the file's bytes are not at hand)."""
    import hashlib

    return hashlib.sha256(json.dumps(plan, sort_keys=True).encode()).hexdigest()


def simulate_plan(
    plan: dict,
    scenario,
    *,
    seed: int = 0,
    perturbation: PlantPerturbation | None = None,
    outdir: str | None = None,
    progress: Callable[[str], None] | None = None,
    max_strokes: int | None = None,
    controller: str = "wbc",
    wbc_every: int = 1,
) -> dict:
    """Run a plan end to end on the physics plant.

    Args:
        plan: a ``lunarsweep.plan/1`` mapping (``json.load`` of ``plan.json``).
            An extra key ``_sha256`` (the file's digest) is used for
            ``plan_sha256`` when present; otherwise the canonical JSON is hashed.
        scenario: the :class:`planner.field.Scenario` the plan was made from
            (panels for the plant's faces, the site gravity and start).
        seed: seeds every sensor noise source.
        perturbation: plant differences (the controller keeps the nominal settings);
            ``None`` = nominal plant.
        outdir: when given, ``metrics.json``, ``log.npz``, ``force.png`` and
            ``coverage.png`` are written there.
        progress: called with one-line progress messages (e.g. a print to stderr).
        max_strokes: run at most this many strokes (later stances, the drives to
            them and the return drive are skipped); ``None`` = the whole plan.
        controller: ``"wbc"`` (default: the whole-body QP of :mod:`wbc.controller` maps the
            task velocities every tick, stability rows included) or ``"resolved_rate"`` (the
            inverse boom Jacobian with a 50 Hz stability check: a baseline, faster).
        wbc_every: solve the whole-body QP every this many control ticks (1 = at the admittance
            rate, the design); in between, the last solution is held and corrected through the
            boom's inverse Jacobian for the change of the task velocity (the force loop keeps
            its rate; stability rows are re-imposed at every solve).

    Returns:
        The metrics mapping (``format: lunarsweep.metrics/1``, see :mod:`sim.metrics`).

    Raises:
        InputError: the plan does not fit the scenario (a missing key, an unknown panel).
        SimulationError: the plant failed numerically.
    """
    t0 = time.perf_counter()
    if plan.get("format") != "lunarsweep.plan/1":
        raise InputError(f"plan: format must be 'lunarsweep.plan/1', got {plan.get('format')!r}")
    plan = dict(plan)
    plan.setdefault("_sha256", plan_sha256({k: v for k, v in plan.items() if k != "_sha256"}))
    runner = MissionRunner(
        plan,
        scenario,
        seed=seed,
        perturbation=perturbation,
        progress=progress,
        max_strokes=max_strokes,
        controller=controller,
        wbc_every=wbc_every,
    )
    try:
        runner.run()
    except LunarsweepError:
        raise
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(f"plan: malformed entry ({type(exc).__name__}: {exc})") from exc
    metrics = runner.metrics(time.perf_counter() - t0)
    if outdir is not None:
        write_outputs(runner, metrics, outdir)
        metrics["wall_seconds"] = time.perf_counter() - t0
        _write_json(Path(outdir) / "metrics.json", metrics)
    return metrics


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float))
    tmp.replace(path)


def write_outputs(runner: MissionRunner, metrics: dict, outdir: str) -> None:
    """``metrics.json``, ``log.npz``, ``force.png`` and ``coverage.png`` in ``outdir``."""
    from sim.plots import coverage_plot, force_plot

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    arrays = runner.log_arrays()
    np.savez_compressed(out / "log.npz", **arrays)
    _write_json(out / "metrics.json", metrics)
    force_plot(arrays, out / "force.png", collisions=metrics.get("collisions") or ())
    coverage_plot(runner.raster, runner.scenario.panels, out / "coverage.png")


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


__all__ = ["simulate_plan", "MissionRunner", "PHASES", "SimulationError", "forward"]
