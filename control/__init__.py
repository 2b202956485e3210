"""lunarsweep: control — task-frame force admittance, tangential loop, contact phase machine.

Plain numpy. Sign convention (see :mod:`control.taskframe`): task velocity
``[v_n, v_t, v_l]`` with ``v_n`` positive toward the face (along the inward
normal ``−n``); ``F_n`` is the compressive normal force magnitude, positive
while the pad presses on the face.
"""

from control.admittance import NormalAdmittance, closed_loop_poles, equivalent_continuous
from control.command import TaskCommand
from control.phases import PHASE_NAMES, ContactPhaseMachine, Phase, PhaseConfig
from control.stiffness import rrp_tip_jacobian, task_compliance, task_stiffness, tip_compliance
from control.stroke import Stroke
from control.stroke_controller import StrokeController
from control.tangential import TangentialGains, TangentialLoop
from control.taskframe import TaskFrame

__all__ = [
    "PHASE_NAMES",
    "ContactPhaseMachine",
    "NormalAdmittance",
    "Phase",
    "PhaseConfig",
    "Stroke",
    "StrokeController",
    "TangentialGains",
    "TangentialLoop",
    "TaskCommand",
    "TaskFrame",
    "closed_loop_poles",
    "equivalent_continuous",
    "rrp_tip_jacobian",
    "task_compliance",
    "task_stiffness",
    "tip_compliance",
]
