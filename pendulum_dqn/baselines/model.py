"""The known pendulum model on a grid: transitions and bilinear interpolation.

Used by value iteration and its lookahead policy. θ is periodic; θ̇ is clamped to the
grid's range, so values outside it are those of the edge.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..env.dynamics import PendulumConfig, reward_of_state, rk4_step, torque_of_action, wrap_angle

NODE_BLOCK = 1 << 14
"""Nodes whose transitions ``grid_transitions`` computes at once: RK4's temporaries for them stay in cache."""


def model_step(states: np.ndarray, pendulum: PendulumConfig) -> tuple[np.ndarray, np.ndarray]:
    """Every action from every state: next states (N, A, 2) and rewards (N, A), both float64."""
    torques = torque_of_action(np.arange(pendulum.n_actions), pendulum)[None, :]
    theta, thetadot = rk4_step(states[:, :1], states[:, 1:], torques, pendulum)
    theta = wrap_angle(theta)
    return np.stack([theta, thetadot], axis=-1), reward_of_state(theta, thetadot, pendulum)


@dataclasses.dataclass(frozen=True)
class PeriodicGrid:
    """Nodes θ_i = -π + i·2π/n_theta (periodic), θ̇_j evenly over [-speed_limit, speed_limit]."""

    n_theta: int
    n_thetadot: int
    speed_limit: float

    def __post_init__(self):
        if self.n_theta < 4 or self.n_thetadot < 2:
            raise ValueError(f"grid too coarse: {self.n_theta} × {self.n_thetadot}")

    @property
    def theta(self) -> np.ndarray:
        return -math.pi + np.arange(self.n_theta) * (2 * math.pi / self.n_theta)

    @property
    def thetadot(self) -> np.ndarray:
        return np.linspace(-self.speed_limit, self.speed_limit, self.n_thetadot)

    def nodes(self) -> np.ndarray:
        """(n_thetadot · n_theta, 2), θ varying fastest."""
        theta, thetadot = np.meshgrid(self.theta, self.thetadot)
        return np.stack([theta.ravel(), thetadot.ravel()], axis=-1)

    def interpolation(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Node indices (..., 4) and bilinear weights (..., 4) of states (..., 2)."""
        theta_position = (wrap_angle(states[..., 0]) + math.pi) / (2 * math.pi / self.n_theta)
        speed_step = 2 * self.speed_limit / (self.n_thetadot - 1)
        speed_position = (np.clip(states[..., 1], -self.speed_limit, self.speed_limit) + self.speed_limit) / speed_step
        i0 = np.floor(theta_position).astype(np.int64)
        j0 = np.minimum(np.floor(speed_position).astype(np.int64), self.n_thetadot - 2)
        ft, fs = theta_position - i0, speed_position - j0
        i0, i1 = i0 % self.n_theta, (i0 + 1) % self.n_theta
        indices = np.stack([j0 * self.n_theta + i0, j0 * self.n_theta + i1,
                            (j0 + 1) * self.n_theta + i0, (j0 + 1) * self.n_theta + i1], axis=-1)
        weights = np.stack([(1 - ft) * (1 - fs), ft * (1 - fs), (1 - ft) * fs, ft * fs], axis=-1)
        return indices, weights

    def interpolate(self, values: np.ndarray, states: np.ndarray) -> np.ndarray:
        """Bilinear interpolation of node values (n_nodes,) at states (..., 2)."""
        indices, weights = self.interpolation(states)
        return (values[indices] * weights).sum(-1)


def grid_transitions(grid: PeriodicGrid, pendulum: PendulumConfig, block: int = NODE_BLOCK
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every action from every node of ``grid``, action-major: the four nodes around each next state
    (A, N, 4), their bilinear weights (A, N, 4) and the rewards (A, N).

    ``model_step`` and ``PeriodicGrid.interpolation`` run on a block of nodes at a time. They work
    element by element, so the values are those of one call on all nodes, at a fraction of the
    memory traffic. Action-major rows let a Bellman backup take its maximum over A contiguous
    vectors (``value_iteration.backup``)."""
    nodes = grid.nodes()
    n_actions = pendulum.n_actions
    successors = np.empty((n_actions, len(nodes), 4), dtype=np.int64)
    weights = np.empty((n_actions, len(nodes), 4))
    rewards = np.empty((n_actions, len(nodes)))
    for start in range(0, len(nodes), block):
        part = slice(start, start + block)
        next_states, rewards_part = model_step(nodes[part], pendulum)  # (b, A, 2), (b, A)
        indices, weights_part = grid.interpolation(next_states)  # (b, A, 4) each
        successors[:, part], weights[:, part] = indices.transpose(1, 0, 2), weights_part.transpose(1, 0, 2)
        rewards[:, part] = rewards_part.T
    return successors, weights, rewards
