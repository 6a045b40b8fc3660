# r2r_mini with four times the train houses (24): everything else is r2r_mini's (the defaults
# below), so its val_unseen and test houses, paths and instructions are r2r_mini's (shards depend
# only on the seed, the house and the per-house counts); only the vocabulary indices differ
# (built from more train text).
defaults:
  - r2r_mini
  - _self_

name: r2r_small
houses:
  train: ${range:100,124}     # train, val_seen, train_aug
