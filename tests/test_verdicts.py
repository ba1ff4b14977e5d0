"""The decision rules, their p-values and stability, by hand-checkable cases."""

import numpy as np
import pytest
from scipy import stats

from pendulum_dqn.analysis import verdicts
from pendulum_dqn.analysis.statistics import t_interval
from pendulum_dqn.analysis.verdicts import (
    DOES_NOT_HOLD,
    HOLDS,
    INCONCLUSIVE,
    Equivalence,
    Greater,
    adjusted_verdict,
    decide,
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


def test_one_sided_p_value_is_the_t_tests():
    """values 1..5 against 0: t = 3/(√2.5/√5) = 4.243 with 4 degrees of freedom; the p of 'the mean
    is > 0' is the upper tail, that of 'the mean is < 0' the lower."""
    values = np.arange(1.0, 6.0)
    entry = decide(Greater(), values)
    t = 3 / (np.sqrt(2.5) / np.sqrt(5))
    assert entry["p_holds"] == pytest.approx(stats.t.sf(t, 4))
    assert entry["p_does_not_hold"] == pytest.approx(stats.t.cdf(t, 4))
    assert entry["p"] == entry["p_holds"] and entry["direction"] == HOLDS
    assert stats.ttest_1samp(values, 0.0, alternative="greater").pvalue == pytest.approx(entry["p"])


def test_equivalence_p_value_is_tost():
    """Two one-sided tests against 10 and 12 (SciPy's one-sample t-tests); 'does not hold' takes
    the side the mean lies towards."""
    values = np.array([10.8, 11.3, 11.1, 10.6, 11.5, 11.0])
    entry = decide(ABOUT_11, values)
    above = stats.ttest_1samp(values, 10.0, alternative="greater").pvalue
    below = stats.ttest_1samp(values, 12.0, alternative="less").pvalue
    assert entry["p_holds"] == pytest.approx(max(above, below))
    assert entry["p_does_not_hold"] == pytest.approx(min(stats.ttest_1samp(values, 10.0, alternative="less").pvalue,
                                                         stats.ttest_1samp(values, 12.0,
                                                                           alternative="greater").pvalue))


@pytest.mark.parametrize("shift", [-3.0, -1.2, -0.9, -0.5, 0.0, 0.4, 0.95, 1.3, 2.5])
def test_verdict_from_the_interval_equals_the_verdict_from_p_at_alpha(shift):
    """At α = 0.025 a direction is taken by the interval exactly when its p-value is below α."""
    rng = np.random.default_rng(int(10 * shift) + 50)
    values = rng.normal(11.0 + shift, 0.8, 12)
    for rule in (ABOUT_11, Greater()):
        data = values - 11.0 if isinstance(rule, Greater) else values
        entry = decide(rule, data)
        assert adjusted_verdict(entry, entry["p"]) == entry["verdict"]
        assert adjusted_verdict(entry, 0.5) == INCONCLUSIVE  # an adjusted p above α decides nothing


def test_decide_reports_everything_the_summary_needs():
    values = np.array([11.2, 10.9, 11.4, 11.0, 11.3, 11.1, 10.8, 11.2])
    entry = decide(Equivalence(13.0, 1.0), values)
    assert entry["verdict"] == DOES_NOT_HOLD and entry["seeds"] == 8
    assert entry["ci95"][1] < 12.0 and entry["p"] < 1e-4 and entry["stability"] == 1.0
    assert entry["direction"] == DOES_NOT_HOLD and "power" not in entry  # no power at the estimate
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


def test_exceeds_decides_only_beyond_its_range_and_its_p_values_agree():
    rule = verdicts.Exceeds(above=1.0, below=0.5)
    assert [rule.verdict(*ci) for ci in ((1.1, 2.0), (0.6, 2.0), (-1.0, 0.4), (0.4, 0.9))] == [
        verdicts.HOLDS, verdicts.INCONCLUSIVE, verdicts.DOES_NOT_HOLD, verdicts.INCONCLUSIVE]
    values = np.random.default_rng(8).normal(1.6, 1.0, 30)
    entry = verdicts.decide(rule, values)  # the interval's verdict is the p-value's at α
    assert (entry["verdict"] == verdicts.HOLDS) == (entry["p_holds"] < verdicts.ALPHA)
    greater = verdicts.decide(verdicts.Greater(), values - 1.0)
    assert entry["p_holds"] == pytest.approx(greater["p_holds"])
    with pytest.raises(ValueError, match="must not exceed"):
        verdicts.Exceeds(above=0.0, below=1.0)
