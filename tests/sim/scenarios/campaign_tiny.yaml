# Tiny campaign test scenario: one vertical panel, one pad width wide and
# 0.15 m tall, straight ahead of the start pose, so the plan is a single
# short stroke (a simulated run takes seconds).
format: lunarsweep.scenario/1
name: campaign-tiny
description: One small vertical panel ahead of the start; a single 0.15 m stroke at 2 N.
site:
  bounds: {x: [-2.0, 6.0], y: [-3.0, 3.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
panels:
  - id: tiny
    center: [1.2, 0.0, 1.6]
    width: 0.25
    height: 0.15
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.05
mission:
  force: 2.0
  force_limit: 10.0
  return_to_start: false
