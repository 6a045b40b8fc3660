# python -m agents.pretrain encoder=unet|depth [dataset=r2r_mini] [encoder.epochs=N] [device=cuda]
defaults:
  - dataset: r2r_mini
  - encoder: unet
  - house: default           # generator settings for encoder.extra_train_houses
  - convert: default
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

data_dir: ${oc.env:SUITE_DATA_DIR,data}
seed: 0
threads: 1                 # torch intra-op threads (the CPUs are shared)
device: auto               # auto | cpu | cuda
frame_size: 224            # rendered frame size (agents see 224x224)
max_train_houses: null     # null = every train house of the dataset
extra_houses_dir: ${data_dir}/scenes/extra   # where encoder.extra_train_houses are generated
workers: 2                 # processes generating extra houses
val_split: val_unseen      # house group the metrics are reported on
run_dir: outputs/pretrain/${dataset.name}/${encoder.name}   # resumable state (optimizer, epoch)
# Copy to agents/checkpoints/ under a new name to release it: agents pin the encoder files they were
# trained on by hash, so overwriting a released encoder would orphan every agent trained on it.
out: ${run_dir}/${encoder.name}_${dataset.name}.pt
resume: true
init: null                 # an encoder checkpoint to start from (fine-tuning, e.g. encoder.crop=null on a released U-Net)
stop_after_epochs: null   # train at most N epochs in this invocation, then exit (resume later)
progress: true
preview_rows: 8            # unet only: frame | GT | prediction PNG next to the checkpoint (half of the rows: most furniture)

hydra:
  output_subdir: null
  run:
    dir: .
