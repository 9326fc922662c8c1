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

Several seeds (training seeds, or seeds of the agents' sampled actions) are aggregated by
:func:`mean_interval_over_seeds`: the mean over seeds of each seed's mean, with a two-level bootstrap
interval that resamples seeds and episodes; :func:`paired_difference_over_seeds` is its paired comparison.

    >>> ci = mean_interval_over_seeds([[0.0] * 4, [1.0] * 4])  # one seed always fails, the other always succeeds
    >>> ci.mean, ci.low, ci.high
    (0.5, 0.0, 1.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 10_000
_CHUNK = 1_000_000  # resampled values held at once by the two-level bootstrap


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


def mean_interval(
    values: Sequence[float], confidence: float = CONFIDENCE, *, resamples: int = RESAMPLES, seed: int = 0
) -> Interval:
    """The mean of ``values`` with its percentile-bootstrap ``confidence`` interval."""
    x = _values(values, "mean_interval")
    mean = float(x.mean())
    if np.ptp(x) == 0:
        return Interval(mean, mean, mean)
    result = stats.bootstrap(
        (x,),
        np.mean,
        confidence_level=confidence,
        n_resamples=resamples,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    ci = result.confidence_interval
    return Interval(mean, float(ci.low), float(ci.high))


def paired_difference(
    a: Sequence[float], b: Sequence[float], confidence: float = CONFIDENCE, *, resamples: int = RESAMPLES, seed: int = 0
) -> Interval:
    """mean(a - b) over paired values (two agents on the same episodes, in the same order), with its interval."""
    x, y = _values(a, "paired_difference"), _values(b, "paired_difference")
    if x.shape != y.shape:
        raise ValueError(f"paired_difference: {x.size} and {y.size} values; pair the same episodes")
    return mean_interval(x - y, confidence, resamples=resamples, seed=seed)


# Several seeds: a two-level bootstrap.
#
# Why two levels: a seed's mean over N episodes varies with the episodes drawn (the interval of one run) and
# with the seed (another training run, other sampled actions). The paper-style evaluation has 2-5 seeds; an
# interval over the seed means alone ignores the episodes, and with so few seeds says next to nothing (with
# 2 seeds a bootstrap of their means spans [min, max]). Resampling both keeps the episodes' share of the
# uncertainty, which dominates when seeds agree, and widens the interval when they do not. It is mildly
# conservative: each level's resampling adds a little of the other level's variance (Davison and Hinkley 1997,
# section 3.8, for nested data; Owen 2007, "The pigeonhole bootstrap", for crossed data). With few seeds the
# seed level is coarse (2 seeds: 3 distinct seed draws), so read it as a check of seed-to-seed spread.
#
# How the episodes are resampled depends on the design. When every seed ran the same episodes (the usual case:
# one episode set, several agent seeds), seeds and episodes are crossed: one resample of the episodes is shared
# by every seed (and by both agents of a paired comparison), so an episode's difficulty stays common to the
# seeds that ran it, as in Owen's pigeonhole bootstrap. When the seeds ran different episodes (other episode
# sets), episodes are nested in seeds: each drawn seed resamples its own episodes.


def _per_seed(values: Sequence[Sequence[float]], name: str) -> list[np.ndarray]:
    if not len(values) or any(np.ndim(v) == 0 for v in values):
        raise ValueError(f"{name}: expected one sequence of values per seed")
    return [_values(v, f"{name}, seed {k}") for k, v in enumerate(values)]


def _counts(rng: np.random.Generator, n: int, rows: int) -> np.ndarray:
    """float64 [rows, n]: how often each of n items is drawn by each of ``rows`` resamples of size n."""
    drawn = rng.integers(0, n, (rows, n)) + n * np.arange(rows)[:, None]
    return np.bincount(drawn.ravel(), minlength=rows * n).reshape(rows, n).astype(np.float64)


def _rows(n: int) -> int:
    return max(1, _CHUNK // n)


def _crossed(groups: list[tuple[np.ndarray, float]], resamples: int, rng: np.random.Generator) -> np.ndarray:
    """sum of ``sign * mean`` over ``(matrix [seeds, episodes], sign)`` groups, per resample: the seeds of
    each group resampled on their own, one resample of the episodes shared by every group."""
    n = groups[0][0].shape[1]
    out = np.zeros(resamples)
    for start in range(0, resamples, _rows(n)):
        rows = min(_rows(n), resamples - start)
        episodes = _counts(rng, n, rows)  # shared: the same episodes for every seed and every group
        for x, sign in groups:
            seeds = _counts(rng, x.shape[0], rows)
            out[start : start + rows] += sign * (seeds * (episodes @ x.T)).sum(1) / (n * x.shape[0])
    return out


def _nested(groups: list[np.ndarray], resamples: int, rng: np.random.Generator) -> np.ndarray:
    """mean over resampled seeds of each drawn seed's mean over its own resampled episodes, per resample."""
    picks = rng.integers(0, len(groups), (resamples, len(groups)))
    means = np.empty(picks.shape)
    for k, x in enumerate(groups):
        slots = picks == k
        drawn = np.empty(int(slots.sum()))
        for start in range(0, drawn.size, _rows(x.size)):  # an independent episode resample per drawn slot
            rows = min(_rows(x.size), drawn.size - start)
            drawn[start : start + rows] = _counts(rng, x.size, rows) @ x / x.size
        means[slots] = drawn
    return means.mean(1)


def _percentiles(mean: float, draws: np.ndarray, confidence: float) -> Interval:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    low, high = np.percentile(draws, [50 * (1 - confidence), 50 * (1 + confidence)])
    return Interval(mean, float(low), float(high))


def mean_interval_over_seeds(
    values: Sequence[Sequence[float]],
    confidence: float = CONFIDENCE,
    *,
    same_episodes: bool = False,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> Interval:
    """The mean over seeds of each seed's mean, with its two-level percentile-bootstrap interval.

    Args:
        values: one sequence per seed (a seed's per-episode values); seeds weigh the same whatever their
            number of episodes.
        same_episodes: every seed ran the same episodes, in the same order (crossed: the episode resample is
            shared by the seeds); else each seed's episodes are resampled on their own (nested). See the
            comment above this function for why both levels are resampled.

    One seed gives :func:`mean_interval` of its values, exactly.
    """
    xs = _per_seed(values, "mean_interval_over_seeds")
    if len(xs) == 1:
        return mean_interval(xs[0], confidence, resamples=resamples, seed=seed)
    mean = float(np.mean([x.mean() for x in xs]))
    if all(np.ptp(x) == 0 and x[0] == xs[0][0] for x in xs):
        return Interval(mean, mean, mean)
    rng = np.random.default_rng(seed)
    if same_episodes:
        if len({x.size for x in xs}) != 1:
            sizes = [x.size for x in xs]
            raise ValueError(f"mean_interval_over_seeds: same_episodes, but the seeds hold {sizes} values")
        draws = _crossed([(np.stack(xs), 1.0)], resamples, rng)
    else:
        draws = _nested(xs, resamples, rng)
    return _percentiles(mean, draws, confidence)


def paired_difference_over_seeds(
    a: Sequence[Sequence[float]],
    b: Sequence[Sequence[float]],
    confidence: float = CONFIDENCE,
    *,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> Interval:
    """The difference of two agents' means over their seeds on the same episodes, with its interval.

    ``a`` and ``b`` hold one sequence per seed of each agent (the agents may have different numbers of seeds),
    every sequence over the same episodes in the same order. Each resample draws the episodes once for both
    agents (paired: the episodes' difficulty cancels) and each agent's seeds on their own (seed k of one agent
    has nothing to do with seed k of the other). One seed each gives :func:`paired_difference`, exactly.
    """
    xa, xb = _per_seed(a, "paired_difference_over_seeds"), _per_seed(b, "paired_difference_over_seeds")
    sizes = {x.size for x in xa + xb}
    if len(sizes) != 1:
        raise ValueError(f"paired_difference_over_seeds: {sorted(sizes)} values per seed; pair the same episodes")
    if len(xa) == len(xb) == 1:
        return paired_difference(xa[0], xb[0], confidence, resamples=resamples, seed=seed)
    ma, mb = np.stack(xa), np.stack(xb)
    mean = float(ma.mean(1).mean() - mb.mean(1).mean())
    if np.ptp(ma) == 0 and np.ptp(mb) == 0:
        return Interval(mean, mean, mean)
    draws = _crossed([(ma, 1.0), (mb, -1.0)], resamples, np.random.default_rng(seed))
    return _percentiles(mean, draws, confidence)
