# The CMA family's schedule on dataset=r2r_fulltrain, sized so that one model trains and is
# evaluated on one core within one working session (~2.5 h), because a session's machine may be
# new and then everything not committed is gone (it happened twice: docs/results.md, sessions 18
# and 21). The at-scale schedule (vlnce_cpu: ~6 h per model plus collection, spread over
# sessions) finishes only if several sessions in a row keep their machine.
# Teacher forcing on 2,100 episodes (700 whole R2R paths, all three instructions of each, drawn
# from all 72 train houses; each path simulated once), the same episodes for every agent
# (episode_seed: the draw does not follow the training seed, so a second seed and Seq2Seq copy
# CMA's trajectories, cache.tf_from, and WS-MGMap's schedule draws a prefix of them), then one
# DAgger iteration of 300 episodes with VLN-CE's expert probability 0.75.
# Measured times: docs/results.md, session 21.
#   python -m suite.train agent=cma dataset=r2r_fulltrain schedule=session_cpu
name: session_cpu
lr: 1.0e-3   # Adam; 4x VLN-CE's 2.5e-4: ~100x fewer updates than its schedule
tf:
  splits: [train]
  episodes: 2100               # whole paths: 700 paths x 3 instructions
  episode_seed: 0              # which episodes: the same for every agent and training seed
  epochs: 5
dagger:
  iterations: 1
  episodes: 300
  epochs: 2                    # over the whole aggregate cache (~2,400 trajectories)
  p: 0.75
collect_max_steps: 300
