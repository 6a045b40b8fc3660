# python -m suite.build dataset=r2r_mini
defaults:
  - dataset: r2r_mini
  - house: default
  - convert: default
  - env: default
  - robot: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

data_dir: ${oc.env:SUITE_DATA_DIR,data}

hydra:
  output_subdir: null
  run:
    dir: .
