"""Confidence intervals for evaluation metrics: percentile bootstrap over episodes (scipy.stats.bootstrap).

The paper reports single runs; ksaven reports a mean with its 95% interval, and the difference of two agents
on the same episodes with the interval of that difference (a paired bootstrap: episodes are resampled
together, so the episodes' difficulty cancels). Resampling is seeded: the same values give the same
interval.

Examples:
    >>> ci = mean_interval([1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0])
    >>> round(ci.mean, 3), ci.low < ci.mean < ci.high
    (0.625, True)
    >>> mean_interval([0.0] * 5)  # no spread, no interval
    Interval(mean=0.0, low=0.0, high=0.0)
    >>> paired_difference([1, 1, 0, 1], [0, 1, 0, 0]).mean
    0.5
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 10_000


class Interval(NamedTuple):
    mean: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.mean:.3f} [{self.low:.3f}, {self.high:.3f}]"


def _values(values: Sequence[float], name: str) -> np.ndarray:
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    if x.size == 0:
        raise ValueError(f"{name}: no values to bootstrap")
    if not np.isfinite(x).all():
        raise ValueError(f"{name}: values must be finite")
    return x


def mean_interval(values: Sequence[float], confidence: float = CONFIDENCE, *, resamples: int = RESAMPLES,
                  seed: int = 0) -> Interval:  # fmt: skip
    """The mean of ``values`` with its percentile-bootstrap ``confidence`` interval."""
    x = _values(values, "mean_interval")
    mean = float(x.mean())
    if np.ptp(x) == 0:
        return Interval(mean, mean, mean)
    result = stats.bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=resamples, method="percentile",
                             vectorized=True, rng=np.random.default_rng(seed))  # fmt: skip
    ci = result.confidence_interval
    return Interval(mean, float(ci.low), float(ci.high))


def paired_difference(a: Sequence[float], b: Sequence[float], confidence: float = CONFIDENCE, *,
                      resamples: int = RESAMPLES, seed: int = 0) -> Interval:  # fmt: skip
    """mean(a - b) over paired values (two agents on the same episodes, in the same order), with its interval."""
    x, y = _values(a, "paired_difference"), _values(b, "paired_difference")
    if x.shape != y.shape:
        raise ValueError(f"paired_difference: {x.size} and {y.size} values; pair the same episodes")
    return mean_interval(x - y, confidence, resamples=resamples, seed=seed)
