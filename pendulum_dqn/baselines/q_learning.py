"""Tabular Q-learning on a discretised state, vectorised across seeds.

The course's tabular homework: a 31 × 31 grid over θ ∈ [-π, π] × θ̇ ∈ [-15, 15], values
outside clamped to the edge cells. Each seed learns on the continuous pendulum with the
same γ, ε schedule, number of steps and random streams (resets, exploration) as a DQN
run of that seed, and is scored greedily on the same evaluation states.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..agent.config import DQNConfig
from ..agent.schedules import epsilon_at, evaluation_due
from ..agent.streams import RunStreams, evaluation_states
from ..analysis.evaluation import rollouts
from ..env.dynamics import PendulumConfig
from ..training.native.kernel import pendulum_stepper
from ..training.trainer import improved


@dataclasses.dataclass(frozen=True)
class TabularGrid:
    """Cells of equal width over θ ∈ [-π, π] × θ̇ ∈ [-speed_limit, speed_limit]."""

    n_theta: int = 31
    """Cells along θ (the course's tabular homework)."""
    n_thetadot: int = 31
    """Cells along θ̇ (the course's tabular homework)."""
    speed_limit: float = 15.0
    """Half-range of θ̇; faster states fall into the edge cells."""

    @property
    def n_cells(self) -> int:
        return self.n_theta * self.n_thetadot

    def cell(self, states: np.ndarray) -> np.ndarray:
        """Cell index of states (..., 2), θ fastest; (...,) int64."""
        i = np.floor((states[..., 0] + math.pi) / (2 * math.pi) * self.n_theta).astype(np.int64)
        j = np.floor((states[..., 1] + self.speed_limit) / (2 * self.speed_limit) * self.n_thetadot).astype(np.int64)
        return np.clip(j, 0, self.n_thetadot - 1) * self.n_theta + np.clip(i, 0, self.n_theta - 1)


@dataclasses.dataclass(frozen=True)
class QLearningConfig:
    step_size: float = 0.1
    """α of the tabular update; not fixed by the course report, a common choice for this
    homework's table (a constant, so late transitions count as much as early ones)."""
    grid: TabularGrid = TabularGrid()

    def __post_init__(self):
        if not (isinstance(self.step_size, float) and 0 < self.step_size <= 1):
            raise ValueError(f"step_size must lie in (0, 1], got {self.step_size!r}")


@dataclasses.dataclass
class QLearningResult:
    seeds: list[int]
    tables: np.ndarray
    """(S, n_cells, n_actions) float64 learned Q."""
    train_return: np.ndarray
    """(S, E) undiscounted training returns."""
    eval_episodes: np.ndarray
    """(V,)"""
    eval_return: np.ndarray
    """(S, V, n_states)"""
    eval_discounted_return: np.ndarray
    """(S, V, n_states)"""
    best_index: np.ndarray
    """(S,) the evaluation chosen on validation, as DQN's (training.trainer.RunResult.best_index)."""
    best_tables: np.ndarray
    """(S, n_cells, n_actions) the tables at that evaluation."""
    test_return: np.ndarray
    """(S, 2, T) undiscounted greedy return from each test state, of the final and the best tables."""
    test_discounted_return: np.ndarray
    """(S, 2, T)"""
    wall_time_s: float


def tabular_policy(table: np.ndarray, grid: TabularGrid):
    """Greedy policy of one table: states (N, 2) → actions (N,)."""
    return lambda states: table[grid.cell(np.asarray(states))].argmax(-1)


def greedy_tables_policy(tables: np.ndarray, grid: TabularGrid):
    """The greedy policies of S tables at once: states (S, N, 2) → actions (S, N)."""
    seed_index = np.arange(len(tables))[:, None]
    return lambda states: tables[seed_index, grid.cell(states)].argmax(-1)


def q_learning(seeds: list[int], *, config: DQNConfig = DQNConfig(), q_config: QLearningConfig = QLearningConfig(),
               pendulum: PendulumConfig = PendulumConfig(), progress=None, native: bool = True) -> QLearningResult:
    """Train one table per seed in lockstep for ``config.episodes`` episodes.

    The pendulums step through the compiled kernel's C step (``native``, the same bits as
    NumPy's: the study's 25 seeds took 26 s here against NumPy's 41 s), or NumPy's.
    """
    started = time.perf_counter()
    advance = pendulum_stepper(pendulum, native=native)
    grid, n_seeds, horizon = q_config.grid, len(seeds), pendulum.horizon
    streams = [RunStreams(seed) for seed in seeds]
    tables = np.zeros((n_seeds, grid.n_cells, pendulum.n_actions))
    seed_index = np.arange(n_seeds)
    starts = evaluation_states(config.n_eval_states, config.eval_seed, pendulum)
    train_return = np.zeros((n_seeds, config.episodes))
    best_score, best_index, best_tables = np.full(n_seeds, -np.inf), np.full(n_seeds, -1), tables.copy()
    eval_episodes, eval_undiscounted, eval_discounted = [], [], []
    step = 0
    for episode in range(config.episodes):
        draws = [s.episode(pendulum=pendulum, batch_size=1) for s in streams]
        states = np.stack([d.initial_state for d in draws])
        explore = np.stack([d.explore_uniforms for d in draws])  # (S, H)
        random_actions = np.stack([d.random_actions for d in draws])
        for t in range(horizon):
            cells = grid.cell(states)
            greedy = tables[seed_index, cells].argmax(-1)
            actions = np.where(explore[:, t] < epsilon_at(step, config), random_actions[:, t], greedy)
            next_states, rewards = advance(states, actions)
            # bootstrapped on every step, the truncated last one included
            targets = rewards + config.gamma * tables[seed_index, grid.cell(next_states)].max(-1)
            current = tables[seed_index, cells, actions]
            tables[seed_index, cells, actions] = current + q_config.step_size * (targets - current)
            train_return[:, episode] += rewards
            states = next_states
            step += 1
        if evaluation_due(episode + 1, config):
            episodes = rollouts(greedy_tables_policy(tables, grid), np.broadcast_to(starts, (n_seeds, *starts.shape)),
                                pendulum, step=advance)
            validation = episodes.returns(config.gamma).mean(-1)
            better = improved(validation, best_score)
            best_score[better], best_index[better] = validation[better], len(eval_episodes)
            best_tables[better] = tables[better]
            eval_episodes.append(episode + 1)
            eval_undiscounted.append(episodes.returns())
            eval_discounted.append(episodes.returns(config.gamma))
        if progress is not None:
            progress({"episode": episode + 1, "steps": step, "mean_return": float(train_return[:, episode].mean())})
    if not eval_episodes:
        best_tables = tables
    test_starts = np.broadcast_to(evaluation_states(config.n_test_states, config.test_seed, pendulum),
                                  (n_seeds, config.n_test_states, 2))
    test = [rollouts(greedy_tables_policy(chosen, grid), test_starts, pendulum, step=advance)
            for chosen in (tables, best_tables)]
    shape = (n_seeds, 0, config.n_eval_states)
    return QLearningResult(
        seeds=list(seeds), tables=tables, train_return=train_return,
        eval_episodes=np.array(eval_episodes, dtype=np.int64),
        eval_return=np.stack(eval_undiscounted, axis=1) if eval_episodes else np.zeros(shape),
        eval_discounted_return=np.stack(eval_discounted, axis=1) if eval_episodes else np.zeros(shape),
        best_index=best_index, best_tables=best_tables,
        test_return=np.stack([episodes.returns() for episodes in test], axis=1),
        test_discounted_return=np.stack([episodes.returns(config.gamma) for episodes in test], axis=1),
        wall_time_s=time.perf_counter() - started)
