"""DQN for R independent runs in lockstep, as one batched computation.

Runs may mix variants and seeds: they share every hyperparameter except the two that
define the variants (``replay_capacity`` and ``target_period``). The trainer is a pure
function of its run specifications: it neither writes files nor plots (on the CPU it
does tune the process's allocator once, allocator.py).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence

import numpy as np
import torch

from .allocator import keep_freed_memory
from .config import DQNConfig
from .dynamics import PendulumConfig, discounted_sum, step_states
from .gradients import td_loss_and_gradients
from .network import initial_parameters, q_values, stack_parameters
from .optimizer import StackedAdamW
from .replay import BatchedReplay
from .schedules import epsilon_at, evaluation_due, learning_starts, target_copy_due
from .streams import RunStreams, evaluation_states

VARIANT_FIELDS = ("replay_capacity", "target_period")
"""The config fields in which runs of one batch may differ."""


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: a variant's name, its config and a seed."""

    variant: str
    seed: int
    config: DQNConfig


@dataclasses.dataclass
class RunResult:
    """What one run recorded. E episodes, V evaluations, S evaluation states."""

    spec: RunSpec
    train_return: np.ndarray
    """(E,) undiscounted return of each training episode."""
    train_discounted_return: np.ndarray
    """(E,) Σ γ^t r_{t+1} of each training episode."""
    loss: np.ndarray
    """(E,) mean TD loss over the episode's gradient steps; NaN before learning starts."""
    epsilon: np.ndarray
    """(E,) ε at the episode's first step."""
    eval_episodes: np.ndarray
    """(V,) training episodes after which the greedy policy was evaluated."""
    eval_return: np.ndarray
    """(V, S) undiscounted greedy return from each evaluation state."""
    eval_discounted_return: np.ndarray
    """(V, S) discounted greedy return from each evaluation state."""
    parameters: dict[str, np.ndarray]
    """Final online weights: w (in, out), b (1, out), float32."""
    wall_time_s: float
    """Wall time of the whole batch this run was trained in."""
    batch_size_runs: int
    """How many runs shared that batch."""


def shared_config(specs: Sequence[RunSpec]) -> DQNConfig:
    """The config the runs share outside ``VARIANT_FIELDS``, or a ValueError naming a field."""
    if not specs:
        raise ValueError("train needs at least one run")
    first = specs[0].config.to_dict()
    for spec in specs[1:]:
        for name, value in spec.config.to_dict().items():
            if name not in VARIANT_FIELDS and value != first[name]:
                raise ValueError(f"runs in one batch must share {name}: {first[name]!r} != {value!r}")
    return specs[0].config


def td_loss(online: dict[str, torch.Tensor], target: dict[str, torch.Tensor],
            batch: tuple[torch.Tensor, ...], gamma: float) -> torch.Tensor:
    """Mean squared TD error per run; (R,). The readable definition, differentiable by
    autograd; training uses its hand-written gradient (gradients.py, tested against this).

    y = r + γ·max_a Q_target(s', a) on every transition, the last of an episode
    included: the time limit is a truncation, so there is no (1 - done) factor.
    """
    observations, actions, rewards, next_observations = batch
    with torch.no_grad():
        targets = rewards + gamma * q_values(target, next_observations).amax(-1)  # (R, B)
    predicted = q_values(online, observations).gather(-1, actions[..., None])[..., 0]  # (R, B)
    return (predicted - targets).square().mean(-1)


class Simulator:
    """Where the pendulums are stepped: NumPy on the host for CPU runs, torch on the GPU.

    The equations are the same array-generic functions either way (dynamics.py). On the
    CPU, NumPy steps 40 pendulums in 0.14 ms against torch's 0.59 ms (measured here):
    the integrator is ~300 operations on tiny arrays, where torch's dispatch dominates.
    """

    def __init__(self, device: torch.device):
        self.device = device
        self.on_host = device.type == "cpu"

    def states(self, array: np.ndarray):
        return array if self.on_host else torch.as_tensor(array, device=self.device)

    def actions(self, actions: torch.Tensor):
        return actions.numpy() if self.on_host else actions

    def tensor(self, array) -> torch.Tensor:
        """A simulator array as a float32 tensor on the device, for the network and the buffer."""
        return (torch.from_numpy(array) if self.on_host else array).to(torch.float32)

    def to_host(self, array) -> np.ndarray:
        """A simulator array as a NumPy array, for the records."""
        return array if self.on_host else array.cpu().numpy()


@torch.no_grad()
def greedy_returns(parameters: dict[str, torch.Tensor], initial_states: np.ndarray, *, gamma: float,
                   pendulum: PendulumConfig, simulator: Simulator) -> tuple[np.ndarray, np.ndarray]:
    """Greedy episodes of R networks from S initial states each.

    Args:
        parameters: stacked weights of R networks.
        initial_states: (R, S, 2) float64.
    Returns:
        undiscounted and discounted returns, each (R, S) float64.
    """
    states = simulator.states(initial_states)
    rewards = np.empty((*initial_states.shape[:2], pendulum.horizon))
    for t in range(pendulum.horizon):
        actions = q_values(parameters, simulator.tensor(states)).argmax(-1)
        states, step_rewards = step_states(states, simulator.actions(actions), pendulum)
        rewards[..., t] = simulator.to_host(step_rewards)
    return rewards.sum(-1), discounted_sum(rewards, gamma)


