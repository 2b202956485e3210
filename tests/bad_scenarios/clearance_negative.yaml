# expect: mission.clearance
# Broken rule: a negative clearance.
format: lunarsweep.scenario/1
name: bad-case
site:
  bounds: {x: [-5.0, 15.0], y: [-10.0, 10.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: lander
      polygon: [[3.0, 3.0], [5.0, 3.0], [5.0, 5.0], [3.0, 5.0]]
panels:
  - id: P1
    center: [10.0, 0.0, 2.0]
    width: 2.0
    height: 2.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
rows:
  - id: R
    origin: [0.0, -6.0, 0.6]
    direction_deg: 0.0
    count: 3
    spacing: 2.2
    width: 2.0
    height: 1.0
    azimuth_deg: 90.0
    tilt_deg: 30.0
robot:
  wheelbase: 1.2
  footprint: [1.6, 1.2]
mission:
  force: 2.0
  overlap: 0.1
  clearance: -0.01  # <-- here
