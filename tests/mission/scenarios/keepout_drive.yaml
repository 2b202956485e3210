# A short drive around a keep-out (a lander foot) to one small vertical
# panel behind it, then back to the start.
format: lunarsweep.scenario/1
name: keepout-drive
description: Drive around a keep-out to a small vertical panel and back (simulated mission test).
site:
  bounds: {x: [-3.0, 20.0], y: [-6.0, 6.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: lander-foot
      polygon: [[3.0, -1.5], [5.0, -1.5], [5.0, 1.5], [3.0, 1.5]]
panels:
  - id: P1
    center: [16.0, 0.0, 2.0]
    width: 0.25
    height: 1.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.2
