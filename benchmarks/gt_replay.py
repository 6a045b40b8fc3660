"""Replay every GT file's actions in the simulator and report how far they land from its locations.

    python benchmarks/gt_replay.py [--dataset r2r_mini] [--splits train,val_seen,...]

Target: every episode within 5 cm at every step (VLN-CE's own GT does not replay).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402


def main() -> int:
    from suite.build import SPLITS, dataset_dir
    from core.config import compose_config
    from suite.env import VLNEnv, env_config
    from suite.episodes import load, load_gt

    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", default="r2r_mini")
    ap.add_argument("--splits", default=",".join(SPLITS))
    a = ap.parse_args()
    cfg = compose_config("build", [f"dataset={a.dataset}"])
    root = dataset_dir(cfg)
    worst_all = 0.0
    t = time.perf_counter()
    for split in a.splits.split(","):
        eps, _ = load(root / f"{split}.json.gz")
        gt = load_gt(root / f"{split}_gt.json.gz")
        seen: dict[int, float] = {}
        env = VLNEnv(eps, root / "scenes", env_config(cfg), render=False)
        for e in eps:
            if e.trajectory_id in seen:
                continue  # instructions of one path share its GT
            env.reset(e)
            for act in gt[e.episode_id]["actions"]:
                env.step(act)
            got, want = np.asarray(env.trajectory), np.asarray(gt[e.episode_id]["locations"])
            err = float(np.linalg.norm(got - want, axis=1).max()) if got.shape == want.shape else float("inf")
            seen[e.trajectory_id] = err
        env.close()
        errs = np.array(list(seen.values()))
        worst_all = max(worst_all, errs.max())
        print(f"{split:15s} {len(errs):4d} paths   max deviation {errs.max() * 100:7.3f} cm   "
              f"within 5 cm: {(errs <= 0.05).mean() * 100:5.1f}%")
    print(f"worst {worst_all * 100:.3f} cm over all splits ({time.perf_counter() - t:.0f} s):",
          "OK" if worst_all <= 0.05 else "FAILED")
    return 0 if worst_all <= 0.05 else 1


if __name__ == "__main__":
    raise SystemExit(main())
