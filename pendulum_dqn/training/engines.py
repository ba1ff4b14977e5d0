"""Two ways to run the training episodes of R runs; trainer.py drives either.

- :class:`NativeEngine` (the CPU default): the compiled kernel (native/dqn.c) runs each
  run's whole episode, its environment steps, action choices and updates, in one call.
- :class:`TorchEngine` (the GPU path, and the CPU's readable twin): the runs step in
  lockstep as batched tensors, the pendulums in NumPy on the host (CPU) or in torch.

Both consume the same per-episode draws and implement the same algorithm; their float32
rounding differs, so they agree to tolerances, not bits (tests/test_native.py).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from ..agent.config import ENGINES, DQNConfig
from ..agent.network import q_values, stack_parameters
from ..agent.replay import ROW, BatchedReplay
from ..agent.schedules import learning_starts, target_copy_due
from ..env.dynamics import PendulumConfig, discounted_sum, step_states
from .native.bindings import Hyperparameters, build_failure, kernel
from .native.build import NativeBuildError
from .native.contract import unsupported
from .torch_engine.optimizer import BETAS, EPS, StackedAdamW
from .update import dqn_update


class Simulator:
    """Where the torch engine steps the pendulums: NumPy on the host for CPU runs, torch on the GPU.

    The equations are the same array-generic functions either way (dynamics.py). On the
    CPU NumPy is the faster of the two (benchmarks/bench_components.py times both): the
    integrator is ~300 operations on tiny arrays, where torch's dispatch dominates.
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
    """Greedy episodes of R networks from S initial states each, as batched tensors.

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


class TorchEngine:
    """R runs in lockstep as batched tensors on ``config.device``."""

    def __init__(self, capacities: Sequence[int], target_periods: Sequence[int], initial: list[dict[str, np.ndarray]],
                 config: DQNConfig, pendulum: PendulumConfig):
        self.device = torch.device(config.device)
        self.config, self.pendulum = config, pendulum
        self.simulator = Simulator(self.device)
        # leaves that autograd differentiates (update.py); the optimizer steps them in place
        self.online = {name: tensor.requires_grad_(True) for name, tensor in stack_parameters(initial,
                                                                                            self.device).items()}
        self.target = {name: tensor.detach().clone() for name, tensor in self.online.items()}
        self.optimizer = StackedAdamW(list(self.online.values()), lr=config.learning_rate,
                                      weight_decay=config.decoupled_weight_decay)  # Adam: AdamW without decay
        self.replay = BatchedReplay(capacities, device=self.device)
        self.target_periods = np.asarray(target_periods)
        self.updates = 0

    @torch.no_grad()  # the update alone records a graph (update.dqn_update)
    def episode(self, initial_states: np.ndarray, explore: np.ndarray, random_actions: np.ndarray,
                replay_uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """One episode of every run; shapes as :meth:`NativeEngine.episode`."""
        config, simulator, device = self.config, self.simulator, self.device
        n_runs, horizon = explore.shape
        states = simulator.states(initial_states)
        explore = torch.as_tensor(explore, device=device)
        random_actions = torch.as_tensor(random_actions, device=device)
        replay_uniforms = torch.as_tensor(replay_uniforms, device=device)
        rewards = np.empty((n_runs, horizon))
        losses = torch.zeros(n_runs, device=device)
        made = 0
        for t in range(horizon):
            # Choose action a using an ε-greedy policy based on Q(s, a; θ) (the draws are the streams')
            observations = simulator.tensor(states)
            greedy = q_values(self.online, observations[:, None])[:, 0].argmax(-1)  # (R,)
            actions = torch.where(explore[:, t], random_actions[:, t], greedy)
            # Execute action a and observe reward r and next state s'
            next_states, step_rewards = step_states(states, simulator.actions(actions), self.pendulum)
            # Store transition (s, a, r, s') in D
            self.replay.add(observations, actions, simulator.tensor(step_rewards), simulator.tensor(next_states))
            rewards[:, t] = simulator.to_host(step_rewards)
            states = next_states
            if self.replay.stored < learning_starts(config):
                continue  # learning starts once D holds one minibatch
            # Sample a minibatch of transitions (s_i, a_i, r_i, s'_i) from D, uniformly
            batch = self.replay.sample(replay_uniforms[:, t])
            # Set y_i = r_i + γ max_a' Q(s'_i, a'; θ⁻); update θ by minimizing (1/|B|) Σ_i (y_i − Q(s_i, a_i; θ))²
            losses += dqn_update(self.online, self.target, batch, config, self.optimizer.step)  # (R,)
            made += 1
            self.updates += 1
            # Every C steps, update θ⁻ ← θ (C gradient steps, each run its own C)
            due = np.flatnonzero(target_copy_due(self.updates, self.target_periods))
            for name, tensor in self.online.items():
                if len(due) == n_runs:
                    self.target[name].copy_(tensor)
                elif len(due):
                    self.target[name][due] = tensor[due]
        return rewards, losses.cpu().numpy(), made

    def parameters(self) -> dict[str, np.ndarray]:
        """A copy of the online weights on the host: w (R, in, out), b (R, 1, out) float32."""
        return {name: tensor.detach().cpu().numpy().copy() for name, tensor in self.online.items()}

    @torch.no_grad()
    def greedy_values(self, states: np.ndarray) -> np.ndarray:
        """max_a Q(s, a) (R, S) float32 of the online networks at (R, S, 2) states."""
        return q_values(self.online, self.simulator.tensor(self.simulator.states(states))).amax(-1).cpu().numpy()

    def greedy_returns(self, initial_states: np.ndarray, parameters: dict[str, np.ndarray] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Undiscounted and discounted returns (R, S) of greedy episodes from (R, S, 2): of the
        online networks, or of ``parameters`` (as :meth:`parameters` returns them) if given."""
        networks = self.online if parameters is None else {
            name: torch.as_tensor(value, device=self.simulator.device) for name, value in parameters.items()}
        return greedy_returns(networks, initial_states, gamma=self.config.gamma, pendulum=self.pendulum,
                              simulator=self.simulator)


