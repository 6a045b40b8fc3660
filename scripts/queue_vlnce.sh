#!/usr/bin/env bash
# The whole retraining queue in two lanes, one per core, so a session only has to (re)start them:
#   nohup nice -n 5 bash scripts/queue_vlnce.sh a > logs/queue_a.log 2>&1 &
#   nohup nice -n 5 bash scripts/queue_vlnce.sh b > logs/queue_b.log 2>&1 &
# Lane a: CMA, Seq2Seq and the second CMA seed (both copy CMA's teacher-forcing data), LAW.
# Lane b: WS-MGMap (and its model after teacher forcing, the DAgger ablation), its second seed
# (copies WS-MGMap's teacher-forcing data), then the WS-MGMap ablation study (scripts/ablations.sh,
# r2r_mini scale). Each model is evaluated (and released,
# scripts/eval_vlnce.sh) as soon as it is trained. Every step resumes where it stopped and a
# finished one only re-checks its outputs, so restarting a lane after an interruption continues
# it; a failing step stops its lane with that step's message last in the log.
# Expected from the measured rates (one lane per core on the 2-core machine): lane a ~28 h of
# CPU, lane b ~27 h, so it spans several sessions.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  a) steps=(cma seq2seq cma_seed1 law) ;;
  b) steps=(wsmgmap wsmgmap_seed1 ablations) ;;
  *) echo "error: unknown lane '${1:-}'; lanes: a (cma, seq2seq, cma_seed1, law), b (wsmgmap, wsmgmap_seed1, ablations)" >&2
     exit 2 ;;
esac
for step in "${steps[@]}"; do
  echo "== $(date -u +%FT%TZ) lane $1: $step"
  if [ "$step" = ablations ]; then
    bash scripts/ablations.sh
  else
    bash scripts/train_vlnce.sh "$step"
    if [ "$step" = wsmgmap ]; then bash scripts/eval_vlnce.sh wsmgmap wsmgmap_tf_only; else bash scripts/eval_vlnce.sh "$step"; fi
  fi
done
echo "== $(date -u +%FT%TZ) lane $1: done; then: python -m leaderboard.tables tables=orderings,seeds ci=interval"
