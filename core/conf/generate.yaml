# python -m scenes.generate seed=S out=DIR
defaults:
  - house: default
  - convert: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

seed: 0
out: data/scenes/house_0000

hydra:
  output_subdir: null
  run:
    dir: .
