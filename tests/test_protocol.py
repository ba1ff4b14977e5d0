"""The evaluation protocol both learners follow, driven by a scripted learner whose returns are known."""

import time

import numpy as np

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.training.protocol import TEST_ROWS, EvaluationProtocol, RunSpec, improved


class ScriptedLearner:
    """R runs whose one parameter is a number, set by the test; the greedy return from every
    state is that number (discounted: half of it), so each checkpoint's score is known."""

    def __init__(self, n_runs: int):
        self.value = np.zeros((n_runs, 1))

    def parameters(self):
        return {"value": self.value.copy()}

    def greedy_returns(self, initial_states, parameters=None):
        value = (self.value if parameters is None else parameters["value"])  # (R, 1)
        returns = np.broadcast_to(value, initial_states.shape[:2]).copy()
        return returns, returns / 2


def test_improved_keeps_the_earlier_checkpoint_on_ties():
    assert improved(np.array([1.0, 2.0, 3.0]), np.array([1.0, 1.5, np.inf])).tolist() == [False, True, False]


def test_the_checkpoint_is_each_runs_first_validation_maximum_and_both_rows_are_tested():
    """Two runs evaluated after episodes 2, 4, 6; run 0 peaks at the second evaluation and ties
    it at the third (the earlier is kept), run 1 improves to the end."""
    config = DQNConfig(episodes=6, eval_every_episodes=2, n_eval_states=3, n_test_states=4)
    learner = ScriptedLearner(2)
    protocol = EvaluationProtocol(learner, config, PendulumConfig(), 2)
    values = {2: (1.0, 1.0), 4: (5.0, 2.0), 6: (5.0, 3.0)}
    for episode in range(1, 7):
        if episode in values:
            learner.value[:, 0] = values[episode]
        protocol.after_episode(episode)
    learner.value[:, 0] = (0.5, 4.0)  # moved after the last evaluation: the final parameters
    rewards = np.ones((6, 2, PendulumConfig().horizon))
    runs = protocol.results([RunSpec("a", 0, config), RunSpec("a", 1, config)], rewards=rewards,
                            loss=np.zeros((6, 2)), epsilon=np.linspace(1, 0, 6), started=time.perf_counter())
    assert [run.best_index for run in runs] == [1, 2]
    assert runs[0].eval_episodes.tolist() == [2, 4, 6] and runs[0].eval_return.shape == (3, 3)
    assert runs[0].eval_return[:, 0].tolist() == [1.0, 5.0, 5.0]
    assert runs[0].best_parameters["value"].tolist() == [5.0] and runs[1].best_parameters["value"].tolist() == [3.0]
    assert runs[0].parameters["value"].tolist() == [0.5]
    final, best = TEST_ROWS.index("final"), TEST_ROWS.index("best")
    assert runs[0].test_return[final].tolist() == [0.5] * 4 and runs[0].test_return[best].tolist() == [5.0] * 4
    assert runs[1].test_discounted_return[best].tolist() == [1.5] * 4
    assert runs[1].train_return.tolist() == [PendulumConfig().horizon] * 6


def test_without_an_evaluation_the_final_parameters_are_the_checkpoint():
    config = DQNConfig(episodes=3, eval_every_episodes=10, n_eval_states=3, n_test_states=2)
    learner = ScriptedLearner(1)
    protocol = EvaluationProtocol(learner, config, PendulumConfig(), 1)
    for episode in range(1, 4):
        learner.value[:, 0] = episode
        protocol.after_episode(episode)
    run, = protocol.results([RunSpec("a", 0, config)], rewards=np.zeros((3, 1, 100)), loss=np.zeros((3, 1)),
                            epsilon=np.zeros(3), started=time.perf_counter())
    assert run.best_index == -1 and run.eval_return.shape == (0, 3)
    assert run.best_parameters["value"].tolist() == [3.0] and run.test_return.tolist() == [[3.0, 3.0]] * 2
