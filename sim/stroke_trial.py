r"""One short simulated stroke at a chosen boom configuration: a cell of the force-control envelope.

A cell is a pad configuration seen from the rover (base at the origin, heading ``+x``): the
extension ``e`` and the boom pitch ``θ`` of the stroke's mid-point, the face tilt, the stroke
direction (``up`` or ``down`` the slope, or ``horizontal``), the force ``F_d`` and the plant's boom
stiffness against what the controller assumes. The face is one panel looking straight back at the
rover (azimuth 180°): the boom lies in the face's plane of symmetry at the stroke's mid-point, and
the stroke runs :data:`STROKE_LENGTH` along the face through it.

:func:`run_cell` executes that stroke with the same code ``lunarsweep simulate`` uses (the
:class:`sim.runner.MissionRunner`: the plant, sensors, in-air alignment with the compliance
identification, the stroke controller and the whole-body QP); the plant starts with the boom
deployed at the stroke's standoff (a deploy from stowed would cost a minute of simulated time per
cell and says nothing about force control). :func:`cell_reachable` says whether the planner's
reach model (:class:`planner.reach.ReachModel`) can produce the cell at all.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from control.params import MissionParams
from planner import timing
from planner.field import Panel, Scenario, Site
from planner.reach import ReachModel
from sim.motion import SagModel
from sim.perturb import PlantPerturbation
from sim.runner import MissionRunner
from wbc.kinematics import inverse
from wbc.params import RobotParams

#: stroke length of a cell [m] (a few stick-slip periods of the softest boom at the default speed)
STROKE_LENGTH = 0.6
#: points along the stroke the reach model checks
REACH_SAMPLES = 7
DIRECTIONS = ("up", "down", "horizontal")
#: a cell's stroke is cut off after this long [s] (a healthy one takes 30-45 s)
TIME_LIMIT = 150.0


@dataclass(frozen=True)
class Cell:
    """One configuration of the envelope.

    Attributes:
        extension: pivot-to-pad distance at the stroke's mid-point [m].
        pitch: boom elevation at the mid-point [rad].
        tilt: face tilt (0 horizontal facing up, π/2 vertical) [rad].
        direction: ``"up"``, ``"down"`` (along the slope) or ``"horizontal"``.
        force: ``F_d`` [N].
        stiffness_scale: the plant's boom stiffnesses (yaw and pitch) × what the controller assumes [1].
    """

    extension: float
    pitch: float
    tilt: float
    direction: str
    force: float = 2.0
    stiffness_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f"cell direction must be one of {DIRECTIONS}, got {self.direction!r}")

    def key(self) -> dict:
        """The cell as plain numbers (angles in degrees)."""
        d = asdict(self)
        d["pitch"] = round(math.degrees(self.pitch), 3)
        d["tilt"] = round(math.degrees(self.tilt), 3)
        return d


def _panel(cell: Cell, robot: RobotParams, length: float) -> tuple[Panel, np.ndarray, np.ndarray]:
    """The cell's face and its stroke ``(start, end)`` (site frame, base at the origin)."""
    pivot = np.asarray(robot.mount, dtype=float)
    mid = pivot + cell.extension * np.array([math.cos(cell.pitch), 0.0, math.sin(cell.pitch)])
    slope = cell.direction != "horizontal"
    width, height = (robot.pad_width, length) if slope else (length, robot.pad_width)
    panel = Panel("F", mid, width, height, math.pi, cell.tilt, structure_depth=0.02)
    axis = panel.v if slope else panel.u
    half = 0.5 * length * axis
    start, end = (mid + half, mid - half) if cell.direction == "down" else (mid - half, mid + half)
    return panel, start, end


def cell_points(
    cell: Cell, robot: RobotParams, length: float = STROKE_LENGTH
) -> tuple[np.ndarray, np.ndarray]:
    """``(points (REACH_SAMPLES, 3), normal (3,))`` along the cell's stroke."""
    panel, start, end = _panel(cell, robot, length)
    s = np.linspace(0.0, 1.0, REACH_SAMPLES)[:, None]
    return start + s * (end - start), panel.normal


def cell_reachable(
    cell: Cell, robot: RobotParams, gravity: float, length: float = STROKE_LENGTH
) -> tuple[bool, int]:
    """Whether the planner's reach model can produce the cell: every point of its stroke reachable
    (joint limits, wrist alignment, stability with and without the force, servos in range) and the
    face above the ground. Returns ``(ok, bits)`` with the reach model's failure bits OR-ed."""
    panel, _, _ = _panel(cell, robot, length)
    pts, normal = cell_points(cell, robot, length)
    # the geometry only (no force envelope: the map is what measures it)
    model = ReachModel(robot, gravity, cell.force, envelope=None)
    code = model.check(np.zeros(3), pts, np.broadcast_to(normal, pts.shape))
    bits = int(np.bitwise_or.reduce(code))
    above = bool(np.all(panel.corners[:, 2] >= 0.0))
    return bits == 0 and above, bits


