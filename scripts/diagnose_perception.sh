#!/usr/bin/env bash
# Where WS-MGMap's loss comes from: perception, or policy and data? Two WS-MGMap models identical
# in everything (r2r_mini, schedule wsmgmap_mini with teacher forcing only, seed 0, the default
# sliding rule, U-Net v4 for f_R) but the fine-grained map's contents: U-Net v4 features, or the
# simulator's one-hot classes (wsmgmap.perception=gt_segmentation, privileged). The U-Net twin is
# the ablation study's base (`wsmgmap.dagger=false`, its released checkpoint; scripts/ablations.sh
# trains it), so only the privileged model is trained here. Both are evaluated on val_unseen, the
# privileged one into its own results store (a diagnostic is never a leaderboard entry), then
# compared paired, with path-resampled 95% intervals:
#   nohup nice -n 5 bash scripts/diagnose_perception.sh > logs/diagnose_perception.log 2>&1 &
# Re-running resumes (training and evaluation both do).
set -euo pipefail
cd "$(dirname "$0")/.."
train=outputs/train/r2r_mini/diagnose_perception/gt_segmentation
out=outputs/diagnostics/perception
base=outputs/runs/r2r_mini/sliding/val_unseen/ablations/dagger-false   # where scripts/ablations.sh evaluates it
echo "== perception=unet (the ablation base): evaluate val_unseen"
python -m suite.run agent=wsmgmap split=val_unseen wsmgmap.dagger=false "hydra.run.dir=$base"
echo "== perception=gt_segmentation: train"
python -m suite.train agent=wsmgmap schedule=wsmgmap_mini wsmgmap.perception=gt_segmentation wsmgmap.dagger=false \
  progress=false "run_dir=$train" "out=$train/wsmgmap.pt"
echo "== perception=gt_segmentation: evaluate val_unseen"
python -m suite.run agent=wsmgmap split=val_unseen wsmgmap.perception=gt_segmentation wsmgmap.dagger=false \
  "+agent_args.checkpoint=$train/wsmgmap.pt" "results_store=$out/results.sqlite" "hydra.run.dir=$out/gt_segmentation"
python scripts/compare_runs.py "unet=$base" "gt_segmentation=$out/gt_segmentation"
