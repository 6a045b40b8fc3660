# CPU-sized schedule for r2r_mini. Measured on the 2-core CPU with 1 thread: collection
# (render + frozen encoders + expert) ~31 env steps/s for seq2seq, ~20-25 for cma/law (RGB map,
# policy in the loop); training on cached features ~2,300 trajectory-steps/s for seq2seq and
# ~450 for cma at the paper sizes. Expert episodes average ~83 steps; DAgger episodes grow from
# ~82 to ~150 steps as the policy takes over. Measured end to end (the released checkpoints,
# two or three jobs sharing the 2 cores): cma 76 min (collection 30, training 46), law 89 min
# (33 + 57), seq2seq 43 min (30 + 13): over the hour for the CMA-based agents; the 50
# teacher-forcing epochs are ~40% of it (tf.epochs=20 would bring cma under an hour, untested).
# Since then the frozen encoders run channels_last: CMA's teacher-forcing collection measured
# ~36 env steps/s with two jobs sharing the cores, so these wall times are now lower (not re-timed).
# A shorter schedule, 300 TF episodes x 10 epochs + DAgger 6 x 40 x 2 (45 min for CMA), tried
# together with U-Net v2, left CMA / LAW pressing into walls (~180-210 collisions per episode;
# README "Training learned agents"); which of the two changes did it is not separated.
name: mini
lr: 1.0e-3   # Adam; 4x VLN-CE's 2.5e-4: this schedule makes ~100x fewer updates
tf:
  splits: [train, train_aug]   # the episode pool (DAgger samples from it too)
  episodes: 150                # null = the whole pool (668 episodes in r2r_mini)
  epochs: 50                   # training on the cache is cheap next to collecting it
dagger:
  iterations: 6
  episodes: 40
  epochs: 4
  p: 0.75                      # executed action is the expert's with probability p ** n
collect_max_steps: 200   # expert paths are ~80 steps; caps a wandering DAgger policy
