# python -m scenes.convert mesh=PATH out=DIR [annotation=PATH]
defaults:
  - convert: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

mesh: null
out: null
annotation: null

hydra:
  output_subdir: null
  run:
    dir: .
