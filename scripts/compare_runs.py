"""Paired comparison of evaluation runs on the same episodes, for studies outside the leaderboard.

`python scripts/compare_runs.py NAME=RUN_DIR NAME=RUN_DIR [...]`

Each RUN_DIR is a `python -m suite.run ... hydra.run.dir=RUN_DIR` folder (its episodes.jsonl).
Prints one Markdown row per run (SR, OS, SPL with bootstrap 95% intervals, NE, TL), then the
paired difference of each later run minus the first over the episodes both hold, in points,
with its paired 95% interval. The intervals resample paths (a path's instructions together), as
the tables do; a run folder written before runs recorded `trajectory_id` is resampled by episode. Used for the diagnostics the tables never rank (for example
scripts/diagnose_perception.sh: WS-MGMap on the simulator's segmentation vs. on the U-Net).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from core.io import read_json_lines
from leaderboard.bootstrap import Interval, bootstrap_mean, merge_paths, paired_difference, path_labels


#: What a run folder's episodes.jsonl holds.
ROWS = "one JSON object per line, as python -m suite.run writes them"
#: The fields of an evaluation row this script reads (an inference run's rows have no metrics).
NEEDED = ("episode_id", "SR", "OS", "SPL", "NE", "TL")


def _rows(folder: Path) -> dict[str, dict[str, Any]]:
    f = folder / "episodes.jsonl"
    if not f.exists():
        raise SystemExit(f"error: {f} does not exist (run: python -m suite.run ... hydra.run.dir={folder})")
    def problem(row: dict[str, Any]) -> str | None:
        missing = [k for k in NEEDED if k not in row]
        return f"no {', '.join(missing)} (an evaluation row, a mode=eval run's, has them)" if missing else None

    try:
        rows = read_json_lines(f, ROWS, problem)
    except ValueError as e:
        raise SystemExit(f"error: {e}") from None
    return {str(r["episode_id"]): r for r in rows}


def _paths(rows: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Each episode's path, the unit the intervals resample (runs before paths were recorded: none)."""
    return dict(zip(rows, path_labels(list(rows), [r.get("trajectory_id") for r in rows.values()])))


def _ci(values: list[float] | Interval, groups: list[Any] | None = None) -> str:
    """Percent points with their bootstrap interval; an Interval is already in points."""
    if isinstance(values, Interval):
        return values.text()
    return bootstrap_mean(np.asarray(values, float) * 100, groups=groups).text()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", metavar="NAME=RUN_DIR")
    a = ap.parse_args()
    runs: list[tuple[str, dict[str, dict[str, Any]]]] = []
    for spec in a.runs:
        name, sep, folder = spec.partition("=")
        if not sep or not name or not folder:
            raise SystemExit(f"error: run {spec!r}: expected NAME=RUN_DIR")
        runs.append((name, _rows(Path(folder))))
    if len(runs) < 2:
        raise SystemExit("error: name at least two runs to compare (NAME=RUN_DIR NAME=RUN_DIR)")

    print("| Run | Episodes | SR % [95% CI] | OS % [95% CI] | SPL % [95% CI] | NE m | TL m |")
    print("|:--|--:|--:|--:|--:|--:|--:|")
    for name, rows in runs:
        col = lambda k: [float(r[k]) for r in rows.values()]
        paths = list(_paths(rows).values())
        print(f"| {name} | {len(rows)} | {_ci(col('SR'), paths)} | {_ci(col('OS'), paths)} | {_ci(col('SPL'), paths)} "
              f"| {np.mean(col('NE')):.2f} | {np.mean(col('TL')):.2f} |")
    print()
    print("| Pair | Episodes | SR difference, points [paired 95% CI] |")
    print("|:--|--:|--:|")
    base_name, base = runs[0]
    for name, rows in runs[1:]:
        sr = lambda rs: {e: 100.0 * float(r["SR"]) for e, r in rs.items()}
        iv = paired_difference(sr(base), sr(rows), groups=merge_paths(_paths(base), _paths(rows)))
        print(f"| {name} - {base_name} | {iv.n} | {_ci(iv) if iv.n else 'no shared episodes'} |")


if __name__ == "__main__":
    main()
