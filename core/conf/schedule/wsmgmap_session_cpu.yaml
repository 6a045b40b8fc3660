# WS-MGMap's schedule on dataset=r2r_fulltrain, sized so that one model trains and is evaluated
# on one core within one working session (~2.5 h), as schedule=session_cpu for the CMA family: a
# session's machine may be new, and then everything not committed is gone. Smaller than
# session_cpu because a WS-MGMap decision row costs ~25x a CMA step to train and its evaluation
# runs the U-Net and the map stack at every step. Teacher forcing on 900 episodes (300 whole
# paths from the 72 train houses), the first 900 of session_cpu's 2,100 (the same episode_seed
# and draw), then one DAgger iteration of 100 episodes with the paper's expert probability 0.5.
# Measured on one core beside another lane: collection ~30 min, a teacher-forcing epoch ~15 min.
#   python -m suite.train agent=wsmgmap dataset=r2r_fulltrain schedule=wsmgmap_session_cpu
name: wsmgmap_session_cpu
lr: 1.0e-3   # Adam; 4x the paper's 2.5e-4
tf:
  splits: [train]
  episodes: 900                # whole paths: 300 paths x 3 instructions
  episode_seed: 0              # which episodes: the same for every agent and training seed
  epochs: 4
dagger:
  iterations: 1
  episodes: 100
  epochs: 1                    # over the whole aggregate cache (~1,000 trajectories, ~17 min on one core)
  p: 0.5
collect_max_steps: 300