class NativeEngine:
    """R runs on the CPU through the compiled kernel, one call per episode; NumPy state on the host.

    ``memoize_targets`` reuses max_a Q_target(s', a) per replay slot between target copies
    (native/dqn.c td_targets); off, every target is computed afresh, to the same bits.
    """

    def __init__(self, capacities: Sequence[int], target_periods: Sequence[int], initial: list[dict[str, np.ndarray]],
                 config: DQNConfig, pendulum: PendulumConfig, *, memoize_targets: bool = True):
        if config.device != "cpu":
            raise ValueError(f"the native engine runs on the CPU, not {config.device!r}; use engine='torch'")
        self.kernel = kernel(config.hidden_size, pendulum.n_actions, config.batch_size)
        self.config, self.pendulum = config, pendulum
        self.online = self.kernel.flatten(initial)  # (R, P)
        self.target = self.online.copy()
        self.exp_avg, self.exp_avg_sq = np.zeros_like(self.online), np.zeros_like(self.online)
        self.capacities = np.asarray(capacities, dtype=np.int64)
        self.replay = np.zeros((len(self.capacities), int(self.capacities.max()), ROW), dtype=np.float32)
        self.target_periods = np.asarray(target_periods, dtype=np.int64)
        self.target_cache = np.zeros(self.replay.shape[:2], dtype=np.float32) if memoize_targets else None
        self.target_stamps = np.full(self.replay.shape[:2], -1, dtype=np.int64) if memoize_targets else None
        self.hyperparameters = Hyperparameters.of(config, BETAS, EPS)
        self.stored = self.updates = 0

    def episode(self, initial_states: np.ndarray, explore: np.ndarray, random_actions: np.ndarray,
                replay_uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """One episode of every run.

        Args:
            initial_states: (R, 2) float64 reset states.
            explore: (R, H) bool, whether step t takes ``random_actions[r, t]`` (int64).
            replay_uniforms: (R, H, B) float64 in [0, 1), the minibatch draws.
        Returns:
            rewards (R, H) float64, the runs' summed TD losses (R,) and the gradient
            steps each run made.
        """
        # the whole episode of every run, pseudocode line by line, is native/dqn.c's dqn_episode
        rewards, loss_sums, made = self.kernel.episode(
            pendulum=self.pendulum, hyperparameters=self.hyperparameters,
            learning_starts=learning_starts(self.config), stored=self.stored, updates=self.updates,
            states=np.array(initial_states, dtype=np.float64), online=self.online, target=self.target,
            exp_avg=self.exp_avg, exp_avg_sq=self.exp_avg_sq, replay=self.replay, capacities=self.capacities,
            target_periods=self.target_periods, explore=np.ascontiguousarray(explore, dtype=bool),
            random_actions=np.ascontiguousarray(random_actions, dtype=np.int64),
            replay_uniforms=np.ascontiguousarray(replay_uniforms, dtype=np.float64),
            target_cache=self.target_cache, target_stamps=self.target_stamps)
        self.stored += explore.shape[1]
        self.updates += made
        return rewards, loss_sums, made

    def parameters(self) -> dict[str, np.ndarray]:
        """A copy of the online weights: w (R, in, out), b (R, 1, out) float32."""
        return self.kernel.unflatten(self.online)

    def greedy_values(self, states: np.ndarray) -> np.ndarray:
        """max_a Q(s, a) (R, S) float32 of the online networks at (R, S, 2) states."""
        return self.kernel.greedy_values(self.online, states)

    def greedy_returns(self, initial_states: np.ndarray, parameters: dict[str, np.ndarray] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Undiscounted and discounted returns (R, S) of greedy episodes from (R, S, 2): of the
        online networks, or of ``parameters`` (as :meth:`parameters` returns them) if given."""
        networks = self.online if parameters is None else self.kernel.flatten(
            [{name: value[r] for name, value in parameters.items()} for r in range(len(initial_states))])
        rewards = self.kernel.greedy_rewards(networks, initial_states, self.pendulum)
        return rewards.sum(-1), discounted_sum(rewards, self.config.gamma)


AUTO = "auto"


def choose_engine(config: DQNConfig, engine: str | None = None, *, notify=None,
                  pendulum: PendulumConfig = PendulumConfig()) -> str:
    """The engine that runs ``config``: ``engine`` if given ('native' or 'torch'), else ('auto' or
    None) the compiled kernel on the CPU where it supports the config (native.contract.KERNEL_FIELDS)
    and can be built here, and the torch engine otherwise, with one line to ``notify`` naming the
    unsupported field or the build's first error. 'native' with a config the kernel cannot run
    is a ValueError that names the field, and where the kernel cannot be built a
    NativeBuildError with that line."""
    if engine not in (None, AUTO, *ENGINES):
        raise ValueError(f"engine must be one of {(AUTO, *ENGINES)}, got {engine!r}")
    reason = unsupported(config)
    if engine == "native" and reason is not None:
        raise ValueError(f"the native engine cannot run this config: {reason}; use engine='auto' or 'torch'")
    if engine == "torch" or (engine not in ENGINES and config.device != "cpu"):
        return "torch"
    if reason is not None:
        if notify is not None:
            notify(f"training on the torch engine: the CPU kernel does not support {reason}")
        return "torch"
    failure = build_failure(config, pendulum)
    if failure is not None:
        if engine == "native":
            raise NativeBuildError(f"{failure}; use engine='auto' or 'torch'")
        if notify is not None:
            notify(f"training on the torch engine: {failure}")
        return "torch"
    if notify is not None and not kernel(config.hidden_size, pendulum.n_actions, config.batch_size).hardware_fma:
        notify("the CPU kernel runs without hardware FMA on this CPU: the same bits as on every other CPU, about "
               "60 times slower; --engine torch is faster, with bits of its own")
    return "native"


def make_engine(name: str, capacities: Sequence[int], target_periods: Sequence[int],
                initial: list[dict[str, np.ndarray]], config: DQNConfig,
                pendulum: PendulumConfig) -> NativeEngine | TorchEngine:
    """The engine called ``name`` for runs with these replay capacities, target periods and initial weights."""
    if name not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {name!r}")
    if name == "native":
        choose_engine(config, "native")  # refuses, naming the field, a config the kernel cannot run
    engine = NativeEngine if name == "native" else TorchEngine
    return engine(capacities, target_periods, initial, config, pendulum)

