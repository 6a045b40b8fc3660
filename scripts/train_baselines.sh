#!/usr/bin/env bash
# Train the three released baselines on r2r_mini with the default mini schedule, release their
# checkpoints into agents/checkpoints/ and evaluate them on val_unseen and val_seen.
# This is the exact procedure behind the released *_r2r_mini.pt files (one CPU thread each).
# CMA trains first: Seq2Seq copies its teacher-forcing data (same episodes and expert).
set -euo pipefail
cd "$(dirname "$0")/.."
agents="${*:-cma seq2seq law}"
runs=outputs/train/r2r_mini
for a in $agents; do
  extra=()
  if [ "$a" = seq2seq ] && [ -f "$runs/cma_mini/state.json" ]; then
    extra=("cache.tf_from=$runs/cma_mini")
  fi
  python -m suite.train agent="$a" progress=false "${extra[@]}"
  cp "$runs/${a}_mini/${a}_r2r_mini.pt" "agents/checkpoints/${a}_r2r_mini.pt"
  python -m suite.run agent="$a" split=val_unseen
done
for a in $agents; do
  python -m suite.run agent="$a" split=val_seen
done
