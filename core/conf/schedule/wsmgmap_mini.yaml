# CPU-sized WS-MGMap schedule for r2r_mini (the teacher-forcing-only ablation study's):
#   python -m suite.train agent=wsmgmap schedule=wsmgmap_mini
# Measured on the 2-core CPU, 1 thread: teacher-forcing collection ~21 env steps/s (U-Net +
# projection every 3 steps), training ~46 decision rows/s at the default model
# (model@model.wsmgmap=wsmgmap_mini).
# DAgger uses expert probability dagger.p ** n (0.5 ** n, the paper's). Sized so that
# collection + training fit in about 1.5 hours on the 2-core CPU shared with other jobs.
name: wsmgmap_mini
lr: 1.0e-3   # Adam; 4x the paper's 2.5e-4: ~300 updates here instead of ~10^5
tf:
  splits: [train, train_aug]
  episodes: 200
  epochs: 6
dagger:
  iterations: 1
  episodes: 40
  epochs: 2
  p: 0.5                      # expert probability p ** n in DAgger iteration n (the paper's 0.5)
collect_max_steps: 300
