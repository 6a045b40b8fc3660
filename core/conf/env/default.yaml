# The task: VLN-CE parity (docs/design.md "Fixed numbers").
max_steps: 500
success_distance: 3.0
seed: 0
max_cached_houses: 2
allow_sliding: true      # R2R-CE rule (habitat allow_sliding): a blocked FORWARD slides along the obstacle; false: it stops (the physical rule)
sensors:
  width: 224
  height: 224
  depth_min: 0.0
  depth_max: 10.0
  depth_normalize: false   # true: VLN-CE's [0, 1] depth
