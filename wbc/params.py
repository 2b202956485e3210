"""Resolved robot settings (the ``robot`` block of a scenario).

Inside the code every angle is in radians; the scenario file and the plan's
``robot`` block keep the scenario's names and units (``*_deg`` keys in
degrees). :data:`ROBOT_KEYS` is the single table of names, defaults and
units; the scenario loader validates types against it and
:meth:`RobotParams.from_scenario` / :meth:`RobotParams.to_scenario` convert.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

#: scenario key -> (default, kind, unit). kind: "float", "vec2", "vec3",
#: "limits" (ordered pair). ``*_deg`` keys are degrees in the file.
ROBOT_KEYS: dict[str, tuple[object, str, str]] = {
    "mass": (80.0, "float+", "kg"),
    "com": ([0.0, 0.0, 0.4], "vec3", "m"),
    "wheelbase": (1.2, "float+", "m"),
    "track": (1.0, "float+", "m"),
    "footprint": ([1.6, 1.2], "vec2+", "m"),
    "turning_radius": (0.8, "float+", "m"),
    "max_speed": (0.3, "float+", "m/s"),
    "max_yaw_rate": (0.5, "float+", "rad/s"),
    "mount": ([0.3, 0.0, 1.5], "vec3", "m"),
    "yaw_limits_deg": ([-170.0, 170.0], "limits", "deg"),
    "pitch_limits_deg": ([-30.0, 80.0], "limits", "deg"),
    "extension_limits": ([0.3, 10.0], "limits+", "m"),
    "yaw_rate": (0.3, "float+", "rad/s"),
    "pitch_rate": (0.2, "float+", "rad/s"),
    "extension_rate": (0.15, "float+", "m/s"),
    "linear_density": (0.25, "float0", "kg/m"),
    "tip_mass": (1.5, "float0", "kg"),
    "pitch_stiffness": (200.0, "float+", "N*m/rad"),
    "yaw_stiffness": (200.0, "float+", "N*m/rad"),
    "pad_width": (0.25, "float+", "m"),
    "boom_radius": (0.05, "float0", "m"),
    "pad_stiffness": (800.0, "float+", "N/m"),
    "wrist_alignment_deg": (60.0, "angle+", "deg"),
    "stability_margin": (0.10, "float0", "m"),
    "force_noise": (0.05, "float0", "N"),
    "vision_noise": (0.005, "float0", "m"),
    "vision_latency": (0.05, "float0", "s"),
}


@dataclass(frozen=True)
class RobotParams:
    """Robot settings in SI units, angles in radians.

    The base frame has its origin on the ground midway between the axles,
    ``x`` forward, ``z`` up. The boom pivot is at ``mount``; the boom is
    yaw (about base ``z``) then pitch (elevation above horizontal) then a
    prismatic extension that is the pivot-to-pad distance.
    """

    mass: float = 80.0  # [kg] rover without boom
    com: tuple[float, float, float] = (0.0, 0.0, 0.4)  # [m] base frame
    wheelbase: float = 1.2  # [m]
    track: float = 1.0  # [m]
    footprint: tuple[float, float] = (1.6, 1.2)  # [m] length, width
    turning_radius: float = 0.8  # [m]
    max_speed: float = 0.3  # [m/s]
    max_yaw_rate: float = 0.5  # [rad/s]
    mount: tuple[float, float, float] = (0.3, 0.0, 1.5)  # [m] base frame
    yaw_limits: tuple[float, float] = (math.radians(-170.0), math.radians(170.0))  # [rad]
    pitch_limits: tuple[float, float] = (math.radians(-30.0), math.radians(80.0))  # [rad]
    extension_limits: tuple[float, float] = (0.3, 10.0)  # [m]
    yaw_rate: float = 0.3  # [rad/s]
    pitch_rate: float = 0.2  # [rad/s]
    extension_rate: float = 0.15  # [m/s]
    linear_density: float = 0.25  # [kg/m]
    tip_mass: float = 1.5  # [kg]
    pitch_stiffness: float = 200.0  # [N*m/rad]
    yaw_stiffness: float = 200.0  # [N*m/rad]
    pad_width: float = 0.25  # [m]
    boom_radius: float = 0.05  # [m] the boom as a capsule around the pivot-pad line, for clearance
    pad_stiffness: float = 800.0  # [N/m]
    wrist_alignment: float = math.radians(60.0)  # [rad]
    stability_margin: float = 0.10  # [m]
    force_noise: float = 0.05  # [N]
    vision_noise: float = 0.005  # [m]
    vision_latency: float = 0.05  # [s]

    @classmethod
    def from_scenario(cls, robot: dict | None = None) -> RobotParams:
        """Build from a (validated) scenario ``robot`` mapping; missing keys take defaults."""
        robot = dict(robot or {})
        kw: dict[str, object] = {}
        for key, (default, _kind, _unit) in ROBOT_KEYS.items():
            value = robot.get(key, default)
            name = key[:-4] if key.endswith("_deg") else key
            if key.endswith("_deg"):
                value = (
                    tuple(math.radians(float(v)) for v in value)
                    if isinstance(value, (list, tuple))
                    else math.radians(float(value))
                )
            elif isinstance(value, (list, tuple)):
                value = tuple(float(v) for v in value)
            else:
                value = float(value)
            kw[name] = value
        return cls(**kw)

    def to_scenario(self) -> dict[str, object]:
        """Every robot key of the scenario format, resolved, in the file's names and units."""
        out: dict[str, object] = {}
        for key in ROBOT_KEYS:
            name = key[:-4] if key.endswith("_deg") else key
            value = getattr(self, name)
            if key.endswith("_deg"):
                value = (
                    [math.degrees(v) for v in value]
                    if isinstance(value, tuple)
                    else math.degrees(value)
                )
            elif isinstance(value, tuple):
                value = list(value)
            out[key] = value
        return out

    def replace(self, **changes: object) -> RobotParams:
        """A copy with some fields changed (internal names and units)."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw.update(changes)
        return RobotParams(**kw)

    @property
    def joint_lower(self) -> tuple[float, float, float]:
        """Lower limits of ``[yaw, pitch, extension]`` [rad, rad, m]."""
        return (self.yaw_limits[0], self.pitch_limits[0], self.extension_limits[0])

    @property
    def joint_upper(self) -> tuple[float, float, float]:
        """Upper limits of ``[yaw, pitch, extension]`` [rad, rad, m]."""
        return (self.yaw_limits[1], self.pitch_limits[1], self.extension_limits[1])

    @property
    def joint_rates(self) -> tuple[float, float, float]:
        """Speed limits of ``[yaw, pitch, extension]`` [rad/s, rad/s, m/s]."""
        return (self.yaw_rate, self.pitch_rate, self.extension_rate)
