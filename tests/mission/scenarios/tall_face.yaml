# A tall vertical face reached from about 4.5 m to 9 m of extension (issue 12): one pad-width column
# from 1 m to 9 m above the ground, the rover kept at least 4.5 m in front of it by the site bounds.
# The lower part passes the boom near horizontal (-6 to +15 deg pitch at 4.5-5.5 m), the upper part
# climbs to 59 deg at 8.8 m. Lunar gravity, default rover and boom.
format: lunarsweep.scenario/1
name: tall-face
description: Tall vertical face reached from 4.5 to 9 m of extension (simulated mission test, issue 12).
site:
  bounds: {x: [-3.0, 2.0], y: [-4.0, 4.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
panels:
  - id: TALL
    center: [6.0, 0.0, 5.0]
    width: 0.25
    height: 8.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
mission:
  return_to_start: false
