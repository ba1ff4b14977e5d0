"""The per-evaluation diagnostics of collapse (analysis/diagnostics.py) against direct counts."""

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis.diagnostics import (
    SERIES,
    aligned,
    collapse_changes,
    group_diagnostics,
    penalty_steps,
    windows,
)
from pendulum_dqn.env.dynamics import PendulumConfig, step_states
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

PENDULUM = PendulumConfig()


def test_penalty_steps_equal_a_count_of_spinning_states():
    """The slow twin: play episodes whose torques drive some pendulums past the speed bound and
    count the steps with |θ̇| > 15 directly."""
    rng = np.random.default_rng(0)
    states = np.column_stack([rng.uniform(-np.pi, np.pi, 400), rng.uniform(-16, 16, 400)])
    constant = rng.integers(0, PENDULUM.n_actions, 400)
    returns, spinning = np.zeros(400), np.zeros(400, dtype=np.int64)
    for _ in range(PENDULUM.horizon):
        actions = np.where(rng.uniform(size=400) < 0.8, constant, rng.integers(0, PENDULUM.n_actions, 400))
        states, rewards = step_states(states, actions, PENDULUM)
        returns += rewards
        spinning += np.abs(states[:, 1]) > PENDULUM.max_speed
    assert (spinning == 0).any() and (spinning > 0).any()
    np.testing.assert_array_equal(penalty_steps(returns, PENDULUM.horizon), spinning)


def test_penalty_steps_at_the_edges_of_their_ranges():
    # k penalised and u upright steps: G = u − 100 k, u + k <= 100
    cases = {0: 0, 100: 0, -1: 1, -100: 1, -101: 2, -200: 2, -9900: 99, -10000: 100}
    assert penalty_steps(np.array(list(cases)), 100).tolist() == list(cases.values())
    with pytest.raises(ValueError, match="horizon"):
        penalty_steps(np.zeros(2), 101)


def test_diagnostics_of_trained_runs_follow_their_records():
    config = DQNConfig(episodes=6, eval_every_episodes=2, n_eval_states=5, n_test_states=4, replay_capacity=256)
    study = Study.from_results(train([RunSpec("standard", seed, config) for seed in (1, 2)], engine="native"))
    entry = group_diagnostics(study, "standard", horizon=PENDULUM.horizon)
    assert entry["episodes"] == [2, 4, 6] and [run["seed"] for run in entry["runs"]] == [1, 2]
    run, record = entry["runs"][0], study.runs["standard"][0]
    assert set(SERIES) <= set(run)
    np.testing.assert_allclose(run["validation"], record.eval_discounted_return.mean(-1))
    np.testing.assert_allclose(run["greedy_value"], record.eval_greedy_value.mean(-1))
    np.testing.assert_allclose(run["parameter_norm"], record.eval_parameter_norm)
    # the loss of the episodes since the previous evaluation, where learning had started
    for at, (start, end) in enumerate([(0, 2), (2, 4), (4, 6)]):
        losses = record.loss[start:end]
        expected = np.nan if np.isnan(losses).all() else np.nanmean(losses)
        np.testing.assert_allclose(run["td_loss"][at], expected)


def synthetic(collapse_at: int | None, rise: float) -> dict:
    """A run of 20 evaluations whose series all step by ``rise`` at ``collapse_at``."""
    step = np.zeros(20) if collapse_at is None else (np.arange(20) >= collapse_at) * rise
    return {"seed": 0, "collapsed": collapse_at is not None,
            "collapse_episode": None if collapse_at is None else 10 * (collapse_at + 1),
            **{name: list(1.0 + step) for name in SERIES}}


def test_collapse_changes_compare_the_same_windows_of_runs_that_kept_their_policy():
    entry = {"episodes": list(range(10, 210, 10)),
             "runs": [synthetic(8, 2.0), synthetic(12, -1.0), synthetic(None, 0.0), synthetic(None, 0.0)]}
    before, after = windows(np.array(entry["episodes"]), 90)
    assert (before, after) == (slice(3, 8), slice(8, 13))
    changes = collapse_changes({"a": entry})
    for name in SERIES:
        assert changes[name]["collapsed"] == {"n": 2, "median": 0.5, "rose": 1}
        assert changes[name]["kept"] == {"n": 4, "median": 0.0, "rose": 0}
    offsets, values = aligned(entry, "validation", 3)
    assert offsets.tolist() == [-3, -2, -1, 0, 1, 2, 3] and values.shape == (2, 7)
    assert values[0].tolist() == [1, 1, 1, 3, 3, 3, 3]


def test_the_mechanism_sentence_names_what_moved_consistently_and_beyond_the_kept_runs():
    from pendulum_dqn.pipeline.findings import collapse_mechanism_sentence

    def change(median, rose, kept=0.0):
        return {"collapsed": {"n": 9, "median": median, "rose": rose}, "kept": {"n": 90, "median": kept, "rose": 40}}

    changes = {"greedy_value": change(2.0, 8), "td_loss": change(0.5, 7, kept=0.6), "parameter_norm": change(-1.0, 1),
               "spin_share": change(0.1, 5), "train_spin_share": change(0.0, 4), "validation": change(-3.0, 0)}
    sentence = collapse_mechanism_sentence(changes)
    # the value rose in 8 of 9 beyond the kept runs; the norm fell in 8 of 9; the loss rose, but no more than
    # in the kept runs; the spinning share rose in only 5 of 9
    assert "the greedy value rose with the collapse; the weights' norm fell with the collapse" in sentence
    assert sentence.endswith("the TD loss, the share of greedy steps that spin and the share of training steps that "
                             "spin did not.")
    quiet = {name: change(0.0, 4) for name in changes}
    assert "no diagnostic moved with the collapse" in collapse_mechanism_sentence(quiet)


def test_the_mechanism_sentence_says_when_runs_that_kept_their_policy_moved_the_same_way():
    from pendulum_dqn.pipeline.findings import MECHANISM_WORDS, collapse_mechanism_sentence

    quiet = {"collapsed": {"n": 9, "median": 0.0, "rose": 4}, "kept": {"n": 90, "median": 0.0, "rose": 40}}
    changes = {name: quiet for name in MECHANISM_WORDS}
    changes["parameter_norm"] = {"collapsed": {"n": 9, "median": 0.15, "rose": 8},
                                 "kept": {"n": 90, "median": 0.14, "rose": 85}}
    sentence = collapse_mechanism_sentence(changes)
    assert "the weights' norm rose with the collapse" in sentence
    assert sentence.endswith("But the weights' norm rose in 85 of the 90 windows of runs that kept their policy too.")
