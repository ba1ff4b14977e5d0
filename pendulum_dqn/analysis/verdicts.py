"""Pre-declared tests with three outcomes: holds, does not hold, inconclusive.

A claim is a hypothesis about the mean of per-seed values (a score, or a paired difference
of scores on common random numbers), decided by the 95% Student-t interval of that mean
(``analysis.statistics.t_interval``) under one of two rules, fixed before any number is seen:

- :class:`Equivalence` ("about x", "similar"): **holds** when the interval lies inside
  [x − δ, x + δ]; **does not hold** when it lies wholly outside; otherwise inconclusive.
  This is Schuirmann's two one-sided tests, each at α = 0.025.
- :class:`Greater` ("more erratic", "matters more"): the mean exceeds 0. **Holds** when the
  interval lies above 0; **does not hold** when it lies below 0 (the opposite direction is
  significant); otherwise inconclusive. A one-sided test at α = 0.025.

Failing to reject is never support: a wide interval is inconclusive. Each rule also gives
its power (the chance that the study reaches the verdict the estimate points to, were
the estimate the truth; Colas et al. 2018, "How many random seeds?") and the seeds that
would give power 0.8, through the noncentral t distribution.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import stats

from .statistics import resample, t_interval, t_intervals

HOLDS, DOES_NOT_HOLD, INCONCLUSIVE = "holds", "does not hold", "inconclusive"
VERDICTS = (HOLDS, DOES_NOT_HOLD, INCONCLUSIVE)
CONFIDENCE = 0.95
"""Of the interval that decides; each one-sided test is at α = (1 − CONFIDENCE)/2."""
TARGET_POWER = 0.8
MAX_SEEDS = 100_000
"""Where the seed search stops: beyond it a claim counts as out of reach."""
STABILITY_RESAMPLES = 2000
STABILITY_SEED = 2018
"""Fixed so that the stability of every verdict is the same on every rebuild."""


def _critical(n: int) -> float:
    return float(stats.t.ppf((1 + CONFIDENCE) / 2, n - 1))


def _reach(distance: float, sd: float, n: int) -> float:
    """P(a one-sided bound clears a boundary ``distance`` (> 0) away from the true mean), n values of spread sd:
    P(T' > t_c) with T' noncentral t, df n − 1, noncentrality distance·√n/sd."""
    if n < 2:
        return 0.0
    if sd == 0:
        return 1.0 if distance > 0 else 0.0
    return float(stats.nct.sf(_critical(n), n - 1, distance * math.sqrt(n) / sd))


@dataclasses.dataclass(frozen=True)
class Equivalence:
    """The mean lies within ``margin`` of ``target``."""

    target: float
    margin: float

    def __post_init__(self):
        if not self.margin > 0:
            raise ValueError(f"an equivalence margin must be > 0, got {self.margin}")

    def verdict(self, low: float, high: float) -> str:
        lower, upper = self.target - self.margin, self.target + self.margin
        if lower <= low and high <= upper:
            return HOLDS
        if high < lower or low > upper:
            return DOES_NOT_HOLD
        return INCONCLUSIVE

    def effect_size(self, mean: float, sd: float) -> float:
        """Distance from the mean to the nearer margin, in standard deviations: > 0 inside
        (towards 'holds'), < 0 outside (towards 'does not hold')."""
        distance = self.margin - abs(mean - self.target)
        return distance / sd if sd > 0 else math.copysign(math.inf, distance)

    def power(self, mean: float, sd: float, n: int) -> float:
        """P(the verdict the mean points to) with n seeds, the mean and sd taken as the truth."""
        offset = abs(mean - self.target)
        if offset < self.margin:  # both one-sided bounds must clear their margins
            return max(0.0, _reach(self.margin - offset, sd, n) + _reach(self.margin + offset, sd, n) - 1.0)
        return _reach(offset - self.margin, sd, n)

    def describe(self) -> str:
        return f"95% CI inside [{self.target - self.margin:g}, {self.target + self.margin:g}]"


@dataclasses.dataclass(frozen=True)
class Greater:
    """The mean exceeds 0."""

    def verdict(self, low: float, high: float) -> str:
        if low > 0:
            return HOLDS
        if high < 0:
            return DOES_NOT_HOLD
        return INCONCLUSIVE

    def effect_size(self, mean: float, sd: float) -> float:
        """Cohen's d of the values against 0."""
        return mean / sd if sd > 0 else math.copysign(math.inf, mean)

    def power(self, mean: float, sd: float, n: int) -> float:
        return _reach(abs(mean), sd, n)

    def describe(self) -> str:
        return "95% CI above 0"


Rule = Equivalence | Greater


def seeds_needed(rule: Rule, mean: float, sd: float, power: float = TARGET_POWER) -> int | None:
    """The fewest seeds whose power reaches ``power``, the mean and sd taken as the truth; None
    when no count up to :data:`MAX_SEEDS` does (an effect on a decision boundary)."""
    if rule.power(mean, sd, MAX_SEEDS) < power:
        return None
    low, high = 2, MAX_SEEDS  # power grows with n: bisect for the first n that reaches it
    while low < high:
        middle = (low + high) // 2
        if rule.power(mean, sd, middle) >= power:
            high = middle
        else:
            low = middle + 1
    return low


def decide(rule: Rule, values) -> dict:
    """The verdict on per-seed ``values`` (S,), with its interval, power and stability."""
    values = np.asarray(values, dtype=np.float64)
    low, high = t_interval(values, CONFIDENCE)
    mean = float(values.mean())
    sd = float(values.std(ddof=1)) if len(values) > 1 else 0.0
    verdict = rule.verdict(low, high)
    return {"verdict": verdict, "measured": mean, "sd": sd, "ci95": [low, high], "seeds": len(values),
            "effect_size": rule.effect_size(mean, sd), "power": rule.power(mean, sd, len(values)),
            "seeds_needed": seeds_needed(rule, mean, sd), "stability": stability(rule, values, verdict)}


def stability(rule: Rule, values, verdict: str, *, resamples: int = STABILITY_RESAMPLES,
              seed: int = STABILITY_SEED) -> float:
    """The share of bootstrap resamples of the seeds that give ``verdict`` again (0 to 1).

    ``values`` are per seed, so resampling them resamples whole seeds: paired differences
    stay paired.
    """
    values = np.asarray(values, dtype=np.float64)
    if len(values) < 2:
        return float("nan")
    lows, highs = t_intervals(resample(values, resamples=resamples, seed=seed), CONFIDENCE)
    return float(np.mean([rule.verdict(low, high) == verdict for low, high in zip(lows, highs)]))
