# A few houses and episodes: what the tests build (twice, to check determinism).
name: r2r_tiny
seed: 0
houses:
  train: [100, 101]
  val_unseen: [200]
  test: [300]
paths_per_house:
  train: 3
  val_seen: 2
  train_aug: 3
  val_unseen: 3
  rxr_val_unseen: 1
  test: 2
instructions_per_path:
  train: 3
  val_seen: 2
  train_aug: 1
  val_unseen: 2
  rxr_val_unseen: 1
  test: 2
graph:
  spacing: 1.8
  max_edge: 4.0
  detour: 1.3
workers: 2
