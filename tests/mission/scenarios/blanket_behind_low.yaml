# (blanket_reach.yaml with a low panel in front.) A 5 m vertical blanket seen across a cable trench the rover may not cross: its top strip is
# cleaned from 8.5 m away, at 9.3-9.7 m of extension (issue 11's long, soft reach: k = 200 N m/rad,
# a 1 N push held by the boom's springs is released only ~0.45 m off the face). Force 1 N,
# horizontal strokes, as in the issue. The executive's tests (tests/mission/test_executive.py) run
# hand-written plans on it.
format: lunarsweep.scenario/1
name: blanket-behind-low
description: The blanket-reach site with a low panel in the trench, in front of the blanket.
site:
  bounds: {x: [-3.0, 12.0], y: [-6.0, 6.0]}
  gravity: 1.62
  start: {x: 1.6, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: trench
      polygon: [[2.6, -4.0], [9.6, -4.0], [9.6, 4.0], [2.6, 4.0]]
panels:
  - id: BLANKET
    center: [10.4, 0.0, 3.75]
    width: 1.0
    height: 5.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
  # a low panel in the trench: the boom to the blanket's top strip passes 0.8 m above it; to the
  # blanket's lower part it would pass through it
  - id: LOW
    center: [6.0, 0.0, 1.5]
    width: 1.0
    height: 2.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.1
mission:
  force: 1.0
  stroke_axis: horizontal
  return_to_start: false
