"""`python -m leaderboard.tables [rule=sliding|no_sliding] [format=md|latex|csv|html] [dataset=NAME] [out=PATH]`

Renders the paper's tables from the results store: Table 1 (methods x val-seen/val-unseen),
the test-split table, the WS-MGMap ablations (map type, auxiliary task x ground-truth type,
projected feature layer, hallucination, DAgger), the RxR transfer table, the localisation /
waypoint figures, and breakdowns (instruction ambiguity, path length, per house) with plots.

Rules that make the tables trustworthy:

- Every number comes from the store alone: the latest *finished* run of each
  (agent, variant, dataset, split, rule) (``ResultsStore.latest_run``), so re-rendering gives
  identical text, and a crashed run never shadows the last good one; a method's row on
  val-seen, test or RxR shows the model its val-unseen run evaluated (``Results.shown``).
- One contact rule per report (``rule=sliding``, the R2R-CE default track, or
  ``rule=no_sliding``): rows of different rules are different tracks and never share a table.
  The paper's reference rows belong to the sliding track (VLN-CE's R2R-CE rule) and appear only
  there.
- A missing run is an empty cell, never an error: the layout is fixed by the paper, not by
  what happens to be in the store.
- Our numbers carry a seeded bootstrap 95% interval that resamples paths (an R2R path's three
  instructions together: their outcomes go together), not single episodes.
- The paper's numbers are reference rows labelled "paper: ...", kept in their own block and
  never compared with ours (they were measured on Matterport3D, not on our houses). Bold marks
  the best of *our* rows per column (lower is better for TL and NE), leaving out privileged
  agents (the oracle reads the ground truth, so it is an upper bound, not a competitor).
"""

from __future__ import annotations

import base64
import csv
import html
import io
import math
import os
import sys
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from core.rules import RULES
from leaderboard import endings, paper, plots
from leaderboard.bootstrap import Interval, bootstrap_mean, merge_paths, paired_difference, path_labels
from suite.agents import variant_seed
from suite.errors import RunError
from scenes.fileio import atomic_write

__all__ = [
    "FORMATS",
    "Cell",
    "Column",
    "Results",
    "Row",
    "Table",
    "build_tables",
    "check_output",
    "check_store",
    "main",
    "render",
    "write_output",
]

FORMATS = ("md", "latex", "csv", "html")

#: Navigation metrics of the paper's tables, in its column order.
NAV = ("TL", "NE", "OS", "SR", "SPL")
#: Metrics reported as fractions in the store and printed as percentages.
PERCENT = {"OS", "SR", "SPL", "nDTW", "SDTW", "loc_iou", "waypoint_in_path"}
LOWER_IS_BETTER = {"TL", "NE"}

AGENT_LABELS = {"random": "Random", "handcrafted": "Hand-crafted", "seq2seq": "Seq2Seq",
                "cma": "CMA", "law": "LAW", "wsmgmap": "WS-MGMap", "oracle": "Oracle (privileged)"}
#: Row order of the method tables; agents not listed follow in name order.
AGENT_ORDER = ("random", "handcrafted", "seq2seq", "cma", "law", "wsmgmap", "oracle")
#: Methods of the paper's Table 1 that always get a row (empty until they are run).
EXPECTED_AGENTS = ("seq2seq", "cma", "law", "wsmgmap")
#: Agents that read the ground truth: shown, but never bold.
PRIVILEGED = {"oracle"}
#: Variant options that read the ground truth: WS-MGMap's diagnostic on the simulator's
#: segmentation (agents.wsmgmap, perception=gt_segmentation). Shown like the oracle, never ranked.
PRIVILEGED_OPTIONS = {"perception=gt_segmentation"}
WSMGMAP = "wsmgmap"
DEFAULT_VARIANT = "default"
#: The ablation study trained without DAgger compares against this variant.
TF_ONLY = "dagger=false"
#: Variant keys of the ablation tables; a variant "key=value" belongs to that ablation.
ABLATION_KEYS = ("map", "aux", "feature_layer", "hallucination", "dagger")
#: The full model's value of each ablation key: that row falls back to the default run.
FULL_MODEL = {"map": "map=multi", "aux": "aux=soft", "feature_layer": "feature_layer=last",
              "hallucination": "hallucination=true", "dagger": "dagger=true"}


# -- table model -------------------------------------------------------------------------------

@dataclass(frozen=True)
class Column:
    """A numeric column: store metric name, header, decimals, and which way is better."""

    metric: str
    header: str
    decimals: int = 1
    better: str | None = "high"     # "high", "low" or None (never bold)
    percent: bool = True


def nav_columns() -> list[Column]:
    """TL NE OS SR SPL as the paper prints them (metres with 2 decimals, rates in %)."""
    return [Column(m, m, 2 if m in LOWER_IS_BETTER else 1,
                   "low" if m in LOWER_IS_BETTER else "high", m in PERCENT) for m in NAV]


@dataclass
class Cell:
    """One number in display units (percent for rates), its interval, and where it came from."""

    value: float | None = None
    lo: float | None = None
    hi: float | None = None
    run_id: int | None = None
    bold: bool = False


@dataclass
class Row:
    labels: tuple[str, ...]
    cells: list[Cell]
    reference: bool = False     # a "paper: ..." row
    compete: bool = True        # takes part in bolding


@dataclass
class Table:
    """A table in the paper's layout: label columns, then column groups (e.g. splits)."""

    key: str
    title: str
    label_headers: tuple[str, ...]
    groups: list[tuple[str, list[Column]]]
    rows: list[Row] = field(default_factory=list)
    lead_spacer: bool = False   # the paper's empty "l" column between labels and numbers
    note: str = ""

    @property
    def columns(self) -> list[tuple[str, Column]]:
        return [(g, c) for g, cols in self.groups for c in cols]

    def mark_best(self) -> None:
        """Bold the best competing value per column, compared as displayed.

        Ties for best are all bold, except when every competing row ties (all SR 0.0).
        """
        for j, (_, col) in enumerate(self.columns):
            if col.better is None:
                continue
            vals = [(i, round(r.cells[j].value, col.decimals)) for i, r in enumerate(self.rows)
                    if r.compete and not r.reference and r.cells[j].value is not None
                    and math.isfinite(r.cells[j].value)]
            if not vals:
                continue
            pick = min if col.better == "low" else max
            best = pick(v for _, v in vals)
            if len(vals) > 1 and all(v == best for _, v in vals):
                continue  # a tie of every row distinguishes nothing
            for i, v in vals:
                self.rows[i].cells[j].bold = v == best


# -- reading the store -------------------------------------------------------------------------

@dataclass(frozen=True)
class Entry:
    """A row source: one (agent, variant) and its display label."""

    agent: str
    variant: str
    label: str

    @property
    def privileged(self) -> bool:
        return self.agent in PRIVILEGED or bool(PRIVILEGED_OPTIONS & set(self.variant.split(",")))


def agent_label(agent: str, variant: str) -> str:
    base = AGENT_LABELS.get(agent, agent)
    if variant == DEFAULT_VARIANT:
        return base
    privileged = " (privileged)" if PRIVILEGED_OPTIONS & set(variant.split(",")) else ""
    return f"{base} ({variant}){privileged}"


def is_ablation_variant(variant: str) -> bool:
    return any(variant.startswith(f"{k}=") for k in ABLATION_KEYS)


def limited(config: Any) -> bool:
    """Whether a run config evaluated only a prefix of its split (``episodes=N``): a smoke test,
    never a leaderboard entry."""
    return isinstance(config, dict) and config.get("episodes") is not None


def current_format(config: Any) -> bool:
    """Whether a run ran on the dataset format this code builds (suite.build.FORMAT); runs from
    before formats were recorded ran on an older one."""
    from suite.build import FORMAT

    return isinstance(config, dict) and config.get("dataset_format") == FORMAT


def trained_text(config: Any) -> str | None:
    """A run config's record of how its model was trained, as 'DATASET/SCHEDULE/UNET'."""
    t = config.get("trained") if isinstance(config, dict) else None
    if not isinstance(t, dict):
        return None
    return "/".join(str(t[k]) for k in ("dataset", "schedule", "unet") if t.get(k))


