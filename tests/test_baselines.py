"""Value iteration, the interpolating grid, tabular Q-learning, and the optimum as a ceiling."""

import math

import numpy as np
import pytest

from pendulum_dqn.agent.config import VARIANTS, DQNConfig, variant_config
from pendulum_dqn.agent.streams import evaluation_states
from pendulum_dqn.agent.tabular import TABLE, QLearningConfig, TabularGrid, tabular_policy
from pendulum_dqn.analysis.evaluation import rollouts
from pendulum_dqn.analysis.tables import ablation_summaries
from pendulum_dqn.baselines.model import PeriodicGrid, grid_transitions, model_step
from pendulum_dqn.baselines.q_learning import GROUP, q_learning
from pendulum_dqn.baselines.results import (
    load_optimal,
    optimal_columns,
    optimal_controller,
    save_optimal,
    save_q_learning,
)
from pendulum_dqn.baselines.value_iteration import bellman_iterate, value_iteration
from pendulum_dqn.env.dynamics import PendulumConfig, step_states
from pendulum_dqn.storage.store import load_run, run_filename
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train


def test_value_iteration_on_a_two_state_mdp():
    """State 0: stay for +1, or move to 1 for 0. State 1: stay for +2 (both actions).
    γ = 0.9: V(1) = 2 / 0.1 = 20; V(0) = max(1 / 0.1, 0 + 0.9 · 20) = max(10, 18) = 18."""
    rewards = np.array([[1.0, 0.0], [2.0, 2.0]])
    successors = np.array([[[0], [1]], [[1], [1]]])
    weights = np.ones((2, 2, 1))
    values, sweeps, residual = bellman_iterate(rewards, successors, weights, gamma=0.9, tolerance=1e-10)
    np.testing.assert_allclose(values, [18.0, 20.0], atol=1e-8)
    assert residual < 1e-10 and sweeps < 400


def test_bellman_with_split_successors():
    """One state, one action, reward 1, next state a 50/50 mix of itself: V = 1 / (1 - γ)."""
    values, _, _ = bellman_iterate(np.array([[1.0]]), np.array([[[0, 0]]]), np.array([[[0.5, 0.5]]]), gamma=0.5,
                                   tolerance=1e-12)
    assert values[0] == pytest.approx(2.0)


def test_bellman_sparse_sweeps_equal_the_plain_gather_bit_for_bit():
    """The sparse product against values[successors]·weights summed, sweep for sweep, on a random
    MDP of 300 states, 5 actions and 4 weighted successors (repeated ones included)."""
    rng = np.random.default_rng(3)
    rewards = rng.normal(size=(300, 5))
    successors = rng.integers(0, 300, (300, 5, 4))
    successors[0, 0] = 7  # one successor four times
    weights = rng.dirichlet(np.ones(4), (300, 5))
    values = np.zeros(300)
    for sweeps in range(1, 40):
        values = (rewards + 0.9 * (values[successors] * weights).sum(-1)).max(-1)
        fast, made, _ = bellman_iterate(rewards, successors, weights, gamma=0.9, tolerance=0.0, max_iterations=sweeps)
        assert made == sweeps and np.array_equal(fast, values)


def test_grid_transitions_in_blocks_are_one_model_step_on_every_node():
    """The blocked, action-major transitions against model_step and interpolation on all nodes at
    once, bit for bit, with blocks that do not divide the nodes, stepped by the kernel and by NumPy."""
    grid, pendulum = PeriodicGrid(12, 7, 20.0), PendulumConfig()
    next_states, rewards = model_step(grid.nodes(), pendulum)
    indices, weights = grid.interpolation(next_states)
    for native in (True, False):
        blocked = grid_transitions(grid, pendulum, block=5, native=native)
        for fast, plain in zip(blocked, (indices.transpose(1, 0, 2), weights.transpose(1, 0, 2), rewards.T)):
            assert np.array_equal(fast, plain)


def test_interpolation_is_exact_for_linear_speed_and_periodic_angle():
    grid = PeriodicGrid(8, 5, 20.0)
    nodes = grid.nodes()
    speed_values = 3.0 * nodes[:, 1] + 1.0
    states = np.array([[0.3, -7.3], [-3.0, 19.9], [3.1, 0.0]])
    np.testing.assert_allclose(grid.interpolate(speed_values, states), 3.0 * states[:, 1] + 1.0)
    # θ is periodic: π + x and -π + x are the same angle
    angle_values = np.cos(nodes[:, 0])
    assert grid.interpolate(angle_values, np.array([[math.pi - 0.01, 2.0]])) == pytest.approx(
        grid.interpolate(angle_values, np.array([[-math.pi - 0.01, 2.0]]))[0])
    # outside the speed range, the edge values
    np.testing.assert_allclose(grid.interpolate(speed_values, np.array([[0.0, 50.0]])), [61.0])


def test_model_step_matches_the_simulator():
    states = np.array([[0.5, 1.0], [-2.0, -4.0]])
    next_states, rewards = model_step(states, PendulumConfig())
    for action in (0, 15, 30):
        expected, expected_rewards = step_states(states, np.full(2, action), PendulumConfig())
        np.testing.assert_array_equal(next_states[:, action], expected)
        np.testing.assert_array_equal(rewards[:, action], expected_rewards)


def test_tabular_grid_clamps_to_edge_cells():
    grid = TabularGrid()
    cells = grid.cell(np.array([[-math.pi, -15.0], [math.pi, 15.0], [0.0, 100.0], [0.0, -100.0], [0.0, 0.0]]))
    assert cells[0] == 0 and cells[1] == grid.n_cells - 1
    assert cells[2] == 30 * 31 + 15 and cells[3] == 15 and cells[4] == 15 * 31 + 15


