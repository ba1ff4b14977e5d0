"""What a policy does: the state grid the maps are drawn on, rollouts, visitation.

Pure functions of any policy callable (states (..., 2) → actions (...)), so the DQN runs
and the baselines go through the same code. Nothing here trains.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from ..env.dynamics import PendulumConfig, discounted_sum, step_states, torque_of_action

Policy = Callable[[np.ndarray], np.ndarray]
SPEED_RANGE = 15.0
"""The maps cover θ̇ ∈ [-15, 15], the speeds the reward allows (above 15 a step costs -100)."""


@dataclasses.dataclass(frozen=True)
class StateGrid:
    """Cell centres of a regular grid over θ ∈ [-π, π] × θ̇ ∈ [-15, 15]."""

    theta: np.ndarray
    """(n_theta,) cell centres in rad."""
    thetadot: np.ndarray
    """(n_thetadot,) cell centres in rad/s."""

    @classmethod
    def regular(cls, resolution: int | tuple[int, int] = 101) -> StateGrid:
        n_theta, n_thetadot = (resolution, resolution) if isinstance(resolution, int) else resolution
        if n_theta < 2 or n_thetadot < 2:
            raise ValueError(f"grid resolution must be at least 2 per axis, got {resolution}")
        return cls(np.linspace(-math.pi, math.pi, n_theta), np.linspace(-SPEED_RANGE, SPEED_RANGE, n_thetadot))

    def states(self) -> np.ndarray:
        """Every grid state, (n_thetadot · n_theta, 2), θ varying fastest."""
        theta, thetadot = np.meshgrid(self.theta, self.thetadot)
        return np.stack([theta.ravel(), thetadot.ravel()], axis=-1)

    @property
    def shape(self) -> tuple[int, int]:
        """(n_thetadot, n_theta): rows are speeds, columns angles, as the heat maps draw them."""
        return len(self.thetadot), len(self.theta)


@dataclasses.dataclass(frozen=True)
class Rollouts:
    """Episodes of H steps from initial states of shape (..., 2), usually (N, 2)."""

    states: np.ndarray
    """(..., H + 1, 2) float64: the initial state, then the state after each step."""
    actions: np.ndarray
    """(..., H) int64."""
    rewards: np.ndarray
    """(..., H) float64, each from the state the step arrived in."""

    def torques(self, pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
        """(..., H) torque in N·m."""
        return torque_of_action(self.actions, pendulum)

    def returns(self, gamma: float | None = None) -> np.ndarray:
        """(...) undiscounted, or with ``gamma`` discounted, return of each episode."""
        return self.rewards.sum(-1) if gamma is None else discounted_sum(self.rewards, gamma)


def rollouts(policy: Policy, initial_states: np.ndarray, pendulum: PendulumConfig = PendulumConfig(), *,
             step=None) -> Rollouts:
    """Run ``policy`` for one episode from each initial state (..., 2) in the NumPy simulator, or
    with ``step(states, actions) → (next states, rewards)`` if given (e.g.
    ``baselines.model.pendulum_stepper``, the kernel's C step: the same bits)."""
    step = step or (lambda states, actions: step_states(states, actions, pendulum))
    initial_states = np.asarray(initial_states, dtype=np.float64)
    if initial_states.ndim < 2 or initial_states.shape[-1] != 2:
        raise ValueError(f"initial states must have shape (N, 2) or (..., N, 2), got {initial_states.shape}")
    batch, horizon = initial_states.shape[:-1], pendulum.horizon
    states = np.empty((*batch, horizon + 1, 2))
    actions = np.empty((*batch, horizon), dtype=np.int64)
    rewards = np.empty((*batch, horizon))
    states[..., 0, :] = initial_states
    for t in range(horizon):
        actions[..., t] = policy(states[..., t, :])
        states[..., t + 1, :], rewards[..., t] = step(states[..., t, :], actions[..., t])
    return Rollouts(states=states, actions=actions, rewards=rewards)


def visitation_density(rollouts: Rollouts, grid: StateGrid) -> np.ndarray:
    """Fraction of all visited states (initial ones excluded) in each grid cell.

    Cells are centred on the grid points; speeds beyond ±15 are counted in the edge
    rows. Returns (n_thetadot, n_theta), summing to 1.
    """
    visited = rollouts.states[..., 1:, :].reshape(-1, 2)

    def edges(centres):
        half = (centres[1] - centres[0]) / 2
        return np.concatenate([centres - half, [centres[-1] + half]])

    speeds = np.clip(visited[:, 1], grid.thetadot[0], grid.thetadot[-1])
    counts, _, _ = np.histogram2d(speeds, visited[:, 0], bins=[edges(grid.thetadot), edges(grid.theta)])
    return counts / counts.sum()


def constant_policy(action: int) -> Policy:
    """Always ``action`` (15 is zero torque); states (..., 2) → (...)."""
    return lambda states: np.full(states.shape[:-1], action, dtype=np.int64)


def random_policy(seed: int, n_actions: int = 31) -> Policy:
    """Uniformly random actions from a generator of its own; states (..., 2) → (...)."""
    rng = np.random.default_rng(seed)
    return lambda states: rng.integers(0, n_actions, states.shape[:-1])
