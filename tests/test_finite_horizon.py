"""The 100-step optimum: backward induction against plain loops and exhaustive search."""

import itertools

import numpy as np
import pytest

from pendulum_dqn.agent.streams import evaluation_states
from pendulum_dqn.analysis import phase2_plan
from pendulum_dqn.baselines import finite_horizon
from pendulum_dqn.baselines.finite_horizon import (
    backward_induction,
    finite_horizon_optimum,
    greedy_returns,
    halving_grids,
    lookahead,
)
from pendulum_dqn.baselines.model import PeriodicGrid, model_step
from pendulum_dqn.env.dynamics import PendulumConfig, step_states

PENDULUM = PendulumConfig()
GAMMA = 0.95


def plain_backward_induction(grid, gamma, steps):
    """V_k(node) = max_a [r(s') + γ V_{k−1}(s')], node by node and action by action."""
    nodes = grid.nodes()
    values = [np.zeros(len(nodes))]
    for _ in range(steps):
        previous, current = values[-1], np.empty(len(nodes))
        for i, node in enumerate(nodes):
            next_states, rewards = model_step(node[None], PENDULUM)
            current[i] = max(rewards[0, a] + gamma * grid.interpolate(previous, next_states[0, a])
                             for a in range(PENDULUM.n_actions))
        values.append(current)
    return np.stack(values)


def test_backward_induction_is_the_plain_recursion():
    grid = PeriodicGrid(8, 9, 20.0)
    np.testing.assert_allclose(backward_induction(grid, GAMMA, 3, PENDULUM), plain_backward_induction(grid, GAMMA, 3),
                               rtol=0, atol=1e-12)


def test_short_horizons_are_exhaustive_search():
    """One step: V_1 is the best reward, exact on any grid. Two steps from exact states: the grid's
    value lies within its interpolation of the best over all 31² action pairs, and the greedy policy,
    a feasible one, returns no more than that best."""
    states = evaluation_states(6, 11)
    grid = PeriodicGrid(200, 201, 20.0)
    values = backward_induction(grid, GAMMA, 1, PENDULUM)
    exhaustive_one = model_step(states, PENDULUM)[1].max(-1)
    np.testing.assert_array_equal(lookahead(grid, values[0], states, GAMMA, PENDULUM).max(-1), exhaustive_one)

    def two_step_return(state, first, second):
        after, reward = step_states(state[None], np.array([first]), PENDULUM)
        _, again = step_states(after, np.array([second]), PENDULUM)
        return reward[0] + GAMMA * again[0]

    exhaustive = np.array([max(two_step_return(state, a, b) for a, b in
                               itertools.product(range(PENDULUM.n_actions), repeat=2)) for state in states])
    greedy = greedy_returns(grid, values, states, GAMMA, PENDULUM)
    assert np.all(greedy <= exhaustive + 1e-12)
    grid_value = lookahead(grid, values[1], states, GAMMA, PENDULUM).max(-1)
    assert np.abs(grid_value - exhaustive).max() <= 1.0  # one reward unit: a state near the upright band's edge


def test_the_optimum_converges_and_bounds_its_greedy_policy():
    states = evaluation_states(20, 3)
    result = finite_horizon_optimum(states, halving_grids(25, 3), gamma=GAMMA, horizon=20, pendulum=PENDULUM)
    assert len(result.means) == 3 and result.per_state.shape == (20,)
    assert result.error_bound == pytest.approx(abs(result.optimum - result.means[-1]))
    with pytest.raises(ValueError, match="three grids"):
        finite_horizon_optimum(states, halving_grids(25, 2), gamma=GAMMA, horizon=20)


@pytest.mark.integration
def test_the_plans_optimum_is_the_one_the_code_computes():
    """The optimum phase 2's plan records, computed again from the model and its test states (about a
    minute and 4 GB): the same number to the digits recorded, within the plan's error bound, above the
    feasible greedy policy's return and within the bound of it."""
    states = evaluation_states(phase2_plan.N_TEST_STATES, phase2_plan.TEST_SEED, PENDULUM)
    result = finite_horizon_optimum(states, phase2_plan.OPTIMUM_GRIDS, gamma=GAMMA,
                                    horizon=phase2_plan.OPTIMUM_HORIZON, pendulum=PENDULUM)
    assert round(result.optimum, 4) == phase2_plan.OPTIMUM
    assert result.error_bound < phase2_plan.OPTIMUM_MAX_ERROR
    assert result.optimum - result.error_bound <= result.greedy_return <= result.optimum


def test_the_optimum_is_saved_and_loaded_whole_and_summarised(tmp_path):
    states = np.array([[3.0, 0.0], [0.1, -1.0]])
    result = finite_horizon.finite_horizon_optimum(states, ((8, 9), (16, 17), (32, 33)), gamma=0.95, horizon=3)
    finite_horizon.save_finite_horizon(tmp_path / "optimum.npz", result)
    loaded = finite_horizon.load_finite_horizon(tmp_path / "optimum.npz")
    assert loaded.grids == result.grids and loaded.means == result.means and loaded.optimum == result.optimum
    assert loaded.per_state.tobytes() == result.per_state.tobytes()
    summary = finite_horizon.finite_horizon_summary(loaded)
    assert summary["optimum"] == result.optimum and summary["per_state"] == list(result.per_state)
    assert summary["grids"] == [[8, 9], [16, 17], [32, 33]] and summary["states"] == 2
