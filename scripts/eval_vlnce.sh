#!/usr/bin/env bash
# After scripts/train_vlnce.sh, which releases each finished seed-0 model as its agent's checkpoint
# (agents/checkpoints/AGENT_r2r_mini.pt: the one the agent loads on the default dataset):
# evaluate it on r2r_mini's val_unseen and val_seen (suite.run) and test (held-out goals: suite.run
# mode=inference, scored and recorded by leaderboard.evaluate) under the default sliding rule;
# later seeds' models (cma_seedN, wsmgmap_seedN) are evaluated from their run folder as variant
# seed=N (the tables' seeds table),
# and WS-MGMap's model after teacher forcing (agents/checkpoints/wsmgmap_tf_only_r2r_mini.pt, which
# scripts/train_vlnce.sh writes when teacher forcing ends; variant dagger=false: the DAgger ablation
# at this scale) on val_unseen only. The agents without weights (random,
# hand-crafted, the privileged oracle: not on test, whose goals it would need) are evaluated the
# same way, so the tables pair every learned agent with them on the same episodes.
# Each evaluation has its own run folder (outputs/runs/r2r_mini/sliding/SPLIT/AGENT_SCHEDULE[_seedN],
# named by the training, so a model of a new release schedule never meets its predecessor's
# episodes there, which suite.run would refuse to resume), so re-running resumes it; a split
# whose run is already shipped (scripts/shipped.py) is skipped, and so is a model not trained
# through every stage (and, for seed 0, not released). Two lanes may
# run this at once: a split one is evaluating ($out.lock) is left to it by the other.
#   bash scripts/eval_vlnce.sh [random handcrafted oracle seq2seq cma law wsmgmap wsmgmap_tf_only cma_seedN wsmgmap_seedN]
# (no step named: all of them, with every seed that has a run folder in outputs/train/r2r_fulltrain)
#   bash scripts/eval_vlnce.sh --rule no_sliding [random handcrafted oracle seq2seq cma law wsmgmap]
# --rule no_sliding: the second track (env.allow_sliding=false: a blocked FORWARD stops at the
# obstacle) for the agents without weights and the released models, on val_unseen only,
# into outputs/runs/r2r_mini/no_sliding/...
#   python -m leaderboard.tables tables=[orderings,seeds] ci=interval
# Ends by writing the store's runs to leaderboard/released_runs/r2r_mini.jsonl (commit it).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=outputs/train/r2r_fulltrain
rule=sliding
known=(random handcrafted oracle seq2seq cma law wsmgmap wsmgmap_tf_only)
seeds=1   # later training seeds are steps too (sliding rule only)
if [ "${1:-}" = --rule ]; then
  case "${2:-}" in
    sliding) ;;
    no_sliding) known=(random handcrafted oracle seq2seq cma law wsmgmap) seeds= ;;
    *) echo "error: --rule '${2:-}'; accepted: sliding, no_sliding" >&2; exit 2 ;;
  esac
  rule=$2
  shift 2
