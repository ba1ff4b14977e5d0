"""The course pendulum: its constants, actions, rewards, resets and one integrator.

Everything here is written once against an "array module" so that the batched
simulator (torch), the Gymnasium environment (NumPy) and the tests share the same
lines. The constants are the course's (the course report "AE 598 Reinforcement Learning:
DQN Homework"); the report's section "The environment and the MDP" states them as one specification.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class PendulumConfig:
    """Physical and task constants of the discrete-action pendulum (the report's section
    "The environment and the MDP")."""

    mass: float = 1.0
    """m in kg."""
    length: float = 1.0
    """l in m."""
    gravity: float = 9.8
    """g in m/s^2."""
    friction: float = 0.1
    """Viscous friction b in N·m·s."""
    dt: float = 0.1
    """Control period in s; the torque is held constant over it."""
    n_actions: int = 31
    """Number of discrete actions, a in {0..30}."""
    max_torque: float = 5.0
    """Torque u = -max_torque + 2·max_torque·a/(n_actions-1) in N·m; a = 15 is zero torque."""
    max_speed: float = 15.0
    """|θ̇| above this is charged -100 per step (the episode goes on)."""
    upright_angle: float = 0.1 * math.pi
    """|θ| below this earns +1 per step."""
    reset_speed: float = 5.0
    """Resets draw θ̇ ~ U[-reset_speed, reset_speed] and θ ~ U[-π, π]."""
    horizon: int = 100
    """Steps per episode before truncation; an episode never terminates early."""
    integrator_substeps: int = 6
    """RK4 substeps per control period. 6 keeps the per-step error below 2e-6 against a
    tight-tolerance solve_ivp for |θ̇| <= 15 (tests/test_dynamics.py), 5x inside the
    1e-5 per step the study requires of any integrator faster than the course's
    solve_ivp; 4 would leave only 1.3x."""

    def __post_init__(self) -> None:
        for name in ("mass", "length", "gravity", "dt", "max_torque", "max_speed",
                     "upright_angle", "reset_speed"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"PendulumConfig.{name} must be a positive finite number, got {value!r}")
        if not (isinstance(self.friction, (int, float)) and math.isfinite(self.friction)
                and self.friction >= 0):
            raise ValueError(f"PendulumConfig.friction must be >= 0 and finite, got {self.friction!r}")
        for name in ("n_actions", "horizon", "integrator_substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"PendulumConfig.{name} must be a positive integer, got {value!r}")
        if self.n_actions < 2:
            raise ValueError(f"PendulumConfig.n_actions must be at least 2, got {self.n_actions}")

    @property
    def torque_step(self) -> float:
        """N·m between neighbouring actions."""
        return 2.0 * self.max_torque / (self.n_actions - 1)

    @property
    def inertia(self) -> float:
        """m·l² in kg·m²."""
        return self.mass * self.length**2

    @property
    def gravity_torque(self) -> float:
        """m·g·l in N·m: gravity's torque with the pendulum horizontal."""
        return self.mass * self.gravity * self.length

    @property
    def substep(self) -> float:
        """The RK4 substep dt / integrator_substeps in s."""
        return self.dt / self.integrator_substeps

    @property
    def speed_bound(self) -> float:
        """|θ̇| no trajectory from a state inside it leaves: where friction outweighs the
        largest torque plus gravity, θ̈ points back inwards. Infinite without friction."""
        if self.friction == 0:
            return math.inf
        return (self.max_torque + self.gravity_torque) / self.friction


def _xp(array):
    """The array module (numpy or torch) that ``array`` belongs to."""
    if isinstance(array, np.ndarray) or np.isscalar(array):
        return np
    import torch

    return torch


def torque_of_action(action, config: PendulumConfig):
    """Torque in N·m of integer actions, any shape; a = (n_actions-1)/2 is zero torque."""
    return -config.max_torque + config.torque_step * action


def wrap_angle(theta):
    """θ wrapped to [-π, π), elementwise."""
    xp = _xp(theta)
    return xp.remainder(theta + math.pi, 2.0 * math.pi) - math.pi


SPEED_PENALTY = 100.0
"""The reward is minus this above the speed bound (the course report's −100)."""


def reward_of_state(theta, thetadot, config: PendulumConfig):
    """Reward of arriving in (θ, θ̇): -100 above the speed bound, else +1 upright, else 0.

    θ must already be wrapped to [-π, π). Same shape as the inputs, float64 for numpy.
    """
    xp = _xp(theta)
    zero = 0.0 * theta  # keeps theta's dtype and device in numpy and torch alike
    reward = xp.where(xp.abs(theta) < config.upright_angle, zero + 1.0, zero)
    return xp.where(xp.abs(thetadot) > config.max_speed, zero - SPEED_PENALTY, reward)


