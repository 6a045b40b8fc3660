# WS-MGMap on the CMA family's data: the released WS-MGMap's schedule on dataset=r2r_fulltrain.
# Teacher forcing on exactly schedule=session_cpu's 2,100 episodes (700 whole paths from the 72
# train houses: the same episode_seed, count and draw) for the same 5 epochs, then one DAgger
# iteration of 300 episodes at the paper's expert probability 0.5 and 2 epochs over the aggregate,
# so WS-MGMap and CMA are compared at equal data, as the paper compares them. The session-sized
# schedule before it (900 + 100 episodes, since removed) left WS-MGMap under-fit and below
# CMA (docs/results.md, session 26); this one was chosen before any of its results were seen.
# It does not fit one working session: measured rates on one core beside another lane (~30
# decision rows/s training, ~27 rows per episode; collection ~10 paths/min) give collection
# ~70 min, each teacher-forcing epoch ~32 min, DAgger collection ~40 min and ~36 min per epoch:
# ~5.7 h, resumed across sessions at episode and epoch boundaries.
#   python -m suite.train agent=wsmgmap dataset=r2r_fulltrain schedule=wsmgmap_cma_episodes
name: wsmgmap_cma_episodes
lr: 1.0e-3   # Adam; 4x the paper's 2.5e-4, as session_cpu
tf:
  splits: [train]
  episodes: 2100               # whole paths: 700 paths x 3 instructions, session_cpu's
  episode_seed: 0              # which episodes: the same for every agent and training seed
  epochs: 5
dagger:
  iterations: 1
  episodes: 300
  epochs: 2                    # over the whole aggregate cache (~2,400 trajectories)
  p: 0.5                      # expert probability p ** n in DAgger iteration n (the paper's 0.5)
collect_max_steps: 300
