"""The extension: a run trained for twice the episodes begins as the study's run, bit for bit, so
continuing a run needs no saved buffer or optimizer state; its rows and long-run summaries."""

import dataclasses

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.analysis.extension import continuation, long_runs
from pendulum_dqn.pipeline.macros import extension_macros
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

SHORT = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=4, n_test_states=8)


def specs(config: DQNConfig, variant: str = "no-replay-no-target") -> list[RunSpec]:
    return [RunSpec(variant, seed, variant_config(variant, config)) for seed in (0, 1)]


@pytest.fixture(scope="module")
def halves():
    first = train(specs(SHORT))
    whole = train(specs(dataclasses.replace(SHORT, episodes=2 * SHORT.episodes)))
    return first, whole


def test_twice_the_episodes_begins_with_the_same_run_bit_for_bit(halves):
    for first, whole in zip(*halves):
        half = SHORT.episodes
        np.testing.assert_array_equal(whole.train_return[:half], first.train_return)
        np.testing.assert_array_equal(whole.loss[:half], first.loss)
        np.testing.assert_array_equal(whole.eval_discounted_return[:len(first.eval_episodes)],
                                      first.eval_discounted_return)


def test_continuation_rows_say_whether_each_run_came_back(halves):
    first, whole = (Study.from_results(results) for results in halves)
    rows = continuation(first, whole)
    assert [(row["variant"], row["seed"]) for row in rows] == [("no-replay-no-target", 0), ("no-replay-no-target", 1)]
    for row, before, after in zip(rows, *halves):
        assert row["best_before"] == pytest.approx(before.test_discounted_return[1].mean())
        assert row["final_after"] == pytest.approx(after.test_discounted_return[0].mean())
        assert row["recovered"] == (row["final_after"] >= row["best_before"] - 1.0)


def test_a_first_half_that_differs_is_refused(halves):
    first, whole = halves
    tampered = [dataclasses.replace(whole[0], train_return=whole[0].train_return + 1.0), whole[1]]
    with pytest.raises(ValueError, match="first 4 episodes are not the study's run"):
        continuation(Study.from_results(first), Study.from_results(tampered))


def test_long_runs_summarise_both_halves():
    results = train([RunSpec("long-course", seed, SHORT) for seed in (300, 301)])
    entry = long_runs(Study.from_results(results))["long-course"]
    assert entry["seeds"] == [300, 301] and len(entry["median"]) == len(entry["episodes"]) == 2
    assert entry["final"]["n"] == 2 and len(entry["quartiles"]) == 2


def test_the_report_names_the_extension_when_it_was_not_run():
    absent = extension_macros(None, None)
    assert "not run" in absent["ExtensionSentence"] and "not run" in absent["LongRunSentence"]
    present = extension_macros([
        {"variant": "standard", "seed": 3, "collapsed": True, "recovered": False},
        {"variant": "standard", "seed": 0, "collapsed": False, "recovered": True}], {"long_runs": {}})
    assert "standard: 0 of 1 collapsed runs came back, 1 of 1 others kept their policy" in present["ExtensionSentence"]
