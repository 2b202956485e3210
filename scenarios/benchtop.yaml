# Benchtop: the paper's experiment, on Earth. A fixed bench rig with the
# deployable boom standing in front of one vertical whiteboard (a rigid,
# smooth proxy for a panel). The boom runs nearly parallel to the board and
# telescopes upward along it from 0.3 m to 1.0 m while the compliant wrist
# turns the pad onto the board: the pivot is 0.25 m from the face, the face
# spans 0.18 m to 0.965 m above the pivot (extension 0.31 m -> 1.00 m, wrist
# alignment up to ~76 deg, hence wrist_alignment_deg 80). Desired normal force
# 2 N (the paper reports ~0.2 N RMS error at 2 N and stable contact 1-10 N).
# The site bounds barely exceed the rover footprint: one stance, no driving.
format: lunarsweep.scenario/1
name: benchtop
description: Paper benchtop test on Earth - one vertical whiteboard, 0.3 to 1.0 m upward sweep at 2 N.
site:
  bounds: {x: [-0.505, 0.505], y: [-0.405, 0.405]}
  gravity: 9.81
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
panels:
  - id: whiteboard
    center: [0.70, 0.0, 1.5725]   # face plane 0.25 m in front of the pivot (x = 0.45)
    width: 0.25                   # one pad width: a single upward stroke
    height: 0.785                 # z from 1.18 to 1.965 m
    azimuth_deg: 180.0            # the board faces the rig (-x)
    tilt_deg: 90.0
    structure_depth: 0.02
robot:
  mass: 25.0
  com: [0.0, 0.0, 0.3]
  wheelbase: 0.8
  track: 0.6
  footprint: [1.0, 0.8]
  turning_radius: 0.4
  max_speed: 0.1
  mount: [0.45, 0.0, 1.0]
  # the board is a solid down to the ground (its stand, spec/scenario.md *Solids*): the stowed boom
  # (yaw 0, pitch 0, shortest extension) stops 1 cm short of it, 0.25 m ahead of the pivot
  extension_limits: [0.23, 1.0]
  # a thin rig boom: the stowed boom's tip stops 2 cm short of the board, closer than a 5 cm capsule
  boom_radius: 0.01
  tip_mass: 0.5
  wrist_alignment_deg: 80
mission:
  force: 2.0
  force_limit: 10.0
  stroke_axis: slope
  return_to_start: true
