# A 6 m tall blanket (vertical, 10 m wide, 0.5 m to 6.5 m above the ground) looking west, 3.2 m behind a
# low row of five 2 m x 1 m panels tilted 30 deg that also look west. The blanket's top is reached over
# the row; its foot, hidden behind the row, only from the 1.9 m gap between them or past the row's
# ends. Issue 11 (b): the boom used to pass through the low row in a third of the blanket's strokes.
format: lunarsweep.scenario/1
name: wall-behind-row
description: A tall blanket behind a low tilted row.
site:
  bounds: {x: [-8.0, 16.0], y: [-12.0, 12.0]}
  start: {x: -6.0, y: 0.0, yaw_deg: 0.0}
panels:
  - {id: WALL, center: [10.0, 0.0, 3.5], width: 10.0, height: 6.0, azimuth_deg: 180.0, tilt_deg: 90.0,
     structure_depth: 0.3}
rows:
  - {id: LOW, origin: [6.8, -4.4, 0.6], direction_deg: 90.0, count: 5, spacing: 2.2, width: 2.0, height: 1.0,
     azimuth_deg: 180.0, tilt_deg: 30.0, structure_depth: 0.3}
