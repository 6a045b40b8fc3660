# CPU-sized schedule for r2r_mini. Expert episodes average ~83 steps; DAgger episodes grow from
# ~85 to ~140 steps as the policy takes over: 390 trajectories, ~40k env steps in all.
# Measured end to end with CMA and LAW training at once on the 2 cores (1 thread each): CMA
# 42 min (collection 18.5 at ~36 env steps/s, training 23 at ~1,100 trajectory-steps/s), LAW 48 min. Seq2Seq copies CMA's teacher-forcing data (cache.tf_from)
# and trains ~2.5x faster per step. Earlier timings, and two variants that did worse (a shorter
# schedule; teacher forcing on the whole pool, tf.episodes: null): docs/results.md, "A retraining
# on U-Net v2" and "More teacher-forcing data from the same houses".
name: mini
lr: 1.0e-3   # Adam; 4x VLN-CE's 2.5e-4: this schedule makes ~100x fewer updates
tf:
  splits: [train, train_aug]   # the episode pool (DAgger samples from it too)
  episodes: 150                # null = the whole pool (1,111 episodes in r2r_mini)
  epochs: 50                   # training on the cache is cheap next to collecting it
dagger:
  iterations: 6
  episodes: 40
  epochs: 4
  p: 0.75                      # executed action is the expert's with probability p ** n
collect_max_steps: 200   # expert paths are ~80 steps; caps a wandering DAgger policy
