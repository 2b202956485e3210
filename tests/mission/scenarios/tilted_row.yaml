# A short row of two small tilted panels (30 deg, facing south) close to the
# ground: pad-width faces, one stroke each up the slope, from one stance.
format: lunarsweep.scenario/1
name: tilted-row
description: Two small 30-degree panels side by side (simulated mission test).
site:
  bounds: {x: [-4.0, 8.0], y: [-6.0, 6.0]}
  gravity: 1.62
  start: {x: 0.0, y: -2.0, yaw_deg: 90.0}
rows:
  - id: TR
    origin: [2.0, 2.0, 0.6]
    direction_deg: 0.0
    count: 2
    spacing: 0.6
    width: 0.25
    height: 0.8
    azimuth_deg: -90.0
    tilt_deg: 30.0
    structure_depth: 0.1
mission:
  return_to_start: false
