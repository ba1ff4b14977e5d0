"""A saved run's greedy policy, as a plain function of states."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from ..agent.network import single_q_values
from .store import load_run


def greedy_policy(parameters: dict[str, np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    """argmax_a Q(s, a) of one network: float states (N, 2) to int64 actions (N,)."""
    def policy(states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != 2:
            raise ValueError(f"states must have shape (N, 2), got {states.shape}")
        with torch.no_grad():
            return single_q_values(parameters, torch.from_numpy(states)).argmax(-1).numpy()

    return policy


def load_policy(path: str | Path) -> Callable[[np.ndarray], np.ndarray]:
    """The greedy policy of the run saved at ``path`` (no arbitrary unpickling)."""
    return greedy_policy(load_run(path).parameters)