fi
steps=("$@")
if [ ${#steps[@]} -eq 0 ]; then
  steps=("${known[@]}")
  if [ -n "$seeds" ]; then
    for d in $runs/cma_session_cpu_seed[1-9] $runs/wsmgmap_wsmgmap_cma_episodes_seed[1-9]; do
      if [ -d "$d" ]; then n=${d##*_seed} f=${d##*/}; steps+=("${f%%_*}_seed$n"); fi
    done
  fi
fi
for step in "${steps[@]}"; do   # every step checked before any evaluation starts
  if [[ " ${known[*]} " != *" $step "* ]] && ! { [ -n "$seeds" ] && [[ $step =~ ^(cma|wsmgmap)_seed[1-9]$ ]]; }; then
    echo "error: unknown step '$step' for rule $rule; steps: ${known[*]}${seeds:+ cma_seedN wsmgmap_seedN (N in 1-9)}" >&2
    exit 2
  fi
done
for step in "${steps[@]}"; do
  case $step in
    random|handcrafted|oracle) agent=$step sched=- seed=- ck= ;;
    seq2seq|cma|law) agent=$step sched=session_cpu seed=0 ck=agents/checkpoints/${step}_r2r_mini.pt ;;
    wsmgmap) agent=wsmgmap sched=wsmgmap_cma_episodes seed=0 ck=agents/checkpoints/wsmgmap_r2r_mini.pt ;;
    wsmgmap_tf_only) agent=wsmgmap sched=wsmgmap_cma_episodes seed=0
                     ck=agents/checkpoints/wsmgmap_tf_only_r2r_mini.pt ;;
    cma_seed*) agent=cma sched=session_cpu seed=${step#cma_seed}
               ck=$runs/cma_session_cpu_seed$seed/cma_r2r_fulltrain.pt ;;
    wsmgmap_seed*) agent=wsmgmap sched=wsmgmap_cma_episodes seed=${step#wsmgmap_seed}
                   ck=$runs/wsmgmap_wsmgmap_cma_episodes_seed$seed/wsmgmap_r2r_fulltrain.pt ;;
  esac
  case $step in   # the model must be trained (and a seed-0 one released, scripts/train_vlnce.sh)
    random|handcrafted|oracle) ready=1 ;;
    seq2seq|cma|law|wsmgmap) ready=$(python scripts/shipped.py --released "$agent" "$sched" && echo 1 || true) ;;
    wsmgmap_tf_only) ready=$(python scripts/shipped.py --released "$agent" "$sched" "${ck##*/}" && echo 1 || true) ;;
    *) ready=$(python scripts/shipped.py --finished "$ck" && echo 1 || true) ;;
  esac
  if [ -z "$ready" ]; then
    if [ "$step" = wsmgmap_tf_only ]; then
      echo "== $step: $ck is (re)written when WS-MGMap's run of $sched ends teacher forcing (bash scripts/train_vlnce.sh wsmgmap)"
    else
      echo "== $step: not trained to the end (and released) yet ($ck); run: bash scripts/train_vlnce.sh ${step%_tf_only}"
    fi
    continue
  fi
  model=() tag= variant=default splits=(val_unseen val_seen test)   # the agents without weights: their own run folders
  case $step in
    wsmgmap_tf_only) model=(wsmgmap.dagger=false "+agent_args.checkpoint=$ck") tag=_${sched}_dagger-false variant=dagger=false
                     splits=(val_unseen) ;;   # an ablation row, not a release
    seq2seq|cma|law|wsmgmap) tag=_$sched ;;
    *_seed*) model=("+agent_args.checkpoint=$ck" "variant='seed=$seed'") tag=_${sched}_seed$seed variant=seed=$seed
             splits=(val_unseen test) ;;
  esac
  # Table 1's val-seen: r2r_mini's val_seen shares no path with r2r_fulltrain's train split.
  # The oracle is privileged: it needs the goals test holds out.
  if [ "$step" = oracle ]; then splits=(val_unseen val_seen); fi
  if [ "$rule" = no_sliding ]; then splits=(val_unseen) model+=(env.allow_sliding=false); fi
  for split in "${splits[@]}"; do
    if python scripts/shipped.py --rule "$rule" "$agent" "$sched" "$seed" "$variant:$split"; then
      echo "== $step: $split ($rule) already shipped"
      continue
    fi
    out=outputs/runs/r2r_mini/$rule/$split/$agent$tag
    mkdir -p "$(dirname "$out")"
    exec {lock}> "$out.lock"   # two lanes may evaluate at once: a split is one lane's while it runs
    if ! flock -n "$lock"; then
      echo "== $step: $split: the other lane is evaluating it"
      exec {lock}>&-
      continue
    fi
    if [ "$split" != test ]; then
      echo "== $step: evaluate $split ($rule)"
      python -m suite.run agent=$agent split=$split "${model[@]}" "hydra.run.dir=$out"
    else
      echo "== $step: test (inference, then scored)"
      python -m suite.run agent=$agent split=test mode=inference "${model[@]}" "hydra.run.dir=$out"
      # scored once: re-running records no second run of the same predictions
      if ! python -c "import hashlib, json, sys; s = json.load(open(sys.argv[1])); \
sys.exit(s['sha256'] != hashlib.sha256(open(sys.argv[2], 'rb').read()).hexdigest())" "$out/scores.json" "$out/predictions.json" 2>/dev/null; then
        python -m leaderboard.evaluate "predictions=$out/predictions.json" split=test record=true agent=$agent \
          "variant='$variant'" "out=$out/scores.json"
      fi
    fi
    exec {lock}>&-
  done
done
# The store's runs as text (leaderboard/released_runs/r2r_mini.jsonl): commit it with the releases,
# so the tables are rebuilt from a clone (python -m leaderboard.archive) without re-evaluating. The
# shipped runs are loaded first (a second load adds nothing), so a new machine's store extends the
# file rather than replacing it; a failed export is reported and does not stop a lane.
if [ -f "${SUITE_DATA_DIR:-data}/results.sqlite" ]; then
  if [ -f leaderboard/released_runs/r2r_mini.jsonl ]; then python -m leaderboard.archive || true; fi
  python -m leaderboard.archive action=export || echo "warning: the export failed; run it again: python -m leaderboard.archive action=export" >&2
fi
