"""What the contact rule changes for the same agents on the same episodes.

`python scripts/compare_rules.py [--dataset r2r_mini] [--split val_unseen] [--runs outputs/runs] AGENT ...`

Reads the run folders `RUNS/DATASET/{sliding,no_sliding}/SPLIT/AGENT` that
`python -m suite.run agent=AGENT split=SPLIT [env.allow_sliding=false]` writes, and prints one
Markdown row per (agent, rule): SR with its bootstrap 95% interval, OS, NE, TL, per-episode
collisions / slid / fully blocked FORWARDs, episodes at the step limit, and the share of steps
spent stuck (leaderboard.failures: >= 50 steps within 5 cm); then, per agent, the paired SR
difference sliding - no_sliding over the episodes both runs hold. The two rules are different
tracks (the leaderboard never mixes them); this compares them, it does not rank anything.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from leaderboard.bootstrap import Interval, bootstrap_mean, merge_paths, paired_difference, path_labels
from leaderboard.failures import stuck_runs, summarise
from scenes.navgrid import NavGrid
from core.rules import RULES

MAX_STEPS = 500


def _rows(folder: Path) -> list[dict[str, Any]]:
    f = folder / "episodes.jsonl"
    if not f.exists():
        raise SystemExit(f"error: {f} does not exist (run: python -m suite.run ...)")
    return [json.loads(line) for line in f.read_text().splitlines() if line.strip()]


def _paths(rows: list[dict[str, Any]]) -> list[Any]:
    """Each episode's path, the unit the intervals resample (runs before paths were recorded: none)."""
    return path_labels([r["episode_id"] for r in rows], [r.get("trajectory_id") for r in rows])


def _ci(values: list[float] | Interval, groups: list[Any] | None = None) -> str:
    """Percent points with their bootstrap interval; an Interval is already in points."""
    if isinstance(values, Interval):
        return values.text()
    return bootstrap_mean(np.asarray(values, float) * 100, groups=groups).text()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("agents", nargs="+")
    ap.add_argument("--dataset", default="r2r_mini")
    ap.add_argument("--split", default="val_unseen")
    ap.add_argument("--runs", default="outputs/runs", type=Path)
    ap.add_argument("--data-dir", default="data", type=Path)
    a = ap.parse_args()
    scenes = a.data_dir / "datasets" / a.dataset / "scenes"
    grids: dict[str, NavGrid] = {}

    def navgrid(scene_id: str) -> NavGrid:
        if scene_id not in grids:
            grids[scene_id] = NavGrid.load(scenes / scene_id / "navgrid.npz")
        return grids[scene_id]

    print("| Agent | Rule | Episodes | SR % [95% CI] | OS % | NE m | TL m | Collisions / ep | Slid / ep "
          "| Blocked / ep | At step limit | Steps stuck % |")
    print("|:--|:--|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|")
    deltas = []
    for agent in a.agents:
        by_rule = {}
        for rule in RULES:
            rows = _rows(a.runs / a.dataset / rule / a.split / agent)
            by_rule[rule] = {str(r["episode_id"]): r for r in rows}
            s = summarise(rows, stuck_runs(rows, navgrid), MAX_STEPS, 0.12)
            mean = lambda k: float(np.mean([float(r[k]) for r in rows]))
            print(f"| {agent} | {rule} | {len(rows)} | {_ci([r['SR'] for r in rows], _paths(rows))} | {100 * mean('OS'):.1f} "
                  f"| {mean('NE'):.2f} | {mean('TL'):.2f} | {mean('collisions'):.1f} | {mean('slid_moves'):.1f} "
                  f"| {mean('blocked_moves'):.1f} | {s['step_limit']} | {100 * s['stuck_steps'] / max(1, s['steps']):.0f} |")
        sr = lambda rule: {e: 100.0 * float(r["SR"]) for e, r in by_rule[rule].items()}
        paths = [dict(zip(by_rule[r], _paths(list(by_rule[r].values())))) for r in RULES]
        iv = paired_difference(sr(RULES[1]), sr(RULES[0]), groups=merge_paths(*paths))
        deltas.append((agent, iv.n, _ci(iv)))
    print()
    print("| Agent | Episodes | SR(sliding) - SR(no_sliding), points [paired 95% CI] |")
    print("|:--|--:|--:|")
    for agent, n, ci in deltas:
        print(f"| {agent} | {n} | {ci} |")


if __name__ == "__main__":
    main()
