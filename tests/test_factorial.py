"""Two-level designs: the fraction's construction, balance, orthogonality and aliases, and the
effect estimator against hand-computed examples."""

import itertools

import numpy as np
import pytest

from pendulum_dqn.analysis.factorial import (
    Design,
    effect_estimates,
    one_sided_p_values,
    percentile_intervals,
    within_cell_resamples,
)
from pendulum_dqn.analysis.gap_study import gap_design


def test_the_plans_fraction_is_balanced_orthogonal_and_resolution_iv():
    design = gap_design()
    cells = design.cells.astype(int)
    assert cells.shape == (16, 6) and len({tuple(row) for row in cells}) == 16
    assert np.all(cells.sum(0) == 0)  # balance: 8 cells at each level of each factor
    np.testing.assert_array_equal(cells.T @ cells, 16 * np.eye(6))  # orthogonal main effects
    for a, b in itertools.combinations(range(6), 2):  # every pair of factors sees all four level pairs
        assert sorted(map(tuple, cells[:, [a, b]].tolist())) == sorted([(-1, -1), (-1, 1), (1, -1), (1, 1)] * 4)
    np.testing.assert_array_equal(cells[:, 4], cells[:, 0] * cells[:, 1] * cells[:, 2])  # E = ABC
    np.testing.assert_array_equal(cells[:, 5], cells[:, 1] * cells[:, 2] * cells[:, 3])  # F = BCD
    assert design.defining_relation() == ["ABCE", "ADEF", "BCDF"]  # Box, Hunter & Hunter's 2^(6-2)_IV
    assert design.resolution() == 4
    assert [cells[0].tolist(), cells[-1].tolist()] == [[-1] * 6, [1] * 6]  # the course's cell and all six


def test_aliases_of_the_fraction():
    design = gap_design()
    assert design.aliases("A") == ["BCE", "DEF", "ABCDF"]  # no main effect meets a main effect or a 2fi
    assert all(len(alias) >= 3 for letter in design.names for alias in design.aliases(letter))
    chains = design.two_factor_chains()
    assert chains == [["AB", "CE"], ["AC", "BE"], ["AD", "EF"], ["AE", "BC", "DF"], ["AF", "DE"], ["BD", "CF"],
                      ["BF", "CD"]]
    assert sum(len(chain) for chain in chains) == 15  # every two-factor interaction is in one chain
    for chain in chains:  # aliased effects have the same contrast column
        for effect in chain[1:]:
            np.testing.assert_array_equal(design.column(chain[0]), design.column(effect))
    # columns of different chains and of the main effects are orthogonal: 6 + 7 estimable contrasts
    columns = np.stack([design.column(e) for e in [*design.names, *(chain[0] for chain in chains)]], 1).astype(int)
    np.testing.assert_array_equal(columns.T @ columns, 16 * np.eye(13))


def test_full_factorial_has_no_aliases_and_bad_generators_are_refused():
    full = Design.regular(3)
    assert full.cells.shape == (8, 3) and full.defining_relation() == [] and full.resolution() is None
    assert full.cells[:, 0].tolist() == [-1, 1] * 4  # standard order: A alternates fastest
    with pytest.raises(ValueError, match="last 1 of ABCD"):
        Design.regular(4, {"C": "AB"})
    with pytest.raises(ValueError, match="two or more distinct base factors"):
        Design.regular(4, {"D": "A"})
    with pytest.raises(ValueError, match="two or more distinct base factors"):
        Design.regular(4, {"D": "ABE"})


def test_effects_of_a_two_by_two_by_hand():
    """Responses 10 (−,−), 14 (+,−), 12 (−,+), 20 (+,+): A = (14 + 20)/2 − (10 + 12)/2 = 6,
    B = (12 + 20)/2 − (10 + 14)/2 = 4, AB = (10 + 20)/2 − (14 + 12)/2 = 2."""
    design = Design.regular(2)
    y = np.array([10.0, 14.0, 12.0, 20.0])
    columns = np.stack([design.column("A"), design.column("B"), design.column("AB")], 1)
    np.testing.assert_allclose(effect_estimates(columns, y), [6.0, 4.0, 2.0])


def test_effect_is_twice_the_coded_linear_models_coefficient():
    """The slow twin: ordinary least squares on the ±1-coded main effects with an intercept."""
    design = gap_design()
    rng = np.random.default_rng(7)
    cell = np.repeat(np.arange(16), 3)
    levels = design.cells[cell].astype(float)
    y = 11 + levels @ np.array([0.4, -0.2, 0.1, 0.0, 0.3, 0.05]) + rng.standard_t(3, len(cell))
    coefficients, *_ = np.linalg.lstsq(np.column_stack([np.ones(len(y)), levels]), y, rcond=None)
    np.testing.assert_allclose(effect_estimates(levels, y), 2 * coefficients[1:])
    np.testing.assert_allclose(effect_estimates(levels, y),
                               [y[levels[:, k] > 0].mean() - y[levels[:, k] < 0].mean() for k in range(6)])


def test_within_cell_resamples_keep_cell_means_and_unbiased_spread():
    cell = np.repeat(np.arange(4), 3)
    y = np.array([1.0, 2.0, 3.0, 10.0, 10.0, 10.0, 0.0, 5.0, 7.0, 4.0, 4.0, 8.0])
    draws = within_cell_resamples(y, cell, resamples=20_000, seed=3)
    assert draws.shape == (20_000, 12)
    np.testing.assert_array_equal(draws[:, 3:6], 10.0)  # a constant cell has nothing to resample
    for c in range(4):
        mine = y[cell == c]
        assert draws[:, cell == c].mean() == pytest.approx(mine.mean(), abs=0.05)
        # the inflated residuals' variance equals the cell's unbiased variance
        assert draws[:, cell == c].var() == pytest.approx(mine.var(ddof=1), rel=0.05, abs=1e-9)
    np.testing.assert_array_equal(within_cell_resamples(y, cell, resamples=5, seed=3),
                                  within_cell_resamples(y, cell, resamples=5, seed=3))


def test_p_values_agree_with_the_percentile_interval():
    rng = np.random.default_rng(0)
    draws = np.column_stack([rng.normal(1.0, 0.3, 9999), rng.normal(0.1, 0.3, 9999), rng.normal(-1.0, 0.3, 9999)])
    above, below = one_sided_p_values(draws)
    intervals = percentile_intervals(draws)
    assert above[0] < 0.025 and intervals[0, 0] > 0  # clearly positive
    assert above[1] > 0.025 and below[1] > 0.025 and intervals[1, 0] < 0 < intervals[1, 1]
    assert below[2] < 0.025 and intervals[2, 1] < 0
    assert above[0] == pytest.approx((1 + (draws[:, 0] <= 0).sum()) / 10_000)
