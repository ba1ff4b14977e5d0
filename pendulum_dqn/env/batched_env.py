"""N pendulums stepped at once in torch, with episodes: resets, a step counter, truncation.

The physics is :func:`pendulum_dqn.env.dynamics.step_states`, which the torch engine calls
directly (on NumPy arrays for CPU runs, torch tensors on a GPU; the CPU kernel steps its C
twin); this class adds the episode bookkeeping for users who want the batched form of the
Gymnasium environment.
The state lives in float64: float32 cannot hold the 1e-5-per-step agreement with the
exact ODE solution that the study requires (dynamics.PendulumConfig.integrator_substeps).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from .dynamics import PendulumConfig, sample_initial_states, step_states, wrap_angle


class BatchedPendulum:
    """N independent pendulums in lockstep, each with its own reset generator.

    All N share the step counter, so all are truncated together at ``config.horizon``.
    Pendulum i resets from ``make_rng(seeds[i])``, the generator the Gymnasium form uses
    for ``reset(seed=seeds[i])``, so both forms see the same reset sequence.
    """

    def __init__(self, *, rngs: Sequence[np.random.Generator], config: PendulumConfig = PendulumConfig(),
                 device: str | torch.device = "cpu"):
        if len(rngs) == 0:
            raise ValueError("BatchedPendulum needs at least one generator")
        self.config = config
        self.device = torch.device(device)
        self.rngs = list(rngs)
        self.states = torch.zeros(len(self.rngs), 2, dtype=torch.float64, device=self.device)
        self.elapsed_steps = 0

    @property
    def n(self) -> int:
        return len(self.rngs)

    def reset(self, states: np.ndarray | torch.Tensor | None = None) -> torch.Tensor:
        """Start new episodes, from ``states`` (N, 2) if given, else one draw per generator."""
        if states is None:
            states = np.concatenate([sample_initial_states(rng, 1, self.config) for rng in self.rngs])
        states = torch.as_tensor(states, dtype=torch.float64, device=self.device)
        if states.shape != (self.n, 2):
            raise ValueError(f"reset states must have shape ({self.n}, 2), got {tuple(states.shape)}")
        self.states = torch.stack([wrap_angle(states[:, 0]), states[:, 1]], dim=-1)
        self.elapsed_steps = 0
        return self.states

    def step(self, actions: torch.Tensor, *, check: bool = True
             ) -> tuple[torch.Tensor, torch.Tensor, bool]:
        """Apply one action per pendulum.

        Args:
            actions: (N,) integer tensor. ``check`` validates its range, which costs a
                device synchronisation; callers that build actions by argmax or randint
                pass ``check=False``.
        Returns:
            next states (N, 2) float64, rewards (N,) float64, and whether the episode
            is truncated after this step.
        """
        if self.elapsed_steps >= self.config.horizon:
            raise RuntimeError("episode is over: call reset() before step()")
        if actions.shape != (self.n,) or actions.dtype in (torch.bool,) or actions.is_floating_point():
            raise ValueError(f"actions must be an integer tensor of shape ({self.n},), "
                             f"got {actions.dtype} {tuple(actions.shape)}")
        if check and bool(((actions < 0) | (actions >= self.config.n_actions)).any()):
            raise ValueError(f"actions must lie in [0, {self.config.n_actions - 1}]")
        self.states, rewards = step_states(self.states, actions.to(self.device), self.config)
        self.elapsed_steps += 1
        return self.states, rewards, self.elapsed_steps == self.config.horizon
