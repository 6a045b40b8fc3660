# python -m leaderboard.failures "runs=[outputs/runs/r2r_mini/sliding/val_unseen/cma]" [dataset=r2r_mini]
defaults:
  - dataset: r2r_mini      # whose nav grids classify where a stuck run ends
  - env: default           # its step limit
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

runs: []                  # run folders of `python -m suite.run` (their episodes.jsonl)
data_dir: ${oc.env:SUITE_DATA_DIR,data}
min_steps: 50             # a stationary run at least this long is "stuck"
radius: 0.05              # m: the base stays within this of where the run began
under_m: 0.12             # m inside the blocked area: beyond the robot radius's reach -> under furniture
max_steps: ${env.max_steps}   # an episode that reached it ran out of steps

hydra:
  output_subdir: null
  run:
    dir: .
