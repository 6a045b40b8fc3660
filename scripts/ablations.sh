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
# `python -m leaderboard.tables` shows the ablation tables. Re-running resumes every step, and a
# run whose release and val_unseen run are shipped (scripts/shipped.py --ablation) is skipped.
# Two lanes may run it at once (scripts/queue_vlnce.sh ends both with it): each run is claimed
# with a lock ($RUNS/NAME.lock, released when its lane stops), a lane moves past a run the other
# lane holds, and a variant first waits until the run whose data it copies is finished.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=outputs/train/r2r_mini/ablations
SCHEDULE=wsmgmap_mini
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(aux=none aux=hard map=none map=fine map=semantic
                                       feature_layer=first feature_layer=classification hallucination=false)
for v in "${variants[@]}"; do
  case ${v%%=*} in map|aux|feature_layer|hallucination) ;;
    *) echo "error: unknown ablation $v; accepted: map=|aux=|feature_layer=|hallucination=VALUE" >&2; exit 2 ;;
  esac
done

# step NAME SOURCE OPTION...: train (or resume) $RUNS/NAME with the variant's OPTION... (copying
# SOURCE's teacher-forcing data; SOURCE "record_all" collects its own, recording every feature
# layer), release it and evaluate it on val_unseen; unless the other lane holds NAME.
step() {
  local name=$1 source=$2 lock
  shift 2
  mkdir -p "$RUNS"
  exec {lock}> "$RUNS/$name.lock"
  if ! flock -n "$lock"; then
    echo "== ${name}: the other lane has it"
    exec {lock}>&-
    return
  fi
  local variant
  variant=$(IFS=,; echo "${*#wsmgmap.}")   # the results store's name: map=none,dagger=false
  if python scripts/shipped.py --ablation "$name" "$variant" $SCHEDULE; then
    echo "== ${name}: shipped (its release and val_unseen run); skipped"
    exec {lock}>&-
    return
  fi
  local src=()
  if [ "$source" = record_all ]; then
    src=(wsmgmap.record_all=true)
  elif [ -n "$source" ]; then
    flock "$RUNS/$source.lock" true   # until the other lane (if it holds it) has finished it
    # a shipped source was not trained on this machine: the variant collects the same episodes
    if [ -d "$RUNS/$source/cache.lmdb" ]; then src=("cache.tf_from=$RUNS/$source"); fi
  fi
  echo "== ${name}: train"
  python -m suite.train agent=wsmgmap schedule=$SCHEDULE "$@" "${src[@]}" "run_dir=$RUNS/$name" progress=false
  cp "$RUNS/$name/wsmgmap_${name}_r2r_mini.pt" agents/checkpoints/
  echo "== ${name}: evaluate val_unseen"
  python -m suite.run agent=wsmgmap split=val_unseen "$@" "hydra.run.dir=outputs/runs/r2r_mini/sliding/val_unseen/ablations/$name"
  exec {lock}>&-
}

BASE=dagger-false
ALL=feature_layer-first_dagger-false
step $BASE "" wsmgmap.dagger=false
# the record-all run first (when a variant copies it), so that the other lane can take it meanwhile
for v in "${variants[@]}"; do
  case ${v%%=*} in feature_layer|hallucination)
    step $ALL record_all wsmgmap.feature_layer=first wsmgmap.dagger=false
    break ;;
  esac
done
for v in "${variants[@]}"; do
  case ${v%%=*} in
    map|aux) source=$BASE ;;
    *) source=$ALL ;;
  esac
  name="${v/=/-}_dagger-false"
  [ "$name" = $ALL ] || step "$name" "$source" "wsmgmap.$v" wsmgmap.dagger=false
done
