# Four rows of eight 2 m x 1 m panels tilted 30 deg, looking north, rows 3.6 m apart: the aisles
# between them are 2.43 m wide (the rows' ground footprints are 1.17 m deep), too narrow for the
# 1.6 m x 1.2 m rover to turn in. Issue 11 (a): a planner that ignores the boom's clearance stands
# south of the first row and reaches over it; only stances in the aisles, along them, clean every row.
format: lunarsweep.scenario/1
name: aisle-rows
description: Four tilted rows 3.6 m apart, cleaned from the aisles.
site:
  bounds: {x: [-7.0, 24.0], y: [-6.0, 17.0]}
  start: {x: -5.0, y: 2.0, yaw_deg: 0.0}
rows:
  - {id: A, origin: [0.0, 0.0, 0.6], direction_deg: 0.0, count: 8, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: B, origin: [0.0, 3.6, 0.6], direction_deg: 0.0, count: 8, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: C, origin: [0.0, 7.2, 0.6], direction_deg: 0.0, count: 8, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
  - {id: D, origin: [0.0, 10.8, 0.6], direction_deg: 0.0, count: 8, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 90.0, tilt_deg: 30.0, structure_depth: 0.3}