class Results:
    """Read-only view of the store for one dataset: latest runs, their metrics and episodes, of
    the runs on the current dataset format (:func:`current_format`).

    A store file that does not exist, or is empty (0 bytes), is an empty store: rendering never
    creates or writes a file, and opening an empty file as a store would write its schema.
    With ``full_split_only`` (the default) the latest finished run *over the whole split* is
    used: a run limited with ``episodes=N`` is a smoke test, not a leaderboard entry.
    """

    def __init__(self, store_path: str | Path | None, dataset: str, *, rule: str, resamples: int = 1000,
                 seed: int = 0, level: float = 0.95, full_split_only: bool = True) -> None:
        if rule not in RULES:
            raise ValueError(f"rule must be one of {', '.join(RULES)}, got {rule!r}")
        self.dataset, self.rule = dataset, rule
        #: the paper's numbers were measured under VLN-CE's sliding rule
        self.paper_track = rule == RULES[0]
        self.full_split_only = bool(full_split_only)
        self.resamples, self.seed, self.level = int(resamples), int(seed), float(level)
        self.store = None
        self._runs = pd.DataFrame(columns=["run_id", "agent", "variant", "split", "config",
                                           "started_at", "finished_at"])
        if store_path is not None and Path(store_path).exists() and Path(store_path).stat().st_size > 0:
            from suite.store import ResultsStore

            self.store = ResultsStore(store_path, read_only=True)
            runs = self.store.runs(dataset=dataset, rule=rule)
            # a run on houses or episodes of another dataset format is not comparable with today's
            self._runs = runs.loc[np.array([current_format(c) for c in runs["config"]], dtype=bool)]
        self._episodes: dict[int, pd.DataFrame] = {}
        self._latest: dict[tuple[str, str, str, str | None], int | None] = {}
        self._also_shown: set[int] = set()   # runs picked by same_model (versions() lists what is shown)

    def run_keys(self) -> list[tuple[str, str, str]]:
        """(agent, variant, split) of every finished run a table may show (see ``full_split_only``), sorted."""
        df = self._whole_split(self._runs[self._runs["finished_at"].notna()])
        return sorted({(str(a), str(v), str(s)) for a, v, s in
                       zip(df["agent"], df["variant"], df["split"])})

    def latest(self, agent: str, variant: str, split: str, trained: str | None = None) -> int | None:
        """The run a table shows for this key (see ``full_split_only``), or ``None``. With
        ``trained`` ('DATASET/SCHEDULE/UNET', as :meth:`trained` reads it), the latest run whose
        model was trained that way if there is one, else the latest of any training: one variant
        may have been trained at two scales (the DAgger ablation at VLN-CE's scale and in the
        r2r_mini study), and a comparison takes the one trained like its reference."""
        key = (agent, variant, split, trained)
        if key not in self._latest:
            run = self._pick(agent, variant, split, trained) if trained else None
            self._latest[key] = run if run is not None else self._pick(agent, variant, split)
        return self._latest[key]

    def _pick(self, agent: str, variant: str, split: str, trained: str | None = None) -> int | None:
        if self.store is None:
            return None
        if not self.full_split_only and trained is None:
            return self.store.latest_run(agent, variant, self.dataset, split, self.rule)
        df = self._runs
        df = df[(df["agent"] == agent) & (df["variant"] == variant) & (df["split"] == split)
                & df["finished_at"].notna()]
        df = self._whole_split(df)
        if trained is not None:
            df = df.loc[np.array([trained_text(c) == trained for c in df["config"]], dtype=bool)]
        if df.empty:
            return None
        # the same order as ResultsStore.latest_run: newest start, then highest id
        df = df.sort_values(["started_at", "run_id"], ascending=False, kind="mergesort")
        return int(df["run_id"].iloc[0])

    def _whole_split(self, df: pd.DataFrame) -> pd.DataFrame:
        """With ``full_split_only``, drop runs limited with episodes=N: a prefix of the split is
        not comparable."""
        if not self.full_split_only:
            return df
        return df.loc[np.array([not limited(c) for c in df["config"]], dtype=bool)]

    def shown(self, agent: str, variant: str, split: str) -> int | None:
        """The run a method's row shows on ``split``: its latest val-unseen run, and on any other
        split a run of the model that one evaluated (blank until it has run there), so a retrained
        agent's earlier model never stands in for it."""
        unseen = self.latest(agent, variant, "val_unseen")
        if unseen is None or split == "val_unseen":
            return self.latest(agent, variant, split)
        return self.same_model(unseen, split)

    def same_model(self, run_id: int, split: str) -> int | None:
        """The latest full run on ``split`` of the model ``run_id`` evaluated (same agent, variant
        and checkpoint hash), or None: a row must not put one model's val-seen beside another's
        val-unseen (a released agent retrained, evaluated on one split so far)."""
        if self.store is None:
            return None
        me = self._runs[self._runs["run_id"] == run_id].iloc[0]
        df = self._runs
        same = [(h == me["checkpoint_hash"]) or (pd.isna(h) and pd.isna(me["checkpoint_hash"]))
                for h in df["checkpoint_hash"]]
        df = df[(df["agent"] == me["agent"]) & (df["variant"] == me["variant"]) & (df["split"] == split)
                & df["finished_at"].notna() & np.array(same, dtype=bool)]
        df = self._whole_split(df)
        if df.empty:
            return None
        df = df.sort_values(["started_at", "run_id"], ascending=False, kind="mergesort")
        run = int(df["run_id"].iloc[0])
        self._also_shown.add(run)
        return run

    def left_out(self) -> int:
        """How many finished runs the tables leave out because they covered part of their split
        (``episodes=N``, with ``full_split_only``): said under the tables, so that a short run of
        one's own agent does not vanish without a word."""
        finished = self._runs[self._runs["finished_at"].notna()]
        return len(finished) - len(self._whole_split(finished))

    def versions(self) -> list[str]:
        """The package versions recorded by the runs the tables show ('python 3.11.7, mujoco
        4.1.0, ...'), one line per distinct set, most runs first; runs from before versions were
        recorded are counted as such. Ties go in text order, not in the order the runs were stored."""
        used = {run for run in self._latest.values() if run is not None} | self._also_shown
        counts: dict[str, int] = {}
        for run_id, config in zip(self._runs["run_id"], self._runs["config"]):
            if int(run_id) in used:
                v = config.get("versions") if isinstance(config, dict) else None
                key = ", ".join(f"{k} {x}" for k, x in v.items()) if v else "not recorded (older runs)"
                counts[key] = counts.get(key, 0) + 1
        return [f"{k} ({n} run{'s' if n != 1 else ''})" for k, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))]

    def trained(self, run_id: int | None) -> str | None:
        """'DATASET/SCHEDULE/UNET' the run's model was trained with (recorded by suite.run), or None
        (an older run, a submission, an agent that is not trained)."""
        return None if run_id is None else trained_text(self.config(run_id))

    def config(self, run_id: int) -> dict[str, Any]:
        """The configuration the run recorded ({} where it recorded none)."""
        rows = self._runs.loc[self._runs["run_id"] == run_id, "config"]
        return rows.iloc[0] if len(rows) and isinstance(rows.iloc[0], dict) else {}

    def started(self, run_id: int) -> tuple[str, int]:
        """A run's place in time, (start time, id): what "latest" orders by, also in a store that
        loaded runs made elsewhere (``leaderboard.archive``), whose ids are not in start order."""
        rows = self._runs.loc[self._runs["run_id"] == run_id, "started_at"]
        return str(rows.iloc[0]), int(run_id)

    def episodes(self, run_id: int) -> pd.DataFrame:
        if run_id not in self._episodes:
            self._episodes[run_id] = self.store.episodes(run_id)
        return self._episodes[run_id]

    def sr(self, run_id: int) -> dict[str, float]:
        """SR (%) per episode id: what the paired comparisons pair."""
        return {str(k): 100.0 * float(v) for k, v in self.episodes(run_id).set_index("episode_id")["SR"].items()}

    def paths(self, run_id: int) -> dict[str, Hashable]:
        """Each episode's path, the unit the intervals resample (``bootstrap.path_labels``)."""
        eps = self.episodes(run_id)
        ids = [str(e) for e in eps["episode_id"]]
        tids = eps["trajectory_id"].tolist() if "trajectory_id" in eps.columns else None
        return dict(zip(ids, path_labels(ids, tids)))

    def aggregate(self, run_id: int, metric: str) -> float | None:
        if metric not in self._runs.columns:
            return None
        v = self._runs.loc[self._runs["run_id"] == run_id, metric]
        if v.empty or pd.isna(v.iloc[0]):
            return None
        return float(v.iloc[0])

    def interval(self, run_id: int, metric: str) -> Interval | None:
        """The run's reported mean with a bootstrap interval from its episodes.

        The mean is the aggregate the runner stored (what it printed); the episodes give the
        interval, and the mean too when the run stored no aggregate for this metric.
        """
        eps = self.episodes(run_id)
        reported = self.aggregate(run_id, metric)
        if metric in eps.columns:
            vals = pd.to_numeric(eps[metric], errors="coerce").to_numpy(np.float64)
            paths = self.paths(run_id)
            groups = [paths[str(e)] for e, v in zip(eps["episode_id"], vals) if not np.isnan(v)]
            vals = vals[~np.isnan(vals)]
            if vals.size:
                iv = bootstrap_mean(vals, groups=groups, resamples=self.resamples, seed=self.seed,
                                    level=self.level)
                return iv if reported is None else Interval(reported, iv.lo, iv.hi, iv.n)
        if reported is None:
            return None
        return Interval(reported, None, None, 0)

    def cell(self, run_id: int | None, col: Column) -> Cell:
        if run_id is None:
            return Cell()
        iv = self.interval(run_id, col.metric)
        if iv is None:
            return Cell(run_id=run_id)
        if col.percent:
            iv = iv.scaled(100.0)
        return Cell(iv.mean, iv.lo, iv.hi, run_id)


