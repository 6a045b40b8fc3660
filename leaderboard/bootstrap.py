"""Bootstrap confidence intervals for per-episode means.

Our splits hold tens to hundreds of episodes, so a difference of a few SR points between two
agents can be noise. Each table number can therefore carry a percentile bootstrap interval:
resample the run's episodes with replacement, recompute the mean, take the 2.5th and 97.5th
percentiles. The generator is seeded, so the interval (and every table that prints it) is
reproducible from the results store alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["DEFAULT_RESAMPLES", "DEFAULT_SEED", "Interval", "bootstrap_mean", "paired_difference"]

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


def bootstrap_mean(values: Sequence[float] | np.ndarray, *, resamples: int = DEFAULT_RESAMPLES,
                   seed: int = DEFAULT_SEED, level: float = 0.95) -> Interval:
    """Mean of ``values`` with a percentile bootstrap interval at ``level``.

    No interval is given for fewer than two values (nothing to resample) or when a value is
    not finite (an unreachable goal makes NE infinite, and an interval around an infinite
    mean means nothing); the mean is still returned so the table shows it.
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    if x.size == 0:
        return Interval(math.nan, None, None, 0)
    mean = float(x.mean())
    if x.size < 2 or resamples < 1 or not np.all(np.isfinite(x)):
        return Interval(mean, None, None, int(x.size))
    if not 0 < level < 1:
        raise ValueError(f"bootstrap_mean: level must be in (0, 1), got {level}")
    rng = np.random.default_rng(seed)
    # Chunked so a large split never allocates resamples x n indices at once.
    means = np.empty(resamples, dtype=np.float64)
    chunk = max(1, 2_000_000 // x.size)
    for start in range(0, resamples, chunk):
        k = min(chunk, resamples - start)
        idx = rng.integers(0, x.size, size=(k, x.size))
        means[start:start + k] = x[idx].mean(axis=1)
    alpha = (1 - level) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return Interval(mean, float(lo), float(hi), int(x.size))


def paired_difference(a: Mapping[str, float], b: Mapping[str, float], *, resamples: int = DEFAULT_RESAMPLES,
                      seed: int = DEFAULT_SEED, level: float = 0.95) -> Interval:
    """Mean of b - a over the episodes both runs hold (keys: episode ids), with its bootstrap
    interval. Pairing removes the episodes' shared difficulty from the comparison, so it
    resolves differences two separate intervals cannot. The episodes are taken in sorted id
    order, so every tool that pairs the same two runs prints the same interval."""
    shared = sorted(set(a) & set(b))
    return bootstrap_mean([float(b[e]) - float(a[e]) for e in shared], resamples=resamples, seed=seed, level=level)
