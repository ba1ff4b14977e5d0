"""Design power: the chance that a design decides, at an effect named in advance.

Power computed at the study's own estimate only restates its p-value (Hoenig & Heisey
2001). Here the effect is the plan's (``analysis.plan.MINIMAL_EFFECTS``), and the spread is
a *pilot's* per-run values, resampled: their residuals from their mean, inflated by
√(n/(n − 1)) so that their spread is unbiased, keep the heavy tail that collapsing runs
give, which a normal model would not. Each simulated study draws its runs from the
residuals, adds the named effect, and is decided by the same test as the real one. The
minimal detectable effect (MDE) is the smallest effect decided with power
``plan.TARGET_POWER``.

Because the tests are location-equivariant (adding e to every value moves the interval by
e), one set of simulated intervals at effect 0 gives the power at every effect.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from .factorial import effect_estimates, within_cell_resamples
from .plan import TARGET_POWER
from .statistics import t_intervals
from .verdicts import Rule

SIMULATIONS = 4000
DESIGN_SEED = 1979
"""Fixed so that every design power is the same on every rebuild."""


def residual_pool(values) -> np.ndarray:
    """A pilot's per-run values (n,) as centred residuals with an unbiased spread (n,)."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or len(values) < 2:
        raise ValueError(f"a pilot needs at least two per-run values, got shape {values.shape}")
    return (values - values.mean()) * np.sqrt(len(values) / (len(values) - 1))


def _t_intervals_at_zero(pool: np.ndarray, n: int, level: float, simulations: int, seed: int):
    draws = pool[np.random.default_rng(seed).integers(0, len(pool), (simulations, n))]
    return t_intervals(draws, 1 - 2 * level)


def greater_power(pool, n: int, effect: float, level: float, *, centred: bool = False,
                  simulations: int = SIMULATIONS, seed: int = DESIGN_SEED) -> tuple[float, float]:
    """Power and MDE of a one-sided t-test of n per-seed values at ``level``, the truth ``effect``
    above 0: (P(the interval's lower bound > 0), the effect with power plan.TARGET_POWER).
    ``pool``: a pilot's values, or with ``centred`` residuals that are already centred and scaled."""
    residuals = np.asarray(pool, dtype=np.float64) if centred else residual_pool(pool)
    low, _ = _t_intervals_at_zero(residuals, n, level, simulations, seed)
    return float(np.mean(low + effect > 0)), float(np.quantile(-low, TARGET_POWER))


def rule_power(pool, n: int, rule: Rule, truth: float, expected: str, level: float, *, centred: bool = False,
               simulations: int = SIMULATIONS, seed: int = DESIGN_SEED) -> float:
    """The chance that ``rule`` (``analysis.verdicts``), read on the 1 − 2·``level`` t-interval of
    n per-seed values, gives the verdict ``expected`` when their mean is ``truth``: each simulated
    study draws its n values from the pilot's residuals (``pool``, or with ``centred`` residuals
    already centred and scaled) and adds ``truth``."""
    residuals = np.asarray(pool, dtype=np.float64) if centred else residual_pool(pool)
    low, high = _t_intervals_at_zero(residuals, n, level, simulations, seed)
    return float(np.mean([rule.verdict(a, b) == expected for a, b in zip(low + truth, high + truth)]))


def seeds_needed(power_at, *, smallest: int = 3, largest: int = 200, target: float = TARGET_POWER) -> int | None:
    """The fewest seeds n in [smallest, largest] with ``power_at(n)`` ≥ ``target``, by bisection (power
    rises with n; a simulated power with a fixed seed may wobble by a simulation's error near the
    target); None if even ``largest`` has less."""
    if power_at(largest) < target:
        return None
    low, high = smallest - 1, largest  # power_at(high) ≥ target; low is below the search
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (low, middle) if power_at(middle) >= target else (middle, high)
    return high


def factorial_effect_power(pool, columns: np.ndarray, cell_of_run: np.ndarray, effect: float, level: float, *,
                           simulations: int = 400, resamples: int = 2000, seed: int = DESIGN_SEED
                           ) -> tuple[float, float]:
    """Power and MDE of one main effect of a factorial design, analysed as the real one is.

    Each simulated study draws every run's residual from ``pool``, estimates the effect of the
    first column of ``columns`` (N, M), resamples within cells and takes the bootstrap p-value
    of 'the effect is > 0'; it decides when that is below ``level``. Returns (power at
    ``effect``, the MDE).
    """
    pool = residual_pool(pool)
    rng = np.random.default_rng(seed)
    threshold = np.empty(simulations)  # per simulated study, the smallest effect it decides
    allowed = int(np.ceil(level * (resamples + 1) - 1)) - 1  # draws at or below 0 a decision allows
    for index in range(simulations):
        responses = pool[rng.integers(0, len(pool), len(cell_of_run))]
        draws = effect_estimates(columns[:, :1], within_cell_resamples(responses, cell_of_run, resamples=resamples,
                                                                       seed=int(rng.integers(2**32))))[:, 0]
        # shifted by e, the p-value is (1 + #(draws ≤ −e)) / (B + 1): below level when at most `allowed` are
        threshold[index] = np.inf if allowed < 0 else -np.sort(draws)[allowed]
    return float(np.mean(threshold < effect)), float(np.quantile(threshold, TARGET_POWER))


def fisher_p_values(n_high: int, n_low: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Fisher exact p-values of every 2 × 2 table with x of n_high and y of n_low runs
    collapsing: ('rate(+) > rate(−)', 'rate(+) < rate(−)'), each (n_high + 1, n_low + 1)."""
    greater = np.empty((n_high + 1, n_low + 1))
    less = np.empty_like(greater)
    for x in range(n_high + 1):
        for y in range(n_low + 1):
            table = [[x, n_high - x], [y, n_low - y]]
            greater[x, y] = stats.fisher_exact(table, alternative="greater").pvalue
            less[x, y] = stats.fisher_exact(table, alternative="less").pvalue
    return greater, less


def collapse_effect_power(base_rate: float, n_per_level: int, effect: float, level: float) -> tuple[float, float]:
    """Exact power of the collapse test (Fisher's, either direction at ``level``) when one level
    collapses at ``base_rate`` and the other at base_rate + effect; and the MDE on a 0.01 grid
    (inf when even a rate of 1 is not detected with power plan.TARGET_POWER)."""
    greater, less = fisher_p_values(n_per_level, n_per_level)
    decided = np.minimum(greater, less) < level
    counts = np.arange(n_per_level + 1)

    def power(step: float) -> float:
        high = stats.binom.pmf(counts, n_per_level, min(1.0, base_rate + step))
        low = stats.binom.pmf(counts, n_per_level, base_rate)
        return float(high @ decided @ low)

    steps = [step for step in np.arange(0.01, 1.0 - base_rate + 1e-9, 0.01) if power(step) >= TARGET_POWER]
    return power(effect), float(steps[0]) if steps else float("inf")
