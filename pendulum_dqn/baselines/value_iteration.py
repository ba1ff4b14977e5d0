"""The optimal controller: value iteration on the known model, and its lookahead policy.

V*(s) = max_a [r(s') + γ V*(s')] with s' the model's next state, V interpolated
bilinearly between grid nodes. The 100-step truncation is ignored: γ^100 < 0.006, so
the infinite-horizon optimum is the ceiling for every 100-step return to within that.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..env.dynamics import PendulumConfig
from .model import PeriodicGrid, grid_transitions, model_step

SPEED_LIMIT = 20.0
"""Grid range of θ̇: beyond the ±15 penalty bound, so the value of breaking it is resolved."""


@dataclasses.dataclass(frozen=True)
class ValueIterationResult:
    grid: PeriodicGrid
    values: np.ndarray
    """(n_nodes,) V* at the grid nodes."""
    iterations: int
    residual: float
    """max |V_{k+1} - V_k| at the last sweep."""
    gamma: float
    pendulum: PendulumConfig

    def value(self, states: np.ndarray) -> np.ndarray:
        """V* interpolated at states (..., 2)."""
        return self.grid.interpolate(self.values, states)

    def action_values(self, states: np.ndarray) -> np.ndarray:
        """One-step lookahead Q(s, a) = r(s') + γ V*(s') at states (N, 2); (N, A)."""
        next_states, rewards = model_step(np.asarray(states, dtype=np.float64), self.pendulum)
        return rewards + self.gamma * self.value(next_states)

    def policy(self, states: np.ndarray) -> np.ndarray:
        """The greedy lookahead action at states (N, 2); (N,) int64."""
        return self.action_values(states).argmax(-1)


def expectation_matrix(successors: np.ndarray, weights: np.ndarray):
    """The sparse (A·N, N) matrix whose product with V (N,) is E[V(s')] of every (s, a), row a·N + s,
    from action-major successors and weights (A, N, K).

    One sparse product a sweep is a few times faster than gathering values[successors] and
    summing (benchmarks/bench_components.py times both); each row adds its K terms in the same
    order, so the values are the same bits (tests/test_baselines.py).
    """
    from scipy import sparse

    n_actions, n_states, n_successors = successors.shape
    return sparse.csr_matrix(
        (weights.reshape(-1), successors.reshape(-1), np.arange(0, successors.size + 1, n_successors)),
        shape=(n_actions * n_states, n_states))


def backup(expectation, rewards: np.ndarray, values: np.ndarray, gamma: float, out: np.ndarray | None = None
           ) -> np.ndarray:
    """One Bellman optimality backup, max_a [r(s, a) + γ E[V(s')]], from the action-major
    ``expectation`` (A·N, N) and rewards (A, N); (N,). In place on the product, which is the same
    arithmetic as r + γ·(E V): IEEE addition commutes."""
    action_values = expectation @ values
    action_values *= gamma
    action_values += rewards.reshape(-1)
    return action_values.reshape(rewards.shape).max(axis=0, out=out)


def iterate(expectation, rewards: np.ndarray, *, gamma: float, tolerance: float, max_iterations: int
            ) -> tuple[np.ndarray, int, float]:
    """Backups from V = 0 until the sup-norm change < tolerance: V (N,), the sweeps made, the last change."""
    values = np.zeros(rewards.shape[1])
    residual, iteration = np.inf, 0
    while iteration < max_iterations and residual >= tolerance:
        iteration += 1
        updated = backup(expectation, rewards, values, gamma)
        residual = float(np.abs(updated - values).max())
        values = updated
    return values, iteration, residual


def bellman_iterate(rewards: np.ndarray, successors: np.ndarray, weights: np.ndarray, *, gamma: float,
                    tolerance: float = 1e-6, max_iterations: int = 5000) -> tuple[np.ndarray, int, float]:
    """Value iteration on a finite MDP whose successors are weighted sets of states.

    Args:
        rewards: (N, A) reward of taking a in s.
        successors: (N, A, K) int indices of the states s' may be (grid nodes around it).
        weights: (N, A, K) their weights (probabilities, or interpolation weights), summing to 1.
    Returns:
        V (N,), the sweeps made, and the last sweep's sup-norm change.
    """
    expectation = expectation_matrix(successors.transpose(1, 0, 2).copy(), weights.transpose(1, 0, 2).copy())
    return iterate(expectation, np.ascontiguousarray(rewards.T), gamma=gamma, tolerance=tolerance,
                   max_iterations=max_iterations)


def value_iteration(*, n_theta: int, n_thetadot: int, gamma: float, pendulum: PendulumConfig = PendulumConfig(),
                    tolerance: float = 1e-6, max_iterations: int = 5000) -> ValueIterationResult:
    """Iterate the Bellman optimality operator on the grid until the sup-norm change < tolerance."""
    if not 0 < gamma < 1:
        raise ValueError(f"value iteration needs 0 < gamma < 1, got {gamma}")
    grid = PeriodicGrid(n_theta, n_thetadot, SPEED_LIMIT)
    successors, weights, rewards = grid_transitions(grid, pendulum)  # (A, N, 4), (A, N, 4), (A, N)
    values, iterations, residual = iterate(expectation_matrix(successors, weights), rewards, gamma=gamma,
                                           tolerance=tolerance, max_iterations=max_iterations)
    return ValueIterationResult(grid=grid, values=values, iterations=iterations, residual=residual, gamma=gamma,
                                pendulum=pendulum)
