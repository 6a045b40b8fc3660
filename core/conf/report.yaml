# python -m scenes.report scenes=DIR
defaults:
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

scenes: data/scenes

hydra:
  output_subdir: null
  run:
    dir: .
