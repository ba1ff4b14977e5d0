"""Tabular Q-learning on a discretised state, vectorised across seeds.

The course's tabular homework (the grid is agent/tabular.py's). Each seed learns on the
continuous pendulum with the same γ, ε schedule, number of steps and random streams (resets,
exploration) as a DQN run of that seed, and goes through the same evaluation protocol
(training/protocol.py): the same validation and test states, the same checkpoint rule, the
same :class:`RunResult`, saved in the same run format.
"""

from __future__ import annotations

import time

import numpy as np

from ..agent.config import DQNConfig
from ..agent.schedules import epsilon_at
from ..agent.streams import RunStreams
from ..agent.tabular import TABLE, QLearningConfig, greedy_tables_policy
from ..analysis.evaluation import rollouts
from ..env.dynamics import PendulumConfig
from ..training.protocol import EvaluationProtocol, RunResult, RunSpec
from .model import pendulum_stepper

GROUP = "q-learning"
"""The group of the tabular runs (``RunSpec.group``), in their specs, files and the tables' columns."""


class TabularRuns:
    """R tables on one grid, learned in lockstep: the protocol's learner (training/protocol.py)."""

    def __init__(self, n_runs: int, q_config: QLearningConfig, gamma: float, pendulum: PendulumConfig, advance):
        self.grid, self.gamma, self.pendulum, self.advance = q_config.grid, gamma, pendulum, advance
        self.tables = np.zeros((n_runs, q_config.grid.n_cells, pendulum.n_actions))
        """(R, n_cells, n_actions) float64, Q of every run's cells."""

    def parameters(self) -> dict[str, np.ndarray]:
        return {TABLE: self.tables.copy()}

    def greedy_values(self, states: np.ndarray) -> np.ndarray:
        """max_a Q(s, a) (R, N) of the tables at the cells of (R, N, 2) states."""
        return self.tables[np.arange(len(self.tables))[:, None], self.grid.cell(states)].max(-1)

    def greedy_returns(self, initial_states: np.ndarray, parameters: dict[str, np.ndarray] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Undiscounted and discounted returns (R, N) of the greedy tables' episodes from (R, N, 2)."""
        tables = self.tables if parameters is None else parameters[TABLE]
        episodes = rollouts(greedy_tables_policy(tables, self.grid), initial_states, self.pendulum, step=self.advance)
        return episodes.returns(), episodes.returns(self.gamma)


def q_learning(seeds: list[int], *, config: DQNConfig = DQNConfig(), q_config: QLearningConfig = QLearningConfig(),
               pendulum: PendulumConfig = PendulumConfig(), progress=None, native: bool = True) -> list[RunResult]:
    """Train one table per seed in lockstep for ``config.episodes`` episodes; one result per seed.

    The pendulums step through the compiled kernel's C step (``native``, the same bits as
    NumPy's, faster on a few dozen states: benchmarks/bench_components.py), or NumPy's.
    ``progress`` is called after each episode as :func:`training.trainer.train` calls it.
    """
    started = time.perf_counter()
    specs = [RunSpec(GROUP, seed, config, q_config) for seed in seeds]
    advance = pendulum_stepper(pendulum, native=native)
    n_runs, horizon, grid = len(seeds), pendulum.horizon, q_config.grid
    runs = TabularRuns(n_runs, q_config, config.gamma, pendulum, advance)
    tables, run_index = runs.tables, np.arange(n_runs)
    protocol = EvaluationProtocol(runs, config, pendulum, n_runs)
    streams = [RunStreams(seed) for seed in seeds]
    rewards = np.zeros((config.episodes, n_runs, horizon))
    squared_td_errors = np.zeros((config.episodes, n_runs))
    epsilons = np.zeros(config.episodes)
    step = 0
    for episode in range(config.episodes):
        draws = [s.episode(pendulum=pendulum, batch_size=1) for s in streams]
        states = np.stack([d.initial_state for d in draws])
        explore = np.stack([d.explore_uniforms for d in draws])  # (R, H)
        random_actions = np.stack([d.random_actions for d in draws])
        epsilons[episode] = epsilon_at(step, config)
        cells = grid.cell(states)
        for t in range(horizon):
            greedy = tables[run_index, cells].argmax(-1)
            actions = np.where(explore[:, t] < epsilon_at(step, config), random_actions[:, t], greedy)
            states, rewards[episode, :, t] = advance(states, actions)
            next_cells = grid.cell(states)  # the next step's cells too
            # bootstrapped on every step, the truncated last one included
            targets = rewards[episode, :, t] + config.gamma * tables[run_index, next_cells].max(-1)
            td_errors = targets - tables[run_index, cells, actions]
            tables[run_index, cells, actions] += q_config.step_size * td_errors
            squared_td_errors[episode] += td_errors ** 2
            cells = next_cells
            step += 1
        protocol.after_episode(episode + 1)
        if progress is not None:
            progress({"episode": episode + 1, "steps": step, "mean_return": float(rewards[episode].sum(-1).mean())})
    return protocol.results(specs, rewards=rewards, loss=squared_td_errors / horizon, epsilon=epsilons,
                            started=started)
