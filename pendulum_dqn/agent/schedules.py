"""Schedules as pure functions of the global environment step (or update) count."""

from __future__ import annotations

import math

import numpy as np

from .config import DQNConfig


def epsilon_at(step: int, config: DQNConfig) -> float:
    """Exploration rate for environment step ``step`` (0-based)."""
    span = config.epsilon_start - config.epsilon_end
    if config.epsilon_schedule == "linear":
        remaining = max(0.0, 1.0 - step / config.epsilon_anneal_steps)
        return config.epsilon_end + span * remaining
    return config.epsilon_end + span * math.exp(-step / config.epsilon_decay_steps)


def learning_starts(config: DQNConfig) -> int:
    """Transitions stored before the first gradient step: one minibatch."""
    return config.batch_size


def target_copy_due(update: int, target_periods: np.ndarray) -> np.ndarray:
    """Which runs re-copy their target after gradient step ``update`` (1-based); periods (R,) → bool (R,).

    With a period of 1 this is every step: the next target equals the online network,
    which is what the course means by "no target network" (agent.config.VARIANTS).
    """
    return update % np.asarray(target_periods) == 0


def evaluation_due(episode: int, config: DQNConfig) -> bool:
    """Whether a greedy evaluation follows training episode ``episode`` (1-based)."""
    return episode % config.eval_every_episodes == 0
