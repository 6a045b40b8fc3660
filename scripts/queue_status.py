"""Where the training runs stand, one line each, read from their run folders alone (state.json,
collect.json, log.csv), so a session can see what the background lanes have done without
starting anything or reading their (long) logs.

    python scripts/queue_status.py [RUNS_DIR ...]      default: outputs/train/r2r_fulltrain

A line gives the run, its stage (teacher forcing, then DAgger iterations), what that stage is
doing (collecting: episodes done of the stage's; training: epoch and the batch of the last
mid-epoch save), the last epoch's loss and how long ago the run last wrote anything.
"""

from __future__ import annotations

import csv
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from agents.trainer import plan_stages
from suite.episodes import read_json_gz


def _pool_size(cfg: dict[str, Any]) -> int | None:
    """Episodes in the run's teacher-forcing splits (its collection pool), if the dataset is built."""
    root = Path(os.environ.get("SUITE_DATA_DIR", "data")) / "datasets" / cfg["dataset"]
    paths = [root / f"{split}.json.gz" for split in cfg["schedule"]["tf"]["splits"]]
    return sum(len(read_json_gz(p)["episodes"]) for p in paths) if all(p.exists() for p in paths) else None


def describe(run: Path) -> str | None:
    """One status line for a run folder, or None if it holds no training run."""
    files = [run / n for n in ("state.json", "collect.json", "log.csv")]
    if not any(f.exists() for f in files[:2]):
        started = (run / "train.lock").exists() or (run / "cache.lmdb").exists()
        return f"{run.name}: starting (no stage position written yet)" if started else None
    try:
        return _describe(run, files)
    except (OSError, ValueError, KeyError, TypeError) as e:   # e.g. read while the trainer replaced a file
        return f"{run.name}: unreadable ({type(e).__name__}: {e}); try again"


def _describe(run: Path, files: list[Path]) -> str:
    state = json.loads(files[0].read_text()) if files[0].exists() else {"stage": 0, "collected": False, "epoch": 0,
                                                                         "cache_count": 0}
    partial = json.loads(files[1].read_text()) if files[1].exists() else None
    cfg = state.get("config") or (partial or {}).get("config") or {}
    # the trainer's own plan (the expert probability does not matter here)
    stages = [(st["kind"], st["episodes"], st["epochs"]) for st in plan_stages(
        OmegaConf.create(cfg["schedule"]), dagger=cfg.get("model_options", {}).get("dagger", True))]
    age = (time.time() - max(f.stat().st_mtime for f in files if f.exists())) / 60
    si = int(state["stage"])
    if si >= len(stages):
        what = "finished"
    else:
        kind, n, epochs = stages[si]
        pool = _pool_size(cfg)
        n = pool if n is None or n < 0 else (min(n, pool) if pool is not None else n)
        head = f"stage {si + 1}/{len(stages)} {kind}"
        if not state.get("collected"):
            # the trainer's own test of whether collect.json belongs to this stage's collection
            mine = partial and partial["stage"] == si and partial["start"] == state.get("cache_count", 0)
            what = f"{head}: collecting, {partial['done'] if mine else 0}/{n} episodes"
        else:
            part = state.get("part") or {}
            at = f", batch {part['batch']} saved" if part.get("epoch") == state["epoch"] else ""
            what = f"{head}: training, epoch {int(state['epoch']) + 1}/{epochs}{at}"
    rows = list(csv.DictReader(files[2].open())) if files[2].exists() else []
    loss = f", last epoch loss {float(rows[-1]['loss']):.3f}" if rows else ""
    return f"{run.name}: {what}{loss} (written {age:.0f} min ago)"


def main(argv: list[str]) -> int:
    for a in argv:   # a folder named that is not there is a typo, not a queue with no runs
        if not Path(a).is_dir():
            print(f"error: RUNS_DIR {a}: {'not a folder' if Path(a).exists() else 'no such folder'}; expected a "
                  f"folder of training run folders (e.g. outputs/train/r2r_fulltrain)", file=sys.stderr)
            return 2
    roots = [Path(a) for a in argv] or [Path("outputs/train/r2r_fulltrain")]
    lines = [line for root in roots if root.is_dir() for run in sorted(root.iterdir()) if run.is_dir()
             if (line := describe(run))]
    print("\n".join(lines) if lines else f"no training runs under {', '.join(map(str, roots))}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
