"""A variant's stated expectation read against its runs: the rule, the paired bootstrap of the
spread against its slow twin, and the table on a tiny study."""

import numpy as np
import pytest

from pendulum_dqn.agent.config import VARIANTS
from pendulum_dqn.analysis import predictions
from pendulum_dqn.analysis.narration import VARIANT_WHY
from pendulum_dqn.analysis.statistics import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED
from pendulum_dqn.pipeline.cli import main
from pendulum_dqn.storage.study import Study


@pytest.mark.parametrize(("side", "low", "high", "expected"), [
    ("lower", -2.0, -0.1, predictions.AS_PREDICTED), ("lower", 0.1, 2.0, predictions.OPPOSITE),
    ("higher", 0.1, 2.0, predictions.AS_PREDICTED), ("higher", -2.0, -0.1, predictions.OPPOSITE),
    ("lower", -1.0, 1.0, predictions.UNDECIDED), ("higher", 0.0, 1.0, predictions.UNDECIDED)])
def test_a_reading_follows_the_interval(side, low, high, expected):
    assert predictions.reading(side, low, high) == expected


def test_every_variant_states_an_expectation_it_can_be_read_by():
    assert set(predictions.PREDICTIONS) == set(VARIANT_WHY) == set(VARIANTS)
    for variant, comparisons in predictions.PREDICTIONS.items():
        for measure, other, side in comparisons:
            assert measure in predictions.MEASURES and other in VARIANTS and other != variant
            assert side in ("lower", "higher")


def test_the_spread_interval_resamples_the_seeds_together():
    rng = np.random.default_rng(0)
    mine, theirs = rng.normal(0, 2, 12), rng.normal(0, 1, 12)
    difference, low, high = predictions.difference_interval("spread", mine, theirs)
    seeds = np.random.default_rng(BOOTSTRAP_SEED).integers(0, 12, (BOOTSTRAP_RESAMPLES, 12))
    draws = [np.std(mine[row], ddof=1) - np.std(theirs[row], ddof=1) for row in seeds]  # one resample at a time
    assert (low, high) == pytest.approx(tuple(np.quantile(draws, [0.025, 0.975])), abs=1e-12)
    assert difference == pytest.approx(np.std(mine, ddof=1) - np.std(theirs, ddof=1))


def test_the_table_has_a_row_for_each_comparison_and_counts_them(tmp_path):
    assert main(["train", "--variants", "all", "--seeds", "3", "--episodes", "3", "--eval-every-episodes", "1",
                 "--n-eval-states", "5", "--out", str(tmp_path), "--quiet", "--workers", "1"]) == 0
    study = Study.load(tmp_path)
    for variant in VARIANTS:
        rows = predictions.prediction_rows(study, variant)
        assert len(rows) == len(predictions.PREDICTIONS[variant])
        assert all(row["low"] <= row["difference"] <= row["high"] or row["measure"] == "spread" for row in rows)
        table = predictions.prediction_table(study, variant)
        assert table.count("\n|") == len(rows) + 1 and f"Of the {len(rows)} comparisons" in table
