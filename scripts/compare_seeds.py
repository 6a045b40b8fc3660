"""Two agents compared over their training seeds, on each held-out split and on the splits pooled.

`python scripts/compare_seeds.py FIRST SECOND [--splits val_unseen test] [--rule sliding]
[--dataset r2r_mini] [--store data/results.sqlite]`, e.g. `python scripts/compare_seeds.py cma wsmgmap`

Reads the results store (`python -m leaderboard.archive` loads the shipped runs into it). For each
split, and for all of them pooled, it prints each agent's seeds and mean SR and SR(SECOND) -
SR(FIRST) in points: per-episode SR averaged over each agent's seeds, paired over the episodes
both hold, with the tables' path bootstrap (the orderings table's "Seed means ΔSR" column, which
is one split). Pooling the held-out splits doubles the paths, which is what resolving a few
points takes; the seeds stay fixed, so the interval is over paths, not over training runs.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from core.rules import RULES
from leaderboard.tables import LEARNED_AGENTS, Results, seed_means_difference, seed_srs
from suite.build import EVAL_SPLITS
from suite.store import DEFAULT_PATH

DEFAULT = "default"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("first", choices=LEARNED_AGENTS, metavar="FIRST", help=f"one of {', '.join(LEARNED_AGENTS)}")
    ap.add_argument("second", choices=LEARNED_AGENTS, metavar="SECOND", help="the agent compared with FIRST")
    ap.add_argument("--splits", nargs="+", default=["val_unseen", "test"], choices=EVAL_SPLITS, metavar="SPLIT",
                    help=f"splits among {', '.join(EVAL_SPLITS)} (default: val_unseen test)")
    ap.add_argument("--rule", default=RULES[0], choices=RULES)
    ap.add_argument("--dataset", default="r2r_mini")
    ap.add_argument("--store", default=str(Path(os.environ.get("SUITE_DATA_DIR", DEFAULT_PATH.parent)) / DEFAULT_PATH.name))
    a = ap.parse_args()
    store = Path(a.store)
    if not store.is_file() or store.stat().st_size == 0:
        raise SystemExit(f"error: --store {store}: no results store there; python -m leaderboard.archive "
                         f"loads the shipped runs into data/results.sqlite")
    try:
        results = Results(store, a.dataset, rule=a.rule)
        datasets = sorted(set(results.store.runs()["dataset"]))
    except ValueError as e:   # not an SQLite file, or not a results store
        raise SystemExit(f"error: {e}") from None
    if a.dataset not in datasets:
        raise SystemExit(f"error: --dataset {a.dataset!r}: no runs of it in {store}; datasets it has runs of: "
                         f"{', '.join(datasets) or 'none'}")
    first, second = (a.first, DEFAULT), (a.second, DEFAULT)
    by_split = {split: seed_srs(results, split) for split in a.splits}
    for split, srs in by_split.items():   # every split checked before anything is printed
        for agent in (first, second):
            if len(srs.get(agent, {})) < 2:
                have = sorted(k[0] for k, v in srs.items() if k[1] == DEFAULT and len(v) > 1)
                raise SystemExit(f"error: {agent[0]}: fewer than two training seeds on {split} in {store} "
                                 f"(rule {a.rule}); agents with several there: {', '.join(have) or 'none'}")

    print(f"| Split | {a.first} seeds: SR | {a.second} seeds: SR | {a.first} mean SR | {a.second} mean SR "
          f"| ΔSR = {a.second} - {a.first} [95% CI] | Episodes |")
    print("|:--|:--|:--|--:|--:|--:|--:|")
    for split, srs in by_split.items():
        d = seed_means_difference(results, first, second, [split])
        seeds = [", ".join(f"{k}: {v:.1f}" for k, v in sorted(srs[agent].items())) for agent in (first, second)]
        means = [sum(srs[agent].values()) / len(srs[agent]) for agent in (first, second)]
        print(f"| {split} | {seeds[0]} | {seeds[1]} | {means[0]:.1f} | {means[1]:.1f} | {d.text()} | {d.n} |")
    if len(a.splits) > 1:   # the seeds and means are the rows above
        d = seed_means_difference(results, first, second, a.splits)
        print(f"| {' + '.join(a.splits)} (pooled) | | | | | {d.text()} | {d.n} |")


if __name__ == "__main__":
    main()