def _agent_rank(agent: str) -> tuple[int, str]:
    return (AGENT_ORDER.index(agent) if agent in AGENT_ORDER else len(AGENT_ORDER), agent)


def method_entries(results: Results, splits: Sequence[str],
                   expected: Sequence[str] = EXPECTED_AGENTS) -> list[Entry]:
    """Rows of a method table: the expected methods plus every non-ablation run in ``splits``."""
    pairs = {(a, DEFAULT_VARIANT) for a in expected}
    pairs |= {(a, v) for a, v, s in results.run_keys()
              if s in splits and not is_ablation_variant(v) and variant_seed(v)[1] == 0}
    ordered = sorted(pairs, key=lambda p: (_agent_rank(p[0]), p[1] != DEFAULT_VARIANT, p[1]))
    return [Entry(a, v, agent_label(a, v)) for a, v in ordered]


def _paper_row(labels: Sequence[str], values: Mapping[str, float] | None,
               columns: Sequence[Column]) -> Row:
    cells = [Cell(None if values is None or c.metric not in values else float(values[c.metric]))
             for c in columns]
    return Row(tuple(paper.PAPER_LABEL.format(labels[0]) if i == 0 else lab
                     for i, lab in enumerate(labels)), cells, reference=True, compete=False)


# -- the tables --------------------------------------------------------------------------------

def table1(results: Results) -> Table:
    """Table 1: methods x (val-seen, val-unseen) with TL NE OS SR SPL; a row's val-seen run is
    of the model its val-unseen run evaluated (blank until that model ran val-seen)."""
    splits = ("val_seen", "val_unseen")
    t = Table("table1", "Table 1: comparison on val-seen and val-unseen", ("Method",),
              [("Val-Seen", nav_columns()), ("Val-Unseen", nav_columns())])
    for e in method_entries(results, splits):
        runs = {s: results.shown(e.agent, e.variant, s) for s in splits}
        cells = [results.cell(runs[s], c) for s, (_, cols) in zip(splits, t.groups) for c in cols]
        t.rows.append(Row((e.label,), cells, compete=not e.privileged))
    for name, by_split in paper.TABLE1.items():
        row = _paper_row((name,), None, [])
        row.cells = [Cell(by_split.get(s, {}).get(c.metric))
                     for s, (_, cols) in zip(splits, t.groups) for c in cols]
        t.rows.append(row)
    t.mark_best()
    return t


def _single_split_table(results: Results, key: str, title: str, split: str, group: str,
                        refs: Mapping[str, Mapping[str, float]], expected: Sequence[str],
                        header: str = "Method") -> Table:
    t = Table(key, title, (header,), [(group, nav_columns())], lead_spacer=key == "test")
    for e in method_entries(results, (split,), expected):
        run = results.shown(e.agent, e.variant, split)
        t.rows.append(Row((e.label,), [results.cell(run, c) for c in nav_columns()],
                          compete=not e.privileged))
    for name, vals in refs.items():
        t.rows.append(_paper_row((name,), vals, nav_columns()))
    t.mark_best()
    return t


def test_table(results: Results) -> Table:
    """The held-out test split (scored by leaderboard.evaluate, recorded with record=true)."""
    return _single_split_table(results, "test", "Test split (held-out goals; VLN-CE leaderboard "
                               "layout)", "test", "Test", paper.TEST, ("wsmgmap",), "Team")


def rxr_table(results: Results) -> Table:
    """Zero-shot transfer to RxR-style instructions (rxr_val_unseen)."""
    return _single_split_table(results, "rxr", "RxR-style instructions (rxr_val_unseen, "
                               "trained on R2R)", "rxr_val_unseen", "RxR Val-Unseen",
                               paper.RXR_VAL_UNSEEN, ("law", "wsmgmap"))


ABLATION_SPECS: dict[str, tuple[str, tuple[str, ...], dict[str, tuple[str, ...]]]] = {
    "map": ("Ablation: map type", ("Map Type",),
            {"map=none": ("No Map",), "map=fine": ("Fine-Grained Map",),
             "map=semantic": ("Semantic Map",), "map=multi": ("Multi-Granularity Map",)}),
    "aux": ("Ablation: auxiliary task and localisation ground-truth type",
            ("Auxiliary Task", "GT Type"),
            {"aux=none": ("✗", "-"), "aux=hard": ("✓", "Hard"), "aux=soft": ("✓", "Soft")}),
    "feature_layer": ("Ablation: projected feature layer", ("Projected Feature",),
                      {"feature_layer=first": ("First Layer",),
                       "feature_layer=classification": ("Classification Layer",),
                       "feature_layer=last": ("Last Layer",)}),
    "hallucination": ("Ablation: hallucination", ("Method",),
                      {"hallucination=false": ("w/o hallucination",),
                       "hallucination=true": ("w/ hallucination",)}),
    "dagger": ("Ablation: DAgger training", ("Method",),
               {"dagger=false": ("w/o DAgger Training",), "dagger=true": ("w/ DAgger Training",)}),
}


def _wsmgmap_run(results: Results, variant: str, split: str, full: str | None, trained: str | None = None
                 ) -> int | None:
    """A WS-MGMap variant's run (trained like ``trained`` where it can); the full-model setting
    falls back to the default run."""
    run = results.latest(WSMGMAP, variant, split, trained)
    if run is None and variant == full:
        run = results.latest(WSMGMAP, DEFAULT_VARIANT, split)
    return run


def _study_training(results: Results, split: str = "val_unseen") -> str | None:
    """How the teacher-forcing-only study's models were trained (scripts/ablations.sh): as its
    newest variant run ('KEY=VALUE,dagger=false'); its base, variant dagger=false, may also exist
    at another scale, so the study's rows are matched to this."""
    runs = [results.latest(a, v, s) for a, v, s in results.run_keys()
            if a == WSMGMAP and s == split and v.endswith("," + TF_ONLY) and variant_seed(v)[1] == 0
            and not Entry(a, v, "").privileged]
    runs = [r for r in runs if r is not None]
    return results.trained(max(runs, key=results.started)) if runs else None


