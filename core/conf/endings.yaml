# python -m leaderboard.endings "runs=[outputs/runs/r2r_mini/sliding/val_unseen/wsmgmap]" \
#     reference=outputs/runs/r2r_mini/sliding/val_unseen/oracle
defaults:
  - env: default           # its step limit
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

runs: []                  # run folders of `python -m suite.run` (their episodes.jsonl)
reference: null           # a run of the same episodes whose path lengths are the yardstick (the oracle's)
short_m: 5.0              # m: a STOP never within the success distance but nearer than this is "stopped short"
max_steps: ${env.max_steps}   # an episode that reached it ran out of steps

hydra:
  output_subdir: null
  run:
    dir: .
