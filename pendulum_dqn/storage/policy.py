"""A saved run's greedy policy, a network's or a table's, as a plain function of states."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from ..agent.network import single_q_values
from ..agent.tabular import TABLE, tabular_policy
from ..training.protocol import RunResult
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


def run_policy(run: RunResult, *, best: bool = False) -> Callable[[np.ndarray], np.ndarray]:
    """The greedy policy of a run's final parameters (or, with ``best``, of its checkpoint chosen
    on validation): states (N, 2) → actions (N,)."""
    parameters = run.best_parameters if best else run.parameters
    if run.spec.tabular is not None:
        return tabular_policy(parameters[TABLE], run.spec.tabular.grid)
    return greedy_policy(parameters)


def load_policy(path: str | Path, *, best: bool = False) -> Callable[[np.ndarray], np.ndarray]:
    """The greedy policy of the run saved at ``path`` (no arbitrary unpickling), as :func:`run_policy`."""
    return run_policy(load_run(path), best=best)
