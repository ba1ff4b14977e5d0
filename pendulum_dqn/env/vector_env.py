"""The batched simulator as a Gymnasium ``VectorEnv``: N pendulums stepped in one NumPy call.

Registered as the ``vector_entry_point`` of ``pendulum_dqn/DiscreteActionPendulum-v0``, so
``gym.make_vec(ENV_ID, num_envs=4096, vectorization_mode="vector_entry_point")`` returns it.
It is the single environment N times over, to the bit: pendulum i draws its resets from the
generator that ``reset(seed=seed + i)`` gives the single environment (as ``SyncVectorEnv``
seeds its copies), and it autoresets as Gymnasium 1.x defines by default
(``AutoresetMode.NEXT_STEP``): the step after an episode's last one resets that pendulum,
ignores its action and returns the new first observation with reward 0, neither
terminated nor truncated.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .dynamics import PendulumConfig, make_rng, sample_initial_states, step_states, torque_of_action


class DiscreteActionPendulumVectorEnv(VectorEnv):
    """``num_envs`` course pendulums. Observations (N, 2) float64, actions (N,) integers in [0, 31)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, config: PendulumConfig = PendulumConfig(),
                 max_episode_steps: int | None = None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if max_episode_steps is not None and not 1 <= max_episode_steps:
            raise ValueError(f"max_episode_steps must be a positive integer, got {max_episode_steps!r}")
        self.num_envs, self.config = num_envs, config
        # the single environment truncates at its horizon; a TimeLimit may cut it shorter
        self.horizon = min(config.horizon, max_episode_steps or config.horizon)
        self.single_action_space = gym.spaces.Discrete(config.n_actions)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.single_observation_space = gym.spaces.Box(
            low=np.array([-math.pi, -config.speed_bound]), high=np.array([math.pi, config.speed_bound]),
            dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.rngs: list[np.random.Generator] = [make_rng(None) for _ in range(num_envs)]
        self.states = np.zeros((num_envs, 2))
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self.ended = np.zeros(num_envs, dtype=bool)
        self.started = False

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; the vector environment takes none")
        if isinstance(seed, list):
            if len(seed) != self.num_envs:
                raise ValueError(f"reset needs one seed per environment ({self.num_envs}), got {len(seed)}")
            self.rngs = [make_rng(s) for s in seed]
        elif seed is not None:  # as SyncVectorEnv seeds its copies
            self.rngs = [make_rng(seed + i) for i in range(self.num_envs)]
        self.states = np.concatenate([sample_initial_states(rng, 1, self.config) for rng in self.rngs])
        self.steps[:] = 0
        self.ended[:] = False
        self.started = True
        return self.states.copy(), {}

    def step(self, actions):
        if not self.started:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,) or not np.issubdtype(actions.dtype, np.integer):
            raise ValueError(f"actions must be {self.num_envs} integers, got {actions.dtype} {actions.shape}")
        if ((actions < 0) | (actions >= self.config.n_actions)).any():
            raise ValueError(f"actions must lie in [0, {self.config.n_actions - 1}]")
        next_states, rewards = step_states(self.states, actions, self.config)
        self.steps += 1
        truncated = self.steps >= self.horizon
        resetting = self.ended  # these ended on the last step: they restart now, their action ignored
        if resetting.any():
            next_states[resetting] = np.concatenate(
                [sample_initial_states(self.rngs[i], 1, self.config) for i in np.flatnonzero(resetting)])
            rewards[resetting] = 0.0
            truncated[resetting] = False
            self.steps[resetting] = 0
        self.states, self.ended = next_states, truncated.copy()
        torque = torque_of_action(actions.astype(np.float64), self.config)
        info = {"torque": np.where(resetting, 0.0, torque), "_torque": ~resetting}  # as SyncVectorEnv stacks infos
        return self.states.copy(), rewards, np.zeros(self.num_envs, dtype=bool), truncated, info
