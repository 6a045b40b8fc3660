# VLN-CE's data scale, sized for the 2-core CPU (spread over sessions; every stage and epoch
# resumes): teacher forcing on the whole train split of dataset=r2r_fulltrain (11,301 episodes,
# 3,767 paths in 72 houses; each path simulated once, collect.share_paths), then one DAgger
# iteration of 1,000 episodes with VLN-CE's expert probability 0.75. One iteration, as WS-MGMap's
# schedule, so that every agent of the comparison sees the same data: three cost ~2 h more per
# model, ~8 h of the 2-core machine's time for the four CMA-family models. Estimated from the
# measured rates on one core (collection ~25-30 env steps/s, CMA training ~1,100 trajectory
# steps/s): CMA ~6 h (teacher-forcing collection 2.7, its 8 epochs 1.8, DAgger 1.5), Seq2Seq
# ~3.5 h with CMA's teacher-forcing data (cache.tf_from), LAW ~6 h. Cache: ~15 KB per CMA / LAW
# step before path sharing, ~4.5 GB for the teacher-forcing stage with it.
#   python -m suite.train agent=cma dataset=r2r_fulltrain schedule=vlnce_cpu
name: vlnce_cpu
lr: 5.0e-4   # Adam; 2x VLN-CE's 2.5e-4, ~25x fewer updates than its schedule
tf:
  splits: [train]
  episodes: null               # the whole split
  epochs: 8
dagger:
  iterations: 1                # a resumed run may change this (trainer TRAINING_ONLY)
  episodes: 1000
  epochs: 1                    # over the whole aggregate cache (~12 k trajectories)
  p: 0.75
collect_max_steps: 300