def ablation_table(results: Results, key: str) -> Table:
    """One ablation on val-unseen; rows are WS-MGMap variants ``key=value``."""
    title, headers, rows = ABLATION_SPECS[key]
    t = Table(f"ablation_{key}", title + " (WS-MGMap, val-unseen)", headers,
              [("Val-Unseen", nav_columns())], lead_spacer=True,
              note=f"rows: runs of agent {WSMGMAP} with variant {key}=...; the full-model row "
                   f"({FULL_MODEL[key]}) falls back to variant {DEFAULT_VARIANT}")
    tf_only = {v: _study_variant(v, True) for v in rows} if key != "dagger" else {FULL_MODEL[key]: TF_ONLY}
    extra = sorted(v for a, v, s in results.run_keys()
                   if a == WSMGMAP and v.startswith(f"{key}=") and v not in rows and v not in tf_only.values()
                   and variant_seed(v)[1] == 0 and not Entry(WSMGMAP, v, "").privileged)
    reference = results.trained(_wsmgmap_run(results, FULL_MODEL[key], "val_unseen", FULL_MODEL[key]))
    for variant in list(rows) + extra:
        labels = rows.get(variant, (variant,) + ("",) * (len(headers) - 1))
        run = _wsmgmap_run(results, variant, "val_unseen", FULL_MODEL[key], reference)
        trained = results.trained(run)
        if run is not None and trained != reference:   # another study's model: shown, not compared
            t.rows.append(Row(labels[:-1] + (f"{labels[-1]} [trained {trained or 'not recorded'}]",),
                              [results.cell(run, c) for c in nav_columns()], compete=False))
            continue
        t.rows.append(Row(labels, [results.cell(run, c) for c in nav_columns()]))
    # The teacher-forcing-only study (scripts/ablations.sh): each variant with dagger=false
    # against the full model with dagger=false. Shown when any of its variants has a run.
    study_ref = _study_training(results)
    study = ({v: results.latest(WSMGMAP, tv, "val_unseen", study_ref) for v, tv in tf_only.items()}
             if key != "dagger" else {})
    if any(run is not None for v, run in study.items() if v != FULL_MODEL[key]):
        for variant, run in study.items():
            labels = rows[variant]
            trained = results.trained(run)
            other = f" [trained {trained or 'not recorded'}]" if run is not None and trained != study_ref else ""
            t.rows.append(Row(labels[:-1] + (labels[-1] + " (TF only)" + other,),
                              [results.cell(run, c) for c in nav_columns()], compete=False))
        t.note += (f"; '(TF only)' rows: variants {key}=...,{TF_ONLY} against {TF_ONLY} (teacher forcing only, "
                   f"scripts/ablations.sh), not bolded")
    for variant, vals in paper.ABLATIONS[key].items():
        labels = rows[variant]
        if variant == FULL_MODEL[key]:
            labels = labels[:-1] + (labels[-1] + " (Ours)",)
        t.rows.append(_paper_row(labels, vals, nav_columns()))
    t.mark_best()
    return t


def localisation_table(results: Results) -> Table:
    """Localisation IoU (top 10% cells) and waypoints inside the GT path area, val-unseen."""
    cols = [Column("loc_iou", "Loc. IoU"), Column("waypoint_in_path", "Waypoint in path")]
    t = Table("localisation", "Instruction-relevant localisation and waypoints (WS-MGMap, "
              "val-unseen)", ("Variant",), [("Val-Unseen", cols)],
              note="metrics loc_iou / waypoint_in_path of the runs; empty where a run does "
                   "not report them")
    names = {"default": "WS-MGMap", "map=semantic": "w/o fine-grained map",
             "aux=none": "w/o auxiliary task"}
    for variant, name in names.items():
        run = results.latest(WSMGMAP, variant, "val_unseen")
        t.rows.append(Row((name,), [results.cell(run, c) for c in cols]))
    study_ref = _study_training(results)
    for variant, name in names.items():  # the teacher-forcing-only study, where it was run
        run = results.latest(WSMGMAP, _study_variant(variant, True), "val_unseen", study_ref)
        if run is not None:
            t.rows.append(Row((name + " (TF only)",), [results.cell(run, c) for c in cols], compete=False))
    for variant, vals in paper.LOCALISATION.items():
        t.rows.append(_paper_row((names[variant],), vals, cols))
    t.mark_best()
    return t


def seed_runs(results: Results, split: str = "val_unseen") -> dict[tuple[str, str], dict[int, int]]:
    """The run of each training seed of each learned (agent, variant) on ``split`` (variant
    "seed=N"; seed 0 is the released run), keeping only seeds trained like seed 0 (dataset,
    schedule, U-Net): a seed trained otherwise measures a change of setup, not of seed."""
    found: dict[tuple[str, str], dict[int, int]] = {}
    for agent, variant, s in results.run_keys():
        base, seed = variant_seed(variant)
        run = results.latest(agent, variant, split) if s == split and agent in LEARNED_AGENTS else None
        if run is None or is_ablation_variant(base) or Entry(agent, base, "").privileged:
            continue
        if results.interval(run, "SR") is not None:
            found.setdefault((agent, base), {})[seed] = run
    out = {}
    for key, by_seed in found.items():
        ref = results.trained(by_seed[0]) if 0 in by_seed else None
        out[key] = {k: run for k, run in by_seed.items() if 0 not in by_seed or results.trained(run) == ref}
    return out


def seed_srs(results: Results, split: str = "val_unseen") -> dict[tuple[str, str], dict[int, float]]:
    """SR (%) per training seed (:func:`seed_runs`)."""
    return {key: {k: 100.0 * results.interval(run, "SR").mean for k, run in by_seed.items()}
            for key, by_seed in seed_runs(results, split).items()}


def _seed_mean_sr(results: Results, runs: Iterable[int]) -> dict[str, float]:
    """SR (%) per episode averaged over an agent's seeds, on the episodes every seed ran."""
    by_run = [results.sr(r) for r in runs]
    shared = set.intersection(*(set(d) for d in by_run))
    return {e: float(np.mean([d[e] for d in by_run])) for e in shared}


def seed_means_difference(results: Results, first: tuple[str, str], second: tuple[str, str],
                          splits: Sequence[str] = ("val_unseen",)) -> Interval | None:
    """SR(second) - SR(first) in points, each agent's per-episode SR averaged over its training
    seeds (:func:`seed_runs`), paired over the episodes both hold on ``splits`` pooled, with the
    tables' path bootstrap (a split's paths are clusters of their own). Averaging seeds removes
    part of the seed noise one seed per agent carries; pooling splits adds paths, which is what
    the split-resolution limit asks for. The seeds are held fixed. None where either agent has
    fewer than two seeds on a split."""
    a: dict[tuple[str, str], float] = {}
    b: dict[tuple[str, str], float] = {}
    groups: dict[tuple[str, str], Hashable] = {}
    for split in splits:
        seeds = seed_runs(results, split)
        if any(len(seeds.get(k, {})) < 2 for k in (first, second)):
            return None
        runs1, runs2 = seeds[first].values(), seeds[second].values()
        paths: dict[str, Hashable] = {}
        for r in (*runs1, *runs2):
            paths = merge_paths(paths, results.paths(r))
        a.update({(split, e): v for e, v in _seed_mean_sr(results, runs1).items()})
        b.update({(split, e): v for e, v in _seed_mean_sr(results, runs2).items()})
        groups.update({(split, e): (split, p) for e, p in paths.items()})
    return paired_difference(a, b, groups=groups, resamples=results.resamples, seed=results.seed,
                             level=results.level)


def seeds_table(results: Results, split: str = "val_unseen") -> Table:
    """Training seeds: each learned model's SR over the seeds evaluated (variant "seed=N"; seed
    0 is the released run), their mean and spread, so a difference between agents can be told
    apart from a difference between seeds of one agent."""
    cols = [Column("n", "Seeds", 0, None, False), Column("mean", "Mean SR", 1, "high", False),
            Column("min", "Min SR", 1, None, False), Column("max", "Max SR", 1, None, False),
            Column("spread", "Spread", 1, None, False)]
    t = Table("seeds", f"Training seeds ({split.replace('_', '-')} SR, %)", ("Method", "Seeds: SR"), [("", cols)],
              note="Spread = max - min over seeds; a difference between two agents' means smaller than "
                   "their spreads is a difference between seeds, not between agents; a seed trained otherwise "
                   "than seed 0 (dataset, schedule or U-Net) is left out")
    for (agent, base), srs in sorted(seed_srs(results, split).items(), key=lambda kv: (_agent_rank(kv[0][0]), kv[0][1])):
        v = [srs[k] for k in sorted(srs)]
        listed = ", ".join(f"{k}: {srs[k]:.1f}" for k in sorted(srs))
        t.rows.append(Row((agent_label(agent, base), listed),
                          [Cell(float(len(v))), Cell(float(np.mean(v))), Cell(min(v)), Cell(max(v)),
                           Cell(max(v) - min(v))]))
    t.mark_best()
    return t


