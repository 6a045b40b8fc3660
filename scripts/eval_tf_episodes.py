"""Closed-loop evaluation of a learned baseline on episodes it was teacher-forced on.

    python scripts/eval_tf_episodes.py agent=cma n=24 [checkpoint=PATH] [any suite.train override]

A sanity check that separates "the pipeline is broken" from "the policy does not generalise":
a policy trained to ~98% accuracy on its teacher-forcing trajectories should also *reach the
goal* on those very episodes when it acts on its own (same features, same controller, greedy
actions). The episodes are the ones ``suite.train`` picks for its teacher-forcing stage (same
config, seed and pool), ``n`` of them drawn with a fixed seed. Prints one line per episode and
the means; nothing is written to the results store (these are training episodes).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")


def main(argv: list[str]) -> tuple[dict[str, float], list[dict]]:
    """Evaluate; returns the means and the per-episode result rows (in teacher-forcing order)."""
    from core.config import ArgumentError, at_least, compose_config, override_error

    mine = ("n", "checkpoint")
    rest = [a for a in argv if a.partition("=")[0] not in mine]   # the training config's overrides
    error = override_error("train", rest)
    if error:
        raise SystemExit(error)
    own = dict(a.split("=", 1) for a in argv if a.partition("=")[0] in mine)
    text = own.get("n", "24")
    try:
        wanted: int | str = int(text)
    except ValueError:
        wanted = text
    if not at_least(1).test(wanted):   # checked before anything is loaded
        raise ArgumentError("n", wanted, at_least(1).accepted + " (episodes to evaluate)")

    from agents.trainer import episode_pool, stage_episodes
    from suite.env import env_config
    from suite.rollout import run_episodes

    cfg = compose_config("train", rest)
    pool, gt, root = episode_pool(cfg, list(cfg.schedule.tf.splits))
    taught = stage_episodes(cfg, pool, "tf", cfg.schedule.tf.episodes, 0)
    n = min(int(wanted), len(taught))
    pick = sorted(np.random.default_rng(1).choice(len(taught), n, replace=False))
    args = {"checkpoint": own["checkpoint"]} if "checkpoint" in own else {}
    rows = []
    for r in run_episodes([taught[i] for i in pick], root / "scenes", env_config(cfg, 0), str(cfg.agent), args,
                          int(cfg.seed), gt=gt):
        rows.append(r)
        print(f"{r['episode_id']}: SR {r['SR']:.0f} OS {r['OS']:.0f} NE {r['NE']:.2f} steps {r['steps']:.0f} "
              f"collisions {r['collisions']:.0f}", flush=True)
    keys = ("TL", "NE", "OS", "SR", "SPL", "nDTW", "steps", "collisions")
    means = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    print(json.dumps({"agent": str(cfg.agent), "episodes": n, **means}))
    return means, rows


if __name__ == "__main__":
    main(sys.argv[1:])
