# The embedded default: 22 houses, VLN-CE-like splits in small (cold build a few minutes).
# val_unseen and test hold 8 houses each (13 paths x 3 instructions = 312 episodes), so a
# paired bootstrap interval (over paths) resolves about 7-8 SR points between two learned agents.
# The train group's per-house counts are r2r_fulltrain's (train then val_seen are drawn first;
# a house's shard depends only on the seed, the house and its group's counts), so on houses
# 100-105 r2r_mini's train and val_seen episodes are r2r_fulltrain's: val_seen holds no path
# that a model trained at either scale was taught (with train: 24, 17 of its 24 paths were
# r2r_fulltrain train paths). Houses with few distinct paths give fewer.
name: r2r_mini
seed: 0
houses:            # house generator seeds per group of splits
  train: [100, 101, 102, 103, 104, 105]      # train, val_seen, train_aug
  val_unseen: ${range:200,208}               # val_unseen, rxr_val_unseen
  test: ${range:300,308}
paths_per_house:
  train: 60                 # at most; x 3 instructions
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
