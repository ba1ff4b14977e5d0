"""The per-variant views of a study: which run to show and what it does.

Each figure shows one representative run: the seed whose final greedy discounted
return is the median of its variant (the lower of the two middle ones for an even
count), so a figure neither flatters nor maligns a variant.
"""

from __future__ import annotations

import math

import numpy as np

from .dynamics import PendulumConfig
from .evaluation import Rollouts, StateGrid, greedy_torque_map, rollouts, value_map, visitation_density
from .policy import greedy_policy
from .streams import evaluation_states
from .study import Study
from .trainer import RunResult

HANGING_DOWN = (-math.pi, 0.0)
"""The example trajectory starts at rest, hanging straight down: a full swing-up."""
VISITATION_EPISODES = 1000
VISITATION_SEED = 1000


def representative_run(study: Study, variant: str) -> RunResult:
    scores = study.final_scores(variant, discounted=True)
    median_index = int(np.argsort(scores, kind="stable")[(len(scores) - 1) // 2])
    return study.runs[variant][median_index]


def policy_map(run: RunResult, grid: StateGrid, pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
    return greedy_torque_map(run.parameters, grid, pendulum)


def run_value_map(run: RunResult, grid: StateGrid) -> np.ndarray:
    return value_map(run.parameters, grid)


def example_rollout(run: RunResult, start=HANGING_DOWN, pendulum: PendulumConfig = PendulumConfig()) -> Rollouts:
    return rollouts(greedy_policy(run.parameters), np.array([start]), pendulum)


def visitation(run: RunResult, grid: StateGrid, *, episodes: int = VISITATION_EPISODES,
               pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
    """Density of states the greedy policy visits from ``episodes`` random resets; (n_thetadot, n_theta)."""
    starts = evaluation_states(episodes, VISITATION_SEED, pendulum)
    return visitation_density(rollouts(greedy_policy(run.parameters), starts, pendulum), grid)
