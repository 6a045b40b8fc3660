"""`python -m leaderboard.failures "runs=[outputs/runs/r2r_mini/sliding/val_unseen/cma,...]"`

Where evaluated agents get stuck. An episode's trajectory (``episodes.jsonl`` of a run folder)
is split into *stationary runs*: consecutive steps during which the base stays within
``radius`` of where the run began (turning in place counts, since only the position is
recorded). A run of at least ``min_steps`` is reported as stuck, and classified by where it
ends on the house's nav grid:

- *at an obstacle*: on the grid or within ``under_m`` of it, i.e. pressed against a wall or a
  piece of furniture that the nav grid's robot-radius margin keeps the expert away from;
- *under furniture*: deeper inside the blocked area than the robot's radius allows, which
  only happens where the chassis fits under something (a bench seat, a table) and the mast is
  caught by it, with the obstacle below the camera's view. Since dataset format 7 a hidden
  skirt fills the space under every such part, so on a current build this count should be 0:
  anything else is a hole in the skirts (``scenes.navgrid.footprint_skirts``) worth a bug report.

Printed per run: episodes that reached the step limit, episodes with a stuck run, stuck runs
and their steps by class. The numbers in docs/results.md "Where they get stuck" come from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from core.io import read_json_lines


@dataclass
class StuckRun:
    episode_id: str
    start: int          # step index at which the base stopped moving
    steps: int
    position: tuple[float, float]
    depth_off_grid: float   # metres from the nearest navigable point (0 = on the grid)


def stationary_runs(xy: np.ndarray, radius: float = 0.05) -> list[tuple[int, int]]:
    """(start, length) of every maximal run of steps whose positions stay within radius of its first."""
    runs, i = [], 0
    while i < len(xy):
        j = i
        while j + 1 < len(xy) and np.hypot(*(xy[j + 1] - xy[i])) < radius:
            j += 1
        runs.append((i, j - i))
        i = j + 1
    return runs


def depth_off_grid(navgrid: Any, xy: np.ndarray, limit: float = 0.6, step: float = 0.01) -> float:
    """Distance from xy to the nearest navigable point (searched on rings 1 cm apart, up to limit)."""
    angles = np.linspace(0.0, 2 * np.pi, 36, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], 1)
    for r in np.arange(0.0, limit, step):
        if np.any(navgrid.is_navigable(xy[None] + r * ring)):
            return float(r)
    return float(limit)


def stuck_runs(rows: list[dict[str, Any]], navgrids: Any, min_steps: int = 50,
               radius: float = 0.05) -> list[StuckRun]:
    out = []
    for r in rows:
        xy = np.asarray(r["trajectory"], float)[:, :2]
        for start, n in stationary_runs(xy, radius):
            if n >= min_steps:
                end = xy[start + n]
                out.append(StuckRun(str(r["episode_id"]), start, n, (float(end[0]), float(end[1])),
                                    depth_off_grid(navgrids(r["scene_id"]), end)))
    return out


#: What leaderboard.failures reads of a run folder's episodes.jsonl.
ROW = ("one JSON object per line, as python -m suite.run writes them in mode=eval: episode_id, scene_id, "
       "steps and trajectory ([[x, y, z], ...])")


def _row_problem(row: dict[str, Any]) -> str | None:
    """What keeps one episodes.jsonl row from being analysed (the key at fault), or None."""
    if not isinstance(row.get("episode_id"), (str, int)) or isinstance(row.get("episode_id"), bool):
        return "key 'episode_id' missing or not a string"
    if not isinstance(row.get("scene_id"), str) or not row["scene_id"]:
        return "key 'scene_id' missing or not a house name"
    if not isinstance(row.get("steps"), (int, float)) or isinstance(row.get("steps"), bool):
        return "key 'steps' missing or not a number"
    try:
        xyz = np.asarray(row.get("trajectory"), float)
    except (TypeError, ValueError):
        xyz = np.empty((0, 0))
    if xyz.ndim != 2 or len(xyz) == 0 or xyz.shape[1] != 3 or not np.isfinite(xyz).all():
        return "key 'trajectory' missing or not a list of finite [x, y, z]"
    return None


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a run's episodes.jsonl. A line that is not such a row (garbage, a row without
    its trajectory, an inference run's rows, which carry no steps) is one ValueError naming the
    file, the line and the key: a traceback from deep inside the analysis would name none."""
    return read_json_lines(path, ROW, _row_problem)


