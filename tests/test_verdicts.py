"""The decision rules, their power and stability, and the seed's claims, by hand-checkable cases."""

import numpy as np
import pytest
from scipy import stats

from pendulum_dqn.analysis.statistics import t_interval
from pendulum_dqn.analysis.verdicts import (
    DOES_NOT_HOLD,
    HOLDS,
    INCONCLUSIVE,
    Equivalence,
    Greater,
    decide,
    seeds_needed,
    stability,
)

ABOUT_11 = Equivalence(11.0, 1.0)


@pytest.mark.parametrize(("low", "high", "verdict"), [
    (10.2, 11.8, HOLDS),            # inside [10, 12]
    (10.0, 12.0, HOLDS),            # touching both margins still inside
    (4.01, 10.16, INCONCLUSIVE),    # the old rule's "about 11": straddles 10
    (9.5, 12.5, INCONCLUSIVE),      # wider than the band on both sides
    (12.1, 13.0, DOES_NOT_HOLD),    # wholly above
    (7.0, 9.9, DOES_NOT_HOLD),      # wholly below
])
def test_equivalence_rule(low, high, verdict):
    assert ABOUT_11.verdict(low, high) == verdict


@pytest.mark.parametrize(("low", "high", "verdict"), [
    (0.1, 2.0, HOLDS), (-0.5, 0.7, INCONCLUSIVE), (-2.0, -0.1, DOES_NOT_HOLD), (0.0, 1.0, INCONCLUSIVE),
])
def test_one_sided_rule(low, high, verdict):
    assert Greater().verdict(low, high) == verdict


def test_t_interval_by_hand():
    """values 1..5: mean 3, s = √2.5, t_{0.975, 4} = 2.776."""
    low, high = t_interval(np.arange(1.0, 6.0))
    half = stats.t.ppf(0.975, 4) * np.sqrt(2.5) / np.sqrt(5)
    assert (low, high) == pytest.approx((3 - half, 3 + half))
    assert half == pytest.approx(1.963, abs=1e-3)
    assert t_interval([4.0]) == (-np.inf, np.inf)


def test_power_of_the_one_sided_rule_matches_the_textbook_t_test():
    """A one-sample t-test, d = 0.5, two-sided α = 0.05 (whose upper tail is our rule): power 0.5645
    at n = 20 and 34 seeds for power 0.8 (Cohen 1988; G*Power gives the same)."""
    assert Greater().power(0.5, 1.0, 20) == pytest.approx(0.5645, abs=5e-4)
    assert seeds_needed(Greater(), 0.5, 1.0) == 34
    assert seeds_needed(Greater(), -0.5, 1.0) == 34  # power to find the opposite direction
    assert seeds_needed(Greater(), 0.0, 1.0) is None


def test_power_of_the_equivalence_rule_agrees_with_simulation():
    """The slow twin: 4,000 simulated studies of 20 seeds, mean 0.3, σ 1.2, margin 1."""
    rule, rng = Equivalence(0.0, 1.0), np.random.default_rng(0)
    hits = [rule.verdict(*t_interval(rng.normal(0.3, 1.2, 20))) == HOLDS for _ in range(4000)]
    assert rule.power(0.3, 1.2, 20) == pytest.approx(np.mean(hits), abs=0.03)
    outside = [rule.verdict(*t_interval(rng.normal(1.8, 1.2, 20))) == DOES_NOT_HOLD for _ in range(4000)]
    assert rule.power(1.8, 1.2, 20) == pytest.approx(np.mean(outside), abs=0.03)


def test_power_grows_with_seeds_and_seeds_needed_is_the_first_that_reaches_it():
    rule = Equivalence(13.0, 1.0)
    needed = seeds_needed(rule, 11.5, 1.0)
    assert rule.power(11.5, 1.0, needed) >= 0.8 > rule.power(11.5, 1.0, needed - 1)
    assert seeds_needed(rule, 12.0, 1.0) is None  # on the boundary: no count decides it


def test_decide_reports_everything_the_summary_needs():
    values = np.array([11.2, 10.9, 11.4, 11.0, 11.3, 11.1, 10.8, 11.2])
    entry = decide(Equivalence(13.0, 1.0), values)
    assert entry["verdict"] == DOES_NOT_HOLD and entry["seeds"] == 8
    assert entry["ci95"][1] < 12.0 and entry["power"] > 0.99 and entry["stability"] == 1.0
    assert entry["effect_size"] < 0  # outside the band: towards "does not hold"
    assert entry["measured"] == pytest.approx(values.mean())


def test_stability_is_low_for_a_verdict_on_the_edge():
    """An interval that only just clears 0 flips under many resamples of the seeds."""
    rng = np.random.default_rng(3)
    values = rng.normal(0.0, 1.0, 20)
    values += 2.2 * values.std(ddof=1) / np.sqrt(20) - values.mean()  # mean just above the critical distance
    verdict = Greater().verdict(*t_interval(values))
    assert verdict == HOLDS
    assert 0.3 < stability(Greater(), values, verdict) < 0.8
    assert stability(Greater(), values + 10, HOLDS) == 1.0
