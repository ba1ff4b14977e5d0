"""DQN for R independent runs at once: the records, the episode loop, the evaluations.

Runs may mix variants and seeds: they share every hyperparameter except the two that
define the variants (``replay_capacity`` and ``target_period``). Each episode's random
draws are made here, per run, on the host; an engine (engines.py) then plays the episode
of every run: the compiled CPU kernel by default, batched torch tensors on CUDA. The
trainer is a pure function of its run specifications: it neither writes files nor plots
(for the torch engine on the CPU it tunes the process's allocator once, allocator.py).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence

import numpy as np

from ..agent.config import DQNConfig
from ..agent.network import initial_parameters
from ..agent.schedules import epsilon_at, evaluation_due
from ..agent.streams import RunStreams, evaluation_states
from ..env.dynamics import PendulumConfig, discounted_sum
from .engines import choose_engine, make_engine
from .torch_engine.allocator import keep_freed_memory

VARIANT_FIELDS = ("replay_capacity", "target_period")
"""The config fields in which runs of one batch may differ."""
TEST_ROWS = ("final", "best")
"""The weights each row of a run's test-set records scores."""


def improved(validation: np.ndarray, best_so_far: np.ndarray) -> np.ndarray:
    """Which runs beat their best validation score so far (strictly, so ties keep the earlier
    checkpoint); validation (R,) and best_so_far (R,) → bool (R,)."""
    return validation > best_so_far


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
    best_index: int
    """Index into the V evaluations of the checkpoint chosen on validation: the first with the
    highest mean discounted return over the validation states; -1 if there was no evaluation."""
    best_parameters: dict[str, np.ndarray]
    """The online weights at that checkpoint (the final ones if there was no evaluation)."""
    test_return: np.ndarray
    """(2, T) undiscounted greedy return from each held-out test state: row 0 of the final
    weights, row 1 of the best-on-validation weights (TEST_ROWS)."""
    test_discounted_return: np.ndarray
    """(2, T) discounted, as ``test_return``."""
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


def train(specs: Sequence[RunSpec], *, pendulum: PendulumConfig = PendulumConfig(), engine: str | None = None,
          progress: Callable[[dict], None] | None = None) -> list[RunResult]:
    """Train every run in ``specs`` at once; returns one result per spec, in order.

    ``engine`` is 'native' (the compiled CPU kernel), 'torch' (batched tensors), or 'auto'/None:
    the kernel on the CPU where it supports the config, else torch (engines.choose_engine).
    ``progress`` is called after each episode with the episode number, the steps done and the
    runs' mean undiscounted training return.
    """
    config = shared_config(specs)
    engine_name = choose_engine(config, engine)
    if config.device == "cpu" and engine_name == "torch":
        keep_freed_memory()
    n_runs, horizon, batch_size = len(specs), pendulum.horizon, config.batch_size
    started = time.perf_counter()

    streams = [RunStreams(spec.seed) for spec in specs]
    initial = [initial_parameters(s.init, hidden_size=config.hidden_size, n_actions=pendulum.n_actions)
               for s in streams]
    runs = make_engine(engine_name, [spec.config.replay_capacity for spec in specs],
                       [spec.config.target_period for spec in specs], initial, config, pendulum)
    eval_states = np.tile(evaluation_states(config.n_eval_states, config.eval_seed, pendulum), (n_runs, 1, 1))
    test_states = np.tile(evaluation_states(config.n_test_states, config.test_seed, pendulum), (n_runs, 1, 1))
    best_score = np.full(n_runs, -np.inf)
    best_index = np.full(n_runs, -1, dtype=np.int64)
    best_parameters = runs.parameters()

    episode_rewards = np.zeros((config.episodes, n_runs, horizon))
    episode_losses = np.zeros((config.episodes, n_runs), dtype=np.float32)
    updates_per_episode = np.zeros(config.episodes, dtype=np.int64)
    epsilons = np.zeros(config.episodes)
    eval_episodes, eval_returns, eval_discounted = [], [], []
    step = 0

    for episode in range(config.episodes):
        draws = [s.episode(pendulum=pendulum, batch_size=batch_size) for s in streams]
        # ε is a function of the step alone, so the whole episode's exploration is decided here
        episode_epsilons = np.array([epsilon_at(step + t, config) for t in range(horizon)])  # (H,)
        epsilons[episode] = episode_epsilons[0]
        rewards, losses, updates = runs.episode(
            np.stack([d.initial_state for d in draws]),  # (R, 2)
            np.stack([d.explore_uniforms for d in draws]) < episode_epsilons,  # (R, H)
            np.stack([d.random_actions for d in draws]), np.stack([d.replay_uniforms for d in draws]))
        episode_rewards[episode], episode_losses[episode], updates_per_episode[episode] = rewards, losses, updates
        step += horizon

        if evaluation_due(episode + 1, config):
            undiscounted, discounted = runs.greedy_returns(eval_states)
            better = improved(discounted.mean(-1), best_score)
            if better.any():
                current = runs.parameters()
                for name, value in best_parameters.items():
                    value[better] = current[name][better]
                best_score[better], best_index[better] = discounted.mean(-1)[better], len(eval_episodes)
            eval_episodes.append(episode + 1)
            eval_returns.append(undiscounted)
            eval_discounted.append(discounted)
        if progress is not None:
            progress({"episode": episode + 1, "steps": step,
                      "mean_return": float(episode_rewards[episode].sum(-1).mean())})

    returns = episode_rewards.sum(-1)  # (E, R)
    discounted = discounted_sum(episode_rewards, config.gamma)
    with np.errstate(invalid="ignore"):
        mean_losses = episode_losses / updates_per_episode[:, None]  # NaN where 0/0
    eval_returns = np.stack(eval_returns, axis=1) if eval_episodes else np.zeros((n_runs, 0, config.n_eval_states))
    eval_discounted = (np.stack(eval_discounted, axis=1) if eval_episodes
                       else np.zeros((n_runs, 0, config.n_eval_states)))
    final = runs.parameters()
    if not eval_episodes:
        best_parameters = final
    # the held-out test states are played once, after training, by the final weights and
    # by the checkpoint the validation curve chose: nothing is selected on them
    test = [runs.greedy_returns(test_states), runs.greedy_returns(test_states, best_parameters)]
    test_returns = np.stack([undiscounted for undiscounted, _ in test], axis=1)  # (R, 2, T)
    test_discounted = np.stack([discounted for _, discounted in test], axis=1)
    wall_time = time.perf_counter() - started
    return [RunResult(spec=spec, train_return=returns[:, r], train_discounted_return=discounted[:, r],
                      loss=mean_losses[:, r], epsilon=epsilons.copy(),
                      eval_episodes=np.array(eval_episodes, dtype=np.int64),
                      eval_return=eval_returns[r], eval_discounted_return=eval_discounted[r],
                      parameters={name: value[r].copy() for name, value in final.items()},
                      best_index=int(best_index[r]),
                      best_parameters={name: value[r].copy() for name, value in best_parameters.items()},
                      test_return=test_returns[r], test_discounted_return=test_discounted[r],
                      wall_time_s=wall_time, batch_size_runs=n_runs)
            for r, spec in enumerate(specs)]
