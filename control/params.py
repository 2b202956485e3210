"""Resolved mission settings (the ``mission`` block of a scenario).

:data:`MISSION_KEYS` is the single table of names, defaults and units; the
scenario loader validates against it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

#: scenario key -> (default, kind, unit)
MISSION_KEYS: dict[str, tuple[object, str, str]] = {
    "force": (2.0, "float+", "N"),
    "force_limit": (10.0, "float+", "N"),
    "overlap": (0.10, "fraction_half", "1"),
    "sweep_speed": (0.05, "float+", "m/s"),
    "stroke_axis": ("slope", "enum:slope,horizontal", ""),
    "return_to_start": (True, "bool", ""),
    "admittance_rate": (500.0, "float+", "Hz"),
    "tangential_rate": (10.0, "float+", "Hz"),
    "natural_frequency": (4.0, "float+", "rad/s"),
    "damping_ratio": (1.0, "float+", "1"),
    "virtual_mass": (1.0, "float+", "kg"),
    "clearance": (0.05, "float0", "m"),
}


@dataclass(frozen=True)
class MissionParams:
    """Mission settings in SI units."""

    force: float = 2.0  # [N] desired normal force magnitude
    force_limit: float = 10.0  # [N]
    overlap: float = 0.10  # [1] fraction of pad width shared by neighbours
    sweep_speed: float = 0.05  # [m/s]
    stroke_axis: str = "slope"  # "slope" (along v) or "horizontal" (along u)
    return_to_start: bool = True
    admittance_rate: float = 500.0  # [Hz]
    tangential_rate: float = 10.0  # [Hz]
    natural_frequency: float = 4.0  # [rad/s]
    damping_ratio: float = 1.0  # [1]
    virtual_mass: float = 1.0  # [kg]
    clearance: float = 0.05  # [m] kept between the rover (body, wheels, boom, pad) and every solid

    @classmethod
    def from_scenario(cls, mission: dict | None = None) -> MissionParams:
        """Build from a (validated) scenario ``mission`` mapping."""
        mission = dict(mission or {})
        kw: dict[str, object] = {}
        for key, (default, kind, _unit) in MISSION_KEYS.items():
            value = mission.get(key, default)
            if kind.startswith("float") or kind.startswith("fraction"):
                value = float(value)
            elif kind == "bool":
                value = bool(value)
            kw[key] = value
        return cls(**kw)

    def to_scenario(self) -> dict[str, object]:
        """Every mission key of the scenario format, resolved."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def replace(self, **changes: object) -> MissionParams:
        kw = self.to_scenario()
        kw.update(changes)
        return MissionParams(**kw)
