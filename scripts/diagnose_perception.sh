#!/usr/bin/env bash
# Where WS-MGMap's loss comes from: perception, or policy and data? Two WS-MGMap runs identical
# in everything (r2r_mini, schedule wsmgmap_mini, the full model, seed 0, the default sliding
# rule, U-Net v4 for f_R) but the fine-grained map's contents: U-Net v4 features, or the
# simulator's one-hot classes (wsmgmap.perception=gt_segmentation, privileged). Both are
# evaluated on val_unseen into their own results store (a diagnostic is never a leaderboard
# entry), then compared episode by episode with paired 95% intervals:
#   nohup nice -n 5 bash scripts/diagnose_perception.sh > logs/diagnose_perception.log 2>&1 &
# Re-running resumes (training and evaluation both do).
set -euo pipefail
cd "$(dirname "$0")/.."
train=outputs/train/r2r_mini/diagnose_perception
out=outputs/diagnostics/perception
for p in unet gt_segmentation; do
  echo "== perception=$p: train"
  python -m suite.train agent=wsmgmap schedule=wsmgmap_mini "wsmgmap.perception=$p" progress=false \
    "run_dir=$train/$p" "out=$train/$p/wsmgmap.pt"
  echo "== perception=$p: evaluate val_unseen"
  python -m suite.run agent=wsmgmap split=val_unseen "wsmgmap.perception=$p" "+agent_args.checkpoint=$train/$p/wsmgmap.pt" \
    "results_store=$out/results.sqlite" "hydra.run.dir=$out/$p"
done
python scripts/compare_runs.py "unet=$out/unet" "gt_segmentation=$out/gt_segmentation"
