# VLN-CE / LAW schedule: teacher forcing (VLN-CE trains 15-45 epochs; 30 here), then DAgger
# 10 iterations x 5,000 episodes x 4 epochs with expert probability beta = 0.75 ** n.
# Cache size (measured per step on r2r_mini): ~15 KB for CMA / LAW, ~4 KB for Seq2Seq, i.e.
# ~250 GB / ~60 GB at R2R scale (157 k augmented episodes + 50 k DAgger): raise cache.map_size
# and put run_dir on a disk that large.
name: paper
lr: 2.5e-4   # Adam; VLN-CE / LAW
tf:
  splits: [train, train_aug]
  episodes: null
  epochs: 30
dagger:
  iterations: 10
  episodes: 5000
  epochs: 4
  p: 0.75
collect_max_steps: 500   # VLN-CE's episode limit
