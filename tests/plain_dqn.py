"""The slow, obvious twin of the batched trainer: one run, written to be read.

CleanRL-style: a Gymnasium environment, an ``nn.Sequential``, a Python list used as a
ring buffer, ``torch.optim.AdamW`` or ``Adam``, ``F.mse_loss`` or ``F.smooth_l1_loss``,
``clip_grad_norm_``. It consumes the same random streams as the batched
trainer (``RunStreams``), so on short runs the two must agree.
"""

import copy

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.agent.network import initial_parameters
from pendulum_dqn.agent.schedules import epsilon_at
from pendulum_dqn.agent.streams import RunStreams
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.env.gym_env import DiscreteActionPendulumEnv


def q_network(parameters: dict[str, np.ndarray]) -> nn.Sequential:
    hidden, n_actions = parameters["w2"].shape[0], parameters["w3"].shape[1]
    network = nn.Sequential(nn.Linear(2, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(),
                            nn.Linear(hidden, n_actions))
    with torch.no_grad():
        for layer, index in zip((network[0], network[2], network[4]), (1, 2, 3)):
            layer.weight.copy_(torch.from_numpy(parameters[f"w{index}"].T))
            layer.bias.copy_(torch.from_numpy(parameters[f"b{index}"][0]))
    return network


def plain_dqn(seed: int, config: DQNConfig, pendulum: PendulumConfig = PendulumConfig(), *, td_loss=None) -> dict:
    """One run; ``td_loss(predicted, targets)`` (B,) → scalar for a loss of the caller's own, else
    F.mse_loss or F.smooth_l1_loss by ``config.loss``."""
    streams = RunStreams(seed)
    q_net = q_network(initial_parameters(streams.init, hidden_size=config.hidden_size,
                                         n_actions=pendulum.n_actions))
    target_net = copy.deepcopy(q_net)
    if config.optimizer == "adamw":
        optimizer = torch.optim.AdamW(q_net.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay)
    else:
        optimizer = torch.optim.Adam(q_net.parameters(), lr=config.learning_rate)
    td_loss = td_loss or (F.smooth_l1_loss if config.loss == "huber" else F.mse_loss)
    env = DiscreteActionPendulumEnv(pendulum)
    ring, stored, updates, step = [None] * config.replay_capacity, 0, 0, 0
    returns, losses = [], []

    for _ in range(config.episodes):
        draws = streams.episode(pendulum=pendulum, batch_size=config.batch_size)
        observation, _ = env.reset(options={"state": draws.initial_state})
        episode_return, episode_losses = 0.0, []
        for t in range(pendulum.horizon):
            observation32 = torch.tensor(observation, dtype=torch.float32)
            if draws.explore_uniforms[t] < epsilon_at(step, config):
                action = int(draws.random_actions[t])
            else:
                with torch.no_grad():
                    action = int(q_net(observation32).argmax())
            next_observation, reward, terminated, truncated, _ = env.step(action)
            assert not terminated  # the pendulum never terminates; truncation is bootstrapped
            ring[stored % config.replay_capacity] = (observation32, action, reward,
                                                     torch.tensor(next_observation, dtype=torch.float32))
            stored += 1
            step += 1
            episode_return += reward
            observation = next_observation

            size = min(stored, config.replay_capacity)
            if size >= config.batch_size:
                indices = [min(int(u * size), size - 1) for u in draws.replay_uniforms[t]]
                batch = [ring[i] for i in indices]
                observations = torch.stack([b[0] for b in batch])
                actions = torch.tensor([b[1] for b in batch])
                rewards = torch.tensor([b[2] for b in batch], dtype=torch.float32)
                next_observations = torch.stack([b[3] for b in batch])
                with torch.no_grad():
                    if config.double_q:  # van Hasselt et al.: the online net picks, the target net values
                        next_actions = q_net(next_observations).argmax(dim=1, keepdim=True)
                        next_values = target_net(next_observations).gather(1, next_actions).squeeze(1)
                    else:
                        next_values = target_net(next_observations).max(dim=1).values
                    targets = rewards + config.gamma * next_values
                predicted = q_net(observations).gather(1, actions[:, None]).squeeze(1)
                loss = td_loss(predicted, targets)
                optimizer.zero_grad()
                loss.backward()
                if config.max_grad_norm > 0:
                    nn.utils.clip_grad_norm_(q_net.parameters(), config.max_grad_norm)
                optimizer.step()
                updates += 1
                episode_losses.append(loss.item())
                if updates % config.target_period == 0:
                    target_net.load_state_dict(q_net.state_dict())
        returns.append(episode_return)
        losses.append(np.mean(episode_losses) if episode_losses else np.nan)

    layers = (q_net[0], q_net[2], q_net[4])
    parameters = {}
    for index, layer in enumerate(layers, start=1):
        parameters[f"w{index}"] = layer.weight.detach().numpy().T
        parameters[f"b{index}"] = layer.bias.detach().numpy()[None]
    return {"train_return": np.array(returns), "loss": np.array(losses), "parameters": parameters}
