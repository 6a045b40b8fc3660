# WS-MGMap at VLN-CE's data scale, sized for the 2-core CPU (spread over sessions; every stage
# and epoch resumes): teacher forcing on the whole train split of dataset=r2r_fulltrain (11,301
# episodes, 3,767 paths in 72 houses; each path simulated once, collect.share_paths), then one
# DAgger iteration of 1,000 episodes with the paper's expert probability 0.5. Smaller than
# vlnce_cpu because a WS-MGMap decision row costs ~25x a CMA step to train: measured on one core
# beside one other job, collection ~20 env steps/s (U-Net + projection every 3 steps), training
# ~40-50 decision rows/s at the default model@model.wsmgmap=wsmgmap_mini (packed rows,
# channels-last), ~27 decision rows per episode. Estimated: teacher-forcing collection ~3.6 h, each teacher-forcing epoch ~2 h,
# DAgger ~3.5 h (collection + one epoch over the aggregate). Cache ~0.2 MB per decision row
# (64 x 100 x 100 fp16, compressed), ~18 GB.
#   python -m suite.train agent=wsmgmap dataset=r2r_fulltrain schedule=wsmgmap_vlnce_cpu
name: wsmgmap_vlnce_cpu
lr: 5.0e-4   # Adam; 2x the paper's 2.5e-4, far fewer updates than its 30 epochs + 10 DAgger rounds
tf:
  splits: [train]
  episodes: null               # the whole split
  epochs: 2                    # a resumed run may change this (trainer TRAINING_ONLY)
dagger:
  iterations: 1
  episodes: 1000
  epochs: 1                    # over the whole aggregate cache (~12 k trajectories)
  p: 0.5                      # expert probability p ** n in DAgger iteration n (the paper's 0.5)
collect_max_steps: 300
