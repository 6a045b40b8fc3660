"""Breakdowns of per-episode results and their figures (matplotlib, Agg, PNG).

Aggregate SR hides *where* an agent fails. Three breakdowns answer the questions the paper's
analysis raises: does the agent handle instructions whose landmark is only identified by an
attribute ("the red chair" beside a blue one: ``attribute_needed``)? how does it degrade with
path length? is one house dragging the mean down (``scene_id``)?

Each breakdown is computed from the per-episode rows of the results store (plus episode
lengths from the dataset files) into plain records, which :mod:`leaderboard.tables` prints
as tables and the ``figure_*`` functions draw. Figures go through ``FigureCanvasAgg``
directly (no pyplot, no global backend switch) and are saved without metadata, so the same
store gives byte-identical PNGs.
"""

from __future__ import annotations

import io
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from leaderboard.bootstrap import Interval, bootstrap_mean, path_labels

__all__ = [
    "Breakdown",
    "Series",
    "ambiguity_breakdown",
    "figure_ambiguity",
    "figure_houses",
    "figure_length",
    "house_breakdown",
    "length_bins",
    "length_breakdown",
]


@dataclass(frozen=True)
class Series:
    """The episodes of one run to break down: a display label, its split and its rows."""

    label: str
    split: str
    episodes: pd.DataFrame


@dataclass(frozen=True)
class Breakdown:
    """One cell group of a breakdown: a series, a bucket, its episode count and metrics."""

    label: str
    split: str
    bucket: str
    n: int
    metrics: Mapping[str, Interval]


def _metric(df: pd.DataFrame, name: str, resamples: int, seed: int) -> Interval:
    if name not in df.columns or len(df) == 0:
        return Interval(math.nan, None, None, 0)
    vals = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=np.float64)
    tids = df["trajectory_id"].tolist() if "trajectory_id" in df.columns else None
    groups = [g for g, v in zip(path_labels(df["episode_id"].tolist(), tids), vals) if not np.isnan(v)]
    vals = vals[~np.isnan(vals)]
    return bootstrap_mean(vals, groups=groups, resamples=resamples, seed=seed)


def _bucket(s: Series, bucket: str, df: pd.DataFrame, names: Sequence[str], resamples: int,
            seed: int) -> Breakdown:
    return Breakdown(s.label, s.split, bucket, len(df),
                     {m: _metric(df, m, resamples, seed) for m in names})


AMBIGUITY_BUCKETS = ("attribute needed", "no attribute needed")


def ambiguity_breakdown(series: Sequence[Series], *, resamples: int = 1000,
                        seed: int = 0) -> list[Breakdown]:
    """SR split by whether the instruction needs an attribute to pick its landmark.

    Episodes without the annotation (``attribute_needed`` missing or null) are left out of
    both buckets rather than guessed.
    """
    out = []
    for s in series:
        df = s.episodes
        flag = df["attribute_needed"] if "attribute_needed" in df.columns else pd.Series(
            [None] * len(df), index=df.index, dtype=object)
        known = flag.map(lambda v: isinstance(v, (bool, np.bool_)))
        for bucket, want in zip(AMBIGUITY_BUCKETS, (True, False)):
            sel = df[known & flag.map(lambda v, w=want: bool(v) == w if isinstance(
                v, (bool, np.bool_)) else False)]
            out.append(_bucket(s, bucket, sel, ("SR", "SPL"), resamples, seed))
    return out


def length_bins(edges: Sequence[float]) -> list[tuple[float, float, str]]:
    """Open-ended bins from sorted inner edges: [5, 10] -> (<5), [5, 10), (10+)."""
    e = [float(x) for x in edges]
    if any(b <= a for a, b in itertools.pairwise(e)):
        raise ValueError(f"length_bins: edges must increase strictly, got {list(edges)}")
    fmt = lambda v: f"{v:g}"
    if not e:
        return [(-math.inf, math.inf, "all")]
    bins = [(-math.inf, e[0], f"<{fmt(e[0])} m")]
    bins += [(a, b, f"{fmt(a)}-{fmt(b)} m") for a, b in itertools.pairwise(e)]
    bins.append((e[-1], math.inf, f"{fmt(e[-1])}+ m"))
    return bins


def length_breakdown(series: Sequence[Series], lengths: Mapping[str, Mapping[str, float]],
                     edges: Sequence[float], *, resamples: int = 1000,
                     seed: int = 0) -> list[Breakdown]:
    """SR and SPL per path-length bin; ``lengths[split][episode_id]`` gives metres.

    An episode's own ``geodesic_distance`` column wins over ``lengths`` (a store written by
    a future runner that records it needs no dataset files). Episodes with no known length
    are left out.
    """
    bins = length_bins(edges)
    out = []
    for s in series:
        df = s.episodes
        table = lengths.get(s.split, {})
        if "geodesic_distance" in df.columns:
            ln = pd.to_numeric(df["geodesic_distance"], errors="coerce")
        else:
            ln = df["episode_id"].map(lambda e, t=table: t.get(str(e), math.nan)).astype(float)
        for lo, hi, name in bins:
            sel = df[(ln >= lo) & (ln < hi)]
            out.append(_bucket(s, name, sel, ("SR", "SPL"), resamples, seed))
    return out


