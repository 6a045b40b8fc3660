# python -m scenes.batch seeds=0-19 out=DIR [workers=2]
defaults:
  - house: default
  - convert: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

seeds: 0-19
out: data/scenes
workers: 2

hydra:
  output_subdir: null
  run:
    dir: .
