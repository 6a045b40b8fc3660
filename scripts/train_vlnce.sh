#!/usr/bin/env bash
# The retraining under the default (sliding) rule: dataset r2r_fulltrain (72 train houses, 11,301
# train episodes; r2r_mini's val_unseen and test), the schedules session_cpu (the CMA family: one
# model per core per working session, since a new machine keeps only what is committed) and
# wsmgmap_cma_episodes (WS-MGMap on session_cpu's episodes, so the two are compared at equal data:
# ~6 h on one core, resumed across sessions), the training default U-Net (v4). Every run resumes where it
# stopped, so re-running a step after an interruption continues it. A seed-0 model is released
# (agents/checkpoints/AGENT_r2r_mini.pt) the moment it is trained, and a released one is not
# trained again (delete it to retrain). One step per core. `--shipped STEP` only asks whether the
# step's evaluations are already shipped (scripts/shipped.py), which the lanes use to skip it.
# `--copy STEP` only gives the run its teacher-forcing data (copied from its source, else
# collected; stop_after_epochs=0), so that the source's cache can be freed, and does nothing
# where the run already has it (its state.json is written: say, it is being trained).
#
#   nohup nice -n 5 bash scripts/train_vlnce.sh cma > logs/train_cma.log 2>&1 &
#   bash scripts/train_vlnce.sh seq2seq | law | cma_seedN | wsmgmap | wsmgmap_seedN [OVERRIDE ...]   (N in 1-9)
# e.g. `bash scripts/train_vlnce.sh seq2seq stop_after_epochs=0` only copies CMA's data.
#   bash scripts/train_vlnce.sh --shipped cma && echo released
#   bash scripts/train_vlnce.sh --copy wsmgmap_seed1
set -euo pipefail
cd "$(dirname "$0")/.."
check= copy=
if [ "${1:-}" = --shipped ]; then check=1; shift; fi   # only ask: exit 0 when scripts/shipped.py says so
if [ "${1:-}" = --copy ]; then copy=1; shift; fi
step="${1:?name a step: cma, seq2seq, law, cma_seedN, wsmgmap, wsmgmap_seedN (N in 1-9)}"
shift
runs=outputs/train/r2r_fulltrain
common=(dataset=r2r_fulltrain progress=false "$@")
shipped=()   # what scripts/shipped.py must find of the step's evaluations (empty: its default)
case "$step" in
  cma|seq2seq|law) agent=$step sched=session_cpu seed=0 ;;
  cma_seed[1-9]) agent=cma sched=session_cpu seed=${step#cma_seed} ;;
  wsmgmap) agent=wsmgmap sched=wsmgmap_cma_episodes seed=0
           shipped=(default:val_unseen default:val_seen default:test dagger=false:val_unseen) ;;
  wsmgmap_seed[1-9]) agent=wsmgmap sched=wsmgmap_cma_episodes seed=${step#wsmgmap_seed} ;;
  *) echo "error: unknown step '$step'; steps: cma, seq2seq, law, cma_seedN, wsmgmap, wsmgmap_seedN (N in 1-9)" >&2; exit 2 ;;
esac
if [ -n "$check" ]; then exec python scripts/shipped.py "$agent" "$sched" "$seed" "${shipped[@]}"; fi
# A later seed and Seq2Seq copy the teacher-forcing trajectories of a run of their family that
# still has them: the seed-0 run (outputs/train/r2r_fulltrain/AGENT_SCHEDULE), for a CMA seed
# else Seq2Seq's (the same episodes and features), else another seed's run (say, on a machine
# where seed 0's cache was freed); without one they collect the same episodes themselves (the
# schedules' episode_seed).
family=${agent/seq2seq/cma}
sources=()
case $step in
  seq2seq) sources=("cma_$sched") ;;
  *_seed*) sources=("${family}_$sched")
           if [ "$family" = cma ]; then sources+=("seq2seq_$sched"); fi
           for k in 1 2 3 4 5 6 7 8 9; do [ "$k" = "$seed" ] || sources+=("${family}_${sched}_seed$k"); done ;;
esac
tf_from=() run_dir=()
for source in "${sources[@]}"; do
  if [ -d "$runs/$source/cache.lmdb" ]; then tf_from=("cache.tf_from=$runs/$source"); break; fi
done
dir=$runs/${agent}_$sched
if [ "$seed" != 0 ]; then dir=${dir}_seed$seed run_dir=("run_dir=$dir"); fi
if [ -n "$copy" ]; then
  if [ -f "$dir/state.json" ]; then echo "== $step: has its teacher-forcing data already"; exit 0; fi
  common+=(stop_after_epochs=0)
fi
# WS-MGMap's model after teacher forcing (the DAgger ablation) is released into the work tree the
# moment teacher forcing ends, so a machine lost during DAgger still leaves it to evaluate
if [ "$step" = wsmgmap ]; then common+=("tf_only_out=$PWD/agents/checkpoints/wsmgmap_tf_only_r2r_mini.pt"); fi
if [ "$seed" = 0 ] && python scripts/shipped.py --released "$agent" "$sched"; then
  echo "== $step: released (agents/checkpoints/${agent}_r2r_mini.pt records this training); nothing to train"
  exit 0
fi
python -m suite.build dataset=r2r_fulltrain
python -m suite.train agent=$agent schedule=$sched seed=$seed "${common[@]}" "${run_dir[@]}" "${tf_from[@]}"
# A finished seed-0 model is released at once: the work tree keeps it when the machine does not
ck=$dir/${agent}_r2r_fulltrain.pt
if [ "$seed" = 0 ] && python scripts/shipped.py --finished "$ck"; then
  cp "$ck" "agents/checkpoints/${agent}_r2r_mini.pt"
  echo "== $step: released as agents/checkpoints/${agent}_r2r_mini.pt (commit it)"
fi