def cell_plan(cell: Cell, robot: RobotParams, mission: MissionParams, length: float = STROKE_LENGTH):
    """``(scenario, plan)``: one panel, one stance at the origin, one stroke."""
    panel, start, end = _panel(cell, robot, length)
    base = np.zeros(3)
    q0, q1 = inverse(base, start, robot), inverse(base, end, robot)
    axis = "horizontal" if cell.direction == "horizontal" else "slope"
    force_limit = max(mission.force_limit, 1.5 * cell.force)
    mission = mission.replace(force=cell.force, force_limit=force_limit, stroke_axis=axis)
    scenario = Scenario(
        name="envelope-cell",
        site=Site(bounds=((-50.0, 50.0), (-50.0, 50.0)), start=(0.0, 0.0, 0.0), gravity=1.62),
        panels=(panel,),
        robot=robot,
        mission=mission,
    )
    stroke = {
        "id": "K0001",
        "panel": panel.id,
        "stance": "S001",
        "start": start.tolist(),
        "end": end.tolist(),
        "width": robot.pad_width,
        "force": cell.force,
        "speed": mission.sweep_speed,
        "q_start": np.asarray(q0).tolist(),
        "q_end": np.asarray(q1).tolist(),
    }
    plan = {
        "format": "lunarsweep.plan/1",
        "scenario": {"name": scenario.name, "sha256": ""},
        "robot": robot.to_scenario(),
        "mission": mission.to_scenario(),
        "stances": [{"id": "S001", "pose": {"x": 0.0, "y": 0.0, "yaw": 0.0}, "strokes": ["K0001"]}],
        "strokes": [stroke],
        "drives": [],
        "uncovered": [],
    }
    return scenario, plan


def cell_runner(
    cell: Cell,
    robot: RobotParams | None = None,
    mission: MissionParams | None = None,
    *,
    seed: int = 0,
    wbc_every: int = 5,
    length: float = STROKE_LENGTH,
    dust_friction_scale: float = 1.0,
) -> tuple[MissionRunner, dict]:
    """``(runner, stroke entry)``: the mission runner of the cell with the boom deployed at the stroke's
    standoff (the plant's own sag: see below); ``dust_friction_scale``
    multiplies the plant's pad friction (a diagnosis: the share of the error friction causes)."""
    robot = robot or RobotParams()
    mission = mission or MissionParams()
    scenario, plan = cell_plan(cell, robot, mission, length)
    gravity = scenario.site.gravity
    scale = cell.stiffness_scale
    pert = PlantPerturbation(
        pitch_stiffness_scale=scale, yaw_stiffness_scale=scale, dust_friction_scale=dust_friction_scale
    )
    entry = plan["strokes"][0]
    standoff = np.asarray(entry["start"]) + timing.APPROACH_STANDOFF * scenario.panels[0].normal
    q_rigid = np.clip(inverse(np.zeros(3), standoff, robot), robot.joint_lower, robot.joint_upper)
    # the servos where the plant's own springs put the pad at the standoff (a deploy with the nominal
    # aim would hang the pad 0.2 m lower on a boom half as stiff as assumed, into the face at high
    # pitch: that is the deploy's business, not the force control's); the controller still starts
    # from its nominal model and identifies the compliance in its in-air look
    plant_robot = robot.replace(
        pitch_stiffness=robot.pitch_stiffness * scale, yaw_stiffness=robot.yaw_stiffness * scale
    )
    q_servo = SagModel(plant_robot, gravity).servo_for(0.0, q_rigid)
    runner = MissionRunner(plan, scenario, seed=seed, perturbation=pert, wbc_every=wbc_every, boom_q0=q_servo)
    return runner, entry


def run_cell(
    cell: Cell,
    robot: RobotParams | None = None,
    mission: MissionParams | None = None,
    *,
    seed: int = 0,
    wbc_every: int = 5,
    length: float = STROKE_LENGTH,
    keep_log: bool = False,
) -> dict:
    """Simulate the cell's stroke; returns its figures.

    Returns:
        ``{"cell", "rms_after_contact", "rms_sweep", "sweep_start_peak", "first_touch_peak",
        "contact_losses", "reapproaches", "max_force", "mean_force", "outcome", "outcome_detail",
        "sim_seconds", "compliance_applied"}`` [N, s] (``outcome``: the stroke's last event,
        ``"done"`` when it lifted off normally), and ``"log"`` (the runner's log arrays) and
        ``"events"`` with ``keep_log``.
    """
    runner, entry = cell_runner(cell, robot, mission, seed=seed, wbc_every=wbc_every, length=length)
    t0 = runner.t
    stats = runner.run_stroke(entry, first=True, time_limit=TIME_LIMIT)
    d = stats.to_dict()
    dt = runner.dt
    events = d["events"]
    settles = sum(1 for e in events if e["event"] == "settle" and e["detail"].startswith("contact"))
    out = {
        "cell": cell.key(),
        "rms_after_contact": d["rms_force_error_after_contact"],
        "rms_sweep": d["rms_force_error"],
        "sweep_start_peak": d["sweep_start_peak_error"],
        "first_touch_peak": d["first_touch_peak_force"],
        "contact_losses": d["contact_losses"],
        "reapproaches": max(settles - 1, 0),
        "max_force": d["max_force"],
        "mean_force": d["mean_force"],
        "outcome": events[-1]["event"] if events else "none",
        "outcome_detail": events[-1]["detail"] if events else "",
        "sim_seconds": runner.t - t0,
        # for a stroke of another length (control.envelope): the after-contact window's time and the
        # integral of (F - F_d)^2 outside the sweep (the settle, holds, re-approaches) [s, N^2 s]
        "after_seconds": stats.after_n * dt,
        "sweep_seconds": stats.sweep_n * dt,
        "settle_energy": max(stats.after_sq - stats.sweep_sq, 0.0) * dt,
        "compliance_applied": runner.metrics(0.0)["boom_compliance"]["applied"],
    }
    if keep_log:
        out["log"] = runner.log_arrays()
        out["events"] = events
    return out
