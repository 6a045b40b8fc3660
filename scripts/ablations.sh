#!/usr/bin/env bash
# WS-MGMap ablation study on r2r_mini, teacher forcing only (every row differs from the released
# `wsmgmap.dagger=false` model in one option; same 200 episodes, 6 epochs, seed 0):
#   bash scripts/ablations.sh [VARIANT ...]     e.g. bash scripts/ablations.sh map=none aux=hard
# Each variant trains (reusing the teacher-forcing cache of a run that recorded what it needs:
# map / aux variants copy the released run's, feature_layer / hallucination variants the
# `feature_layer=first record_all=true` run's), is released to agents/checkpoints/ and evaluated
# on val_unseen into the results store; `python -m leaderboard.tables` shows the ablation tables.
# Re-running skips finished steps (training and evaluation both resume).
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=outputs/train/r2r_mini
BASE=$RUNS/wsmgmap_wsmgmap_mini                                   # the released model's run
ALL=$RUNS/wsmgmap_feature_layer-first_dagger-false_wsmgmap_mini   # records every layer
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(aux=none aux=hard map=none map=fine map=semantic
                                       feature_layer=first feature_layer=classification hallucination=false)
for v in "${variants[@]}"; do
  key=${v%%=*}
  case $key in
    map|aux) src=(cache.tf_from=$BASE) ;;
    feature_layer|hallucination)
      if [ "$v" = feature_layer=first ]; then src=(wsmgmap.record_all=true); else src=(cache.tf_from=$ALL); fi ;;
    *) echo "error: unknown ablation $v (map|aux|feature_layer|hallucination=...)" >&2; exit 2 ;;
  esac
  opts=(wsmgmap.$v wsmgmap.dagger=false)
  tag=${v/=/-}_dagger-false
  echo "== $v: train"
  python -m suite.train agent=wsmgmap schedule=wsmgmap_mini "${opts[@]}" "${src[@]}" progress=false
  cp "$RUNS/wsmgmap_${tag}_wsmgmap_mini/wsmgmap_${tag}_r2r_mini.pt" agents/checkpoints/
  echo "== $v: evaluate val_unseen"
  python -m suite.run agent=wsmgmap split=val_unseen "${opts[@]}"
done
