# python -m scenes.preview scene=DIR [out=DIR] [frames=N]
defaults:
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

scene: null
out: null
frames: 4
seed: 0

hydra:
  output_subdir: null
  run:
    dir: .
