# python -m suite.train agent=seq2seq|cma|law|wsmgmap [schedule=mini|paper|...] [device=cpu|cuda] [dataset=r2r_mini]
# Teacher forcing then DAgger on frozen-encoder features cached in LMDB (agents/trainer.py).
# Resumable: re-run the same command after an interruption (state in run_dir).
defaults:
  - dataset: r2r_mini
  - house: default
  - convert: default
  - env: default
  - robot: default
  - schedule: mini
  - model@model.seq2seq: seq2seq      # architecture sizes; law uses model.cma
  - model@model.cma: cma
  - model@model.wsmgmap: wsmgmap_mini   # model@model.wsmgmap=wsmgmap for the released-code sizes
  - wsmgmap: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

trainer: imitation        # found by name (suite.agents.TRAINERS): teacher forcing + DAgger, agents/trainer.py
agent: seq2seq            # seq2seq | cma | law (= cma trained with the path-aligned expert) | wsmgmap
expert: auto              # auto: shortest_path for seq2seq/cma, path_aligned for law
device: cpu               # cpu | cuda | auto
threads: 1                # torch intra-op threads (the CPUs are shared)
seed: 0
data_dir: ${oc.env:SUITE_DATA_DIR,data}
split: train              # used only to locate the dataset; the schedule names the splits
episodes: null
encoders:                 # frozen encoders (python -m agents.pretrain); relative paths = repo root
  unet: agents/checkpoints/unet_v4_r2r_mini.pt   # the best released U-Net (29.2% mIoU, docs/results.md "Encoders")
  depth: agents/checkpoints/depth_r2r_mini.pt
optim:
  lr: ${schedule.lr}      # the schedule's: VLN-CE's 2.5e-4 at paper scale
  batch_size: 5           # trajectories per batch (VLN-CE)
  inflection_weight: 3.2  # CE weight where the expert action changes (VLN-CE)
  progress_weight: 1.0    # progress-monitor MSE weight
  grad_clip: null
collect:
  max_steps: ${schedule.collect_max_steps}   # steps recorded per trajectory (env.max_steps still applies)
  backend: local          # local | ray: spread the episodes of a collection stage over Ray workers
  workers: 2              # Ray workers (one simulator + learner copy each)
  ray_address: null       # join this Ray cluster; null = start Ray on this machine
  share_paths: true       # teacher forcing: simulate each path once; its other instructions' trajectories are
                          # cache aliases (the same data as collecting each; 1/3 of the simulation at 3 per path)
cache:
  map_size: 68719476736   # 64 GiB of address space (file grows with the data); paper scale needs more
  tf_from: null           # a run dir whose teacher-forcing trajectories this run copies instead of collecting
                          # (checked: same episodes, encoders and recorded features; e.g. WS-MGMap map/aux variants)
run_dir: outputs/train/${dataset.name}/${agent}${variant_tag:${agent}}_${schedule.name}
out: ${run_dir}/${agent}${variant_tag:${agent}}_${dataset.name}.pt   # copy to agents/checkpoints/ to make it the agent's default
tf_only_out: ${run_dir}/tf_only_${dataset.name}.pt   # WS-MGMap with DAgger: also the model after teacher forcing,
                          # as variant dagger=false (the very weights that run would train); null: not written
resume: true
stop_after_epochs: null   # train at most N epochs in this invocation, then exit (re-run to resume); 0: only
                          # collect (or copy, cache.tf_from) the current stage's trajectories
checkpoint_every_s: 900   # also save the run inside an epoch at most this often (one process; a WS-MGMap epoch
                          # at VLN-CE's scale takes hours): a resumed run continues from the batch it reached
progress: true
tensorboard: true         # only used when the tensorboard package is importable

hydra:
  output_subdir: null
  run:
    dir: .
