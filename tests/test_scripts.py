"""The background queue's shell scripts: how two lanes share the ablation study, which models a
lane skips (or only evaluates), and where a training step takes its teacher-forcing data.

The training and evaluation commands are replaced by a stand-in ``python`` on PATH that records
its arguments and writes the checkpoint a trained run leaves (a finished run is only re-checked,
as the trainer does); what is tested is the scripts' scheduling (each run trained once, a copying
variant after its source), not the learning.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[1]

FAKE_PYTHON = """#!/usr/bin/env bash
for a in "$@"; do case $a in run_dir=*) run=${a#run_dir=} ;; esac; done
if [ "$1" = scripts/shipped.py ]; then   # the shipped runs: one query per line
  grep -qxF "$*" "$SHIPPED"
elif [ "$2" = suite.train ] && [ -e "$run" ]; then
  echo "recheck $(basename "$run")" >> "$CALLS"
elif [ "$2" = suite.train ]; then
  echo "start $(basename "$run") $(date +%s.%N) $*" >> "$CALLS"
  sleep 0.5
  mkdir -p "$run/cache.lmdb" && touch "$run/wsmgmap_$(basename "$run")_r2r_mini.pt"
  echo "end $(basename "$run") $(date +%s.%N)" >> "$CALLS"
fi
"""


def test_two_lanes_share_the_ablation_study_and_train_each_run_once(tmp_path):
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "ablations.sh", tmp_path / "scripts")
    (tmp_path / "agents" / "checkpoints").mkdir(parents=True)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "python").write_text(FAKE_PYTHON)
    (bin_dir / "python").chmod(0o755)
    calls, shipped = tmp_path / "calls.log", tmp_path / "shipped.txt"
    shipped.write_text("")
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}", "CALLS": str(calls), "SHIPPED": str(shipped)}
    lanes = [subprocess.Popen(["bash", "scripts/ablations.sh"], cwd=tmp_path, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for _ in range(2)]
    logs = [lane.communicate(timeout=120)[0] for lane in lanes]
    assert [lane.returncode for lane in lanes] == [0, 0], logs

    events = [line.split(" ", 3) for line in calls.read_text().splitlines()]
    starts = {e[1]: (float(e[2]), e[3]) for e in events if e[0] == "start"}
    ends = {e[1]: float(e[2]) for e in events if e[0] == "end"}
    base, record_all = "dagger-false", "feature_layer-first_dagger-false"
    variants = ["aux-none", "aux-hard", "map-none", "map-fine", "map-semantic", "feature_layer-classification",
                "hallucination-false"]
    runs = [base, record_all, *(f"{v}_dagger-false" for v in variants)]
    assert sorted(e[1] for e in events if e[0] == "start") == sorted(runs)   # each trained once
    assert any("the other lane has it" in log for log in logs)   # the work was shared
    for run in runs[2:]:
        source = base if run.startswith(("aux", "map")) else record_all
        assert f"cache.tf_from=outputs/train/r2r_mini/ablations/{source}" in starts[run][1]
        assert starts[run][0] >= ends[source]   # it copies a finished run
    assert "wsmgmap.record_all=true" in starts[record_all][1]
    assert sorted(p.name for p in (tmp_path / "agents" / "checkpoints").iterdir()) == \
        sorted(f"wsmgmap_{r}_r2r_mini.pt" for r in runs)

    # a new machine: the base is shipped, so it is skipped and a variant collects its episodes itself
    shutil.rmtree(tmp_path / "outputs")
    shipped.write_text(f"scripts/shipped.py --ablation {base} dagger=false wsmgmap_mini\n")
    calls.unlink()
    done = subprocess.run(["bash", "scripts/ablations.sh", "map=none"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and f"{base}: shipped" in done.stdout, done.stdout + done.stderr
    started = [line for line in calls.read_text().splitlines() if line.startswith("start")]
    assert len(started) == 1 and "map-none_dagger-false" in started[0] and "cache.tf_from" not in started[0]
    assert "wsmgmap.map=none wsmgmap.dagger=false" in started[0]


def _shipped(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(tmp_path / "scripts" / "shipped.py"), *args],
                          capture_output=True, text=True, timeout=120)


def test_shipped_runs_decide_which_models_a_lane_skips(tmp_path):
    """A model is done when the shipped file holds its runs, of its training, on the default rule,
    on every split asked; a seed-0 model also needs the released checkpoint of that training."""
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "shipped.py", tmp_path / "scripts")
    shipped = tmp_path / "leaderboard" / "released_runs" / "r2r_mini.jsonl"
    shipped.parent.mkdir(parents=True)
    (tmp_path / "agents" / "checkpoints").mkdir(parents=True)
    assert _shipped(tmp_path, "random", "-", "-").returncode == 1   # no file yet

    from suite.build import FORMAT

    trained = {"dataset": "r2r_fulltrain", "dataset_format": FORMAT, "schedule": "session_cpu", "seed": 0,
               "unet": "unet_v4_r2r_mini"}

    def run(agent, split, variant="default", rule="sliding", dataset_format=FORMAT, **training):
        return {"agent": agent, "split": split, "variant": variant, "rule": rule,
                "config": {"trained": {**trained, **training} if agent != "random" else None,
                           "dataset_format": dataset_format}}

    def write(*runs):
        shipped.write_text("".join(json.dumps(r) + "\n" for r in runs))

    write(run("random", "val_unseen"), run("random", "val_seen"), run("random", "test", rule="no_sliding"))
    assert _shipped(tmp_path, "random", "-", "-", "default:val_unseen", "default:val_seen").returncode == 0
    assert _shipped(tmp_path, "random", "-", "-").returncode == 1   # test only on the other rule
    assert _shipped(tmp_path, "--rule", "no_sliding", "random", "-", "-", "default:test").returncode == 0
    assert _shipped(tmp_path, "--rule", "no_sliding", "random", "-", "-", "default:val_unseen").returncode == 1
    bad_rule = _shipped(tmp_path, "--rule", "slide", "random", "-", "-")
    assert bad_rule.returncode == 2 and bad_rule.stderr == "error: --rule 'slide': accepted: sliding, no_sliding\n"
    write(run("random", "val_unseen", dataset_format=FORMAT - 1), run("random", "val_seen"))
    assert _shipped(tmp_path, "random", "-", "-", "default:val_unseen").returncode == 1   # an older dataset

    cma = [run("cma", s) for s in ("val_unseen", "val_seen", "test")]
    write(*cma)
    assert _shipped(tmp_path, "cma", "session_cpu", "0").returncode == 1   # no released checkpoint
    checkpoint = tmp_path / "agents" / "checkpoints" / "cma_r2r_mini.pt"
    config = {"dataset": "r2r_fulltrain", "dataset_format": FORMAT, "schedule": {"name": "session_cpu"}, "seed": 0,
              "encoders": {"unet": "agents/checkpoints/unet_v4_r2r_mini.pt"}}
    torch.save({"config": config}, checkpoint)
    assert _shipped(tmp_path, "cma", "session_cpu", "0").returncode == 0
    torch.save({"config": {**config, "dataset_format": None}}, checkpoint)
    assert _shipped(tmp_path, "cma", "session_cpu", "0").returncode == 1   # released before formats: retrain
    torch.save({"config": config}, checkpoint)
    assert _shipped(tmp_path, "cma", "vlnce_cpu", "0").returncode == 1   # another schedule's model
    torch.save({"config": {**config, "schedule": {"name": "mini"}}}, checkpoint)
    assert _shipped(tmp_path, "cma", "session_cpu", "0").returncode == 1   # the release is another training
    write(run("cma", "val_unseen", "seed=1", seed=1), run("cma", "test", "seed=1", seed=1))
    assert _shipped(tmp_path, "cma", "session_cpu", "1").returncode == 0   # a second seed ships no checkpoint
    assert _shipped(tmp_path, "cma", "session_cpu", "2").returncode == 1

    bad = _shipped(tmp_path, "cma", "session_cpu", "one")
    assert bad.returncode == 2 and "SEED 'one'" in bad.stderr and "Traceback" not in bad.stderr

    # --released: the release is this schedule's seed-0 model, trained through every stage
    torch.save({"config": config, "metrics": {"stages_done": 1, "stages": 2}}, checkpoint)
    assert _shipped(tmp_path, "--finished", str(checkpoint)).returncode == 1
    assert _shipped(tmp_path, "--released", "cma", "session_cpu").returncode == 1   # half trained
    torch.save({"config": config, "metrics": {"stages_done": 2, "stages": 2}}, checkpoint)
    assert _shipped(tmp_path, "--finished", str(checkpoint)).returncode == 0
    assert _shipped(tmp_path, "--released", "cma", "session_cpu").returncode == 0
    assert _shipped(tmp_path, "--released", "cma", "vlnce_cpu").returncode == 1
    assert _shipped(tmp_path, "--released", "law", "session_cpu").returncode == 1   # none released
    checkpoint.write_bytes(b"cut short")
    assert _shipped(tmp_path, "--finished", str(checkpoint)).returncode == 1
    # --ablation: scripts/ablations.sh's runs, r2r_mini scale, each with its own release
    write(run("wsmgmap", "val_unseen", "map=none,dagger=false", dataset="r2r_mini", schedule="wsmgmap_mini"))
    ablation = ("--ablation", "map-none_dagger-false", "map=none,dagger=false", "wsmgmap_mini")
    assert _shipped(tmp_path, *ablation).returncode == 1   # not released
    torch.save({"config": {**config, "dataset": "r2r_mini", "schedule": {"name": "wsmgmap_mini"}}},
               tmp_path / "agents" / "checkpoints" / "wsmgmap_map-none_dagger-false_r2r_mini.pt")
    assert _shipped(tmp_path, *ablation).returncode == 0
    assert _shipped(tmp_path, *ablation[:3], "mini").returncode == 1
    assert _shipped(tmp_path, "--ablation", "aux-none_dagger-false", "aux=none,dagger=false",
                    "wsmgmap_mini").returncode == 1
    usage = _shipped(tmp_path, "--released", "cma")
    assert usage.returncode == 2 and usage.stderr.startswith("usage:") and "Traceback" not in usage.stderr


FAKE_TRAIN_PYTHON = """#!/usr/bin/env bash
echo "$*" >> "$CALLS"
case "$1 $2" in   # a model is finished when its checkpoint is there, released when the agent's is
  "scripts/shipped.py --finished") [ -e "$3" ] ;;
  "scripts/shipped.py --released") [ -e "agents/checkpoints/$3_r2r_mini.pt" ] ;;
