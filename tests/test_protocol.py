"""The evaluation protocol both learners follow, driven by a scripted learner whose returns are known."""

import time

import numpy as np

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.training.protocol import TEST_ROWS, EvaluationProtocol, RunSpec, improved, parameter_norms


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

    def greedy_values(self, states):
        return np.broadcast_to(self.value, states.shape[:2]) / 4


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
    # what the learner believed at each evaluation: its greedy values and its parameters' norm
    assert runs[1].eval_greedy_value.shape == (3, 3) and runs[1].eval_greedy_value[:, 0].tolist() == [0.25, 0.5, 0.75]
    assert runs[0].eval_parameter_norm.tolist() == [1.0, 5.0, 5.0]


def test_without_an_evaluation_the_final_parameters_are_the_checkpoint():
    config = DQNConfig(episodes=3, eval_every_episodes=10, n_eval_states=3, n_test_states=2)
    learner = ScriptedLearner(1)
    protocol = EvaluationProtocol(learner, config, PendulumConfig(), 1)
    for episode in range(1, 4):
        learner.value[:, 0] = episode
        protocol.after_episode(episode)
    run, = protocol.results([RunSpec("a", 0, config)], rewards=np.zeros((3, 1, 100)), loss=np.zeros((3, 1)),
                            epsilon=np.zeros(3), started=time.perf_counter())
    assert run.best_index == -1 and run.eval_return.shape == run.eval_greedy_value.shape == (0, 3)
    assert run.eval_parameter_norm.shape == (0,)
    assert run.best_parameters["value"].tolist() == [3.0] and run.test_return.tolist() == [[3.0, 3.0]] * 2


def test_parameter_norms_are_the_l2_norm_of_all_arrays_of_each_run():
    rng = np.random.default_rng(0)
    parameters = {"w": rng.normal(size=(3, 4, 5)).astype(np.float32),
                  "b": rng.normal(size=(3, 1, 5)).astype(np.float32)}
    slow = [np.sqrt(sum(float(x) ** 2 for value in parameters.values() for x in value[r].ravel())) for r in range(3)]
    np.testing.assert_allclose(parameter_norms(parameters), slow, rtol=1e-14)
    reordered = dict(reversed(list(parameters.items())))
    np.testing.assert_array_equal(parameter_norms(reordered), parameter_norms(parameters))
