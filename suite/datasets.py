"""Loading a split's episodes (and GT) and grouping them by house.

Below the command-line runner so that the environment factory, the trainer and the Ray
backends read episodes the same way without importing the runner.
"""

from __future__ import annotations

import sys
from typing import Any, Callable

from omegaconf import DictConfig

from suite.errors import RunError

__all__ = ["load_split", "split_by_house"]


def load_split(cfg: DictConfig):
    """Episodes of the requested split, building the dataset first if needed."""
    from suite.build import FORMAT, SPLITS, build, dataset_dir, dataset_format
    from suite.episodes import EpisodeFileError, load, load_gt

    if cfg.split not in SPLITS:
        raise RunError(f"unknown split {cfg.split!r}; choose one of: {', '.join(SPLITS)}")
    root = dataset_dir(cfg)
    if not (root / "dataset.json").exists():
        print(f"dataset {cfg.dataset.name!r} is not built yet: building it in {root} (once; later runs reuse it)",
              file=sys.stderr)
        build(cfg)
    elif dataset_format(root) != FORMAT:
        print(f"dataset {cfg.dataset.name!r} in {root} has format {dataset_format(root)}, this code writes "
              f"{FORMAT}: rebuilding what changed (once)", file=sys.stderr)
        build(cfg)
    try:
        episodes, _ = load(root / f"{cfg.split}.json.gz")
    except EpisodeFileError as e:
        raise RunError(f"{e} (rebuild with: python -m suite.build dataset={cfg.dataset.name})")
    if cfg.episodes is not None:
        episodes = episodes[: int(cfg.episodes)]
    gt = {}
    if episodes and episodes[0].goal is not None:
        try:
            gt = load_gt(root / f"{cfg.split}_gt.json.gz")
        except EpisodeFileError as e:
            raise RunError(f"{e} (rebuild with: python -m suite.build dataset={cfg.dataset.name})")
    return root, episodes, {e.episode_id: {"locations": gt[e.episode_id]["locations"]} for e in episodes
                            if e.episode_id in gt}


def split_by_house(episodes: list, k: int, house: Callable[[Any], str] = lambda e: e.scene_id) -> list[list]:
    """Give each worker whole houses, balancing episode counts (greedy, deterministic).
    ``house`` names an item's house (items need not be episodes)."""
    by_house: dict[str, list] = {}
    for e in episodes:
        by_house.setdefault(house(e), []).append(e)
    buckets: list[list] = [[] for _ in range(k)]
    for house in sorted(by_house, key=lambda h: (-len(by_house[h]), h)):
        min(buckets, key=len).extend(by_house[house])
    return [b for b in buckets if b]