esac
"""


def test_train_steps_copy_teacher_data_only_where_it_is(tmp_path):
    """Seq2Seq and a second seed copy the seed-0 run's trajectories when that run has them, and
    collect the same episodes themselves when it does not (a new machine, the source released)."""
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "train_vlnce.sh", tmp_path / "scripts")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "python").write_text(FAKE_TRAIN_PYTHON)
    (bin_dir / "python").chmod(0o755)
    calls = tmp_path / "calls.log"
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}", "CALLS": str(calls)}

    def train(*args):   # the trainer's command line (the last command for --shipped)
        calls.unlink(missing_ok=True)
        done = subprocess.run(["bash", "scripts/train_vlnce.sh", *args], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        lines = calls.read_text().splitlines()
        return next((line for line in lines if "suite.train" in line), lines[-1])

    runs = "outputs/train/r2r_fulltrain"
    assert "cache.tf_from" not in train("seq2seq")
    (tmp_path / runs / "cma_session_cpu" / "cache.lmdb").mkdir(parents=True)
    assert f"cache.tf_from={runs}/cma_session_cpu" in train("seq2seq")
    line = train("cma_seed1")
    assert f"cache.tf_from={runs}/cma_session_cpu" in line and f"run_dir={runs}/cma_session_cpu_seed1" in line
    assert "cache.tf_from" not in train("cma") and "cache.tf_from" not in train("law")
    (tmp_path / runs / "cma_session_cpu" / "cache.lmdb").rmdir()   # freed, or CMA released on another machine
    (tmp_path / runs / "seq2seq_session_cpu" / "cache.lmdb").mkdir(parents=True)
    assert "cache.tf_from" not in train("seq2seq")
    assert f"cache.tf_from={runs}/seq2seq_session_cpu" in train("cma_seed1")   # the same episodes and features
    assert "cache.tf_from" not in train("wsmgmap_seed1")
    # --copy: only the teacher-forcing data, and nothing where the run has it (the other lane trains it)
    (tmp_path / runs / "wsmgmap_wsmgmap_cma_episodes" / "cache.lmdb").mkdir(parents=True)
    line = train("--copy", "wsmgmap_seed1")
    assert line.endswith(f"run_dir={runs}/wsmgmap_wsmgmap_cma_episodes_seed1 "
                         f"cache.tf_from={runs}/wsmgmap_wsmgmap_cma_episodes") and " stop_after_epochs=0 " in line
    (tmp_path / runs / "wsmgmap_wsmgmap_cma_episodes_seed1").mkdir()
    (tmp_path / runs / "wsmgmap_wsmgmap_cma_episodes_seed1" / "state.json").write_text("{}")
    calls.unlink()
    done = subprocess.run(["bash", "scripts/train_vlnce.sh", "--copy", "wsmgmap_seed1"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "has its teacher-forcing data already" in done.stdout, done.stderr
    assert not calls.exists()
    assert train("--shipped", "wsmgmap").split()[1:] == [
        "wsmgmap", "wsmgmap_cma_episodes", "0", "default:val_unseen", "default:val_seen", "default:test",
        "dagger=false:val_unseen"]
    assert train("--shipped", "wsmgmap_seed1").split()[1:] == ["wsmgmap", "wsmgmap_cma_episodes", "1"]

    # a seed-0 model is released the moment it is trained, and a released one is not trained again
    released = tmp_path / "agents" / "checkpoints" / "cma_r2r_mini.pt"
    released.parent.mkdir(parents=True)
    (tmp_path / runs / "cma_session_cpu" / "cma_r2r_fulltrain.pt").write_text("model")
    assert "suite.train" in train("cma") and released.read_text() == "model"
    assert "suite.train" not in train("cma")
    (tmp_path / runs / "cma_session_cpu_seed1").mkdir()
    (tmp_path / runs / "cma_session_cpu_seed1" / "cma_r2r_fulltrain.pt").write_text("seed 1")
    assert "suite.train" in train("cma_seed1") and released.read_text() == "model"   # a second seed is no release

    # a later seed copies another seed's trajectories where the seed-0 run's cache was freed
    (tmp_path / runs / "wsmgmap_wsmgmap_cma_episodes" / "cache.lmdb").rmdir()
    (tmp_path / runs / "wsmgmap_wsmgmap_cma_episodes_seed1" / "cache.lmdb").mkdir()
    line = train("wsmgmap_seed2")
    assert line.endswith(f"run_dir={runs}/wsmgmap_wsmgmap_cma_episodes_seed2 "
                         f"cache.tf_from={runs}/wsmgmap_wsmgmap_cma_episodes_seed1") and " seed=2 " in line
    (tmp_path / runs / "seq2seq_session_cpu" / "cache.lmdb").rmdir()
    assert "cache.tf_from" not in train("cma_seed2")   # no CMA-family cache left: it collects them itself
    (tmp_path / runs / "cma_session_cpu_seed2" / "cache.lmdb").mkdir(parents=True)
    assert train("cma_seed3").endswith(f"cache.tf_from={runs}/cma_session_cpu_seed2")
    assert "cache.tf_from" not in train("cma_seed2")   # never its own


FAKE_EVAL_PYTHON = """#!/usr/bin/env bash
case "$1 $2" in
  "scripts/shipped.py --released") grep -qs "$4" "agents/checkpoints/${5:-$3_r2r_mini.pt}"; exit ;;   # of that schedule
  "scripts/shipped.py --finished") [ -e "$3" ]; exit ;;
  scripts/shipped.py*) grep -qxF "$*" "$SHIPPED"; exit ;;   # the shipped runs: one query per line
  "-c "*) exit 1 ;;   # no test predictions scored yet
