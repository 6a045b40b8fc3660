"""The background queue's shell scripts: how two lanes share the ablation study.

The training and evaluation commands are replaced by a stand-in ``python`` on PATH that records
its arguments and writes the checkpoint a trained run leaves (a finished run is only re-checked,
as the trainer does); what is tested is the scripts' scheduling (each run trained once, a copying
variant after its source), not the learning.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

FAKE_PYTHON = """#!/usr/bin/env bash
for a in "$@"; do case $a in run_dir=*) run=${a#run_dir=} ;; esac; done
if [ "$2" = suite.train ] && [ -e "$run" ]; then
  echo "recheck $(basename "$run")" >> "$CALLS"
elif [ "$2" = suite.train ]; then
  echo "start $(basename "$run") $(date +%s.%N) $*" >> "$CALLS"
  sleep 0.5
  mkdir -p "$run" && touch "$run/wsmgmap_$(basename "$run")_r2r_mini.pt"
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
    calls = tmp_path / "calls.log"
    env = {**os.environ, "PATH": f"{bin_dir}:{os.environ['PATH']}", "CALLS": str(calls)}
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
