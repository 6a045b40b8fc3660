"""`python -m leaderboard.endings "runs=[outputs/runs/r2r_mini/sliding/val_unseen/wsmgmap,...]"`

How evaluated agents end their episodes, which SR alone does not say: an agent that stops too
early and one that never stops both score 0. Every episode of a run falls in one class:

- *success*: it stopped within the success distance (SR);
- *passed the goal*: it came within the success distance but ended elsewhere (OS without SR);
- *ran out of steps*: never within the success distance, and it reached the step limit;
- *stopped short*: never within the success distance, and it stopped within ``short_m`` of the
  goal (a STOP fired too early, or on the wrong side of a wall);
- *stopped far*: never within the success distance, and it stopped ``short_m`` or more away (lost).

With ``reference=`` (a run of the same episodes, the oracle's: its path is the shortest walk to
the goal) the median of path length over the reference's says how far the agent walks. WS-MGMap
runs also carry ``progress_at_stop`` (the true progress where its progress head stopped it),
whose mean is printed when present. The numbers in docs/results.md "it stops short" come from
here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from leaderboard.failures import read_rows

#: What leaderboard.endings reads of a run folder's episodes.jsonl.
ROW = ("one JSON object per line, as python -m suite.run writes them in mode=eval: episode_id, steps, "
       "SR, OS, NE and TL")

CLASSES = ("success", "passed the goal", "ran out of steps", "stopped short", "stopped far")


def _row_problem(row: Any) -> str | None:
    """What keeps one episodes.jsonl row from being classified (the key at fault), or None."""
    if not isinstance(row, dict):
        return "not a JSON object"
    if not isinstance(row.get("episode_id"), (str, int)) or isinstance(row.get("episode_id"), bool):
        return "key 'episode_id' missing or not a string"
    for key in ("steps", "SR", "OS", "NE", "TL"):
        v = row.get(key)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v):
            return f"key '{key}' missing or not a finite number"
    return None


def classify(row: dict[str, Any], max_steps: int, short_m: float) -> str:
    """The class of one episode (one of CLASSES)."""
    if row["SR"] > 0:
        return "success"
    if row["OS"] > 0:
        return "passed the goal"
    if row["steps"] >= max_steps:
        return "ran out of steps"
    return "stopped short" if row["NE"] < short_m else "stopped far"


def summarise(rows: list[dict[str, Any]], max_steps: int, short_m: float,
              reference: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """Episodes per class; with a reference run, the median of TL over the reference's TL (its
    episodes paired by id; one the reference lacks is a ValueError naming it); the mean
    ``progress_at_stop`` over the episodes that carry it."""
    out: dict[str, Any] = {"episodes": len(rows), **{c: 0 for c in CLASSES}}
    for r in rows:
        out[classify(r, max_steps, short_m)] += 1
    if reference is not None:
        ref = {str(r["episode_id"]): float(r["TL"]) for r in reference}
        missing = [str(r["episode_id"]) for r in rows if str(r["episode_id"]) not in ref]
        if missing:
            raise ValueError(f"episode(s) {', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''} not in the "
                             f"reference run (pass a run of the same split)")
        ratios = [float(r["TL"]) / ref[str(r["episode_id"])] for r in rows if ref[str(r["episode_id"])] > 0]
        out["tl_ratio_median"] = float(np.median(ratios)) if ratios else None
    at_stop = [float(r["progress_at_stop"]) for r in rows if isinstance(r.get("progress_at_stop"), (int, float))]
    if at_stop:
        out["progress_at_stop"] = (float(np.mean(at_stop)), len(at_stop))
    return out


def describe(run: str, s: dict[str, Any], short_m: float) -> str:
    """One line per run: the classes, then what the reference and the progress head add."""
    n = s["episodes"]
    parts = [f"{c} {s[c]} ({100.0 * s[c] / n:.0f}%)" for c in CLASSES]
    text = f"{run}: {n} episodes; " + ", ".join(parts) + f" (short: under {short_m:g} m)"
    if s.get("tl_ratio_median") is not None:
        text += f"; path length / reference's: median {s['tl_ratio_median']:.2f}"
    if "progress_at_stop" in s:
        mean, k = s["progress_at_stop"]
        text += f"; true progress where its progress head stopped it: mean {mean:.2f} over {k}"
    return text


def main() -> None:
    from collections.abc import Sequence

    from core.config import Rule, at_least, check_args, hydra_main, positive_number
    from suite.errors import RunError

    folders = Rule('run folders of python -m suite.run: "runs=[PATH,...]" (or runs=PATH for one)',
                   lambda v: isinstance(v, str) or (isinstance(v, Sequence) and all(isinstance(x, str) for x in v)))
    folder = Rule("a run folder of python -m suite.run on the same episodes (the oracle's), or null",
                  lambda v: v is None or isinstance(v, str))

    def load(run: str) -> list[dict[str, Any]]:
        f = Path(run) / "episodes.jsonl"
        if not f.exists():
            raise SystemExit(f"error: {f} does not exist (a run folder of `python -m suite.run`)")
        try:
            return read_rows(f, _row_problem, ROW)
        except ValueError as e:
            raise RunError(str(e)) from None

    @hydra_main("endings")
    def _main(cfg: Any) -> None:
        check_args(cfg, {"runs": folders, "reference": folder, "short_m": positive_number(),
                         "max_steps": at_least(1)})
        if not cfg.runs:
            raise SystemExit('error: runs is empty; pass run folders: "runs=[outputs/runs/r2r_mini/sliding/val_unseen/cma]"')
        reference = load(cfg.reference) if cfg.reference else None
        runs = [(run, load(run)) for run in ([cfg.runs] if isinstance(cfg.runs, str) else cfg.runs)]
        lines = []
        for run, rows in runs:   # every run read and classified before the first line is printed
            try:
                s = summarise(rows, int(cfg.max_steps), float(cfg.short_m), reference)
            except ValueError as e:
                raise RunError(f"{run}: {e}; reference={cfg.reference}") from None
            lines.append(describe(run, s, float(cfg.short_m)))
        print("\n".join(lines))

    _main()


if __name__ == "__main__":
    main()
