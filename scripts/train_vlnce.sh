#!/usr/bin/env bash
# The retraining at VLN-CE's data scale under the default (sliding) rule: dataset r2r_fulltrain
# (72 train houses, 11,301 train episodes; r2r_mini's val_unseen and test), schedule vlnce_cpu,
# the training default U-Net (v4). Every run resumes where it stopped, so re-running a step after
# an interruption (or in the next session) continues it; a finished run only rewrites its
# checkpoint. One step per core; the order matters only where a run copies another's
# teacher-forcing data (seq2seq and the second CMA seed copy CMA's).
#
#   nohup nice -n 5 bash scripts/train_vlnce.sh cma > logs/train_cma.log 2>&1 &
#   bash scripts/train_vlnce.sh seq2seq | law | cma_seed1 | wsmgmap | wsmgmap_seed1 [OVERRIDE ...]
# e.g. `bash scripts/train_vlnce.sh seq2seq stop_after_epochs=0` only copies CMA's data.
set -euo pipefail
cd "$(dirname "$0")/.."
step="${1:?name a step: cma, seq2seq, law, cma_seed1, wsmgmap, wsmgmap_seed1}"
shift
runs=outputs/train/r2r_fulltrain
common=(dataset=r2r_fulltrain progress=false "$@")
case "$step" in cma|seq2seq|law|cma_seed1|wsmgmap|wsmgmap_seed1) ;;
  *) echo "error: unknown step '$step'; steps: cma, seq2seq, law, cma_seed1, wsmgmap, wsmgmap_seed1" >&2; exit 2 ;;
esac
python -m suite.build dataset=r2r_fulltrain
case "$step" in
  cma) python -m suite.train agent=cma schedule=vlnce_cpu "${common[@]}" ;;
  seq2seq) python -m suite.train agent=seq2seq schedule=vlnce_cpu "${common[@]}" "cache.tf_from=$runs/cma_vlnce_cpu" ;;
  law) python -m suite.train agent=law schedule=vlnce_cpu "${common[@]}" ;;
  cma_seed1) python -m suite.train agent=cma schedule=vlnce_cpu seed=1 "${common[@]}" \
               "run_dir=$runs/cma_vlnce_cpu_seed1" "cache.tf_from=$runs/cma_vlnce_cpu" ;;
  wsmgmap) python -m suite.train agent=wsmgmap schedule=wsmgmap_vlnce_cpu "${common[@]}" ;;
  wsmgmap_seed1) python -m suite.train agent=wsmgmap schedule=wsmgmap_vlnce_cpu seed=1 "${common[@]}" \
                   "run_dir=$runs/wsmgmap_wsmgmap_vlnce_cpu_seed1" "cache.tf_from=$runs/wsmgmap_wsmgmap_vlnce_cpu" ;;
esac
