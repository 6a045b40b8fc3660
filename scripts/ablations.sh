#!/usr/bin/env bash
# WS-MGMap ablation study on r2r_mini, teacher forcing only: every row differs from the
# `wsmgmap.dagger=false` model in one option (same 200 episodes, schedule wsmgmap_mini, seed 0,
# the training default U-Net, the default sliding rule). It is far cheaper than a model at
# VLN-CE's scale, so the tables keep it apart from the released full model and compare each
# variant with its own base.
#   nohup nice -n 5 bash scripts/ablations.sh > logs/ablations.log 2>&1 &
#   bash scripts/ablations.sh [VARIANT ...]     e.g. bash scripts/ablations.sh map=none aux=hard
# The base (dagger=false) and the run that records every feature layer (feature_layer=first
# record_all=true) collect teacher-forcing data; each other variant copies theirs (map / aux
# variants the base's, feature_layer / hallucination variants the record_all run's). Each model
# is released to agents/checkpoints/ and evaluated on val_unseen into the results store;
# `python -m leaderboard.tables` shows the ablation tables. Re-running resumes every step.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=outputs/train/r2r_mini/ablations
BASE=$RUNS/dagger-false
ALL=$RUNS/feature_layer-first_dagger-false
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(aux=none aux=hard map=none map=fine map=semantic
                                       feature_layer=first feature_layer=classification hallucination=false)
for v in "${variants[@]}"; do
  case ${v%%=*} in map|aux|feature_layer|hallucination) ;;
    *) echo "error: unknown ablation $v; accepted: map=|aux=|feature_layer=|hallucination=VALUE" >&2; exit 2 ;;
  esac
done

# release_and_evaluate NAME OPTION...: train (or resume) $RUNS/NAME with the variant's options plus
# the training-only ones in "${src[@]}", release it and evaluate it on val_unseen.
release_and_evaluate() {
  local name=$1; shift
  echo "== ${name}: train"
  python -m suite.train agent=wsmgmap schedule=wsmgmap_mini "$@" "${src[@]}" "run_dir=$RUNS/$name" progress=false
  cp "$RUNS/$name/wsmgmap_${name}_r2r_mini.pt" agents/checkpoints/
  echo "== ${name}: evaluate val_unseen"
  python -m suite.run agent=wsmgmap split=val_unseen "$@" "hydra.run.dir=outputs/runs/r2r_mini/sliding/val_unseen/ablations/$name"
}

src=()
release_and_evaluate dagger-false wsmgmap.dagger=false
for v in "${variants[@]}"; do
  case ${v%%=*} in
    map|aux) src=(cache.tf_from=$BASE) ;;
    *) if [ "$v" = feature_layer=first ]; then src=(wsmgmap.record_all=true); else src=(cache.tf_from=$ALL); fi ;;
  esac
  release_and_evaluate "${v/=/-}_dagger-false" "wsmgmap.$v" wsmgmap.dagger=false
done
