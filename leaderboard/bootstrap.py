"""Bootstrap confidence intervals for per-episode means.

Our splits hold tens to hundreds of episodes, so a difference of a few SR points between two
agents can be noise. Each table number can therefore carry a percentile bootstrap interval:
resample the run's episodes with replacement, recompute the mean, take the 2.5th and 97.5th
percentiles. The generator is seeded, so the interval (and every table that prints it) is
reproducible from the results store alone.

Episodes are not independent: an R2R path carries three instructions, and an agent that reaches
(or misses) the goal on one mostly does on all three (79-87% of r2r_mini's val_unseen paths for
the released agents, against 55-67% for independent outcomes). Resampling episodes one by one
then treats a path's correlated outcomes as independent and gives too narrow an interval. With ``groups`` (the episodes' paths) whole groups are
resampled instead: a cluster bootstrap, the mean of each resample the sum over its groups over
their episode count.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["DEFAULT_RESAMPLES", "DEFAULT_SEED", "Interval", "bootstrap_mean", "merge_paths", "paired_difference",
           "path_labels"]

DEFAULT_RESAMPLES = 1000
DEFAULT_SEED = 0


@dataclass(frozen=True)
class Interval:
    """A mean with its bootstrap interval; ``lo``/``hi`` are ``None`` when not computable."""

    mean: float
    lo: float | None
    hi: float | None
    n: int

    @property
    def half_width(self) -> float | None:
        """Half the interval width: what "mean +-x" prints (the interval may be asymmetric)."""
        if self.lo is None or self.hi is None:
            return None
        return (self.hi - self.lo) / 2

    def text(self, decimals: int = 1) -> str:
        """'mean [lo, hi]' (just the mean where no interval is computable), as the reports print it."""
        m = f"{self.mean:.{decimals}f}"
        return m if self.lo is None or self.hi is None else f"{m} [{self.lo:.{decimals}f}, {self.hi:.{decimals}f}]"

    def scaled(self, factor: float) -> Interval:
        """The same interval in other units (fractions -> percent)."""
        s = lambda v: None if v is None else v * factor
        return Interval(self.mean * factor, s(self.lo), s(self.hi), self.n)


def _path_id(t: object) -> int | None:
    """A recorded trajectory id, or None where there is none (missing, NaN, pandas' NA, or the
    -1 an episode file without ids is read with)."""
    try:
        v = float(t)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return None if math.isnan(v) or v < 0 else int(v)


def path_labels(episode_ids: Sequence[object], trajectory_ids: Sequence[object] | None) -> list[Hashable]:
    """The group of each episode for :func:`bootstrap_mean`: its path (``trajectory_id``, which
    every run records per episode) or, where a run did not record it, the episode alone."""
    if trajectory_ids is None:
        trajectory_ids = [None] * len(episode_ids)
    ids = [_path_id(t) for t in trajectory_ids]
    return [("episode", str(e)) if t is None else ("path", t) for e, t in zip(episode_ids, ids)]


def merge_paths(a: Mapping[str, Hashable], b: Mapping[str, Hashable]) -> dict[str, Hashable]:
    """The paths of two runs' episodes for :func:`paired_difference`: an episode's path from
    whichever run recorded it (one run from before paths were recorded must not make the pair
    fall back to the narrower episode bootstrap). Two runs that give one episode two paths ran
    on different splits, and pairing them would be wrong."""
    out = dict(b)
    for e, g in a.items():
        if isinstance(g, tuple) and g[0] == "path":
            other = out.get(e)
            if isinstance(other, tuple) and other[0] == "path" and other != g:
                raise ValueError(f"episode {e!r} is on path {g[1]} in one run and {other[1]} in the other")
            out[e] = g
        else:
            out.setdefault(e, g)
    return out


def bootstrap_mean(values: Sequence[float] | np.ndarray, *, groups: Sequence[Hashable] | None = None,
                   resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED,
                   level: float = 0.95) -> Interval:
    """Mean of ``values`` with a percentile bootstrap interval at ``level``.

    ``groups`` (one label per value, e.g. the episode's path) resamples whole groups rather than
    single values; ``None`` makes each value its own group. No interval is given for fewer than
    two groups (nothing to resample) or when a value is not finite (an unreachable goal makes NE
    infinite, and an interval around an infinite mean means nothing); the mean is still
    returned so the table shows it.
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    if groups is not None and len(groups) != x.size:
        raise ValueError(f"bootstrap_mean: {len(groups)} group labels for {x.size} values")
    if x.size == 0:
        return Interval(math.nan, None, None, 0)
    mean = float(x.mean())
    if groups is None:
        sums, counts = x, None
    else:
        index: dict[Hashable, int] = {}
        codes = np.array([index.setdefault(g, len(index)) for g in groups], dtype=np.int64)
        sums, counts = np.bincount(codes, weights=x), np.bincount(codes).astype(np.float64)
    if sums.size < 2 or resamples < 1 or not np.all(np.isfinite(x)):
        return Interval(mean, None, None, int(x.size))
    if not 0 < level < 1:
        raise ValueError(f"bootstrap_mean: level must be in (0, 1), got {level}")
    rng = np.random.default_rng(seed)
    # Chunked so a large split never allocates resamples x n indices at once.
    means = np.empty(resamples, dtype=np.float64)
    chunk = max(1, 2_000_000 // sums.size)
    for start in range(0, resamples, chunk):
        k = min(chunk, resamples - start)
        idx = rng.integers(0, sums.size, size=(k, sums.size))
        means[start:start + k] = (sums[idx].mean(axis=1) if counts is None
                                  else sums[idx].sum(axis=1) / counts[idx].sum(axis=1))
    alpha = (1 - level) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return Interval(mean, float(lo), float(hi), int(x.size))


def paired_difference(a: Mapping[str, float], b: Mapping[str, float], *,
                      groups: Mapping[str, Hashable] | None = None, resamples: int = DEFAULT_RESAMPLES,
                      seed: int = DEFAULT_SEED, level: float = 0.95) -> Interval:
    """Mean of b - a over the episodes both runs hold (keys: episode ids), with its bootstrap
    interval. Pairing removes the episodes' shared difficulty from the comparison, so it
    resolves differences two separate intervals cannot. ``groups`` (episode id -> its path)
    resamples whole paths; an episode it lacks is a group of its own. The episodes are taken in
    sorted id order, so every tool that pairs the same two runs prints the same interval."""
    shared = sorted(set(a) & set(b))
    labels = None if groups is None else [groups.get(e, ("episode", e)) for e in shared]
    return bootstrap_mean([float(b[e]) - float(a[e]) for e in shared], groups=labels,
                          resamples=resamples, seed=seed, level=level)