def endings_table(results: Results, split: str = "val_unseen") -> Table:
    """How each method's episodes end (leaderboard.endings): a premature STOP, a lost agent and
    one that never stops all score 0 SR, and tell different stories about what to fix. Beside
    the methods, WS-MGMap's model after teacher forcing (the DAgger ablation at the released
    model's training), since that is where its STOP moved."""
    cols = [Column(c, c[0].upper() + c[1:], 1, None, False) for c in endings.CLASSES]
    cols += [Column("tl_ratio", "TL / oracle TL (median)", 2, None, False),
             Column("progress_at_stop", "True progress at its STOP", 2, None, False)]
    t = Table("endings", f"How episodes end ({split.replace('_', '-')}, % of episodes)", ("Method",), [("", cols)],
              note=f"classes in this order: success; passed the goal (came within the success distance, did not "
                   f"succeed); ran out of steps; robot failed; stopped short (never within the success distance, "
                   f"stopped under {endings.SHORT_M:g} m from the goal); stopped far. TL / oracle TL: median over "
                   f"the episodes, against the oracle's run. True progress at its STOP: WS-MGMap's mean over the "
                   f"episodes its progress head stopped (its STOP rule is predicted progress > 0.8), where its run "
                   f"records it")
    oracle = results.latest("oracle", DEFAULT_VARIANT, split)
    reference = results.episodes(oracle).to_dict("records") if oracle is not None else None
    entries = [e for e in method_entries(results, (split,)) if e.agent != "oracle"]
    released = results.latest(WSMGMAP, DEFAULT_VARIANT, split)
    if released is not None:
        entries.append(Entry(WSMGMAP, TF_ONLY, agent_label(WSMGMAP, TF_ONLY)))
    for e in entries:
        run = results.latest(e.agent, e.variant, split,
                             results.trained(released) if e.variant == TF_ONLY else None)
        if e.variant == TF_ONLY and run is not None and results.trained(run) != results.trained(released):
            continue   # only the r2r_mini study's: the ablation tables show it
        max_steps = results.config(run).get("env", {}).get("max_steps") if run is not None else None
        eps = results.episodes(run) if run is not None else pd.DataFrame()
        # not run, a run from before it recorded its step limit, or one whose episodes lack a metric
        if max_steps is None or eps.empty or not all(k in eps and eps[k].notna().all() for k in endings.NEEDS):
            t.rows.append(Row((e.label,), [Cell() for _ in cols], compete=False))
            continue
        s = endings.summarise(eps.to_dict("records"), int(max_steps), reference=reference)
        cells = [Cell(100.0 * s[c] / s["episodes"], run_id=run) for c in endings.CLASSES]
        cells.append(Cell(s.get("tl_ratio_median"), run_id=run))
        at_stop = eps["progress_at_stop"].dropna() if "progress_at_stop" in eps else []
        cells.append(Cell(float(np.mean(at_stop)) if len(at_stop) else None, run_id=run))
        t.rows.append(Row((e.label,), cells, compete=False))
    return t


#: The paper's orderings (worse first), as chains of (agent, variant); the numbers are in leaderboard/paper.py.
ORDERINGS: dict[str, list[tuple[str, str]]] = {
    "methods": [("seq2seq", DEFAULT_VARIANT), ("cma", DEFAULT_VARIANT), ("law", DEFAULT_VARIANT),
                (WSMGMAP, DEFAULT_VARIANT)],
    "cma_wsmgmap": [("cma", DEFAULT_VARIANT), (WSMGMAP, DEFAULT_VARIANT)],   # issue 5's headline claim
    "map": [(WSMGMAP, "map=none"), (WSMGMAP, "map=fine"), (WSMGMAP, "map=semantic"), (WSMGMAP, "map=multi")],
    "aux": [(WSMGMAP, "aux=none"), (WSMGMAP, "aux=hard"), (WSMGMAP, "aux=soft")],
    "feature_layer": [(WSMGMAP, "feature_layer=first"), (WSMGMAP, "feature_layer=classification"),
                      (WSMGMAP, "feature_layer=last")],
    "hallucination": [(WSMGMAP, "hallucination=false"), (WSMGMAP, "hallucination=true")],
    "dagger": [(WSMGMAP, "dagger=false"), (WSMGMAP, "dagger=true")],
}
#: Not the paper's claims but the benchmark's sanity floor: every learned agent must beat the
#: non-learning agents (issue 4), judged with the same paired interval as the orderings.
FLOOR_AGENTS = ("random", "handcrafted")
LEARNED_AGENTS = ("seq2seq", "cma", "law", WSMGMAP)


def _paper_sr(agent: str, variant: str) -> float | None:
    if agent != WSMGMAP or variant == DEFAULT_VARIANT:
        return paper.TABLE1.get(AGENT_LABELS.get(agent, agent), {}).get("val_unseen", {}).get("SR")
    key = variant.split("=", 1)[0]
    return paper.ABLATIONS.get(key, {}).get(variant, {}).get("SR")


def _study_variant(variant: str, tf_only: bool) -> str:
    """The run variant of a chain entry: the full-model setting is the default run (or the
    TF-only reference), anything else keeps its name (plus ,dagger=false in the TF-only study)."""
    full = variant in FULL_MODEL.values() or variant == DEFAULT_VARIANT
    if not tf_only:
        return DEFAULT_VARIANT if full else variant
    return TF_ONLY if full else f"{variant},{TF_ONLY}"


def orderings_table(results: Results, split: str = "val_unseen") -> Table:
    """Does each of the paper's orderings hold here? SR(better) - SR(worse), paired over the
    episodes both runs share, with a bootstrap interval: a small split cannot separate a few
    points, and this says so instead of ranking noise."""
    cols = [Column("paper", "Paper ΔSR", 1, None, False), Column("ours", "Ours ΔSR", 1, None, False),
            Column("seed_means", "Seed means ΔSR", 1, None, False), Column("n", "Episodes", 0, None, False)]
    t = Table("orderings", f"The paper's orderings on our benchmark ({split.replace('_', '-')} SR)",
              ("Ordering", "Training", "Holds here?"), [("", cols)],
              note="ΔSR = SR(right) - SR(left) in points; ours is paired over shared episodes with a "
                   "bootstrap interval that resamples their paths; 'yes' / 'reversed' only when the "
                   "interval excludes 0 and, where an agent has several training seeds (the seeds table), "
                   "the difference exceeds their spread: else 'within seed spread', a difference two seeds of one agent also make; seed "
                   "means ΔSR: where both agents have several seeds, the same paired difference of their "
                   "per-episode SR averaged over seeds (the seeds are held fixed: it does not make two seeds "
                   "a sample of training runs); the "
                   "Random / Hand-crafted rows are the benchmark's floor, not a claim of the paper")
    if split != "val_unseen":
        t.note += f"; Paper ΔSR is the paper's val-unseen difference, the claim checked here on {split.replace('_', '-')}"
    methods = ("methods", "cma_wsmgmap", "floor")
    pairs = {k: list(zip(c, c[1:])) for k, c in ORDERINGS.items()}
    pairs["floor"] = [((f, DEFAULT_VARIANT), (a, DEFAULT_VARIANT)) for a in LEARNED_AGENTS for f in FLOOR_AGENTS]
    chains = [(k, False) for k in pairs] + [(k, True) for k in ORDERINGS if k not in (*methods, "dagger")]
    # An ablation compares runs trained alike: the released model's training, or the TF-only study's.
    reference = {False: results.trained(results.latest(WSMGMAP, DEFAULT_VARIANT, split)),
                 True: _study_training(results, split)}
    spreads = {key: max(v.values()) - min(v.values()) for key, v in seed_srs(results, split).items() if len(v) > 1}
    for key, tf_only in chains:
        ref = None if key in methods else reference[tf_only]
        for (a1, v1), (a2, v2) in pairs[key]:
            name = lambda a, v: AGENT_LABELS.get(a, a) if key in methods else v
            label = f"{name(a1, v1)} < {name(a2, v2)}"
            p1, p2 = _paper_sr(a1, v1), _paper_sr(a2, v2)
            paper_cell = Cell(None if p1 is None or p2 is None or not results.paper_track else p2 - p1)
            r1 = results.latest(a1, _study_variant(v1, tf_only) if a1 == WSMGMAP else v1, split, ref)
            r2 = results.latest(a2, _study_variant(v2, tf_only) if a2 == WSMGMAP else v2, split, ref)
            if r1 is None or r2 is None:
                if tf_only:
                    continue  # the TF-only study lists only what was run
                missing = "not run" if key in methods else "not run at the released model's training (see TF only)"
                t.rows.append(Row((label, "released", missing), [paper_cell, Cell(), Cell(), Cell()]))
                continue
            t1, t2 = results.trained(r1), results.trained(r2)
            if key not in methods and t1 != t2:   # an ablation compares one training setup
                t.rows.append(Row((label, "TF only" if tf_only else "released",
                                   f"not comparable (trained {t1 or 'not recorded'} vs {t2 or 'not recorded'})"),
                                  [paper_cell, Cell(), Cell(), Cell()]))
                continue
            iv = paired_difference(results.sr(r1), results.sr(r2), groups=merge_paths(results.paths(r1), results.paths(r2)),
                                   resamples=results.resamples,
                                   seed=results.seed, level=results.level)
            direction = "higher" if iv.mean > 0 else "lower" if iv.mean < 0 else "equal"
            resolved = (iv.lo is not None and iv.lo > 0) or (iv.hi is not None and iv.hi < 0)
            widest = max(((AGENT_LABELS.get(a, a), spreads[(a, v)]) for a, v in ((a1, v1), (a2, v2))
                          if (a, v) in spreads), key=lambda x: x[1], default=None)
            if not resolved:
                verdict = f"not resolved ({direction})"
            elif widest is not None and abs(iv.mean) <= widest[1] + 1e-9:
                verdict = f"within seed spread ({direction}; {widest[0]}'s seeds differ by {widest[1]:.1f})"
            else:
                verdict = "yes" if iv.mean > 0 else "reversed"
            training = "TF only" if tf_only else "released"
            if key in methods and a1 in LEARNED_AGENTS and a2 in LEARNED_AGENTS and t1 != t2:
                # two released models trained differently (a retraining half done): say so beside the verdict
                training += f" (trained {t1 or 'not recorded'} vs {t2 or 'not recorded'})"
            m = seed_means_difference(results, (a1, v1), (a2, v2), (split,)) if key in methods else None
            means = Cell() if m is None else Cell(m.mean, m.lo, m.hi)
            t.rows.append(Row((label, training, verdict), [paper_cell, Cell(iv.mean, iv.lo, iv.hi), means,
                                                           Cell(float(iv.n))]))
    return t


