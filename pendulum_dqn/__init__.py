"""pendulum-dqn: DQN and its ablations on the course's discrete-action pendulum.

Importing the package registers the Gymnasium environment
``pendulum_dqn/DiscreteActionPendulum-v0``.
"""

import gymnasium as gym

from .dynamics import PendulumConfig
from .gym_env import ENV_ID, DiscreteActionPendulumEnv

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="pendulum_dqn.gym_env:DiscreteActionPendulumEnv")

__all__ = ["ENV_ID", "DiscreteActionPendulumEnv", "PendulumConfig"]
