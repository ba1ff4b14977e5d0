"""pendulum-dqn: DQN and its ablations on the course's discrete-action pendulum.

The parts, each a subpackage, import only the parts before them:
``env`` → ``agent`` → ``training`` → ``storage`` → ``analysis`` → ``baselines`` → ``pipeline``.
The names below are the public face; importing the package also registers the Gymnasium
environment ``pendulum_dqn/DiscreteActionPendulum-v0``.
"""

import gymnasium as gym

from .agent.config import DQNConfig, variant_config
from .env.dynamics import PendulumConfig
from .env.gym_env import ENV_ID, DiscreteActionPendulumEnv
from .storage.policy import load_policy, run_policy
from .storage.study import Study
from .training.protocol import RunResult, RunSpec
from .training.trainer import train

if ENV_ID not in gym.registry:
    # the time limit is the episode's own 100-step truncation: gym.make wraps it in one TimeLimit
    gym.register(id=ENV_ID, entry_point="pendulum_dqn.env.gym_env:DiscreteActionPendulumEnv",
                 vector_entry_point="pendulum_dqn.env.vector_env:DiscreteActionPendulumVectorEnv",
                 max_episode_steps=PendulumConfig().horizon)

__all__ = ["ENV_ID", "DQNConfig", "DiscreteActionPendulumEnv", "PendulumConfig", "RunResult", "RunSpec", "Study",
           "load_policy", "run_policy", "train", "variant_config"]
