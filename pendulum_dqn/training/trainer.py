"""DQN for R independent runs at once: the episode loop (the evaluations and records are protocol.py's).

Runs may mix variants and seeds: they share every hyperparameter except the two that
define the variants (``replay_capacity`` and ``target_period``). Each episode's random
draws are made here, per run, on the host; an engine (engines.py) then plays the episode
of every run: the compiled CPU kernel by default, batched torch tensors on CUDA. The
trainer is a pure function of its run specifications: it neither writes files nor plots
(for the torch engine on the CPU it tunes the process's allocator once, allocator.py).
"""

from __future__ import annotations

import functools
import gc
import time
from collections.abc import Callable, Sequence

import numpy as np

from ..agent.config import DQNConfig
from ..agent.network import initial_parameters
from ..agent.schedules import epsilon_at
from ..agent.streams import RunStreams
from ..env.dynamics import PendulumConfig
from .engines import choose_engine, make_engine
from .protocol import EvaluationProtocol, RunResult, RunSpec
from .torch_engine.allocator import keep_freed_memory

VARIANT_FIELDS = ("replay_capacity", "target_period")
"""The config fields in which runs of one batch may differ."""


@functools.cache
def freeze_startup_objects() -> None:
    """Once per process: the objects alive at the first training (torch's and NumPy's, about a
    million) leave the cycle collector, whose full passes over them took 2.6% of a native run's
    time under perf here (1.0% after). Garbage is collected first, so none is kept for good."""
    gc.collect()
    gc.freeze()


def shared_config(specs: Sequence[RunSpec]) -> DQNConfig:
    """The config the runs share outside ``VARIANT_FIELDS``, or a ValueError naming a field."""
    if not specs:
        raise ValueError("train needs at least one run")
    if any(spec.tabular is not None for spec in specs):
        raise ValueError("train trains DQN runs; a tabular run trains with baselines.q_learning.q_learning")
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
    engine_name = choose_engine(config, engine, pendulum=pendulum)
    freeze_startup_objects()
    if config.device == "cpu" and engine_name == "torch":
        keep_freed_memory()
    n_runs, horizon, batch_size = len(specs), pendulum.horizon, config.batch_size
    started = time.perf_counter()

    streams = [RunStreams(spec.seed) for spec in specs]
    initial = [initial_parameters(s.init, hidden_size=config.hidden_size, n_actions=pendulum.n_actions)
               for s in streams]
    runs = make_engine(engine_name, [spec.config.replay_capacity for spec in specs],
                       [spec.config.target_period for spec in specs], initial, config, pendulum)
    protocol = EvaluationProtocol(runs, config, pendulum, n_runs)
    episode_rewards = np.zeros((config.episodes, n_runs, horizon))
    episode_losses = np.zeros((config.episodes, n_runs), dtype=np.float32)
    updates_per_episode = np.zeros(config.episodes, dtype=np.int64)
    epsilons = np.zeros(config.episodes)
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
        protocol.after_episode(episode + 1)
        if progress is not None:
            progress({"episode": episode + 1, "steps": step,
                      "mean_return": float(episode_rewards[episode].sum(-1).mean())})

    with np.errstate(invalid="ignore"):
        mean_losses = episode_losses / updates_per_episode[:, None]  # NaN where 0/0
    return protocol.results(specs, rewards=episode_rewards, loss=mean_losses, epsilon=epsilons, started=started)
