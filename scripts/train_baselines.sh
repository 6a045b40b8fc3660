#!/usr/bin/env bash
# Train the three released baselines on r2r_mini with the default mini schedule, release their
# checkpoints into agents/checkpoints/ and evaluate them on val_unseen and val_seen.
# This is the exact procedure behind the released *_r2r_mini.pt files (one CPU thread each).
set -euo pipefail
cd "$(dirname "$0")/.."
agents="${*:-seq2seq cma law}"
for a in $agents; do
  python -m suite.train agent="$a" progress=false
  cp "outputs/train/r2r_mini/${a}_mini/${a}_r2r_mini.pt" "agents/checkpoints/${a}_r2r_mini.pt"
  python -m suite.run agent="$a" split=val_unseen
done
for a in $agents; do
  python -m suite.run agent="$a" split=val_seen
done
