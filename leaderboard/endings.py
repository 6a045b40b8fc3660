"""How evaluated agents end their episodes, which SR alone does not say: an agent that stops too
early and one that never stops both score 0. Every episode of a run falls in one class:

- *success*: it stopped within the success distance (SR);
- *passed the goal*: it came within the success distance but did not succeed (OS without SR);
- *ran out of steps*: never within the success distance, and it reached the step limit (a STOP
  that is the limit's last action counts here: the store does not record which ended it);
- *robot failed*: never within the success distance, and the robot failed (``failed``);
- *stopped short*: never within the success distance, and it stopped within ``SHORT_M`` of the
  goal (a STOP that fired too early, or on the wrong side of a wall);
- *stopped far*: never within the success distance, and it stopped ``SHORT_M`` or more away (lost).

Against a reference run of the same episodes (the oracle's: the shortest walk to each goal) the
median of path length over the reference's says how far an agent walks before it stops.
``python -m leaderboard.tables tables=endings`` shows both for every method.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: m: a STOP never within the success distance but nearer the goal than this "stopped short".
SHORT_M = 5.0

CLASSES = ("success", "passed the goal", "ran out of steps", "robot failed", "stopped short", "stopped far")
#: The per-episode metrics a classification reads.
NEEDS = ("SR", "OS", "steps", "NE")


def classify(row: Mapping[str, Any], max_steps: int, short_m: float = SHORT_M) -> str:
    """The class of one episode (one of CLASSES) from its SR, OS, steps, failure and NE."""
    if row["SR"] > 0:
        return "success"
    if row["OS"] > 0:
        return "passed the goal"
    if row["steps"] >= max_steps:
        return "ran out of steps"
    if isinstance(row.get("failed"), str) and row["failed"]:
        return "robot failed"
    return "stopped short" if row["NE"] < short_m else "stopped far"


def summarise(rows: Sequence[Mapping[str, Any]], max_steps: int, short_m: float = SHORT_M,
              reference: Sequence[Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """Episodes per class; with a reference run, the median over the episodes both hold of TL
    over the reference's TL (None when they share none)."""
    out: dict[str, Any] = {"episodes": len(rows), **{c: 0 for c in CLASSES}}
    for r in rows:
        out[classify(r, max_steps, short_m)] += 1
    if reference is not None:
        ref = {str(r["episode_id"]): float(r["TL"]) for r in reference}
        ratios = [float(r["TL"]) / ref[str(r["episode_id"])] for r in rows
                  if ref.get(str(r["episode_id"]), 0.0) > 0]
        out["tl_ratio_median"] = float(np.median(ratios)) if ratios else None
    return out
