# python -m suite.run agent=NAME split=SPLIT [dataset=...] [episodes=N] [num_envs=K]
defaults:
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

agent: wsmgmap
split: val_seen
dataset: r2r_mini
data_dir: data
episodes: null
num_envs: 1

hydra:
  output_subdir: null
  run:
    dir: .
