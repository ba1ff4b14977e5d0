"""Every random number a run uses, derived from its seed alone.

A run's seed spawns four independent streams (``numpy.random.SeedSequence``): network
initialisation, environment resets, exploration, and replay sampling. Draws are made
a whole episode at a time on the host, so a run's numbers never depend on which other
runs share its batch, on the device, or on the thread count.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..env.dynamics import PendulumConfig, sample_initial_states


@dataclasses.dataclass
class EpisodeDraws:
    """One run's draws for one episode of H steps."""

    initial_state: np.ndarray
    """(2,) float64, the reset state."""
    explore_uniforms: np.ndarray
    """(H,) float64: step t explores if its value is below ε."""
    random_actions: np.ndarray
    """(H,) int64 in [0, n_actions): the action taken when exploring."""
    replay_uniforms: np.ndarray
    """(H, B) float64 in [0, 1): the minibatch indices of each step's update."""


class RunStreams:
    """The generators of one run."""

    def __init__(self, seed: int):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        init, resets, exploration, replay = np.random.SeedSequence(int(seed)).spawn(4)
        self.init = np.random.Generator(np.random.PCG64(init))
        self.resets = np.random.Generator(np.random.PCG64(resets))
        self.exploration = np.random.Generator(np.random.PCG64(exploration))
        self.replay = np.random.Generator(np.random.PCG64(replay))

    def episode(self, *, pendulum: PendulumConfig, batch_size: int) -> EpisodeDraws:
        horizon = pendulum.horizon
        return EpisodeDraws(
            initial_state=sample_initial_states(self.resets, 1, pendulum)[0],
            explore_uniforms=self.exploration.random(horizon),
            random_actions=self.exploration.integers(0, pendulum.n_actions, horizon),
            replay_uniforms=self.replay.random((horizon, batch_size)),
        )


def evaluation_states(n: int, seed: int, pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
    """The fixed evaluation initial states, drawn from the reset distribution; (n, 2) float64."""
    return sample_initial_states(np.random.Generator(np.random.PCG64(seed)), n, pendulum)
