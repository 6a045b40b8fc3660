# VLN-CE's data scale, sized for the 2-core CPU (spread over sessions; every stage and epoch
# resumes): teacher forcing on the whole train split of dataset=r2r_fulltrain (11,301 episodes,
# 3,767 paths in 72 houses; each path simulated once, collect.share_paths), then DAgger
# iterations of 1,000 episodes with VLN-CE's expert probability 0.75 ** n. Estimated from the
# measured rates on one core (collection ~25-30 env steps/s, CMA training ~1,100 trajectory
# steps/s): CMA ~9 h (teacher-forcing collection 2.7, its 8 epochs 1.8, DAgger 4.5), Seq2Seq
# ~5 h with CMA's teacher-forcing data (cache.tf_from), LAW ~9 h. Cache: ~15 KB per CMA / LAW
# step before path sharing, ~4.5 GB for the teacher-forcing stage with it.
#   python -m suite.train agent=cma dataset=r2r_fulltrain schedule=vlnce_cpu
name: vlnce_cpu
lr: 5.0e-4   # Adam; 2x VLN-CE's 2.5e-4, ~25x fewer updates than its schedule
tf:
  splits: [train]
  episodes: null               # the whole split
  epochs: 8
dagger:
  iterations: 3
  episodes: 1000
  epochs: 1                    # each over the whole aggregate cache (11-14 k trajectories)
  p: 0.75
collect_max_steps: 300