def summarise(rows: list[dict[str, Any]], runs: list[StuckRun], max_steps: int, under_m: float) -> dict[str, Any]:
    under = [s for s in runs if s.depth_off_grid > under_m]
    steps = [int(r["steps"]) for r in rows]
    return {"episodes": len(rows), "steps": sum(steps), "step_limit": sum(n >= max_steps for n in steps),
            "with_stuck_run": len({s.episode_id for s in runs}), "stuck_runs": len(runs),
            "stuck_steps": sum(s.steps for s in runs), "under_furniture_runs": len(under),
            "under_furniture_steps": sum(s.steps for s in under)}


def main() -> None:
    from collections.abc import Sequence

    from core.config import Rule, at_least, check_args, hydra_main, positive_number
    from suite.errors import RunError

    # one folder, `runs=PATH`, is taken as a list of one (iterating the string would read its characters)
    folders = Rule('run folders of python -m suite.run: "runs=[PATH,...]" (or runs=PATH for one)',
                   lambda v: isinstance(v, str) or (isinstance(v, Sequence) and all(isinstance(x, str) for x in v)))

    @hydra_main("failures")
    def _main(cfg: Any) -> None:
        from scenes.navgrid import NavGrid

        check_args(cfg, {"runs": folders, "min_steps": at_least(1), "radius": positive_number(),
                         "under_m": positive_number(), "max_steps": at_least(1)})
        if not cfg.runs:
            raise SystemExit('error: runs is empty; pass run folders: "runs=[outputs/runs/r2r_mini/sliding/val_unseen/cma]"')
        grids: dict[str, Any] = {}
        scenes = Path(cfg.data_dir) / "datasets" / str(cfg.dataset.name) / "scenes"
        # every run read and its houses' nav grids loaded before the first is printed
        runs: list[tuple[str, list[dict[str, Any]]]] = []
        for run in [cfg.runs] if isinstance(cfg.runs, str) else cfg.runs:
            f = Path(run) / "episodes.jsonl"
            if not f.exists():
                raise SystemExit(f"error: {f} does not exist (a run folder of `python -m suite.run`)")
            try:
                rows = read_rows(f)
            except ValueError as e:
                raise RunError(str(e)) from None
            houses = sorted({r["scene_id"] for r in rows} - set(grids))
            missing = [h for h in houses if not (scenes / h / "navgrid.npz").is_file()]
            if missing:
                raise RunError(f"{run}: house(s) {', '.join(missing)} not in dataset {cfg.dataset.name} (no nav grid "
                               f"under {scenes}); pass the dataset the run evaluated: dataset=NAME (and data_dir=)")
            try:
                grids.update({h: NavGrid.load(scenes / h / "navgrid.npz") for h in houses})
            except ValueError as e:   # a nav grid NavGrid.load cannot read (its message names the file)
                raise RunError(str(e)) from None
            runs.append((run, rows))
        for run, rows in runs:
            s = summarise(rows, stuck_runs(rows, grids.__getitem__, int(cfg.min_steps), float(cfg.radius)),
                          int(cfg.max_steps), float(cfg.under_m))
            print(f"{run}: {s['episodes']} episodes, {s['step_limit']} at the step limit, {s['with_stuck_run']} with a "
                  f"stuck run (>= {cfg.min_steps} steps within {cfg.radius} m); {s['stuck_runs']} stuck runs, "
                  f"{s['stuck_steps']} of {s['steps']} steps; under furniture: {s['under_furniture_runs']} runs, "
                  f"{s['under_furniture_steps']} steps")

    _main()


if __name__ == "__main__":
    main()