esac
echo "$*" >> "$CALLS"
"""


def test_evaluations_skip_shipped_splits_and_unreleased_models(tmp_path):
    """A lane on a new machine evaluates what the work tree's releases have not yet shipped, from
    the released checkpoint, and names what it cannot evaluate instead of failing."""
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "eval_vlnce.sh", tmp_path / "scripts")
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "python").write_text(FAKE_EVAL_PYTHON)
    (bin_dir / "python").chmod(0o755)
    calls, shipped = tmp_path / "calls.log", tmp_path / "shipped.txt"
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}", "CALLS": str(calls), "SHIPPED": str(shipped)}

    def evaluate(*steps):
        calls.unlink(missing_ok=True)
        done = subprocess.run(["bash", "scripts/eval_vlnce.sh", *steps], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        return done.stdout, calls.read_text().splitlines() if calls.exists() else []

    (tmp_path / "agents" / "checkpoints").mkdir(parents=True)
    (tmp_path / "agents" / "checkpoints" / "wsmgmap_r2r_mini.pt").write_text("released: wsmgmap_cma_episodes")
    shipped.write_text("scripts/shipped.py --rule sliding wsmgmap wsmgmap_cma_episodes 0 default:val_unseen\n"
                       "scripts/shipped.py --rule sliding random - - default:val_unseen\n")
    out, ran = evaluate("wsmgmap_tf_only", "wsmgmap", "cma", "random")
    tf_only_later = "wsmgmap_tf_only_r2r_mini.pt is (re)written when WS-MGMap's run of wsmgmap_cma_episodes ends"
    assert tf_only_later in out
    assert "cma: not trained to the end (and released) yet" in out
    runs = [line for line in ran if line.startswith("-m suite.run")]
    assert [r.split()[2:4] for r in runs] == [["agent=wsmgmap", "split=val_seen"], ["agent=wsmgmap", "split=test"],
                                              ["agent=random", "split=val_seen"], ["agent=random", "split=test"]]
    assert all("agent_args.checkpoint" not in r for r in runs)   # the released checkpoint, the agent's default
    assert [line.split()[2] for line in ran if "leaderboard.evaluate" in line] == [
        "predictions=outputs/runs/r2r_mini/sliding/test/wsmgmap_wsmgmap_cma_episodes/predictions.json",
        "predictions=outputs/runs/r2r_mini/sliding/test/random/predictions.json"]

    tf_only = tmp_path / "agents/checkpoints/wsmgmap_tf_only_r2r_mini.pt"
    tf_only.write_text("after teacher forcing: wsmgmap_session_cpu")   # the earlier release's: not evaluated again
    out, ran = evaluate("wsmgmap_tf_only")
    assert ran == [] and tf_only_later in out
    tf_only.write_text("after teacher forcing: wsmgmap_cma_episodes")
    held = tmp_path / "outputs/runs/r2r_mini/sliding/val_unseen/wsmgmap_wsmgmap_cma_episodes_dagger-false.lock"
    held.parent.mkdir(parents=True)
    with open(held, "w") as lock:   # the other lane is evaluating it
        fcntl.flock(lock, fcntl.LOCK_EX)
        out, ran = evaluate("wsmgmap_tf_only")
    assert ran == [] and "val_unseen: the other lane is evaluating it" in out
    _, ran = evaluate("wsmgmap_tf_only")
    assert ran == ["-m suite.run agent=wsmgmap split=val_unseen wsmgmap.dagger=false "
                   f"+agent_args.checkpoint={tf_only.relative_to(tmp_path)} "
                   "hydra.run.dir=outputs/runs/r2r_mini/sliding/val_unseen/wsmgmap_wsmgmap_cma_episodes_dagger-false"]

    # a later seed: from its run folder as variant seed=N on val_unseen and test; named, or found there
    seed2 = tmp_path / "outputs/train/r2r_fulltrain/wsmgmap_wsmgmap_cma_episodes_seed2"
    seed2.mkdir(parents=True)
    (seed2 / "wsmgmap_r2r_fulltrain.pt").write_text("seed 2")
    shipped.write_text("")
    for steps in [("wsmgmap_seed2",), ()]:
        _, ran = evaluate(*steps)
        seed_runs = [line for line in ran if "variant='seed=2'" in line and "suite.run" in line]
        assert [line.split()[2:4] for line in seed_runs] == [["agent=wsmgmap", "split=val_unseen"],
                                                            ["agent=wsmgmap", "split=test"]]
        assert all(f"+agent_args.checkpoint={seed2.relative_to(tmp_path)}/wsmgmap_r2r_fulltrain.pt" in line
                   for line in seed_runs)
        assert "hydra.run.dir=outputs/runs/r2r_mini/sliding/test/wsmgmap_wsmgmap_cma_episodes_seed2" in seed_runs[1]
    shipped.write_text("scripts/shipped.py --rule sliding random - - default:val_unseen\n")

    # the no-sliding track: val_unseen only, env.allow_sliding=false, its own run folders and shipped runs
    with open(shipped, "a") as f:
        f.write("scripts/shipped.py --rule no_sliding random - - default:val_unseen\n")
    out, ran = evaluate("--rule", "no_sliding", "random", "handcrafted", "wsmgmap")
    assert "random: val_unseen (no_sliding) already shipped" in out
    assert ran == ["-m suite.run agent=handcrafted split=val_unseen env.allow_sliding=false "
                   "hydra.run.dir=outputs/runs/r2r_mini/no_sliding/val_unseen/handcrafted",
                   "-m suite.run agent=wsmgmap split=val_unseen env.allow_sliding=false "
                   "hydra.run.dir=outputs/runs/r2r_mini/no_sliding/val_unseen/wsmgmap_wsmgmap_cma_episodes"]


def test_eval_tf_episodes_refuses_a_count_that_is_not_a_whole_number_in_one_line(tmp_path):
    from cli_output import one_line

    for n, shown in [("abc", "'abc'"), ("0", "0")]:
        r = subprocess.run([sys.executable, "scripts/eval_tf_episodes.py", "agent=cma", f"n={n}",
                            f"data_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert r.returncode != 0 and "Traceback" not in r.stderr and r.stdout == ""
        assert one_line(r.stderr) == f"error: n={shown}: expected a whole number >= 1 (episodes to evaluate)"
    r = subprocess.run([sys.executable, "scripts/eval_tf_episodes.py", "agent=cma", "justaword"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert one_line(r.stderr) == "error: 'justaword': expected key=value (e.g. split=val_unseen), or ~key to delete one"


def test_queue_status_refuses_a_runs_folder_that_is_not_there(tmp_path):
    from cli_output import one_line

    missing = tmp_path / "nonexistent"
    r = subprocess.run([sys.executable, "scripts/queue_status.py", str(missing)], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stdout == ""
    assert one_line(r.stderr) == (f"error: RUNS_DIR {missing}: no such folder; expected a folder of training run "
                                  f"folders (e.g. outputs/train/r2r_fulltrain)")
    empty = subprocess.run([sys.executable, "scripts/queue_status.py", str(tmp_path)], cwd=ROOT, capture_output=True,
                           text=True, timeout=120)   # a folder with no runs yet is an answer, not an error
    assert empty.returncode == 0 and empty.stdout.strip() == f"no training runs under {tmp_path}"
