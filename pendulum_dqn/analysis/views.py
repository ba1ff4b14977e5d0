"""Policies to look at: a policy and a value function, whatever learned them.

A run, a network's or a Q-learning table's, and the optimal controller all become a :class:`PolicyView`,
so every map, trajectory and animation is drawn by the same code. For a variant the
figures show one representative run: the seed whose final greedy discounted return is
the median of its variant (the lower middle one for an even count), so a figure
neither flatters nor maligns a variant.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import torch

from ..agent.network import single_q_values
from ..agent.streams import evaluation_states
from ..agent.tabular import TABLE, tabular_value
from ..env.dynamics import PendulumConfig, torque_of_action
from ..storage.policy import run_policy
from ..storage.study import Study
from ..training.protocol import RunResult
from .evaluation import Policy, Rollouts, StateGrid, rollouts, visitation_density

HANGING_DOWN = (-math.pi, 0.0)
"""The example trajectory starts at rest, hanging straight down: a full swing-up."""
NAMED_STATES = {"hanging down at rest": HANGING_DOWN, "upright at rest": (0.0, 0.0),
                "upright, spinning at 10 rad/s": (0.0, 10.0)}
"""The states whose action values 04_ablation draws: the swing-up's start, the goal, and a fast spin
that the −100 for |θ̇| > 15 is near."""
VISITATION_EPISODES = 1000
VISITATION_SEED = 1000


@dataclasses.dataclass(frozen=True)
class PolicyView:
    name: str
    """What the figures call it, e.g. 'standard (seed 3)'."""
    policy: Policy
    """states (N, 2) → actions (N,)."""
    value: Callable[[np.ndarray], np.ndarray]
    """states (N, 2) → V(s) (N,) as the agent estimates it."""

    def torque_map(self, grid: StateGrid, pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
        """(n_thetadot, n_theta) torque in N·m of the chosen action."""
        return torque_of_action(np.asarray(self.policy(grid.states())), pendulum).reshape(grid.shape)

    def value_map(self, grid: StateGrid) -> np.ndarray:
        """(n_thetadot, n_theta) V(s)."""
        return np.asarray(self.value(grid.states())).reshape(grid.shape)

    def value_at(self, state=HANGING_DOWN) -> float:
        """V(s) at one state (θ, θ̇), hanging down at rest by default."""
        return float(np.asarray(self.value(np.array([state], dtype=np.float64)))[0])

    def example_rollout(self, start=HANGING_DOWN, pendulum: PendulumConfig = PendulumConfig()) -> Rollouts:
        return rollouts(self.policy, np.array([start]), pendulum)

    def visitation(self, grid: StateGrid, *, episodes: int = VISITATION_EPISODES,
                   pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
        """Density of visited states over ``episodes`` episodes from random resets; (n_thetadot, n_theta)."""
        starts = evaluation_states(episodes, VISITATION_SEED, pendulum)
        return visitation_density(rollouts(self.policy, starts, pendulum), grid)


def representative_index(final_scores: np.ndarray) -> int:
    """Index of the median score (the lower middle one for an even count)."""
    return int(np.argsort(final_scores, kind="stable")[(len(final_scores) - 1) // 2])


def representative_run(study: Study, variant: str) -> RunResult:
    return study.runs[variant][representative_index(study.scores(variant, "final"))]


def run_view(run: RunResult) -> PolicyView:
    """A run's final greedy policy and its value estimate max_a Q(s, a), a network's or a table's."""
    if run.spec.tabular is not None:
        value = tabular_value(run.parameters[TABLE], run.spec.tabular.grid)
    else:
        def value(states):
            with torch.no_grad():
                return single_q_values(run.parameters, torch.from_numpy(np.asarray(states))).amax(-1).numpy()

    return PolicyView(name=f"{run.spec.group} (seed {run.spec.seed})", policy=run_policy(run), value=value)


def action_values(run: RunResult, states: np.ndarray) -> np.ndarray:
    """A DQN run's final Q(s, ·) at ``states`` (N, 2): (N, A)."""
    with torch.no_grad():
        return single_q_values(run.parameters, torch.from_numpy(np.asarray(states, dtype=np.float64))).numpy()
