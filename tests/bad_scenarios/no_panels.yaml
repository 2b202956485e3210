# expect: panels
# Broken rule: an empty panel list and no rows.
format: lunarsweep.scenario/1
name: bad-case
site:
  bounds: {x: [-5.0, 15.0], y: [-10.0, 10.0]}
  gravity: 1.62
  start: {x: 0.0, y: 0.0, yaw_deg: 0.0}
  keep_out:
    - name: lander
      polygon: [[3.0, 3.0], [5.0, 3.0], [5.0, 5.0], [3.0, 5.0]]
panels: []
robot:
  wheelbase: 1.2
  footprint: [1.6, 1.2]
mission:
  force: 2.0
  overlap: 0.1
