# Mixed site: a small, varied installation around a lander. One VSAT-like
# vertical blanket (3 m x 6 m, 1 m to 7 m above the ground) facing west, a row
# of four 45-deg panels looking north, a row of three 20-deg panels looking
# south, the lander keep-out near the start and two craters (12-gon keep-outs)
# the rover must drive around. Lunar gravity, default rover.
format: lunarsweep.scenario/1
name: mixed-site
description: Vertical blanket, 45 and 20 degree rows, lander and two craters as keep-outs.
site:
  bounds: {x: [-5.0, 30.0], y: [-15.0, 15.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: lander
      polygon: [[8.0, -2.0], [10.0, -2.0], [11.0, -1.0], [11.0, 1.0], [10.0, 2.0], [8.0, 2.0], [7.0, 1.0],
                [7.0, -1.0]]
    - name: crater-north
      polygon: [[17.5, 8.0], [17.165, 9.25], [16.25, 10.165], [15.0, 10.5], [13.75, 10.165], [12.835, 9.25],
                [12.5, 8.0], [12.835, 6.75], [13.75, 5.835], [15.0, 5.5], [16.25, 5.835], [17.165, 6.75]]
    - name: crater-south
      polygon: [[7.5, -9.0], [7.299, -8.25], [6.75, -7.701], [6.0, -7.5], [5.25, -7.701], [4.701, -8.25],
                [4.5, -9.0], [4.701, -9.75], [5.25, -10.299], [6.0, -10.5], [6.75, -10.299], [7.299, -9.75]]
panels:
  - id: WALL-1
    center: [24.0, 0.0, 4.0]
    width: 3.0
    height: 6.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
rows:
  - id: T45
    origin: [14.0, -9.0, 1.0]
    direction_deg: 0.0
    count: 4
    spacing: 2.2
    width: 2.0
    height: 1.0
    azimuth_deg: 90.0
    tilt_deg: 45.0
    structure_depth: 0.3
  - id: T20
    origin: [20.0, 9.0, 0.5]
    direction_deg: 0.0
    count: 3
    spacing: 2.2
    width: 2.0
    height: 1.0
    azimuth_deg: 270.0
    tilt_deg: 20.0
    structure_depth: 0.3