def house_breakdown(series: Sequence[Series], *, resamples: int = 1000,
                    seed: int = 0) -> list[Breakdown]:
    """SR, SPL and NE per house (``scene_id``), houses in name order."""
    out = []
    for s in series:
        df = s.episodes
        if "scene_id" not in df.columns:
            continue
        for house in sorted({str(h) for h in df["scene_id"].dropna()}):
            sel = df[df["scene_id"].astype(str) == house]
            out.append(_bucket(s, house, sel, ("SR", "SPL", "NE"), resamples, seed))
    return out


# -- figures ---------------------------------------------------------------------------------

def _figure(width: float, height: float, ncols: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    return fig, axes


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def _series_names(records: Sequence[Breakdown]) -> list[str]:
    names: list[str] = []
    for r in records:
        key = f"{r.label} [{r.split}]"
        if key not in names:
            names.append(key)
    return names


def _bars(ax, records: Sequence[Breakdown], buckets: Sequence[str], metric: str,
          title: str) -> None:
    """Grouped bars: one group per series, one bar per bucket, 95% interval whiskers."""
    names = _series_names(records)
    index = {(f"{r.label} [{r.split}]", r.bucket): r for r in records}
    width = 0.8 / max(1, len(buckets))
    x = np.arange(len(names))
    for k, bucket in enumerate(buckets):
        vals, err = [], [[], []]
        for name in names:
            r = index.get((name, bucket))
            iv = r.metrics.get(metric) if r is not None else None
            v = iv.mean * 100 if iv is not None and np.isfinite(iv.mean) else np.nan
            vals.append(v)
            lo = iv.lo * 100 if iv is not None and iv.lo is not None else v
            hi = iv.hi * 100 if iv is not None and iv.hi is not None else v
            err[0].append(max(0.0, v - lo) if np.isfinite(v) else 0.0)
            err[1].append(max(0.0, hi - v) if np.isfinite(v) else 0.0)
        ax.bar(x + (k - (len(buckets) - 1) / 2) * width, vals, width, yerr=err, capsize=3,
               label=bucket)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel(f"{metric} (%)")
    ax.set_ylim(0, 105)
    ax.set_title(title)
    if buckets:
        ax.legend(fontsize=8)


def _empty(ax, title: str) -> None:
    ax.set_title(title)
    ax.text(0.5, 0.5, "no runs in the results store", ha="center", va="center",
            transform=ax.transAxes)
    ax.set_xticks([])
    ax.set_yticks([])


def figure_ambiguity(records: Sequence[Breakdown]) -> bytes:
    """PNG: SR with and without an attribute-disambiguated landmark, per run."""
    fig, (ax,) = _figure(max(5.0, 1.2 * len(_series_names(records)) + 2), 4)
    title = "SR by instruction ambiguity"
    if records:
        _bars(ax, records, AMBIGUITY_BUCKETS, "SR", title)
    else:
        _empty(ax, title)
    return _png(fig)


def figure_length(records: Sequence[Breakdown], bin_names: Sequence[str]) -> bytes:
    """PNG: SR and SPL per path-length bin, one line per run (bins with no episode skipped)."""
    fig, axes = _figure(10, 4, ncols=2)
    names = _series_names(records)
    index = {(f"{r.label} [{r.split}]", r.bucket): r for r in records}
    for ax, metric in zip(axes, ("SR", "SPL")):
        title = f"{metric} by path length"
        if not records:
            _empty(ax, title)
            continue
        for name in names:
            ys = []
            for b in bin_names:
                r = index.get((name, b))
                ok = r is not None and r.n > 0 and np.isfinite(r.metrics[metric].mean)
                ys.append(r.metrics[metric].mean * 100 if ok else np.nan)
            ax.plot(range(len(bin_names)), ys, marker="o", label=name)
        ax.set_xticks(range(len(bin_names)))
        ax.set_xticklabels(bin_names, fontsize=8)
        ax.set_xlabel("geodesic start-goal distance")
        ax.set_ylabel(f"{metric} (%)")
        ax.set_ylim(-2, 105)
        ax.set_title(title)
        ax.legend(fontsize=7)
    return _png(fig)


def figure_houses(records: Sequence[Breakdown]) -> bytes:
    """PNG: SR per house, one panel per split, one bar per run."""
    splits = sorted({r.split for r in records})
    fig, axes = _figure(max(6.0, 5.0 * len(splits)), 4, ncols=max(1, len(splits)))
    if not records:
        _empty(axes[0], "SR per house")
        return _png(fig)
    for ax, split in zip(axes, splits):
        recs = [r for r in records if r.split == split]
        houses = sorted({r.bucket for r in recs})
        labels = []
        for r in recs:
            if r.label not in labels:
                labels.append(r.label)
        index = {(r.label, r.bucket): r for r in recs}
        width = 0.8 / max(1, len(labels))
        x = np.arange(len(houses))
        for k, lab in enumerate(labels):
            vals = []
            for h in houses:
                r = index.get((lab, h))
                vals.append(r.metrics["SR"].mean * 100 if r is not None and r.n else np.nan)
            ax.bar(x + (k - (len(labels) - 1) / 2) * width, vals, width, label=lab)
        ax.set_xticks(x)
        ax.set_xticklabels(houses, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel("SR (%)")
        ax.set_ylim(0, 105)
        ax.set_title(f"SR per house ({split})")
        ax.legend(fontsize=7)
    return _png(fig)
