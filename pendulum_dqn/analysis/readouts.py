"""The quantities the notebooks read off runs and maps, apart from the sentences that word them
(``analysis.narration``): a seed's late TD loss, the step its greedy policy first reaches upright
from rest, a torque map's share at the limit, and the states where a tabular policy has no choice.
"""

from __future__ import annotations

import numpy as np

from ..agent.tabular import TABLE
from ..storage.study import Study
from .evaluation import Rollouts, StateGrid
from .views import run_view


def first_upright_step(rollout: Rollouts, index: int = 0) -> int | None:
    """The first step (1-based) whose reward is +1 (|θ| < 0.1π) in episode ``index``; None if none."""
    upright = np.flatnonzero(rollout.rewards[index] > 0)
    return int(upright[0]) + 1 if len(upright) else None


def swing_ups(study: Study, variant: str) -> list[int | None]:
    """Per seed, the first upright step of its final greedy policy from hanging down at rest."""
    return [first_upright_step(run_view(run).example_rollout()) for run in study.runs[variant]]


def tied_table_states(run, grid: StateGrid) -> np.ndarray:
    """For a tabular run (RunSpec.tabular): (n_thetadot, n_theta), True where the grid state's table cell holds
    the same value for every action (never updated, or updated alike), so that its greedy action is the
    argmax's first by default rather than a choice."""
    table = run.parameters[TABLE]  # (cells, A)
    values = table[run.spec.tabular.grid.cell(grid.states())]  # (n_thetadot · n_theta, A), θ fastest
    return np.all(values == values[:, :1], axis=1).reshape(grid.shape)


def late_loss(study: Study, variant: str) -> np.ndarray:
    """(S,) each seed's mean TD loss over the last tenth of its episodes."""
    loss = study.stacked(variant, "loss")  # (S, E)
    return loss[:, -max(1, loss.shape[1] // 10):].mean(1)


def full_torque_share(torques: np.ndarray, max_torque: float = 5.0) -> float:
    """The share of a torque map (n_thetadot, n_theta) in N·m at either limit, where a bang-bang policy mostly is."""
    return float(np.mean(np.isclose(np.abs(torques), max_torque)))
