"""Statistics over seeds: mean, spread, bootstrap intervals, IQM, probability of improvement.

Small pure functions in the manner of rliable. Scores have a leading seed axis; every
bootstrap uses a fixed random state, so intervals are reproducible.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import stats

BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 2015
"""Fixed so that every interval in the report is the same on every rebuild."""


@dataclasses.dataclass(frozen=True)
class Summary:
    """Mean, sample standard deviation, 95% bootstrap CI of the mean, IQM, and the values."""

    mean: float
    std: float
    ci_low: float
    ci_high: float
    iqm: float
    values: tuple[float, ...]

    def to_dict(self) -> dict:
        return {"mean": self.mean, "std": self.std, "ci95": [self.ci_low, self.ci_high], "iqm": self.iqm,
                "n": len(self.values), "values": list(self.values)}


def interquartile_mean(scores: np.ndarray, axis: int = 0) -> np.ndarray:
    """Mean of the middle 50% of ``scores`` along ``axis`` (25% trimmed from each end)."""
    return stats.trim_mean(scores, 0.25, axis=axis)


def bootstrap_mean_ci(scores: np.ndarray, *, confidence: float = 0.95, axis: int = 0,
                      resamples: int = BOOTSTRAP_RESAMPLES,
                      seed: int = BOOTSTRAP_SEED) -> tuple[np.ndarray, np.ndarray]:
    """Percentile-bootstrap CI of the mean over ``axis`` (the seeds); (low, high) shaped as the mean.

    With a single seed, or all seeds equal, the interval collapses to the mean.
    """
    scores = np.asarray(scores, dtype=np.float64)
    mean = scores.mean(axis=axis)
    if scores.shape[axis] < 2:
        return mean, mean
    result = stats.bootstrap((scores,), np.mean, axis=axis, confidence_level=confidence, n_resamples=resamples,
                             method="percentile", vectorized=True, random_state=np.random.default_rng(seed))
    low, high = result.confidence_interval
    # a constant column has a degenerate bootstrap distribution: its CI is the value itself
    return np.where(np.isnan(low), mean, low), np.where(np.isnan(high), mean, high)


def summarize(scores) -> Summary:
    """The :class:`Summary` of per-seed scores (S,)."""
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim != 1 or len(scores) == 0:
        raise ValueError(f"summarize takes a non-empty 1-D array of per-seed scores, got shape {scores.shape}")
    low, high = bootstrap_mean_ci(scores)
    std = float(scores.std(ddof=1)) if len(scores) > 1 else 0.0
    return Summary(mean=float(scores.mean()), std=std, ci_low=float(low), ci_high=float(high),
                   iqm=float(interquartile_mean(scores)), values=tuple(float(v) for v in scores))


def probability_of_improvement(x, y) -> float:
    """P(X > Y) + ½ P(X = Y) for a random seed of X against a random seed of Y.

    The Mann-Whitney statistic divided by |x|·|y| (Agarwal et al. 2021, rliable).
    """
    x, y = np.asarray(x, dtype=np.float64)[:, None], np.asarray(y, dtype=np.float64)[None, :]
    return float(((x > y) + 0.5 * (x == y)).mean())
