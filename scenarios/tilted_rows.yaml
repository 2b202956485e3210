# Tilted rows: three rows of ten 2 m x 1 m panels tilted 30 deg, looking north
# (azimuth 90 deg), their centres 0.6 m above the ground (corners at 0.35 to
# 0.85 m). Each panel's low edge is on its north side; the rover (footprint
# 1.6 m x 1.2 m) drives and stands in the 4.3 m aisle north of each row and
# reaches down onto the faces with the boom pitched 10-30 deg below horizontal.
# Rows are 5.5 m apart (north to south), panels 2.2 m apart along each row.
format: lunarsweep.scenario/1
name: tilted-rows
description: Three rows of ten 30-degree panels with drivable aisles between them.
site:
  bounds: {x: [-6.0, 27.0], y: [-3.0, 16.0]}
  gravity: 1.62
  start: {x: -4.0, y: 2.75, yaw_deg: 0.0}
rows:
  - id: A
    origin: [0.0, 0.0, 0.6]
    direction_deg: 0.0
    count: 10
    spacing: 2.2
    width: 2.0
    height: 1.0
    azimuth_deg: 90.0
    tilt_deg: 30.0
    structure_depth: 0.3
  - id: B
    origin: [0.0, 5.5, 0.6]
    direction_deg: 0.0
    count: 10
    spacing: 2.2
    width: 2.0
    height: 1.0
    azimuth_deg: 90.0
    tilt_deg: 30.0
    structure_depth: 0.3
  - id: C
    origin: [0.0, 11.0, 0.6]
    direction_deg: 0.0
    count: 10
    spacing: 2.2
    width: 2.0
    height: 1.0
    azimuth_deg: 90.0
    tilt_deg: 30.0
    structure_depth: 0.3
