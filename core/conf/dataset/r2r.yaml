# Paper scale: 61 / 11 / 18 houses like MP3D, split sizes like VLN-CE's R2R_VLNCE v1-3.
name: r2r
seed: 0
houses:
  train: ${range:1000,1061}
  val_unseen: ${range:2000,2011}
  test: ${range:3000,3018}
paths_per_house:
  train: 59          # 10,819 episodes / 61 houses / 3 instructions
  val_seen: 4        # 778
  train_aug: 800     # EnvDrop-style augmentation (VLN-CE: 146k extra paths)
  val_unseen: 56     # 1,839
  rxr_val_unseen: 300
  test: 63           # 3,408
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
