"""Every schedule is a pure function of the step count; checked by hand."""

import dataclasses

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.agent.schedules import epsilon_at, evaluation_due, learning_starts, target_copy_due

CONFIG = DQNConfig()


@pytest.mark.parametrize("step, expected", [(0, 0.9), (5_000, 0.475), (10_000, 0.05), (50_000, 0.05)])
def test_linear_epsilon_by_hand(step, expected):
    # 0.05 + 0.85 · (1 - step / 10,000), then flat
    assert epsilon_at(step, CONFIG) == pytest.approx(expected)


def test_exponential_epsilon_by_hand():
    config = dataclasses.replace(CONFIG, epsilon_schedule="exponential")
    assert epsilon_at(0, config) == pytest.approx(0.9)
    assert epsilon_at(1_000, config) == pytest.approx(0.05 + 0.85 / np.e)
    assert epsilon_at(10**6, config) == pytest.approx(0.05)


def test_target_copies_per_variant():
    periods = np.array([variant_config(v).target_period for v in ("standard", "no-target")])
    assert periods.tolist() == [100, 1]
    assert target_copy_due(1, periods).tolist() == [False, True]
    assert target_copy_due(100, periods).tolist() == [True, True]
    assert sum(target_copy_due(u, periods)[0] for u in range(1, 1001)) == 10


def test_learning_starts_and_evaluations():
    assert learning_starts(CONFIG) == 128
    assert [e for e in range(1, 31) if evaluation_due(e, CONFIG)] == [10, 20, 30]


def test_variants_are_explicit_settings_of_two_fields():
    standard = DQNConfig()
    for name, capacity, period in [("standard", 10_000, 100), ("no-target", 10_000, 1),
                                   ("no-replay", 128, 100), ("no-replay-no-target", 128, 1)]:
        config = variant_config(name, standard)
        assert (config.replay_capacity, config.target_period) == (capacity, period)
        assert dataclasses.replace(config, replay_capacity=10_000, target_period=100) == standard
    with pytest.raises(ValueError, match="unknown variant"):
        variant_config("no-everything")
