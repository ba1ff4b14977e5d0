"""DQN in one file: the course's Algorithm 1 for a single run, to read top to bottom.

This is the reference implementation. The fast engines (``training.engines``: the compiled
CPU kernel and batched torch) train R runs at once and must give the same numbers as this
loop on short runs (``tests/test_trainer.py``, for all four variants and every gap field), so
a new loss, optimizer or config field is written here first. It is written as the course's
pseudocode reads, in the manner of CleanRL's ``dqn.py``::

    Initialize replay buffer D
    Initialize Q-network weights θ and target network weights θ⁻
    for episode = 1, 2, ... do
        Initialize state s
        for t = 1, ..., T do
            Choose action a using an ε-greedy policy based on Q(s, a; θ)
            Execute action a and observe reward r and next state s'
            Store transition (s, a, r, s') in D
            Sample a minibatch of transitions (s_i, a_i, r_i, s'_i) from D
            Set y_i = r_i + γ max_a' Q(s'_i, a'; θ⁻)
            Update θ by minimizing (1/|B|) Σ_i (y_i − Q(s_i, a_i; θ))²
            Every C steps, update θ⁻ ← θ

Names are the config's (``agent.config.DQNConfig``): ``replay_capacity`` is |D|,
``batch_size`` |B|, ``target_period`` C (counted in gradient steps), ``gamma`` γ. Beyond the
course's algorithm, and off by default: the Huber loss, double DQN's targets, Adam instead of
AdamW, and gradient clipping (the gap study's factors, ``agent.factors``). Every random draw (initial weights, resets,
exploration, minibatch indices) comes from the run's streams (``agent.streams.RunStreams``),
which the engines consume in the same order; that is what lets them agree bit for bit.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..env.dynamics import PendulumConfig
from ..env.gym_env import DiscreteActionPendulumEnv
from .config import DQNConfig
from .network import initial_parameters
from .schedules import epsilon_at, learning_starts
from .streams import RunStreams


def q_network(parameters: dict[str, np.ndarray]) -> nn.Sequential:
    """The 2 → H → H → A tanh MLP with the given weights: w (in, out) and b (1, out) float32."""
    hidden, n_actions = parameters["w2"].shape[0], parameters["w3"].shape[1]
    network = nn.Sequential(nn.Linear(2, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(),
                            nn.Linear(hidden, n_actions))
    with torch.no_grad():
        for layer, index in zip((network[0], network[2], network[4]), (1, 2, 3)):
            layer.weight.copy_(torch.from_numpy(parameters[f"w{index}"].T))
            layer.bias.copy_(torch.from_numpy(parameters[f"b{index}"][0]))
    return network


def network_parameters(network: nn.Sequential) -> dict[str, np.ndarray]:
    """The inverse of :func:`q_network`: w1…w3 (in, out) and b1…b3 (1, out)."""
    parameters = {}
    for index, layer in enumerate((network[0], network[2], network[4]), start=1):
        parameters[f"w{index}"] = layer.weight.detach().numpy().T
        parameters[f"b{index}"] = layer.bias.detach().numpy()[None]
    return parameters


def reference_dqn(seed: int, config: DQNConfig, pendulum: PendulumConfig = PendulumConfig(), *,
                  td_loss=None) -> dict:
    """Train one run of ``config.episodes`` episodes; returns its per-episode training return (E,)
    and mean loss (E,; NaN before learning starts) and its final ``parameters``.

    ``td_loss(predicted, targets)``, both (B,), → a scalar: a loss of the caller's own; by default
    the mean squared TD error, or the Huber loss with ``config.loss == "huber"``.
    """
    streams = RunStreams(seed)
    # Initialize Q-network weights θ and target network weights θ⁻ (a copy)
    q_net = q_network(initial_parameters(streams.init, hidden_size=config.hidden_size, n_actions=pendulum.n_actions))
    target_net = copy.deepcopy(q_net)
    if config.optimizer == "adamw":
        optimizer = torch.optim.AdamW(q_net.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay)
    else:
        optimizer = torch.optim.Adam(q_net.parameters(), lr=config.learning_rate)
    td_loss = td_loss or (F.smooth_l1_loss if config.loss == "huber" else F.mse_loss)
    env = DiscreteActionPendulumEnv(pendulum)
    # Initialize replay buffer D: a ring of replay_capacity transitions
    replay, stored = [None] * config.replay_capacity, 0
    updates, step, returns, losses = 0, 0, [], []

    for _ in range(config.episodes):
        draws = streams.episode(pendulum=pendulum, batch_size=config.batch_size)  # this episode's random numbers
        observation, _ = env.reset(options={"state": draws.initial_state})  # Initialize state s
        episode_return, episode_losses = 0.0, []
        for t in range(pendulum.horizon):
            # Choose action a using an ε-greedy policy based on Q(s, a; θ)
            s = torch.tensor(observation, dtype=torch.float32)
            if draws.explore_uniforms[t] < epsilon_at(step, config):
                action = int(draws.random_actions[t])
            else:
                with torch.no_grad():
                    action = int(q_net(s).argmax())  # the first of equal maxima
            # Execute action a and observe reward r and next state s'
            next_observation, reward, terminated, _, _ = env.step(action)
            assert not terminated  # the pendulum never terminates; a truncated episode still bootstraps
            # Store transition (s, a, r, s') in D
            replay[stored % config.replay_capacity] = (s, action, reward,
                                                       torch.tensor(next_observation, dtype=torch.float32))
            stored, step = stored + 1, step + 1
            episode_return += reward
            observation = next_observation

            size = min(stored, config.replay_capacity)
            if stored < learning_starts(config):
                continue  # learning starts once D holds one minibatch
            # Sample a minibatch of transitions (s_i, a_i, r_i, s'_i) from D, uniformly
            batch = [replay[min(int(u * size), size - 1)] for u in draws.replay_uniforms[t]]
            states = torch.stack([b[0] for b in batch])
            actions = torch.tensor([b[1] for b in batch])
            rewards = torch.tensor([b[2] for b in batch], dtype=torch.float32)
            next_states = torch.stack([b[3] for b in batch])
            # Set y_i = r_i + γ max_a' Q(s'_i, a'; θ⁻)
            with torch.no_grad():
                if config.double_q:  # van Hasselt et al.: θ picks a', θ⁻ values it
                    next_actions = q_net(next_states).argmax(dim=1, keepdim=True)
                    next_values = target_net(next_states).gather(1, next_actions).squeeze(1)
                else:
                    next_values = target_net(next_states).max(dim=1).values
                targets = rewards + config.gamma * next_values
            # Update θ by minimizing (1/|B|) Σ_i (y_i − Q(s_i, a_i; θ))²
            predicted = q_net(states).gather(1, actions[:, None]).squeeze(1)
            loss = td_loss(predicted, targets)
            optimizer.zero_grad()
            loss.backward()
            if config.max_grad_norm > 0:
                nn.utils.clip_grad_norm_(q_net.parameters(), config.max_grad_norm)
            optimizer.step()
            updates += 1
            episode_losses.append(loss.item())
            # Every C steps, update θ⁻ ← θ: C gradient steps (target_period), as the config defines it
            if updates % config.target_period == 0:
                target_net.load_state_dict(q_net.state_dict())
        returns.append(episode_return)
        losses.append(np.mean(episode_losses) if episode_losses else np.nan)

    return {"train_return": np.array(returns), "loss": np.array(losses), "parameters": network_parameters(q_net)}
