"""Modelling constants of the MuJoCo plant that are not robot settings (:class:`PlantConfig`)."""

from __future__ import annotations

from dataclasses import dataclass

#: pad mass beyond the wrist force sensor [kg] (taken from ``tip_mass``)
PAD_MASS = 0.02
#: mass of each servo-side link (the models lump the rover and boom masses) [kg]
LINK_MASS = 1e-4
#: wheel sphere radius [m]
WHEEL_RADIUS = 0.05
#: joint names of the free-ish base, in qpos order
BASE_JOINTS = ("base_x", "base_y", "base_yaw", "base_z", "base_pitch", "base_roll")
WHEELS = ("wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr")


@dataclass(frozen=True)
class PlantConfig:
    """Plant modelling constants that are not robot settings.

    Attributes:
        timestep: MuJoCo step [s].
        friction_static: pad-face stiction coefficient μ_s [1].
        friction_dynamic: pad-face sliding coefficient μ_d [1].
        shear_stiffness: pad pre-sliding tangential stiffness [N/m].
        shear_damping: pad pre-sliding tangential damping [N·s/m].
        pad_damping: pad normal material damping [N·s/m].
        stick_speed: sliding speed below which the pad sticks again [m/s].
        structural_damping: damping ratio of the boom's lumped springs [1].
        servo_kp: boom servo position gains (yaw, pitch [N·m/rad], ext [N/m]).
        servo_kv: boom servo velocity gains.
        servo_armature: servo-side reflected inertia (yaw, pitch [kg m²], ext [kg]).
        drive_kp: drive position gains (x, y [N/m], yaw [N·m/rad]).
        drive_kv: drive velocity gains.
        tilt_tipped: base tilt [rad] beyond which the rover counts as tipped over.
        drive_accel: the drive's acceleration limits (linear [m/s²], yaw [rad/s²]): the commanded
            ``(v, ω)`` is reached through a ramp, as motor torque and traction allow.
        servo_accel: the boom servos' acceleration limits (yaw, pitch [rad/s²], ext [m/s²]): the
            servo amplifiers ramp to a new commanded rate instead of jumping.
        servo_torque_reserve: torque the yaw and pitch servos have beyond holding the boom
            [N·m]: their angular acceleration is at most this over the boom's inertia about the
            pivot (a long boom accelerates slowly).
        servo_force_reserve: force the extension servo has beyond holding the tip [N]: its
            acceleration is at most this over the tip mass.
    """

    timestep: float = 0.002
    friction_static: float = 0.5
    friction_dynamic: float = 0.3
    shear_stiffness: float = 2000.0
    shear_damping: float = 20.0
    pad_damping: float = 20.0
    stick_speed: float = 1e-3
    structural_damping: float = 0.05
    servo_kp: tuple[float, float, float] = (2e5, 2e5, 2e5)
    servo_kv: tuple[float, float, float] = (4e3, 4e3, 4e3)
    servo_armature: tuple[float, float, float] = (5.0, 5.0, 5.0)
    drive_kp: tuple[float, float, float] = (2e4, 2e4, 2e4)
    drive_kv: tuple[float, float, float] = (2e3, 2e3, 1e3)
    tilt_tipped: float = 0.15
    drive_accel: tuple[float, float] = (0.5, 1.0)
    servo_accel: tuple[float, float, float] = (5.0, 5.0, 2.0)
    servo_torque_reserve: float = 10.0
    servo_force_reserve: float = 5.0
