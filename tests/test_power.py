"""Design power: each simulation against a closed form or a brute-force twin."""

import numpy as np
import pytest
from scipy import stats

from pendulum_dqn.analysis.power import (
    collapse_effect_power,
    factorial_effect_power,
    fisher_p_values,
    greater_power,
    residual_pool,
    rule_power,
    seeds_needed,
)
from pendulum_dqn.analysis.verdicts import DOES_NOT_HOLD, HOLDS, Equivalence, Greater


def test_residual_pool_is_centred_with_an_unbiased_spread():
    values = np.array([1.0, 2.0, 4.0, 9.0])
    pool = residual_pool(values)
    assert pool.mean() == pytest.approx(0.0) and pool.var() == pytest.approx(values.var(ddof=1))
    with pytest.raises(ValueError, match="at least two"):
        residual_pool([3.0])


def test_greater_power_with_normal_residuals_matches_the_noncentral_t():
    """From a large normal pilot the simulated power approaches the t-test's: d = 0.5, n = 20,
    one-sided α = 0.025 gives 0.5645 (Cohen 1988)."""
    pilot = np.random.default_rng(0).normal(0.0, 1.0, 20_000)
    power, mde = greater_power(pilot, 20, 0.5, 0.025, simulations=20_000)
    assert power == pytest.approx(0.5645, abs=0.015)
    exact = stats.nct.sf(stats.t.ppf(0.975, 19), 19, mde * np.sqrt(20))
    assert exact == pytest.approx(0.8, abs=0.015)  # the MDE is where the t-test's power is 0.8


def test_heavy_tails_lower_the_power():
    """A pilot with one collapsed run in ten has more spread than its bulk: less power."""
    bulk = np.random.default_rng(2).normal(11.5, 0.3, 90)
    with_collapses = np.concatenate([bulk, np.full(10, 5.0)])
    assert greater_power(with_collapses, 25, 0.5, 0.025)[0] < greater_power(bulk, 25, 0.5, 0.025)[0]


def test_factorial_power_agrees_with_a_two_sample_z_approximation():
    """48 runs, 24 a level, normal residuals σ = 1: an effect of 0.8 has power near
    Φ(0.8/(2σ/√48) − z_{0.975}) = Φ(2.771 − 1.96) = 0.79."""
    pilot = np.random.default_rng(3).normal(0.0, 1.0, 5000)
    cell = np.repeat(np.arange(16), 3)
    levels = np.where(cell % 2 == 0, -1, 1)[:, None]
    power, mde = factorial_effect_power(pilot, levels, cell, 0.8, 0.025, simulations=300, resamples=1000)
    assert power == pytest.approx(stats.norm.cdf(0.8 / (2 / np.sqrt(48)) - 1.96), abs=0.08)
    assert 0.6 < mde < 1.1


def test_fisher_p_values_and_exact_collapse_power_against_brute_force():
    greater, less = fisher_p_values(6, 6)
    assert greater[5, 0] == pytest.approx(stats.fisher_exact([[5, 1], [0, 6]], alternative="greater").pvalue)
    assert less[0, 5] == pytest.approx(greater[5, 0])  # the mirror table
    power, mde = collapse_effect_power(0.1, 24, 0.4, 0.025)
    rng = np.random.default_rng(4)
    high, low = rng.binomial(24, 0.5, 20_000), rng.binomial(24, 0.1, 20_000)
    greater, less = fisher_p_values(24, 24)
    assert power == pytest.approx(np.mean(np.minimum(greater, less)[high, low] < 0.025), abs=0.01)
    assert collapse_effect_power(0.1, 24, mde, 0.025)[0] >= 0.8 > collapse_effect_power(0.1, 24, mde - 0.01,
                                                                                       0.025)[0]


def test_rule_power_of_greater_is_greater_power():
    """The same draws decide the same: the general rule's power is the one-sided test's."""
    pilot = np.random.default_rng(4).normal(0.0, 1.0, 40)
    assert rule_power(pilot, 15, Greater(), 0.6, HOLDS, 0.025) == greater_power(pilot, 15, 0.6, 0.025)[0]


def test_equivalence_power_matches_a_normal_closed_form():
    """With a large normal pilot, P(the 95% interval lies inside [−δ, δ]) at a true mean of 0 is
    P(|mean| + half-width < δ); the half-width barely varies at n = 30, so it is about
    2·Φ((δ − t·σ/√n)/(σ/√n)) − 1. Two margins away, 'does not hold' needs the same width."""
    pilot = np.random.default_rng(5).normal(0.0, 1.5, 20_000)
    n, se = 30, 1.5 / np.sqrt(30)
    closed = 2 * stats.norm.cdf((1.0 - stats.t.ppf(0.975, n - 1) * se) / se) - 1
    assert rule_power(pilot, n, Equivalence(0.0, 1.0), 0.0, HOLDS, 0.025, simulations=20_000) == pytest.approx(
        closed, abs=0.02)
    beyond = stats.norm.cdf((1.0 - stats.t.ppf(0.975, n - 1) * se) / se)
    assert rule_power(pilot, n, Equivalence(0.0, 1.0), -2.0, DOES_NOT_HOLD, 0.025,
                      simulations=20_000) == pytest.approx(beyond, abs=0.02)


def test_seeds_needed_is_the_first_size_with_the_power():
    assert seeds_needed(lambda n: n / 10) == 8
    assert seeds_needed(lambda n: 0.1, largest=20) is None
