# A strip of a VSAT-like vertical blanket high up: one pad-width stroke from
# 7.5 m to 9.5 m above the ground, reached at about 9.5 m of extension from a
# stance a few metres in front of it. Lunar gravity, default rover and boom.
format: lunarsweep.scenario/1
name: vsat-strip
description: Top strip of a vertical blanket, reached near full extension (simulated mission test).
site:
  bounds: {x: [-3.0, 12.0], y: [-6.0, 6.0]}
  gravity: 1.62
  start: {x: 1.0, y: 0.0, yaw_deg: 0.0}
panels:
  - id: VSAT-top
    center: [8.0, 0.0, 8.5]
    width: 0.25
    height: 2.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
mission:
  return_to_start: false
