"""The pendulum as a Gymnasium environment: ``pendulum_dqn/DiscreteActionPendulum-v0``."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from .dynamics import (
    PendulumConfig,
    reward_of_state,
    rk4_step,
    sample_initial_states,
    torque_of_action,
    wrap_angle,
)
from .solve_ivp_env import solve_ivp_step

ENV_ID = "pendulum_dqn/DiscreteActionPendulum-v0"
INTEGRATORS = ("rk4", "solve_ivp")


def checked_action(action: Any, n_actions: int) -> int:
    """``action`` as a Python int, or a TypeError/ValueError saying what is wrong with it.

    Integers (Python, NumPy, or 0-d integer arrays) in [0, n_actions) pass; floats,
    booleans, strings and out-of-range values are refused, never rounded or clipped.
    """
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action[()]
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
        raise TypeError(f"action must be an integer in [0, {n_actions - 1}], "
                        f"got {action!r} of type {type(action).__name__}")
    if not 0 <= action < n_actions:
        raise ValueError(f"action must be an integer in [0, {n_actions - 1}], got {action}")
    return int(action)


class DiscreteActionPendulumEnv(gym.Env):
    """The course pendulum, one episode of ``config.horizon`` steps (the report's section
    "The environment and the MDP").

    Observation: float64 array (θ, θ̇), θ in [-π, π) with 0 upright. Action: Discrete(31),
    torque -5 + 10·a/30 N·m. The episode never terminates; it is truncated after exactly
    ``horizon`` steps. ``reset(options={"state": (θ, θ̇)})`` starts from a given state.
    ``integrator`` picks RK4 (default, the batched simulator's numerics) or the course's
    per-step ``solve_ivp``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    """One frame per 0.1 s step. ``render_mode="rgb_array"`` returns (H, W, 3) uint8 frames;
    there is no "human" window, which would need a GUI toolkit this package does not carry."""

    def __init__(self, config: PendulumConfig = PendulumConfig(), integrator: str = "rk4",
                 render_mode: str | None = None):
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = config
        self.integrator = integrator
        self.action_space = gym.spaces.Discrete(config.n_actions)
        self.observation_space = gym.spaces.Box(
            low=np.array([-math.pi, -config.speed_bound]), high=np.array([math.pi, config.speed_bound]),
            dtype=np.float64)
        self._state = np.zeros(2)
        self._elapsed_steps: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; the only option is 'state'")
        if "state" in options:
            state = np.asarray(options["state"], dtype=np.float64)
            if (state.shape != (2,) or not np.all(np.isfinite(state))
                    or abs(state[1]) > self.config.speed_bound):
                raise ValueError("options['state'] must be two finite numbers (θ, θ̇) with "
                                 f"|θ̇| <= {self.config.speed_bound:g}, got {options['state']!r}")
            self._state = np.array([wrap_angle(state[0]), state[1]])
        else:
            self._state = sample_initial_states(self.np_random, 1, self.config)[0]
        self._elapsed_steps = 0
        return self._state.copy(), {}

    def step(self, action):
        if self._elapsed_steps is None or self._elapsed_steps >= self.config.horizon:
            raise RuntimeError("call reset() before step(): the episode has not started or is over")
        torque = float(torque_of_action(checked_action(action, self.config.n_actions), self.config))
        theta, thetadot = self._state
        if self.integrator == "rk4":
            theta, thetadot = rk4_step(theta, thetadot, torque, self.config)
        else:
            theta, thetadot = solve_ivp_step(theta, thetadot, torque, self.config)
        theta = float(wrap_angle(theta))
        self._state = np.array([theta, thetadot])
        reward = float(reward_of_state(theta, thetadot, self.config))
        self._elapsed_steps += 1
        truncated = self._elapsed_steps == self.config.horizon
        return self._state.copy(), reward, False, truncated, {"torque": torque}

    def render(self) -> np.ndarray | None:
        """The pendulum now, as an (H, W, 3) uint8 frame (``render_mode="rgb_array"``); None without a mode."""
        if self.render_mode is None:
            gym.logger.warn("render() was called without a render_mode; pass render_mode='rgb_array' to gym.make")
            return None
        return pendulum_frame(self._state[0], upright=abs(self._state[0]) < self.config.upright_angle)


FRAME_SIZE = 256


def pendulum_frame(theta: float, *, upright: bool = False, size: int = FRAME_SIZE) -> np.ndarray:
    """A (size, size, 3) uint8 picture of the pendulum at angle θ (0 upright): a rod from the
    pivot to the bob, green while the pole earns its reward, blue otherwise."""
    y, x = np.mgrid[0:size, 0:size] + 0.5
    centre, reach = size / 2, 0.4 * size
    tip = np.array([centre + reach * math.sin(theta), centre - reach * math.cos(theta)])  # image y grows downwards
    along = np.clip(((x - centre) * (tip[0] - centre) + (y - centre) * (tip[1] - centre)) / reach ** 2, 0.0, 1.0)
    rod = np.hypot(x - (centre + along * (tip[0] - centre)), y - (centre + along * (tip[1] - centre))) < 0.025 * size
    bob = np.hypot(x - tip[0], y - tip[1]) < 0.07 * size
    pivot = np.hypot(x - centre, y - centre) < 0.03 * size
    frame = np.full((size, size, 3), 255, dtype=np.uint8)
    frame[rod | bob] = (42, 157, 75) if upright else (27, 108, 168)
    frame[pivot] = (34, 34, 34)
    return frame
