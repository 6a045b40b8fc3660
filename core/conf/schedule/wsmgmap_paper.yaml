# WS-MGMap's schedule (paper appendix B): teacher forcing 30 epochs on the augmented data, then
# DAgger 10 iterations x 5,000 episodes x 4 epochs with expert probability 0.5 ** n. For a GPU
# machine with a large disk (a decision row is ~0.2 MB compressed at 64 x 100 x 100 fp16).
name: wsmgmap_paper
lr: 2.5e-4   # Adam; paper appendix B
tf:
  splits: [train, train_aug]
  episodes: null
  epochs: 30
dagger:
  iterations: 10
  episodes: 5000
  epochs: 4
  p: 0.5                      # expert probability p ** n in DAgger iteration n (the paper's 0.5)
collect_max_steps: 500
