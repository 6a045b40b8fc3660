#!/usr/bin/env bash
# The released semantic U-Net, agents/checkpoints/unet_v4_r2r_mini.pt, from scratch: three
# pretraining runs, each starting from the previous one's weights (docs/results.md "Encoders"):
#   v2: 66 houses (r2r_mini's six train houses + encoder-only seeds 400-459) x 60 frames,
#       112 x 112 crops, 22 epochs (core/conf/encoder/unet.yaml)
#   v3: v2 fine-tuned on full 224 x 224 frames, 5 epochs at lr 5e-4
#   v4: v3 fine-tuned on 126 houses (seeds 400-519) at 160 x 160 crops, 3 epochs at lr 5e-4
# About 2.5 h of CPU on this machine's two cores. Each run resumes where it stopped, so re-running
# continues. The result is left in outputs/: agents pin their encoder files by hash, so a new
# encoder is released under a new name, never over the one the released agents were trained on.
#   nohup nice -n 5 bash scripts/pretrain_unet.sh > logs/pretrain_unet.log 2>&1 &
set -euo pipefail
cd "$(dirname "$0")/.."
runs=outputs/pretrain/r2r_mini
python -m suite.build dataset=r2r_mini
python -m agents.pretrain encoder=unet threads=2 progress=false "run_dir=$runs/unet_v2"
python -m agents.pretrain encoder=unet encoder.crop=null encoder.epochs=5 encoder.lr=5.0e-4 threads=2 progress=false \
  "init=$runs/unet_v2/unet_r2r_mini.pt" "run_dir=$runs/unet_v3"
python -m agents.pretrain encoder=unet 'encoder.extra_train_houses=${range:400,520}' encoder.crop=160 encoder.epochs=3 \
  encoder.lr=5.0e-4 threads=2 progress=false "init=$runs/unet_v3/unet_r2r_mini.pt" "run_dir=$runs/unet_v4"
echo "U-Net v4 retrained: $runs/unet_v4/unet_r2r_mini.pt (preview next to it); the released one: agents/checkpoints/unet_v4_r2r_mini.pt"
