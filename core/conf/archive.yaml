# python -m leaderboard.archive action=load|export [dataset=NAME] [file=PATH]
# load: put the released agents' evaluation runs shipped with the suite (or FILE) into the results
#       store, so the tables rank your runs against ours without re-evaluating ours.
# export: write the store's finished whole-split runs of the dataset to FILE (how the shipped
#       file is made, after the released agents are evaluated).
defaults:
  - dataset: r2r_mini
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

action: load
file: null              # null: leaderboard/released_runs/DATASET.jsonl, the file shipped with the suite
data_dir: ${oc.env:SUITE_DATA_DIR,data}
results_store: ${data_dir}/results.sqlite

hydra:
  output_subdir: null
  run:
    dir: .
