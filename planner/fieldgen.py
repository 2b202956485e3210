"""Generated solar fields for tests and benchmarks (built in code, no file).

:func:`grid_field` lays ``n`` identical tilted panels out in rows facing
east-north-east, with aisles between the rows wide enough for the rover.
:func:`vsat_scenario` is a single tall vertical blanket. Both use the
default robot and mission unless told otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from control.params import MissionParams
from planner.field import KeepOut, Panel, Scenario, Site
from wbc.params import RobotParams


def grid_field(n_panels: int, per_row: int = 20, width: float = 2.0, height: float = 1.2,
               tilt_deg: float = 30.0, spacing: float = 2.2, row_pitch: float = 7.0,
               robot: RobotParams | None = None, mission: MissionParams | None = None,
               name: str | None = None, centre_z: float = 1.0, block: int = 0,
               cross_aisle: float = 7.0) -> Scenario:
    """Rows of ``per_row`` tilted panels (the last row may be shorter).

    Rows run north along ``y``; every face looks east (azimuth 0) and its
    centre is at ``centre_z`` height. Row ``r`` sits at ``x = r * row_pitch``.
    With ``block > 0`` every ``block`` panels of a row a cross-aisle of
    ``cross_aisle`` [m] is left free. The start is south-west of the field.
    """
    if n_panels < 1:
        raise ValueError("n_panels must be >= 1")
    per_row = max(1, min(per_row, n_panels))
    panels = []
    ymax_used = 0.0
    for k in range(n_panels):
        r, i = divmod(k, per_row)
        y = i * spacing + ((i // block) * (cross_aisle - spacing + width) if block > 0 else 0.0)
        ymax_used = max(ymax_used, y)
        centre = np.array([r * row_pitch, y, centre_z])
        panels.append(Panel(id=f"R{r + 1:03d}-{i + 1:02d}", center=centre, width=width, height=height,
                            azimuth=0.0, tilt=math.radians(tilt_deg)))
    n_rows = math.ceil(n_panels / per_row)
    xmax = (n_rows - 1) * row_pitch + row_pitch
    ymax = ymax_used + 6.0
    site = Site(bounds=((-8.0, xmax + 2.0), (-8.0, ymax)), start=(-4.0, -4.0, 0.0))
    return Scenario(name=name or f"grid-{n_panels}", site=site, panels=tuple(panels),
                    robot=robot or RobotParams(), mission=mission or MissionParams())


def benchmark_field(n_panels: int) -> Scenario:
    """A roughly square field like ``scenarios/field_1000.yaml``: 2 m x 1 m panels tilted 30 deg,
    centres 0.6 m high, blocks of 25 panels 2.2 m apart, 7 m cross-aisles, rows 5.5 m apart."""
    blocks = max(1, math.ceil(n_panels / 25))
    per_row_blocks = max(1, round(math.sqrt(blocks * 5.5 / (25 * 2.2 + 7.0))))
    per_row = min(n_panels, 25 * per_row_blocks)
    return grid_field(n_panels, per_row=per_row, width=2.0, height=1.0, tilt_deg=30.0, spacing=2.2,
                      row_pitch=5.5, centre_z=0.6, block=25, name=f"bench-{n_panels}")


def vsat_scenario(height: float = 8.0, width: float = 4.0, keep_out: bool = False,
                  robot: RobotParams | None = None, mission: MissionParams | None = None) -> Scenario:
    """One vertical blanket facing west at ``x = 10``, bottom edge 1.0 m above the ground."""
    panel = Panel(id="VSAT-1", center=np.array([10.0, 0.0, 1.0 + 0.5 * height]), width=width,
                  height=height, azimuth=math.pi, tilt=0.5 * math.pi)
    kos: tuple[KeepOut, ...] = ()
    if keep_out:
        kos = (KeepOut("lander", np.array([[-6.0, 4.0], [-3.0, 4.0], [-3.0, 7.0], [-6.0, 7.0]])),)
    half = max(10.0, 0.5 * width + 4.0)
    site = Site(bounds=((-10.0, 14.0), (-half, half)), start=(-5.0, 0.0, 0.0), keep_out=kos)
    return Scenario(name="vsat-one", site=site, panels=(panel,), robot=robot or RobotParams(),
                    mission=mission or MissionParams())
