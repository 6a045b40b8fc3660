#!/usr/bin/env bash
# The whole retraining queue in two lanes, one per core, so a session only has to (re)start them:
#   nohup nice -n 5 bash scripts/queue_vlnce.sh a & nohup nice -n 5 bash scripts/queue_vlnce.sh b &
# Each lane logs to logs/queue_LANE.log. A new session lays the work tree anew, which would lose
# outputs/ (caches, half-trained runs) and data/ with it: the lanes keep them in $VLNCE_STATE
# (default ~/.local/state/vlnce-suite), outside the tree, behind symlinks of the same names.
# Lane a: CMA; then WS-MGMap and its model after teacher forcing evaluated beside lane b, split by
# split, if lane b has trained them by then (scripts/train_vlnce.sh releases both into
# agents/checkpoints/ as they are trained, about when CMA's evaluation ends); Seq2Seq and the second CMA seed (both copy CMA's
# teacher-forcing data), LAW, WS-MGMap's second seed (copies lane b's WS-MGMap's teacher-forcing
# data as soon as it is collected, so the two seeds train side by side).
# Lane b: the agents without weights evaluated (random, hand-crafted, oracle: what every learned
# agent is paired with), WS-MGMap (and its model after teacher forcing, the DAgger ablation); its
# cache is freed once the second seed holds its copy. Both lanes end with the WS-MGMap ablation
# study (scripts/ablations.sh, r2r_mini scale), which the two share run by run: the lane that
# finishes first starts it and the other takes what is left. Lane b then trains the perception
# diagnostic (scripts/diagnose_perception.sh, ~1 h: the ablation base on the simulator's
# segmentation, never ranked). Then more training seeds, so that
# seed means can tell WS-MGMap from CMA (the seeds table): WS-MGMap's third (lane a, ~6 h, copying
# the second seed's teacher-forcing data) and CMA's third and fourth (lane b, ~1.5 h each; the
# first collects the family's data again, since CMA's cache is freed). Last, both lanes share the
# no-sliding track (scripts/eval_vlnce.sh --rule no_sliding: val_unseen of every released model
# and of the agents without weights). Each model is evaluated (and
# released, scripts/eval_vlnce.sh) as soon as it is trained. Every step resumes where it stopped and a finished one only re-checks its outputs, so
# restarting a lane after an interruption continues it (`python scripts/queue_status.py` says where each
# run stands); a failing step stops its lane with that
# step's message last in the log. Edit the queue scripts by writing a copy and renaming it over
# the old file, never in place: a running bash reads its script as it goes, and a lane in the
# middle of one would go on reading the edited file at the old byte offset.
# Disk: a trained run's trajectory cache is deleted once no later step copies from it (the
# copies are made first, with stop_after_epochs=0), so the caches of finished runs do not pile up
# on the disk (WS-MGMap's: ~2 MB per trajectory, ~5 GB for 2,400). A freed run that is resumed
# (more DAgger iterations, say) collects its cache again first (agents/trainer.py).
# The CMA family's models are sized to train and be evaluated within one working session on one
# core (schedule session_cpu): a session's machine may be new, and then only what is committed is
# left. WS-MGMap trains on the same episodes (wsmgmap_cma_episodes, ~6 h on one core), so its
# runs resume across sessions and finish only on a machine that survives between them. A model whose evaluations are already shipped (scripts/shipped.py:
# leaderboard/released_runs/r2r_mini.jsonl and, for seed 0, the released checkpoint) is skipped,
# and a released one that is not yet fully evaluated is evaluated without training it again, so
# on a new machine a lane starts where the work tree's releases and shipped runs stop.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=outputs/train/r2r_fulltrain
nosliding="eval --rule no_sliding random handcrafted oracle cma wsmgmap seq2seq law"
case "${1:-}" in
  a) steps=(cma "eval wsmgmap wsmgmap_tf_only" "copy seq2seq" "copy cma_seed1" "free cma_session_cpu" seq2seq "free seq2seq_session_cpu"
            cma_seed1 "free cma_session_cpu_seed1" law "free law_session_cpu" "copy wsmgmap_seed1" wsmgmap_seed1
            ablations "copy wsmgmap_seed2" "free wsmgmap_wsmgmap_cma_episodes_seed1" wsmgmap_seed2 "$nosliding") ;;
  b) steps=("eval random handcrafted oracle" wsmgmap "copy wsmgmap_seed1" "free wsmgmap_wsmgmap_cma_episodes"
            ablations diagnose cma_seed2 "copy cma_seed3" "free cma_session_cpu_seed2" cma_seed3 "free cma_session_cpu_seed3"
            "$nosliding") ;;
  *) echo "error: unknown lane '${1:-}'; lanes: a (cma, wsmgmap and wsmgmap_tf_only evaluated, seq2seq, cma_seed1, law, wsmgmap_seed1, ablations, wsmgmap_seed2, the no-sliding track), b (random, handcrafted and oracle evaluated; wsmgmap, ablations, the perception diagnostic, cma_seed2, cma_seed3, the no-sliding track)" >&2
     exit 2 ;;
esac
state="${VLNCE_STATE:-$HOME/.local/state/vlnce-suite}"
for dir in outputs data logs; do
  if [ -L "$dir" ]; then mkdir -p "$(readlink "$dir")"      # a link whose target has gone: an empty one again
  elif [ ! -e "$dir" ]; then mkdir -p "$state/$dir" && ln -s "$state/$dir" "$dir"
  elif [ -n "$(ls -A "$state/$dir" 2>/dev/null)" ]; then   # e.g. a command wrote it before the lanes restarted
    echo "error: $dir/ is a folder of this work tree, but $state/$dir holds the lanes' earlier work;" \
         "move $dir/ aside (mv $dir $dir.local) and start the lane again" >&2
    exit 2
  fi
done
exec >> "logs/queue_$1.log" 2>&1
for step in "${steps[@]}"; do
  echo "== $(date -u +%FT%TZ) lane $1: $step"
  case $step in
    ablations) bash scripts/ablations.sh ;;
    diagnose) bash scripts/diagnose_perception.sh ;;
    "eval "*) bash scripts/eval_vlnce.sh ${step#eval } ;;   # shipped splits skipped, one not yet trained named
    "copy "*) if bash scripts/train_vlnce.sh --shipped "${step#copy }"; then echo "   shipped; skipped"
              else bash scripts/train_vlnce.sh --copy "${step#copy }"; fi ;;   # its teacher-forcing data only
    "free "*) rm -rf "$runs/${step#free }/cache.lmdb" ;;
    *) if bash scripts/train_vlnce.sh --shipped "$step"; then echo "   shipped; skipped"; continue; fi
       bash scripts/train_vlnce.sh "$step"   # trains and releases it (a released one: nothing to do)
       # WS-MGMap's model after teacher forcing first (unless lane a is evaluating it): the DAgger ablation
       if [ "$step" = wsmgmap ]; then bash scripts/eval_vlnce.sh wsmgmap_tf_only wsmgmap; else bash scripts/eval_vlnce.sh "$step"; fi ;;
  esac
done
echo "== $(date -u +%FT%TZ) lane $1: done; then: python -m leaderboard.tables tables=[orderings,seeds] ci=interval"
echo "   and ship the runs (commit): python -m leaderboard.archive action=export"
