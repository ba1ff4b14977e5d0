"""R replay ring buffers in one preallocated tensor, one ring per run, written in lockstep.

Every run stores one transition per environment step, so the write position of run r
after ``step`` stores is ``step % capacity[r]`` and its fill level ``min(step, capacity[r])``:
both are known on the host without reading the device. No terminal flag is stored: the
pendulum never terminates, and the 100-step limit is bootstrapped through.

A transition is packed into one float32 row (θ, θ̇, action, reward, θ', θ̇'), so a step
writes and a minibatch reads with one indexing operation each; actions (< 2^24) and
rewards (0, 1, -100) are exact in float32.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

OBSERVATION, ACTION, REWARD, NEXT_OBSERVATION = slice(0, 2), 2, 3, slice(4, 6)
ROW = 6


class BatchedReplay:
    """Transitions (s, a, r, s') of R runs; run r keeps its latest ``capacities[r]``."""

    def __init__(self, capacities: Sequence[int], *, device: torch.device):
        self.capacities = np.asarray(capacities, dtype=np.int64)  # (R,)
        n_runs, self.largest = len(self.capacities), int(self.capacities.max())
        self.rows = torch.zeros(n_runs * self.largest, ROW, device=device)  # run r owns rows r·largest ...
        self._offsets = np.arange(n_runs, dtype=np.int64) * self.largest
        self._offsets_device = torch.as_tensor(self._offsets, device=device)[:, None]  # (R, 1)
        self.stored = 0

    def sizes(self) -> np.ndarray:
        """Transitions each run holds; shape (R,)."""
        return np.minimum(self.stored, self.capacities)

    def add(self, observations: torch.Tensor, actions: torch.Tensor, rewards: torch.Tensor,
            next_observations: torch.Tensor) -> None:
        """One transition per run: observations (R, 2), actions (R,), rewards (R,), next (R, 2)."""
        dtype = observations.dtype
        rows = torch.cat([observations, actions[:, None].to(dtype), rewards[:, None].to(dtype), next_observations],
                         dim=1)  # (R, 6)
        positions = torch.as_tensor(self._offsets + self.stored % self.capacities, device=self.rows.device)
        self.rows.index_copy_(0, positions, rows)
        self.stored += 1

    def sample(self, uniforms: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """A minibatch per run from uniform draws in [0, 1), shape (R, B).

        Index ``floor(u · size)`` is uniform over the run's stored transitions; drawing
        u from each run's own generator keeps a run's sample independent of the batch.
        Returns observations (R, B, 2), actions (R, B) int64, rewards (R, B), next (R, B, 2).
        """
        sizes = self.sizes()
        size_tensor = torch.as_tensor(sizes, device=uniforms.device, dtype=uniforms.dtype)[:, None]
        # u < 1, but u·size can round up to size itself in floating point
        indices = torch.minimum((uniforms * size_tensor).to(torch.int64),
                                torch.as_tensor(sizes - 1, device=uniforms.device)[:, None])
        rows = self.rows.index_select(0, (indices + self._offsets_device).view(-1)).view(*indices.shape, ROW)
        return (rows[..., OBSERVATION], rows[..., ACTION].to(torch.int64), rows[..., REWARD],
                rows[..., NEXT_OBSERVATION])

    def transitions(self, run: int) -> tuple[torch.Tensor, ...]:
        """Run ``run``'s stored transitions in slot order: observations (n, 2), actions (n,), rewards (n,),
        next observations (n, 2)."""
        rows = self.rows[run * self.largest: run * self.largest + int(self.sizes()[run])]
        return rows[:, OBSERVATION], rows[:, ACTION].to(torch.int64), rows[:, REWARD], rows[:, NEXT_OBSERVATION]
