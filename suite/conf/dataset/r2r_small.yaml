# r2r_mini with four times the train houses (24): the same val_unseen and test houses, paths and
# instructions (shards depend only on the seed, the house and the per-house counts), so its
# val_unseen is r2r_mini's task; only the vocabulary indices differ (built from more train text).
name: r2r_small
seed: 0
houses:            # house generator seeds per group of splits
  train: ${range:100,124}                    # train, val_seen, train_aug
  val_unseen: [200, 201]                     # val_unseen, rxr_val_unseen
  test: [300, 301]
paths_per_house:
  train: 24
  val_seen: 4
  train_aug: 60
  val_unseen: 12
  rxr_val_unseen: 4
  test: 12
instructions_per_path:
  train: 3
  val_seen: 3
  train_aug: 1
  val_unseen: 3
  rxr_val_unseen: 1
  test: 3
graph:
  spacing: 1.8
  max_edge: 4.0
  detour: 1.3
workers: 2
