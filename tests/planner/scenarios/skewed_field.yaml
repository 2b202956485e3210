# A field of 200 panels (2 m x 1 m, tilted 30 deg, looking north) in ten rows of twenty, each row
# slightly skewed (1.5 to 4 deg off east) and shifted, rows about 4.6 m apart: aisles of 3.0 to 3.8 m
# that narrow along their length. Issue 11 (c): the planner used to pick 436 stances and fail on
# the drives.
format: lunarsweep.scenario/1
name: skewed-field
description: 200 panels in ten slightly skewed rows.
site:
  bounds: {x: [-8.0, 56.0], y: [-7.0, 52.0]}
  start: {x: -6.0, y: 2.0, yaw_deg: 0.0}
rows:
  - {id: S01, origin: [0.00, 0.00, 0.6], direction_deg: 2.0, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 92.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S02, origin: [0.40, 4.90, 0.6], direction_deg: 3.5, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 93.5, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S03, origin: [0.80, 9.20, 0.6], direction_deg: 1.5, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 91.5, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S04, origin: [0.00, 14.10, 0.6], direction_deg: 4.0, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 94.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S05, origin: [0.40, 18.40, 0.6], direction_deg: 2.5, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 92.5, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S06, origin: [0.80, 23.30, 0.6], direction_deg: 3.0, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 93.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S07, origin: [0.00, 27.60, 0.6], direction_deg: 1.5, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 91.5, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S08, origin: [0.40, 32.50, 0.6], direction_deg: 3.5, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 93.5, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S09, origin: [0.80, 36.80, 0.6], direction_deg: 2.0, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 92.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: S10, origin: [0.00, 41.70, 0.6], direction_deg: 4.0, count: 20, spacing: 2.2, width: 2.0,
     height: 1.0, azimuth_deg: 94.0, tilt_deg: 30.0, structure_depth: 0.3}