def random_policy_return(starts, gamma):
    rng = np.random.default_rng(0)
    return rollouts(lambda s: rng.integers(0, 31, len(s)), starts).returns(gamma).mean()


def test_q_learning_beats_a_random_policy():
    """300 episodes (30,000 steps) of 3 seeds: the greedy table beats uniform random actions
    (here about 1.3 against 0.8 discounted; tabular learning on this grid is slow)."""
    config = DQNConfig(episodes=300, eval_every_episodes=300, n_eval_states=100)
    runs = q_learning([0, 1, 2], config=config)
    starts = evaluation_states(100, config.eval_seed)
    learned = np.mean([run.eval_discounted_return[-1].mean() for run in runs])
    assert learned > random_policy_return(starts, config.gamma) + 0.25
    # the greedy table policy, rolled out independently, reproduces the recorded score
    policy = tabular_policy(runs[0].parameters[TABLE], TabularGrid())
    assert rollouts(policy, starts).returns(config.gamma).mean() == pytest.approx(
        runs[0].eval_discounted_return[-1].mean())


def test_q_learning_through_the_kernel_step_is_numpys_bit_for_bit():
    config = DQNConfig(episodes=12, eval_every_episodes=4, n_eval_states=6, n_test_states=9)
    fast, plain = (q_learning([0, 3], config=config, native=native) for native in (True, False))
    for fast_run, plain_run in zip(fast, plain):
        for name in ("train_return", "loss", "eval_return", "test_return", "test_discounted_return"):
            assert np.array_equal(getattr(fast_run, name), getattr(plain_run, name)), name
        for name in ("parameters", "best_parameters"):
            assert np.array_equal(getattr(fast_run, name)[TABLE], getattr(plain_run, name)[TABLE]), name


def test_q_learning_runs_are_run_files_a_study_reads(tmp_path):
    """The tabular runs are saved as DQN's are (a run file each and a manifest), read back by
    ``Study.load`` and scored by the same table code as the variants."""
    config = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=5)
    runs = q_learning([0, 1], config=config, q_config=QLearningConfig(step_size=0.2))
    save_q_learning(tmp_path / GROUP, runs)
    loaded = load_run(tmp_path / GROUP / run_filename(runs[1].spec))
    assert loaded.spec == runs[1].spec and loaded.spec.tabular == QLearningConfig(step_size=0.2)
    np.testing.assert_array_equal(loaded.best_parameters[TABLE], runs[1].best_parameters[TABLE])
    study = Study.load(tmp_path / GROUP)
    assert study.groups == [GROUP] and study.seeds(GROUP) == [0, 1]
    assert ablation_summaries(study)[GROUP]["final weights, test states, discounted"].values == tuple(
        run.test_discounted_return[0].mean() for run in runs)
    # the best tables are the ones of the first validation maximum
    assert [run.best_index for run in runs] == [int(run.eval_discounted_return.mean(-1).argmax()) for run in runs]


def test_optimal_file_round_trips(tmp_path):
    config = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=5)
    optimal = optimal_controller(config=config, resolutions=(11, 21), progress=None)
    save_optimal(tmp_path / "o.npz", optimal)
    reloaded = load_optimal(tmp_path / "o.npz")
    assert reloaded.resolutions == [11, 21] and len(reloaded.refinement_changes()) == 1
    np.testing.assert_array_equal(reloaded.controller().policy(evaluation_states(5, 598)),
                                  optimal.controller().policy(evaluation_states(5, 598)))
    assert optimal_columns(reloaded)["checkpoint chosen on validation, test states, discounted"].std == 0.0
    assert reloaded.expected_start_value == optimal.expected_start_value and reloaded.extrapolated() is None
    assert reloaded.test_discounted_return.shape == (config.n_test_states,)


def test_lookahead_policy_beats_every_dqn_variant_at_a_reduced_budget():
    config = DQNConfig(episodes=30, eval_every_episodes=30, n_eval_states=50)
    runs = train([RunSpec(v, s, variant_config(v, config)) for v in VARIANTS for s in (0, 1)])
    best_dqn = max(run.eval_discounted_return[-1].mean() for run in runs)
    controller = value_iteration(n_theta=41, n_thetadot=41, gamma=config.gamma)
    optimum = rollouts(controller.policy, evaluation_states(50, config.eval_seed)).returns(config.gamma).mean()
    assert optimum > best_dqn


def test_the_tied_states_are_those_whose_table_cell_holds_one_value_for_every_action():
    from pendulum_dqn.analysis.evaluation import StateGrid
    from pendulum_dqn.analysis.figures import policy_heatmap
    from pendulum_dqn.analysis.readouts import tied_table_states

    config = DQNConfig(episodes=4, eval_every_episodes=2, n_eval_states=5)
    run = q_learning([0], config=config)[0]
    grid = StateGrid.regular(21)
    tied = tied_table_states(run, grid)
    table, cells = run.parameters[TABLE], run.spec.tabular.grid.cell(grid.states())
    slow = [[len(set(table[cells[row * 21 + column]].tolist())) == 1 for column in range(21)] for row in range(21)]
    assert tied.shape == grid.shape and tied.tolist() == slow  # the slow twin, state by state
    assert 0 < tied.mean() < 1  # 400 steps leave some cells untouched and update others
    torques = np.where(tied, np.nan, 1.0)
    image = policy_heatmap(torques, grid).axes[0].images[0]
    assert tuple(image.cmap.get_bad()) != tuple(image.cmap(0.5))  # a NaN state has a colour of its own
