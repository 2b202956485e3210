# VSAT pair: two VSAT-like vertical solar blankets, 4 m wide and 8 m tall
# (lower edge 1.5 m above the ground, top at 9.5 m), standing side by side
# east of a lander whose keep-out sits between the rover's start and the
# blankets. Lunar gravity, the default rover with its 10 m boom: the top
# corners are reached from stances with the pivot about 5 m in front of each
# blanket (pitch ~56 deg, extension ~9.6 m, wrist alignment ~59 deg < 60).
format: lunarsweep.scenario/1
name: vsat-pair
description: Two 4 m x 8 m vertical blankets facing west, a lander keep-out between start and array.
site:
  bounds: {x: [-4.0, 16.0], y: [-12.0, 12.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: lander
      polygon: [[3.0, -1.5], [5.0, -1.5], [6.0, -0.5], [6.0, 0.5], [5.0, 1.5], [3.0, 1.5], [2.0, 0.5], [2.0, -0.5]]
panels:
  - id: VSAT-1
    center: [12.0, -4.0, 5.5]
    width: 4.0
    height: 8.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
  - id: VSAT-2
    center: [12.0, 4.0, 5.5]
    width: 4.0
    height: 8.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
