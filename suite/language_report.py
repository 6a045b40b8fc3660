"""`python -m suite.language_report [dataset=r2r_mini] [split=train]`: our instructions vs R2R's.

Prints the statistics of a split's instructions next to the public R2R targets
(suite/data/r2r_language_targets.json), so the generator is tuned by numbers.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from core.config import check_args, hydra_main, one_of


@hydra_main("language_report")
def main(cfg: Any) -> None:
    from suite.build import SPLITS, dataset_dir
    from suite.episodes import EpisodeFileError, load
    from suite.language import compare, load_targets, stats

    check_args(cfg, {"split": one_of(*SPLITS)})
    path = dataset_dir(cfg) / f"{cfg.split}.json.gz"
    try:
        episodes, _ = load(path)
    except EpisodeFileError as e:
        raise SystemExit(f"error: {e} (build it with: python -m suite.build dataset={cfg.dataset.name})")
    texts = [e.instruction_text for e in episodes]
    paths = [e.trajectory_id for e in episodes]
    table = compare(stats(texts, path_ids=paths), load_targets())
    with pd.option_context("display.max_rows", 200, "display.width", 160):
        print(f"{len(texts)} instructions of {cfg.dataset.name}/{cfg.split}")
        print(table.to_string(index=False))


if __name__ == "__main__":
    main()
