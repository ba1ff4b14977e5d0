"""Statistics against hand computations on tiny inputs."""

import numpy as np
import pytest

from pendulum_dqn.analysis.statistics import (
    bootstrap_mean_ci,
    interquartile_mean,
    probability_of_improvement,
    summarize,
)


def test_summary_mean_std_by_hand():
    # mean 2.5, sample variance ((1.5² + 0.5²) · 2) / 3 = 5/3
    summary = summarize([1.0, 2.0, 3.0, 4.0])
    assert summary.mean == 2.5
    assert summary.std == pytest.approx(np.sqrt(5 / 3))
    # the t-interval: 2.5 ± t_{0.975, 3}·s/2 = 2.5 ± 3.182·1.291/2
    assert (summary.ci_low, summary.ci_high) == pytest.approx((2.5 - 2.0543, 2.5 + 2.0543), abs=1e-4)
    assert summary.iqm_low <= summary.iqm <= summary.iqm_high
    assert summarize([7.0]).to_dict()["ci95"] == [7.0, 7.0]  # one controller: a point, no interval


def test_stratified_bootstrap_resamples_each_sample_within_itself():
    """Two samples whose values never overlap: every resample keeps P(X > Y) at 1."""
    from pendulum_dqn.analysis.statistics import bootstrap_ci, probabilities_of_improvement

    assert bootstrap_ci(probabilities_of_improvement, [5.0, 6.0, 7.0], [1.0, 2.0]) == (1.0, 1.0)
    low, high = bootstrap_ci(probabilities_of_improvement, [1.0, 3.0, 5.0], [2.0, 4.0])
    assert 0.0 <= low < 0.5 < high <= 1.0


def test_performance_profile_by_hand():
    from pendulum_dqn.analysis.statistics import performance_profile

    assert performance_profile([1.0, 2.0, 3.0, 4.0], [0.0, 2.0, 3.5, 4.0]).tolist() == [1.0, 0.5, 0.25, 0.0]


def test_iqm_by_hand():
    # eight values: drop the lowest two and the highest two, average 3, 4, 5, 6
    assert interquartile_mean(np.array([100.0, 1, 2, 3, 4, 5, 6, -50])) == pytest.approx(
        np.mean([2, 3, 4, 5]))
    assert interquartile_mean(np.array([1.0, 2, 3, 4, 5, 6, 7, 8])) == pytest.approx(4.5)


def test_bootstrap_is_reproducible_and_covers_the_mean():
    scores = np.array([0.0, 1.0, 2.0, 10.0, 3.0])
    first, second = bootstrap_mean_ci(scores), bootstrap_mean_ci(scores)
    assert first == second
    assert first[0] < scores.mean() < first[1]
    # the mean of a resample lies between the smallest and largest value
    assert scores.min() <= first[0] and first[1] <= scores.max()


def test_bootstrap_degenerate_cases():
    assert bootstrap_mean_ci(np.array([3.0])) == (3.0, 3.0)
    low, high = bootstrap_mean_ci(np.array([[2.0, 1.0], [2.0, 5.0], [2.0, 3.0]]), axis=0)
    assert low[0] == high[0] == 2.0  # a constant column collapses to its value
    assert low[1] < 3.0 < high[1]


def test_bootstrap_agrees_with_a_direct_resampling_estimate():
    """The percentile CI is close to quantiles of means of explicit resamples."""
    rng = np.random.default_rng(0)
    scores = rng.normal(5.0, 2.0, size=10)
    means = scores[rng.integers(0, 10, size=(20000, 10))].mean(1)
    low, high = bootstrap_mean_ci(scores)
    assert low == pytest.approx(np.quantile(means, 0.025), abs=0.1)
    assert high == pytest.approx(np.quantile(means, 0.975), abs=0.1)


def test_probability_of_improvement_by_hand():
    # pairs (x, y): 3>1, 3>2, 1=1 (half), 1<2  →  (1 + 1 + 0.5 + 0) / 4
    assert probability_of_improvement([3.0, 1.0], [1.0, 2.0]) == pytest.approx(0.625)
    assert probability_of_improvement([5.0], [1.0, 2.0, 3.0]) == 1.0
    assert probability_of_improvement([1.0, 2.0], [1.0, 2.0]) == 0.5


def test_summarize_rejects_bad_shapes():
    with pytest.raises(ValueError, match="1-D"):
        summarize(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="non-empty"):
        summarize([])
