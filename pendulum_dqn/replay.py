"""R replay ring buffers in preallocated tensors, one per run, all written in lockstep.

Every run stores one transition per environment step, so the write position of run r
after ``step`` stores is ``step % capacity[r]`` and its fill level ``min(step, capacity[r])``:
both are known on the host without reading the device. No terminal flag is stored: the
pendulum never terminates, and the 100-step limit is bootstrapped through.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch


class BatchedReplay:
    """Transitions (s, a, r, s') of R runs; run r keeps its latest ``capacities[r]``."""

    def __init__(self, capacities: Sequence[int], *, device: torch.device, observation_size: int = 2):
        self.capacities = np.asarray(capacities, dtype=np.int64)  # (R,)
        n_runs, largest = len(self.capacities), int(self.capacities.max())
        self.observations = torch.zeros(n_runs, largest, observation_size, device=device)
        self.actions = torch.zeros(n_runs, largest, dtype=torch.int64, device=device)
        self.rewards = torch.zeros(n_runs, largest, device=device)
        self.next_observations = torch.zeros(n_runs, largest, observation_size, device=device)
        self._runs = torch.arange(n_runs, device=device)
        self._capacities = torch.as_tensor(self.capacities, device=device)
        self.stored = 0

    def sizes(self) -> np.ndarray:
        """Transitions each run holds; shape (R,)."""
        return np.minimum(self.stored, self.capacities)

    def add(self, observations: torch.Tensor, actions: torch.Tensor, rewards: torch.Tensor,
            next_observations: torch.Tensor) -> None:
        """One transition per run: observations (R, 2), actions (R,), rewards (R,), next (R, 2)."""
        positions = torch.remainder(torch.full_like(self._capacities, self.stored), self._capacities)
        self.observations[self._runs, positions] = observations
        self.actions[self._runs, positions] = actions
        self.rewards[self._runs, positions] = rewards
        self.next_observations[self._runs, positions] = next_observations
        self.stored += 1

    def sample(self, uniforms: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """A minibatch per run from uniform draws in [0, 1), shape (R, B).

        Index ``floor(u · size)`` is uniform over the run's stored transitions; drawing
        u from each run's own generator keeps a run's sample independent of the batch.
        Returns observations (R, B, 2), actions (R, B), rewards (R, B), next (R, B, 2).
        """
        sizes = torch.as_tensor(self.sizes(), device=uniforms.device, dtype=uniforms.dtype)
        # u < 1, but u·size can round up to size itself in floating point
        indices = torch.minimum((uniforms * sizes[:, None]).to(torch.int64), sizes[:, None].to(torch.int64) - 1)
        runs = self._runs[:, None]
        return (self.observations[runs, indices], self.actions[runs, indices],
                self.rewards[runs, indices], self.next_observations[runs, indices])
