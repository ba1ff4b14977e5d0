"""Pre-declared tests with three outcomes: holds, does not hold, inconclusive.

A claim is a hypothesis about the mean of per-seed values (a score, or a paired difference
of scores on common random numbers), decided by the 95% Student-t interval of that mean
(``analysis.statistics.t_interval``) under one of three rules, fixed before any number is seen:

- :class:`Equivalence` ("about x", "similar"): **holds** when the interval lies inside
  [x − δ, x + δ]; **does not hold** when it lies wholly outside; otherwise inconclusive.
  This is Schuirmann's two one-sided tests, each at α = 0.025.
- :class:`Greater` ("more erratic", "matters more"): the mean exceeds 0. **Holds** when the
  interval lies above 0; **does not hold** when it lies below 0 (the opposite direction is
  significant); otherwise inconclusive. A one-sided test at α = 0.025.
- :class:`Exceeds` (phase 2's "critical", "much more erratic", a share of an optimum known within
  a range): **holds** when the interval lies above one boundary, **does not hold** when it lies
  below another, at or below the first; otherwise inconclusive. Greater is Exceeds at 0 and 0.

Failing to reject is never support: a wide interval is inconclusive. Each rule also gives
the p-values of its two directions (:meth:`Equivalence.p_values`): a direction is taken at
level α exactly when its p-value is below α, so a family of claims can be adjusted for
multiplicity (``analysis.multiplicity``) and each decided at its adjusted p-value
(:func:`adjusted_verdict`). Power is not computed here from the estimate, which would only
restate the p-value: ``analysis.power`` computes it at effects the plan names.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import stats

from .plan import ALPHA
from .statistics import resample, t_interval, t_intervals

HOLDS, DOES_NOT_HOLD, INCONCLUSIVE = "holds", "does not hold", "inconclusive"
VERDICTS = (HOLDS, DOES_NOT_HOLD, INCONCLUSIVE)
HELPS, HURTS = "helps", "hurts"
"""An effect's two decided directions (a main effect of the factorial), beside INCONCLUSIVE."""
CONFIDENCE = 1 - 2 * ALPHA
"""Of the interval that decides (0.95): each of its bounds is a one-sided test at α = 0.025."""
STABILITY_RESAMPLES = 2000
STABILITY_SEED = 2018
"""Fixed so that the stability of every verdict is the same on every rebuild."""


def _one_sided(distance: float, se: float, n: int) -> float:
    """P(T ≥ distance/se), T Student-t with n − 1 degrees of freedom: the p-value of 'the mean
    lies more than ``distance`` beyond a boundary' (distance > 0 on the claimed side)."""
    if n < 2:
        return 1.0
    if se == 0:
        return 0.0 if distance > 0 else 1.0
    return float(stats.t.sf(distance / se, n - 1))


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

    def p_values(self, mean: float, se: float, n: int) -> tuple[float, float]:
        """(p of 'holds', p of 'does not hold'): the larger of the two one-sided tests that the
        mean lies above x − δ and below x + δ (TOST), and the smaller of the tests that it lies
        below x − δ or above x + δ."""
        lower, upper = self.target - self.margin, self.target + self.margin
        holds = max(_one_sided(mean - lower, se, n), _one_sided(upper - mean, se, n))
        outside = min(_one_sided(lower - mean, se, n), _one_sided(mean - upper, se, n))
        return holds, outside

    def describe(self) -> str:
        low, high = (f"{bound:g}".replace("-", "−") for bound in (self.target - self.margin, self.target + self.margin))
        return f"95% CI inside [{low}, {high}]"  # a true minus sign, which the report's LaTeX sets as one


@dataclasses.dataclass(frozen=True)
class Greater:
    """The mean exceeds 0."""

    def verdict(self, low: float, high: float) -> str:
        if low > 0:
            return HOLDS
        if high < 0:
            return DOES_NOT_HOLD
        return INCONCLUSIVE

    def p_values(self, mean: float, se: float, n: int) -> tuple[float, float]:
        """(p of 'the mean is > 0', p of 'the mean is < 0'), each one-sided."""
        return _one_sided(mean, se, n), _one_sided(-mean, se, n)

    def describe(self) -> str:
        return "95% CI above 0"


@dataclasses.dataclass(frozen=True)
class Exceeds:
    """The mean exceeds ``above`` (holds) or lies below ``below`` (does not hold), ``below`` ≤
    ``above``: a boundary known only to lie in [below, above] (a share of an optimum known within
    its error bound) decides only when the interval clears the whole range, and a margin above 0
    (``below`` = 0) asks for more than an effect of 0."""

    above: float
    below: float

    def __post_init__(self):
        if not self.below <= self.above:
            raise ValueError(f"below ({self.below}) must not exceed above ({self.above})")

    def verdict(self, low: float, high: float) -> str:
        if low > self.above:
            return HOLDS
        if high < self.below:
            return DOES_NOT_HOLD
        return INCONCLUSIVE

    def p_values(self, mean: float, se: float, n: int) -> tuple[float, float]:
        """(p of 'the mean is > above', p of 'the mean is < below'), each one-sided."""
        return _one_sided(mean - self.above, se, n), _one_sided(self.below - mean, se, n)

    def describe(self) -> str:
        above, below = (f"{bound:g}".replace("-", "−") for bound in (self.above, self.below))
        return f"95% CI above {above} (holds) or below {below} (does not hold)"


Rule = Equivalence | Greater | Exceeds


def adjusted_verdict(entry: dict, p_adjusted: float, alpha: float = ALPHA) -> str:
    """The verdict of a test entry (from :func:`decide`) once its p-value is adjusted: the
    direction its smaller p-value points to when the adjusted one is below ``alpha``, else
    inconclusive."""
    return entry["direction"] if p_adjusted < alpha else INCONCLUSIVE


def decide(rule: Rule, values, *, confidence: float = CONFIDENCE) -> dict:
    """The unadjusted verdict on per-seed ``values`` (S,), with its interval, p-values and stability.

    ``p`` is the smaller of the two directions' p-values and ``direction`` the verdict it
    points to; at level α = (1 − ``confidence``)/2 the verdict is that direction exactly when p < α.
    """
    values = np.asarray(values, dtype=np.float64)
    low, high = t_interval(values, confidence)
    mean = float(values.mean())
    sd = float(values.std(ddof=1)) if len(values) > 1 else 0.0
    verdict = rule.verdict(low, high)
    p_holds, p_not = rule.p_values(mean, sd / math.sqrt(len(values)), len(values))
    return {"verdict": verdict, "measured": mean, "sd": sd, "ci95": [low, high], "seeds": len(values),
            "p": min(p_holds, p_not), "p_holds": p_holds, "p_does_not_hold": p_not,
            "direction": HOLDS if p_holds <= p_not else DOES_NOT_HOLD,
            "stability": stability(rule, values, verdict, confidence=confidence)}


def stability(rule: Rule, values, verdict: str, *, resamples: int = STABILITY_RESAMPLES,
              seed: int = STABILITY_SEED, confidence: float = CONFIDENCE) -> float:
    """The share of bootstrap resamples of the seeds that give ``verdict`` again (0 to 1).

    ``values`` are per seed, so resampling them resamples whole seeds: paired differences
    stay paired.
    """
    values = np.asarray(values, dtype=np.float64)
    if len(values) < 2:
        return float("nan")
    lows, highs = t_intervals(resample(values, resamples=resamples, seed=seed), confidence)
    return float(np.mean([rule.verdict(low, high) == verdict for low, high in zip(lows, highs)]))
