"""The known pendulum model on a grid: transitions, stepped by NumPy or the kernel's C step, and
bilinear interpolation.

Used by value iteration and its lookahead policy, backward induction and tabular Q-learning. θ is
periodic; θ̇ is clamped to the grid's range, so values outside it are those of the edge.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..agent.config import DQNConfig
from ..env.dynamics import PendulumConfig, reward_of_state, rk4_step, step_states, torque_of_action, wrap_angle
from ..training.native.bindings import kernel
from ..training.native.build import NativeBuildError

NODE_BLOCK = 1 << 14
"""Nodes whose transitions ``grid_transitions`` computes at once: RK4's temporaries for them stay in cache."""


def model_step(states: np.ndarray, pendulum: PendulumConfig) -> tuple[np.ndarray, np.ndarray]:
    """Every action from every state: next states (N, A, 2) and rewards (N, A), both float64."""
    torques = torque_of_action(np.arange(pendulum.n_actions), pendulum)[None, :]
    theta, thetadot = rk4_step(states[:, :1], states[:, 1:], torques, pendulum)
    theta = wrap_angle(theta)
    return np.stack([theta, thetadot], axis=-1), reward_of_state(theta, thetadot, pendulum)


def pendulum_stepper(pendulum: PendulumConfig, *, native: bool = True):
    """``step(states (..., 2), actions (...)) → (next states, rewards)`` like ``dynamics.step_states``,
    through the kernel's C step: the same bits (tests/test_native.py), without NumPy's ~300
    array operations a call, which dominate on a few dozen states. NumPy's own step if not
    ``native`` or where the kernel cannot be built (no C compiler)."""
    def numpy_step(states: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return step_states(states, actions, pendulum)

    if not native:
        return numpy_step
    try:
        compiled = kernel(DQNConfig.hidden_size, pendulum.n_actions, DQNConfig.batch_size)
    except NativeBuildError:
        return numpy_step

    def step(states: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        stepped = np.array(states, dtype=np.float64).reshape(-1, 2)  # a copy, stepped in place
        rewards = compiled.pendulum_steps(stepped, np.ascontiguousarray(actions, dtype=np.int64).reshape(-1),
                                          pendulum)
        return stepped.reshape(np.shape(states)), rewards.reshape(np.shape(actions))

    return step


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


def grid_transitions(grid: PeriodicGrid, pendulum: PendulumConfig, block: int = NODE_BLOCK, *, native: bool = True
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every action from every node of ``grid``, action-major: the four nodes around each next state
    (A, N, 4), their bilinear weights (A, N, 4) and the rewards (A, N).

    ``model_step``'s transitions, stepped by ``pendulum_stepper`` (the kernel's C step where it
    builds: the same bits, about twice as fast on many states), and interpolated a block of nodes
    at a time, which keeps the temporaries in cache. Action-major rows let a Bellman backup take
    its maximum over A contiguous vectors (``value_iteration.backup``)."""
    nodes = grid.nodes()
    n_actions = pendulum.n_actions
    step = pendulum_stepper(pendulum, native=native)
    successors = np.empty((n_actions, len(nodes), 4), dtype=np.int64)
    weights = np.empty((n_actions, len(nodes), 4))
    rewards = np.empty((n_actions, len(nodes)))
    for start in range(0, len(nodes), block):
        part = slice(start, start + block)
        states = np.repeat(nodes[part, None, :], n_actions, axis=1)  # (b, A, 2): each node once per action
        next_states, rewards_part = step(states, np.broadcast_to(np.arange(n_actions), states.shape[:2]))
        indices, weights_part = grid.interpolation(next_states)  # (b, A, 4) each
        successors[:, part], weights[:, part] = indices.transpose(1, 0, 2), weights_part.transpose(1, 0, 2)
        rewards[:, part] = rewards_part.T
    return successors, weights, rewards
