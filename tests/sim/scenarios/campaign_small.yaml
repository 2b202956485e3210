# Small campaign of the campaign tests and benchmarks/campaign_scaling.py: 8 runs, one stroke each.
format: lunarsweep.campaign/1
seed: 11
runs: 8
max_strokes: 1
parameters:
  pitch_stiffness_scale: {dist: uniform, low: 0.5, high: 1.5}
  yaw_stiffness_scale: {dist: uniform, low: 0.5, high: 1.5}
  pad_friction_static: {dist: uniform, low: 0.4, high: 0.8}
  dust_friction_scale: {dist: uniform, low: 0.8, high: 1.5}
  force_noise_scale: {dist: loguniform, low: 0.5, high: 2.0}
  vision_latency: {dist: uniform, low: 0.03, high: 0.15}
  gravity: {dist: normal, mean: 1.62, std: 0.01, low: 1.59, high: 1.65}
faults:
  force_dropout: {probability: 0.5, duration: 0.1, window: contact}
