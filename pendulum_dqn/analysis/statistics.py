"""Statistics over seeds: mean, spread, t and bootstrap intervals, IQM, probability of improvement,
performance profiles.

Small pure functions in the manner of rliable (Agarwal et al. 2021, "Deep RL at the edge
of the statistical precipice"). Scores have a leading seed axis; every bootstrap uses a
fixed random state, so intervals are reproducible.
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
    """Mean, sample standard deviation, 95% t-interval of the mean, IQM with its 95% bootstrap
    interval, and the values."""

    mean: float
    std: float
    ci_low: float
    ci_high: float
    iqm: float
    iqm_low: float
    iqm_high: float
    values: tuple[float, ...]

    def to_dict(self) -> dict:
        return {"mean": self.mean, "std": self.std, "ci95": [self.ci_low, self.ci_high], "iqm": self.iqm,
                "iqm_ci95": [self.iqm_low, self.iqm_high], "n": len(self.values), "values": list(self.values)}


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
    mean = float(scores.mean())
    low, high = t_interval(scores) if len(scores) > 1 else (mean, mean)  # one value: a point, no interval
    iqm_low, iqm_high = bootstrap_ci(lambda draws: interquartile_mean(draws, axis=-1), scores)
    std = float(scores.std(ddof=1)) if len(scores) > 1 else 0.0
    return Summary(mean=mean, std=std, ci_low=low, ci_high=high, iqm=float(interquartile_mean(scores)),
                   iqm_low=iqm_low, iqm_high=iqm_high, values=tuple(float(v) for v in scores))


def probability_of_improvement(x, y) -> float:
    """P(X > Y) + ½ P(X = Y) for a random seed of X against a random seed of Y.

    The Mann-Whitney statistic divided by |x|·|y| (Agarwal et al. 2021, rliable).
    """
    return float(probabilities_of_improvement(np.asarray(x)[None], np.asarray(y)[None])[0])


def probabilities_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:func:`probability_of_improvement` of each row pair: x (B, Sx), y (B, Sy) → (B,)."""
    x, y = np.asarray(x, dtype=np.float64)[:, :, None], np.asarray(y, dtype=np.float64)[:, None, :]
    return ((x > y) + 0.5 * (x == y)).mean((1, 2))


def t_interval(values, confidence: float = 0.95) -> tuple[float, float]:
    """Student-t interval of the mean of ``values`` (S,): mean ± t_{(1+c)/2, S-1}·s/√S.

    The interval the claims are decided by (analysis.verdicts): unlike a percentile
    bootstrap it keeps its coverage at 10 to 30 seeds, and its power has a closed form
    (analysis.verdicts). A single value gives an infinite interval: one seed decides nothing.
    """
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or len(values) == 0:
        raise ValueError(f"t_interval takes a non-empty 1-D array, got shape {values.shape}")
    low, high = t_intervals(values, confidence)
    return float(low), float(high)


def t_intervals(values: np.ndarray, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """:func:`t_interval` of every row: values (..., S) → low, high (...)."""
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[-1]
    mean = values.mean(-1)
    if n < 2:
        return np.full_like(mean, -np.inf), np.full_like(mean, np.inf)
    half = stats.t.ppf((1 + confidence) / 2, n - 1) * values.std(-1, ddof=1) / np.sqrt(n)
    return mean - half, mean + half


def resample(values, *, resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED) -> np.ndarray:
    """Bootstrap resamples of per-seed ``values`` (S,), drawn with replacement; (resamples, S)."""
    values = np.asarray(values, dtype=np.float64)
    return values[np.random.default_rng(seed).integers(0, len(values), (resamples, len(values)))]


def bootstrap_ci(statistic, *samples, confidence: float = 0.95, resamples: int = BOOTSTRAP_RESAMPLES,
                 seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """Percentile-bootstrap CI of ``statistic(*samples)``, each sample (S_i,) resampled within
    itself: the stratified bootstrap of rliable, one stratum per sample (variant).

    ``statistic`` takes arrays with a leading resample axis, (B, S_i) each, and returns (B,).
    """
    samples = [np.asarray(s, dtype=np.float64) for s in samples]
    if min(len(s) for s in samples) < 2:
        value = float(statistic(*(s[None] for s in samples))[0])
        return value, value
    rng = np.random.default_rng(seed)  # one generator: the strata's draws are independent
    draws = [s[rng.integers(0, len(s), (resamples, len(s)))] for s in samples]  # (B, S_i) each
    low, high = np.quantile(statistic(*draws), [(1 - confidence) / 2, (1 + confidence) / 2])
    return float(low), float(high)


def performance_profile(scores, thresholds) -> np.ndarray:
    """Fraction of runs whose score exceeds each threshold τ; scores (..., S), thresholds (K,) → (..., K)."""
    scores = np.asarray(scores, dtype=np.float64)
    return (scores[..., None, :] > np.asarray(thresholds, dtype=np.float64)[:, None]).mean(-1)