# -- breakdowns --------------------------------------------------------------------------------

def _dataset_lengths(data_dir: str | Path | None, dataset: str, splits: Iterable[str],
                     key: str) -> dict[str, dict[str, float]]:
    """Per-episode path lengths from the dataset files (empty for a missing file)."""
    from suite.episodes import EpisodeFileError, load, load_gt

    out: dict[str, dict[str, float]] = {}
    if data_dir is None:
        return out
    root = Path(data_dir) / "datasets" / dataset
    for split in splits:
        lengths: dict[str, float] = {}
        try:
            if (root / f"{split}.json.gz").exists():
                eps, _ = load(root / f"{split}.json.gz")
                for e in eps:
                    v = e.geodesic_distance if key == "geodesic_distance" else e.info.get(key)
                    if v is not None:
                        lengths[e.episode_id] = float(v)
            if not lengths and (root / f"{split}_gt.json.gz").exists():  # held-out test
                for eid, g in load_gt(root / f"{split}_gt.json.gz").items():
                    if isinstance(g, dict) and g.get(key) is not None:
                        lengths[str(eid)] = float(g[key])
        except (EpisodeFileError, TypeError, ValueError) as e:
            print(f"warning: path lengths of {split} unavailable: {e}", file=sys.stderr)
        out[split] = lengths
    return out


@dataclass
class Breakdowns:
    """The three breakdowns (records) for the tables and the figures."""

    ambiguity: list[plots.Breakdown]
    length: list[plots.Breakdown]
    length_bins: list[str]
    houses: list[plots.Breakdown]


def breakdowns(results: Results, splits: Sequence[str], data_dir: str | Path | None,
               edges: Sequence[float], length_key: str = "geodesic_distance") -> Breakdowns:
    series = []
    for e in method_entries(results, splits, expected=()):
        for s in splits:
            run = results.shown(e.agent, e.variant, s)
            if run is not None:
                series.append(plots.Series(e.label, s, results.episodes(run)))
    kw = {"resamples": results.resamples, "seed": results.seed}
    lengths = _dataset_lengths(data_dir, results.dataset, splits, length_key) if series else {}
    return Breakdowns(plots.ambiguity_breakdown(series, **kw),
                      plots.length_breakdown(series, lengths, edges, **kw),
                      [b[2] for b in plots.length_bins(edges)],
                      plots.house_breakdown(series, **kw))


def _breakdown_table(key: str, title: str, records: Sequence[plots.Breakdown],
                     buckets: Sequence[str], metrics: Sequence[str], by_row: bool = False) -> Table:
    """Rows (method, split[, bucket]) and, unless ``by_row``, one column group per bucket."""
    def cols() -> list[Column]:
        return [Column(m, m, 2 if m in LOWER_IS_BETTER else 1, None, m in PERCENT)
                for m in metrics] + [Column("n", "n", 0, None, False)]

    def cells(r: plots.Breakdown | None) -> list[Cell]:
        out = []
        for c in cols():
            if r is None:
                out.append(Cell())
            elif c.metric == "n":
                out.append(Cell(float(r.n)))
            else:
                iv = r.metrics[c.metric]
                if not math.isfinite(iv.mean) and r.n == 0:
                    out.append(Cell())
                    continue
                iv = iv.scaled(100.0) if c.percent else iv
                out.append(Cell(iv.mean, iv.lo, iv.hi))
        return out

    if by_row:
        t = Table(key, title, ("Method", "Split", "House"), [("", cols())])
        for r in records:
            t.rows.append(Row((r.label, r.split, r.bucket), cells(r)))
        return t
    t = Table(key, title, ("Method", "Split"), [(b, cols()) for b in buckets])
    index = {(r.label, r.split, r.bucket): r for r in records}
    seen: list[tuple[str, str]] = []
    for r in records:
        if (r.label, r.split) not in seen:
            seen.append((r.label, r.split))
    for label, split in seen:
        t.rows.append(Row((label, split),
                          [c for b in buckets for c in cells(index.get((label, split, b)))]))
    return t


# -- assembling --------------------------------------------------------------------------------

TABLE_KEYS = ("table1", "test", "ablation_map", "ablation_aux", "ablation_feature_layer",
              "ablation_hallucination", "ablation_dagger", "rxr", "localisation", "orderings", "seeds",
              "endings", "ambiguity", "path_length", "houses")


@dataclass
class Report:
    dataset: str
    rule: str
    tables: list[Table]
    figures: dict[str, bytes]       # file name -> PNG
    ci: str
    resamples: int
    level: float
    versions: list[str] = field(default_factory=list)   # the package versions of the runs shown
    left_out: int = 0                                    # finished runs on part of a split, not shown

    def left_out_text(self) -> str:
        n = self.left_out
        return (f"Left out: {n} finished run{'s' if n != 1 else ''} on part of a split (episodes=N); "
                f"full_split_only=false shows {'them' if n != 1 else 'it'}.") if n else ""


def build_tables(results: Results, *, data_dir: str | Path | None = None,
                 splits: Sequence[str] = ("val_seen", "val_unseen"),
                 length_edges: Sequence[float] = (5, 10, 15, 20),
                 length_key: str = "geodesic_distance", figures: bool = True,
                 only: Sequence[str] | None = None,
                 comparison_split: str = "val_unseen") -> tuple[list[Table], dict[str, bytes]]:
    """Every table (in paper order) and, if ``figures``, the breakdown PNGs; the orderings and
    seeds tables compare on ``comparison_split`` (the paper's val_unseen, or test to check that a
    val_unseen verdict carries over to held-out goals)."""
    tables = [table1(results), test_table(results)]
    tables += [ablation_table(results, k) for k in ABLATION_KEYS]
    tables += [rxr_table(results), localisation_table(results), orderings_table(results, comparison_split),
               seeds_table(results, comparison_split),
               endings_table(results)]
    b = breakdowns(results, splits, data_dir, length_edges, length_key)
    tables += [
        _breakdown_table("ambiguity", "SR by instruction ambiguity (attribute needed to pick "
                         "the landmark)", b.ambiguity, plots.AMBIGUITY_BUCKETS, ("SR",)),
        _breakdown_table("path_length", f"SR and SPL by path length ({length_key})", b.length,
                         b.length_bins, ("SR", "SPL")),
        _breakdown_table("houses", "Per-house results", b.houses, (), ("SR", "SPL", "NE"),
                         by_row=True),
    ]
    if not results.paper_track:
        for t in tables:
            t.rows = [r for r in t.rows if not r.reference]
    if only is not None:
        unknown = sorted(set(only) - set(TABLE_KEYS))
        if unknown:
            raise ValueError(f"unknown table(s) {', '.join(unknown)}; choose from: "
                             f"{', '.join(TABLE_KEYS)}")
        tables = [t for t in tables if t.key in only]
    figs: dict[str, bytes] = {}
    if figures:
        figs = {"ambiguity.png": plots.figure_ambiguity(b.ambiguity),
                "path_length.png": plots.figure_length(b.length, b.length_bins),
                "houses.png": plots.figure_houses(b.houses)}
    return tables, figs


# -- rendering ---------------------------------------------------------------------------------

def _num(v: float | None, decimals: int) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{decimals}f}"


