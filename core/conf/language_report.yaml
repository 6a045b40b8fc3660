# python -m suite.language_report [dataset=r2r_mini] [split=train]
defaults:
  - dataset: r2r_mini
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

split: train
data_dir: ${oc.env:SUITE_DATA_DIR,data}

hydra:
  output_subdir: null
  run:
    dir: .