def angular_acceleration(theta, thetadot, torque, config: PendulumConfig):
    """θ̈ = (u - b·θ̇ + m·g·l·sin θ) / (m·l²), with θ = 0 upright."""
    xp = _xp(theta)
    return (torque - config.friction * thetadot + config.gravity_torque * xp.sin(theta)) / config.inertia


def rk4_step(theta, thetadot, torque, config: PendulumConfig):
    """Advance (θ, θ̇) by one control period dt with classic RK4 on fixed substeps.

    Works elementwise on numpy arrays or torch tensors of any common shape; float64 is
    expected (float32 cannot hold the 1e-5 agreement over a step). θ is not wrapped.
    """
    h = config.substep
    for _ in range(config.integrator_substeps):
        k1_theta = thetadot
        k1_speed = angular_acceleration(theta, thetadot, torque, config)
        k2_theta = thetadot + 0.5 * h * k1_speed
        k2_speed = angular_acceleration(theta + 0.5 * h * k1_theta, k2_theta, torque, config)
        k3_theta = thetadot + 0.5 * h * k2_speed
        k3_speed = angular_acceleration(theta + 0.5 * h * k2_theta, k3_theta, torque, config)
        k4_theta = thetadot + h * k3_speed
        k4_speed = angular_acceleration(theta + h * k3_theta, k4_theta, torque, config)
        theta = theta + (h / 6.0) * (k1_theta + 2.0 * k2_theta + 2.0 * k3_theta + k4_theta)
        thetadot = thetadot + (h / 6.0) * (k1_speed + 2.0 * k2_speed + 2.0 * k3_speed + k4_speed)
    return theta, thetadot


def step_states(states, actions, config: PendulumConfig):
    """One control period for a batch of pendulums (numpy or torch), without bookkeeping.

    Args:
        states: (..., 2) float64, columns (θ, θ̇), θ in [-π, π).
        actions: (...) integer actions in [0, n_actions); not range-checked here.
    Returns:
        next_states (..., 2) float64 with θ wrapped, and rewards (...) float64
        computed from the next state.
    """
    xp = _xp(states)
    # the torque in float64: an integer tensor times a Python float would be float32 in torch
    actions = np.asarray(actions, dtype=states.dtype) if xp is np else actions.to(states.dtype)
    torque = torque_of_action(actions, config)
    theta, thetadot = rk4_step(states[..., 0], states[..., 1], torque, config)
    theta = wrap_angle(theta)
    return xp.stack([theta, thetadot], -1), reward_of_state(theta, thetadot, config)


def discounted_sum(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """Σ_t γ^t rewards[..., t] over the last axis (the steps of an episode); shape rewards.shape[:-1].

    An elementwise product and NumPy's own pairwise sum, not a matrix product: BLAS would sum
    in an order that depends on its thread count and on the batch's shape, and the same run
    would then record other bits in another process (found by tests/test_executor.py). The
    powers γ^t are a running product, IEEE multiplications only: NumPy's float64 ``power`` has
    its own AVX-512 code beside libm's, and the run's bits must not depend on the CPU.
    """
    steps = rewards.shape[-1]
    powers = np.multiply.accumulate(np.concatenate([[1.0], np.full(max(steps - 1, 0), float(gamma))]))[:steps]
    return (np.asarray(rewards) * powers).sum(-1)


def sample_initial_states(rng: np.random.Generator, n: int, config: PendulumConfig) -> np.ndarray:
    """n reset states (θ, θ̇) ~ U[-π, π) × U[-reset_speed, reset_speed]; shape (n, 2) float64.

    Every form of the environment resets through this function with a generator made
    by :func:`make_rng`, so one seed gives one sequence of resets everywhere.
    """
    theta = rng.uniform(-math.pi, math.pi, size=n)
    thetadot = rng.uniform(-config.reset_speed, config.reset_speed, size=n)
    return np.stack([theta, thetadot], axis=-1)


def make_rng(seed: int | None) -> np.random.Generator:
    """The generator Gymnasium builds for ``reset(seed=seed)`` (PCG64 over SeedSequence)."""
    from gymnasium.utils import seeding

    rng, _ = seeding.np_random(seed)
    return rng