def _ci_text(cell: Cell, col: Column, ci: str) -> str:
    """The interval as "±h" or "[lo, hi]" (empty when there is none or ci=none)."""
    if ci == "none" or cell.lo is None or cell.hi is None or cell.value is None:
        return ""
    if ci == "pm":
        return f"±{_num((cell.hi - cell.lo) / 2, col.decimals)}"
    return f"[{_num(cell.lo, col.decimals)}, {_num(cell.hi, col.decimals)}]"


def _header(col: Column, *, arrows: tuple[str, str] = ("↓", "↑")) -> str:
    if col.better is None:
        return col.header
    return f"{col.header} {arrows[0] if col.better == 'low' else arrows[1]}"


def _track(report: Report) -> str:
    """The track a report shows, named by its contact rule."""
    return {"sliding": "sliding track (R2R-CE rule: a blocked FORWARD slides along the obstacle)",
            "no_sliding": "no-sliding track (a blocked FORWARD stops at the obstacle)"}[report.rule]


def _describe(report: Report) -> str:
    if report.ci == "none":
        return "no intervals"
    form = "±: half-width of" if report.ci == "pm" else "[lo, hi]:"
    return (f"{form} the {report.level:.0%} bootstrap interval over paths (a path's instructions "
            f"resampled together; a run that recorded no paths, by episode; {report.resamples} "
            f"resamples, fixed seed)")


def render_md(report: Report, figure_src: Mapping[str, str] | None = None) -> str:
    def esc(s: str) -> str:
        return s.replace("|", "\\|")

    out = [f"# Results: dataset {report.dataset}, {_track(report)}", "",
           (f"Latest finished val-unseen run per (agent, variant), and that model's runs on the other "
            f"splits; rates in %, TL/NE in m; "
            f"{_describe(report)}. Bold: best of our rows (privileged rows excluded). "
            + ("Rows labelled \"paper:\" are the numbers reported in the WS-MGMap paper "
               "(Matterport3D), for reference only." if report.rule == RULES[0] else
               "The WS-MGMap paper's numbers were measured under the sliding rule and are shown "
               "in that track only.")), ""]
    for t in report.tables:
        out += [f"## {t.title}", ""]
        if t.note:
            out += [f"_{t.note}_", ""]
        heads = list(t.label_headers) + [
            (f"{g} {_header(c)}" if g else _header(c)) for g, c in t.columns]
        out.append("| " + " | ".join(esc(h) for h in heads) + " |")
        out.append("|" + "|".join([":--"] * len(t.label_headers) + ["--:"] * len(t.columns)) + "|")
        for r in t.rows:
            vals = []
            for cell, (_, col) in zip(r.cells, t.columns):
                s = _num(cell.value, col.decimals)
                if s and cell.bold:
                    s = f"**{s}**"
                ci = _ci_text(cell, col, report.ci)
                vals.append(f"{s} {ci}".strip())
            out.append("| " + " | ".join([esc(x) for x in r.labels] + vals) + " |")
        out.append("")
    if report.figures:
        out += ["## Figures", ""] + [f"![{n}]({(figure_src or {}).get(n, n)})"
                                         for n in report.figures] + [""]
    if report.left_out:
        out += [report.left_out_text(), ""]
    if report.versions:
        out += ["Package versions of these runs: " + "; ".join(report.versions), ""]
    return "\n".join(out)


_TEX_ESCAPES = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
                "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
                "\\": r"\textbackslash{}", "<": r"$<$", ">": r"$>$", "±": r"$\pm$",
                "✓": r"\checkmark", "✗": r"$\times$", "Δ": r"$\Delta$"}


def tex_escape(s: str) -> str:
    return "".join(_TEX_ESCAPES.get(ch, ch) for ch in s)


def _tex_label(t: Table, label: str, i: int) -> str:
    return tex_escape(label)


def render_latex_table(t: Table, ci: str) -> str:
    """A booktabs tabular in the paper's layout (needs \\usepackage{booktabs, amssymb})."""
    nl = len(t.label_headers)
    lead = 1 if t.lead_spacer else 0
    spec = "l" * nl if nl == 1 and t.key in ("table1", "rxr", "test", "localisation") else "c" * nl
    if t.key.startswith(("ambiguity", "path_length", "houses")):
        spec = "l" * nl
    spec += "l" * lead
    starts, pos = [], nl + lead + 1
    for k, (_, cols) in enumerate(t.groups):
        if k:
            spec += "l"
            pos += 1
        starts.append(pos)
        spec += "c" * len(cols)
        pos += len(cols)
    lines = [f"% {tex_escape(t.title)}", f"\\begin{{tabular}}{{{spec}}}", r"\toprule"]
    if any(g for g, _ in t.groups):
        head = [""] * (nl + lead)
        for k, (g, cols) in enumerate(t.groups):
            if k:
                head.append("")
            head.append(f"\\multicolumn{{{len(cols)}}}{{c}}{{{tex_escape(g)}}}")
        lines.append(" & ".join(head) + r" \\")
        lines.append(" ".join(f"\\cmidrule(r){{{s}-{s + len(cols) - 1}}}"
                              for s, (_, cols) in zip(starts, t.groups)))
    arrows = (r"$\downarrow$", r"$\uparrow$")
    head = [tex_escape(h) for h in t.label_headers] + [""] * lead
    for k, (_, cols) in enumerate(t.groups):
        if k:
            head.append("")
        head += [tex_escape(c.header) + ("" if c.better is None else
                                         " " + arrows[0 if c.better == "low" else 1])
                 for c in cols]
    lines += [" & ".join(head) + r" \\", r"\midrule"]
    previous_ref: bool | None = None
    for r in t.rows:
        if previous_ref is not None and r.reference != previous_ref:
            lines.append(r"\midrule")
        previous_ref = r.reference
        cells = [_tex_label(t, lab, i) for i, lab in enumerate(r.labels)] + [""] * lead
        j = 0
        for k, (_, cols) in enumerate(t.groups):
            if k:
                cells.append("")
            for col in cols:
                cell = r.cells[j]
                j += 1
                s = _num(cell.value, col.decimals)
                if s and cell.bold:
                    s = f"\\textbf{{{s}}}"
                c = _ci_text(cell, col, ci)
                if c:
                    s += ("" if ci == "pm" else " ") + "{\\scriptsize " + tex_escape(c) + "}"
                cells.append(s)
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines)


def render_latex(report: Report) -> str:
    head = [f"% Results for dataset {tex_escape(report.dataset)}, {tex_escape(_track(report))}; {_describe(report)}.",
            "% Rows labelled 'paper:' are numbers reported in the WS-MGMap paper (reference).",
            "% Needs \\usepackage{booktabs,amssymb}.", ""]
    foot = [f"% {report.left_out_text()}"] if report.left_out else []
    foot += [f"% Package versions of these runs: {v}" for v in report.versions]
    return "\n".join(head) + "\n\n".join(render_latex_table(t, report.ci)
                                        for t in report.tables) + "\n" + "".join(f + "\n" for f in foot)


