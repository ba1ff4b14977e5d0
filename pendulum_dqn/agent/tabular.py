"""The tabular learner's pieces: a grid of cells over the state and a table of Q values on it.

The course's tabular homework: a 31 × 31 grid over θ ∈ [-π, π] × θ̇ ∈ [-15, 15], values
outside clamped to the edge cells, learned by one-step Q-learning with a constant step size
(``baselines.q_learning``). A table is an array (n_cells, n_actions); R tables stacked are
(R, n_cells, n_actions), as R networks' weights are stacked.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

TABLE = "q"
"""The name of a tabular run's one parameter array, the table, in its run file."""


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
    """What a tabular run needs besides the protocol's settings (``DQNConfig``'s γ, ε, episodes, evaluation)."""

    step_size: float = 0.1
    """α of the tabular update; not fixed by the course report, a common choice for this
    homework's table (a constant, so late transitions count as much as early ones)."""
    grid: TabularGrid = TabularGrid()

    def __post_init__(self):
        if not (isinstance(self.step_size, float) and 0 < self.step_size <= 1):
            raise ValueError(f"step_size must lie in (0, 1], got {self.step_size!r}")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, fields: dict[str, Any]) -> QLearningConfig:
        return cls(step_size=fields["step_size"], grid=TabularGrid(**fields["grid"]))


def tabular_policy(table: np.ndarray, grid: TabularGrid):
    """Greedy policy of one table (n_cells, n_actions): states (N, 2) → actions (N,)."""
    return lambda states: table[grid.cell(np.asarray(states))].argmax(-1)


def tabular_value(table: np.ndarray, grid: TabularGrid):
    """max_a Q(s, a) of one table: states (N, 2) → values (N,)."""
    return lambda states: table[grid.cell(np.asarray(states))].max(-1)


def greedy_tables_policy(tables: np.ndarray, grid: TabularGrid):
    """The greedy policies of R tables (R, n_cells, n_actions) at once: states (R, N, 2) → actions (R, N)."""
    run_index = np.arange(len(tables))[:, None]
    return lambda states: tables[run_index, grid.cell(states)].argmax(-1)
