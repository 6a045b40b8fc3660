# python -m leaderboard.evaluate predictions=FILE split=test [dataset=r2r_mini]
defaults:
  - dataset: r2r_mini
  - env: default          # success_distance and the simulator a submission is replayed in, as in suite.run
  - robot: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

predictions: null       # the VLN-CE style JSON file to score
split: test             # any split: test takes goals from test_gt.json.gz, others from the episode file
rule: sliding           # the contact rule the predictions were produced under: sliding (R2R-CE, the
                        # default track) | no_sliding; the scores are recorded under it
episodes: null          # score only the first N episodes (as suite.run episodes=N)
# limits on a submission (it is untrusted input)
max_bytes: 50000000     # file size limit, checked before reading
max_entries: 501        # poses per episode: the start + at most 500 actions
bounds_margin: 1.0      # metres a position may lie outside the house's nav-grid extent
z_margin: 1.0           # metres a position may lie above/below the floor
start_tolerance: 0.5    # first pose within this distance of the episode start (null: unchecked)
max_step_m: 1.0         # longest move between consecutive poses (null: unchecked)
replay_tolerance_m: 0.02   # each pose within this of where the replayed simulator puts the robot (null: not replayed)
replay_tolerance_deg: 2.0  # and its heading within this many degrees
out: null               # write metrics + per-episode scores as JSON here
record: false           # also record the scores as a run in the results store (needs agent=)
agent: null
variant: default
seed: 0
data_dir: ${oc.env:SUITE_DATA_DIR,data}
results_store: ${data_dir}/results.sqlite

hydra:
  output_subdir: null
  run:
    dir: .
