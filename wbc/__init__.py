"""lunarsweep: wbc — robot model, stability model and the whole-body controller.

Modules (import them directly; this package imports nothing heavy itself):

* :mod:`wbc.params`, :mod:`wbc.kinematics`, :mod:`wbc.stability`: shared robot
  settings, closed-form RRP kinematics, the spec's static centre-of-pressure model;
* :mod:`wbc.model`: the Pinocchio model (planar base + RRP boom, frames
  ``base``/``pivot``/``pad``), :class:`~wbc.model.RobotModel` and the
  "kinematics computed" type :class:`~wbc.model.RobotState`;
* :mod:`wbc.urdf`: URDF export of the model at a given extension;
* :mod:`wbc.deflection`: static deflection of the compliant boom,
  :func:`~wbc.deflection.deflected_margin`, :func:`~wbc.deflection.tipping_force`;
* :mod:`wbc.cop`: the deflected centre of pressure linearised in ``q̇``;
* :mod:`wbc.tasks`, :mod:`wbc.constraints`: the QP's tasks and hard constraints;
* :mod:`wbc.solvers`: QP backends by name (DAQP called directly, the others through qpsolvers);
* :mod:`wbc.controller`: :class:`~wbc.controller.WholeBodyController`.

A control tick::

    from wbc.controller import SensedState, WholeBodyController
    from wbc.tasks import BaseHoldTask, BoomPostureTask, TipVelocityTask

    wbc = WholeBodyController(robot, gravity, solver="daqp", dt=1 / 500)
    task = TipVelocityTask(normal, tangent)            # face frame, once per stroke
    task.set_velocity((v_n, v_t, 0.0))                 # every tick, from the force/tangential loops
    res = wbc.step(SensedState(base_pose, q_encoders, force_world), task,
                   [BaseHoldTask(), BoomPostureTask()])
    admittance.take_achieved(res.achieved_task_velocity[0])   # anti-windup
    if not res.ok: ...                                 # q̇ = 0 was commanded; res.reason says why
"""