def render_csv(report: Report) -> str:
    """Long format: one line per number, so scripts need no layout knowledge."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", "rule", "source", "row", "group", "metric", "value", "ci_lo", "ci_hi",
                "run_id", "best"])
    for t in report.tables:
        for r in t.rows:
            label = " / ".join(x for x in r.labels if x)
            for cell, (g, col) in zip(r.cells, t.columns):
                w.writerow([t.key, report.rule, "paper" if r.reference else "ours", label, g, col.metric,
                            _num(cell.value, 6), _num(cell.lo, 6), _num(cell.hi, 6),
                            "" if cell.run_id is None else cell.run_id, int(cell.bold)])
    return buf.getvalue()


def render_html(report: Report, figure_src: Mapping[str, str] | None = None) -> str:
    """A static page; figures embedded as base64 unless ``figure_src`` gives relative paths."""
    e = html.escape
    out = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\">",
           f"<title>Results: {e(report.dataset)}, {e(_track(report))}</title>",
           ("<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;"
            "margin-bottom:1.5em}td,th{padding:2px 8px;border-bottom:1px solid #ddd}"
            "td.n{text-align:right}tr.paper td{color:#666;font-style:italic}"
            ".ci{color:#888;font-size:80%}</style></head><body>"),
           f"<h1>Results: dataset {e(report.dataset)}, {e(_track(report))}</h1>",
           (f"<p>Latest finished val-unseen run per (agent, variant), and that model's runs on the other "
            f"splits; rates in %, TL/NE in m; "
            f"{e(_describe(report))}. Bold: best of our rows. Grey italic rows labelled "
            f"&quot;paper:&quot; are numbers reported in the WS-MGMap paper, for reference.</p>")]
    for t in report.tables:
        out.append(f"<h2>{e(t.title)}</h2>")
        if t.note:
            out.append(f"<p><em>{e(t.note)}</em></p>")
        out.append("<table>")
        if any(g for g, _ in t.groups):
            out.append("<tr>" + "".join("<th></th>" for _ in t.label_headers) + "".join(
                f"<th colspan=\"{len(cols)}\">{e(g)}</th>" for g, cols in t.groups) + "</tr>")
        out.append("<tr>" + "".join(f"<th>{e(h)}</th>" for h in t.label_headers)
                   + "".join(f"<th>{e(_header(c))}</th>" for _, c in t.columns) + "</tr>")
        for r in t.rows:
            tds = [f"<td>{e(x)}</td>" for x in r.labels]
            for cell, (_, col) in zip(r.cells, t.columns):
                s = e(_num(cell.value, col.decimals))
                if s and cell.bold:
                    s = f"<b>{s}</b>"
                c = _ci_text(cell, col, report.ci)
                if c:
                    s += f" <span class=\"ci\">{e(c)}</span>"
                tds.append(f"<td class=\"n\">{s}</td>")
            cls = " class=\"paper\"" if r.reference else ""
            out.append(f"<tr{cls}>" + "".join(tds) + "</tr>")
        out.append("</table>")
    if report.figures:
        out.append("<h2>Figures</h2>")
        for name, png in report.figures.items():
            src = (figure_src or {}).get(name) or \
                "data:image/png;base64," + base64.b64encode(png).decode("ascii")
            out.append(f"<figure><img alt=\"{e(name)}\" src=\"{e(src)}\">"
                       f"<figcaption>{e(name)}</figcaption></figure>")
    if report.left_out:
        out.append("<p>" + e(report.left_out_text()) + "</p>")
    if report.versions:
        out.append("<p>Package versions of these runs: " + e("; ".join(report.versions)) + "</p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def render(report: Report, fmt: str, figure_src: Mapping[str, str] | None = None) -> str:
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of: {', '.join(FORMATS)}")
    if fmt == "md":
        return render_md(report, figure_src)
    if fmt == "latex":
        return render_latex(report)
    if fmt == "csv":
        return render_csv(report)
    return render_html(report, figure_src)


def make_report(cfg: Any) -> Report:
    """Everything the CLI renders, from a composed `tables` config."""
    ci = str(cfg.ci)
    if ci not in ("pm", "interval", "none"):
        raise ValueError(f"ci must be pm, interval or none, got {ci!r}")
    only = None if cfg.tables in (None, "all") else (
        [str(cfg.tables)] if isinstance(cfg.tables, str) else [str(x) for x in cfg.tables])
    if only == []:   # an empty report would look like a store without runs
        raise ValueError(f"tables=[] selects no table; pass tables=all, or one or a list of: {', '.join(TABLE_KEYS)}")
    results = Results(cfg.results_store, str(cfg.dataset.name), rule=str(cfg.rule),
                      resamples=int(cfg.bootstrap.resamples),
                      seed=int(cfg.bootstrap.seed), level=float(cfg.bootstrap.level),
                      full_split_only=bool(cfg.full_split_only))
    want_figs = str(cfg.format) == "html" or cfg.plots_dir is not None
    tables, figs = build_tables(results, data_dir=cfg.data_dir,
                                splits=[str(s) for s in cfg.breakdown_splits],
                                length_edges=[float(x) for x in cfg.length_bins],
                                length_key=str(cfg.length_key), figures=want_figs, only=only,
                                comparison_split=str(cfg.comparison_split))
    return Report(str(cfg.dataset.name), str(cfg.rule), tables, figs, ci, int(cfg.bootstrap.resamples),
                  float(cfg.bootstrap.level), results.versions(), results.left_out())


def check_output(key: str, value: Any, *, folder: bool = False) -> None:
    """Refuse an output path of the wrong kind (a folder where a file goes, a file where a folder
    goes) before anything is computed or written, in one line naming the key: the OS error would
    name only the path, or a file inside it, and come after other outputs were written."""
    if value is None:
        return
    path = Path(str(value))
    if folder and path.exists() and not path.is_dir():
        raise RunError(f"{key}={path}: not a folder; expected a folder (or a path that does not exist yet)")
    if not folder and path.is_dir():
        raise RunError(f"{key}={path}: a folder; expected a file path")


def write_output(key: str, value: Any, data: bytes | str, name: str | None = None) -> None:
    """Write the file given as ``key`` (or ``name`` in the folder given as ``key``); a failure is
    one line naming the key, so that the user knows which argument to change."""
    path = Path(str(value)) / name if name else Path(str(value))
    try:
        atomic_write(path, data)
    except OSError as e:
        raise RunError(f"{key}={value}: cannot write {name + ' there' if name else 'there'} "
                       f"({e.strerror or e})") from None


def run(cfg: Any) -> str:
    """Render per ``cfg``; writes ``out`` and PNGs when asked; returns the text."""
    fmt = str(cfg.format)
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of: {', '.join(FORMATS)}")
    check_output("out", cfg.out)
    check_output("plots_dir", cfg.plots_dir, folder=True)
    report = make_report(cfg)
    figure_src = None
    if cfg.plots_dir is not None:
        pdir = Path(str(cfg.plots_dir))
        for name, png in report.figures.items():
            write_output("plots_dir", cfg.plots_dir, png, name)
        if cfg.out is not None:
            base = Path(str(cfg.out)).resolve().parent
            figure_src = {n: Path(os.path.relpath((pdir / n).resolve(), base)).as_posix()
                          for n in report.figures}
    elif fmt != "html":
        report.figures = {}
    text = render(report, fmt, figure_src)
    if cfg.out is not None:
        write_output("out", cfg.out, text.encode("utf-8"))
    return text


def check_store(key: str, value: Any) -> None:
    """A command that reads the store refuses one that is not there (or is an empty file) in one
    line saying how to fill it: empty tables would look like results, and opening an empty file
    as a store would write into it."""
    path = Path(str(value))
    if path.is_dir():
        raise RunError(f"{key}={path}: a folder; expected a results store file (SQLite)")
    if not path.is_file() or path.stat().st_size == 0:
        raise RunError(f"{key}={path}: {'an empty file' if path.exists() else 'no such file'}; a results store is "
                       f"filled by python -m suite.run agent=NAME split=SPLIT {key}={path}, or by "
                       f"python -m leaderboard.archive {key}={path} (the released runs)")


def _names_in(v: Any, names: Sequence[str]) -> bool:
    """A list (not one string) whose items are all among ``names``."""
    return isinstance(v, Sequence) and not isinstance(v, str) and all(x in names for x in v)


def _increasing_numbers(v: Any) -> bool:
    """A list of finite numbers, each above the one before (length_bins' inner edges)."""
    if isinstance(v, str) or not isinstance(v, Sequence):
        return False
    xs = list(v)
    return (all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in xs)
            and all(a < b for a, b in zip(xs, xs[1:])))


def main() -> None:
    from core.config import BOOLEAN, INTEGER, Rule, at_least, check_args, hydra_main, one_of
    from suite.build import EVAL_SPLITS, SPLITS

    @hydra_main("tables")
    def _main(cfg: Any) -> None:
        check_args(cfg, {"rule": one_of(*RULES), "format": one_of(*FORMATS), "ci": one_of("pm", "interval", "none"),
                         "bootstrap.resamples": at_least(1), "bootstrap.seed": INTEGER,
                         "bootstrap.level": Rule("a number in (0, 1)", lambda v: isinstance(v, float) and 0 < v < 1),
                         "full_split_only": BOOLEAN,
                         "breakdown_splits": Rule(f"a list of splits among {', '.join(SPLITS)}",
                                                  lambda v: _names_in(v, SPLITS)),
                         "length_bins": Rule("a list of increasing numbers (inner bin edges in metres), "
                                             "e.g. [5,10,15,20]", _increasing_numbers),
                         "length_key": one_of("geodesic_distance", "path_length"),
                         "comparison_split": one_of(*EVAL_SPLITS)})
        check_store("results_store", cfg.results_store)
        try:
            text = run(cfg)
        except (ValueError, KeyError, OSError) as e:
            raise SystemExit(f"error: {e}") from None
        if cfg.out is None:
            sys.stdout.write(text)
        else:
            print(f"wrote {cfg.out} ({cfg.format})", file=sys.stderr)

    _main()


if __name__ == "__main__":
    main()
