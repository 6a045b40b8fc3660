# The embedded default: 22 houses, VLN-CE-like splits in small (cold build a few minutes).
# val_unseen and test hold 8 houses each (13 paths x 3 instructions = 312 episodes), so a
# 5-point SR difference between two agents is resolvable with paired bootstrap intervals.
name: r2r_mini
seed: 0
houses:            # house generator seeds per group of splits
  train: [100, 101, 102, 103, 104, 105]      # train, val_seen, train_aug
  val_unseen: ${range:200,208}               # val_unseen, rxr_val_unseen
  test: ${range:300,308}
paths_per_house:
  train: 24
  val_seen: 4
  train_aug: 60
  val_unseen: 13
  rxr_val_unseen: 4
  test: 13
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
