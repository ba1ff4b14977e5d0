"""Holm's procedure against textbook examples and its defining properties."""

import numpy as np
import pytest

from pendulum_dqn.analysis.multiplicity import holm


def test_holm_matches_a_worked_example():
    """Four p-values 0.01, 0.04, 0.03, 0.005: sorted 0.005, 0.01, 0.03, 0.04 are multiplied by
    4, 3, 2, 1 (0.02, 0.03, 0.06, 0.04) and made monotone (0.02, 0.03, 0.06, 0.06)."""
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02])


def test_holm_on_fifteen_tests_by_hand():
    """Fifteen sorted p-values: the i-th is multiplied by 16 − i, so the adjusted values begin
    15 × 0.0001, 14 × 0.0004, 13 × 0.0019, 12 × 0.0095, 11 × 0.0201."""
    p = [0.0001, 0.0004, 0.0019, 0.0095, 0.0201, 0.0278, 0.0298, 0.0344, 0.0459, 0.3240, 0.4262, 0.5719,
         0.6528, 0.7590, 1.000]
    np.testing.assert_allclose(holm(p)[:5], [0.0015, 0.0056, 0.0247, 0.1140, 0.2211], atol=1e-4)


def test_the_issues_example_leaves_two_claims_undecided():
    """Six claims at α = 0.025: the two with p ≈ 0.009 and 0.013 pass raw but not under Holm."""
    p = np.array([1e-6, 0.3, 0.013, 0.009, 0.2, 0.0005])
    adjusted = holm(p)
    assert (p < 0.025).sum() == 4 and (adjusted < 0.025).sum() == 2
    assert adjusted[2] >= 0.025 and adjusted[3] >= 0.025


def test_holm_is_monotone_bounded_and_never_below_the_raw_p():
    rng = np.random.default_rng(1)
    p = rng.uniform(0, 0.2, 30)
    adjusted = holm(p)
    assert np.all(adjusted >= p) and np.all(adjusted <= 1)
    order = np.argsort(p)
    assert np.all(np.diff(adjusted[order]) >= 0)
    assert holm([0.04]) == pytest.approx([0.04])  # a family of one is not adjusted


def test_holm_refuses_what_is_not_a_p_value():
    with pytest.raises(ValueError, match="p-values in"):
        holm([0.1, 1.2])
