# Issue 11's site, small: a flat deck, a 45-degree panel and a 5 m vertical blanket, force 1 N and
# horizontal strokes. From one stance behind a trench the blanket's top strip is cleaned at
# 9.4-9.7 m of extension, then the 45-degree panel beside the rover at 2.4 m; the flat deck (the
# wrist cannot seat on a face that looks straight up from below the pivot) is left uncovered. The
# executive's tests (tests/mission/test_executive.py) run a hand-written plan on it.
format: lunarsweep.scenario/1
name: deck-panel-blanket
description: Flat deck, 45-degree panel and 5 m vertical blanket, force 1 N, horizontal strokes.
site:
  bounds: {x: [-3.0, 12.0], y: [-6.0, 6.0]}
  gravity: 1.62
  start: {x: 1.6, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: trench
      polygon: [[2.6, -4.0], [9.6, -4.0], [9.6, 1.2], [2.6, 1.2]]
panels:
  - id: BLANKET
    center: [10.4, 0.0, 3.75]
    width: 1.0
    height: 5.0
    azimuth_deg: 180.0
    tilt_deg: 90.0
    structure_depth: 0.3
  - id: P45
    center: [2.2, 2.2, 0.6]
    width: 0.75
    height: 0.75
    azimuth_deg: -90.0
    tilt_deg: 45.0
    structure_depth: 0.1
  - id: DECK
    center: [-1.5, -2.5, 0.8]
    width: 1.0
    height: 1.0
    azimuth_deg: 0.0
    tilt_deg: 0.0
    structure_depth: 0.3
mission:
  force: 1.0
  stroke_axis: horizontal
  return_to_start: false
