# r2r_mini's evaluation splits with R2R's training scale: 72 train houses and ~11,000 train
# episodes (R2R's train split: 10,819 in 61 scenes; small houses hold fewer than 60 distinct
# paths, so 61 houses gave 9,333), so agents train at VLN-CE's data scale and
# are ranked on the default dataset's val_unseen / test. Everything but the train houses and the
# train_aug count is r2r_mini's (the defaults below; a house's shard depends only on the seed,
# the house and its group's per-house counts): its val_unseen and test houses, paths and
# instructions are r2r_mini's, and so are the train and val_seen episodes of houses 100-105,
# so r2r_mini's val_seen is part of this val_seen and shares no path with this train split. The
# vocabulary indices differ (built from more train text; checkpoints carry their word list).
#   python -m suite.build dataset=r2r_fulltrain
defaults:
  - r2r_mini
  - _self_

name: r2r_fulltrain
houses:
  train: ${range:100,172}     # 72 houses: train, val_seen, train_aug
paths_per_house:
  train_aug: 4                # the teacher-forcing pool is train; a few augmented paths keep the split