@torch.no_grad()  # gradients are written out by hand (gradients.py)
def train(specs: Sequence[RunSpec], *, pendulum: PendulumConfig = PendulumConfig(),
          progress: Callable[[dict], None] | None = None) -> list[RunResult]:
    """Train every run in ``specs`` at once; returns one result per spec, in order.

    ``progress`` is called after each episode with the episode number, the steps done
    and the runs' mean undiscounted training return.
    """
    config = shared_config(specs)
    device = torch.device(config.device)
    if device.type == "cpu":
        keep_freed_memory()
    simulator = Simulator(device)
    n_runs, horizon, batch_size = len(specs), pendulum.horizon, config.batch_size
    started = time.perf_counter()

    streams = [RunStreams(spec.seed) for spec in specs]
    online = stack_parameters([initial_parameters(s.init, hidden_size=config.hidden_size,
                                                  n_actions=pendulum.n_actions) for s in streams], device)
    target = {name: tensor.clone() for name, tensor in online.items()}
    optimizer = StackedAdamW(list(online.values()), lr=config.learning_rate, weight_decay=config.weight_decay)
    replay = BatchedReplay([spec.config.replay_capacity for spec in specs], device=device)
    target_periods = np.array([spec.config.target_period for spec in specs])
    eval_states = np.tile(evaluation_states(config.n_eval_states, config.eval_seed, pendulum), (n_runs, 1, 1))

    episode_rewards = np.zeros((config.episodes, n_runs, horizon))
    episode_losses = torch.zeros(config.episodes, n_runs, device=device)
    updates_per_episode = np.zeros(config.episodes, dtype=np.int64)
    epsilons = np.zeros(config.episodes)
    eval_episodes, eval_returns, eval_discounted = [], [], []
    step = updates = 0

    for episode in range(config.episodes):
        draws = [s.episode(pendulum=pendulum, batch_size=batch_size) for s in streams]
        states = simulator.states(np.stack([d.initial_state for d in draws]))  # (R, 2) float64
        # ε is a function of the step alone, so the whole episode's exploration is decided here
        episode_epsilons = np.array([epsilon_at(step + t, config) for t in range(horizon)])  # (H,)
        explore = torch.as_tensor(np.stack([d.explore_uniforms for d in draws]) < episode_epsilons,
                                  device=device)  # (R, H)
        random_actions = torch.as_tensor(np.stack([d.random_actions for d in draws]), device=device)
        replay_uniforms = torch.as_tensor(np.stack([d.replay_uniforms for d in draws]), device=device)
        epsilons[episode] = episode_epsilons[0]

        for t in range(horizon):
            observations = simulator.tensor(states)
            greedy = q_values(online, observations[:, None])[:, 0].argmax(-1)  # (R,)
            actions = torch.where(explore[:, t], random_actions[:, t], greedy)
            next_states, rewards = step_states(states, simulator.actions(actions), pendulum)
            replay.add(observations, actions, simulator.tensor(rewards), simulator.tensor(next_states))
            episode_rewards[episode, :, t] = simulator.to_host(rewards)
            step += 1
            states = next_states

            if replay.stored >= learning_starts(config):
                batch = replay.sample(replay_uniforms[:, t])
                losses, gradients = td_loss_and_gradients(online, target, batch, config.gamma)  # (R,)
                optimizer.step([gradients[name] for name in online])
                episode_losses[episode] += losses
                updates += 1
                updates_per_episode[episode] += 1
                due = np.flatnonzero(target_copy_due(updates, target_periods))
                for name, tensor in online.items():
                    if len(due) == n_runs:
                        target[name].copy_(tensor)
                    elif len(due):
                        target[name][due] = tensor[due]

        if evaluation_due(episode + 1, config):
            undiscounted, discounted = greedy_returns(online, eval_states, gamma=config.gamma, pendulum=pendulum,
                                                      simulator=simulator)
            eval_episodes.append(episode + 1)
            eval_returns.append(undiscounted)
            eval_discounted.append(discounted)
        if progress is not None:
            progress({"episode": episode + 1, "steps": step,
                      "mean_return": float(episode_rewards[episode].sum(-1).mean())})

    wall_time = time.perf_counter() - started
    returns = episode_rewards.sum(-1)  # (E, R)
    discounted = discounted_sum(episode_rewards, config.gamma)
    with np.errstate(invalid="ignore"):
        mean_losses = episode_losses.cpu().numpy() / updates_per_episode[:, None]  # NaN where 0/0
    eval_returns = np.stack(eval_returns, axis=1) if eval_episodes else np.zeros((n_runs, 0, config.n_eval_states))
    eval_discounted = (np.stack(eval_discounted, axis=1) if eval_episodes
                       else np.zeros((n_runs, 0, config.n_eval_states)))
    final = {name: tensor.cpu().numpy() for name, tensor in online.items()}
    return [RunResult(spec=spec, train_return=returns[:, r], train_discounted_return=discounted[:, r],
                      loss=mean_losses[:, r], epsilon=epsilons.copy(),
                      eval_episodes=np.array(eval_episodes, dtype=np.int64),
                      eval_return=eval_returns[r], eval_discounted_return=eval_discounted[r],
                      parameters={name: value[r].copy() for name, value in final.items()},
                      wall_time_s=wall_time, batch_size_runs=n_runs)
            for r, spec in enumerate(specs)]
