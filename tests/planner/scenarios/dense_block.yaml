# A 60-panel block: six rows of ten 2 m x 1 m panels tilted 30 deg, looking north, 3.2 m apart (2.03 m
# aisles: the rover fits only along them, with 0.4 m to spare on each side), and a flat cable trench
# (a keep-out of no height: the rover may not drive over it, the boom may pass above it) along the
# block's east end. Issue 11 (a): the planner used to pick 68 stances and fail on the drives.
format: lunarsweep.scenario/1
name: dense-block
description: Six tilted rows 3.2 m apart beside a cable trench.
site:
  bounds: {x: [-8.0, 30.0], y: [-6.0, 22.0]}
  start: {x: -6.0, y: 1.5, yaw_deg: 0.0}
  keep_out:
    - name: cable-trench
      polygon: [[22.2, -2.0], [23.0, -2.0], [23.0, 18.5], [22.2, 18.5]]
rows:
  - {id: R1, origin: [0.0, 0.0, 0.6], direction_deg: 0.0, count: 10, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: R2, origin: [0.0, 3.2, 0.6], direction_deg: 0.0, count: 10, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: R3, origin: [0.0, 6.4, 0.6], direction_deg: 0.0, count: 10, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: R4, origin: [0.0, 9.6, 0.6], direction_deg: 0.0, count: 10, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: R5, origin: [0.0, 12.8, 0.6], direction_deg: 0.0, count: 10, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: R6, origin: [0.0, 16.0, 0.6], direction_deg: 0.0, count: 10, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
