"""The evaluation protocol every learner of the study follows, and the record of one run.

DQN (trainer.py) and tabular Q-learning (baselines/q_learning.py) train R runs in lockstep
and each hands :class:`EvaluationProtocol` a *learner*: an object whose ``parameters()``
copies the R runs' current parameters (name → (R, ...) arrays), whose
``greedy_returns(states, parameters=None)`` plays greedy episodes from states (R, N, 2), of
the current parameters or of given ones, returning undiscounted and discounted returns
(R, N), and whose ``greedy_values(states)`` gives max_a Q(s, a) (R, N) of the current
parameters. The protocol evaluates on the validation states at the scheduled episodes (and
records there what the learner believes, its greedy values, and its parameters' norm), keeps
the checkpoint with the best mean discounted validation return, plays the held-out test
states once with the final and the chosen parameters (nothing is selected on them), and
assembles one :class:`RunResult` per run. So both learners are scored by the same code and
saved in the same run format (storage/store.py).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from ..agent.config import DQNConfig
from ..agent.schedules import evaluation_due
from ..agent.streams import evaluation_states
from ..agent.tabular import QLearningConfig
from ..env.dynamics import PendulumConfig, discounted_sum

TEST_ROWS = ("final", "best")
"""The parameters each row of a run's test-set records scores."""


def improved(validation: np.ndarray, best_so_far: np.ndarray) -> np.ndarray:
    """Which runs beat their best validation score so far (strictly, so ties keep the earlier
    checkpoint); validation (R,) and best_so_far (R,) → bool (R,)."""
    return validation > best_so_far


def parameter_norms(parameters: dict[str, np.ndarray]) -> np.ndarray:
    """The L2 norm (R,) float64 of each run's parameters, all arrays together, name → (R, ...).

    Each float32 value's square is exact in float64 and math.fsum rounds their sum once, so
    the norm has the same bits whatever the CPU or the order of the arrays."""
    runs = len(next(iter(parameters.values())))
    return np.array([math.sqrt(math.fsum(np.concatenate(
        [np.square(value[r].astype(np.float64)).ravel() for value in parameters.values()]))) for r in range(runs)])


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: the name of its group, its config and a seed."""

    group: str
    """The runs it is analysed with: an ablation variant ('standard', ...), 'q-learning', a factorial
    cell ('gap+huber', ...), 'gap-confirmation', an extension group ('long-course', ...)."""
    seed: int
    config: DQNConfig
    """A DQN run's settings; a tabular run uses the protocol's among them (γ, ε, episodes, evaluation)."""
    tabular: QLearningConfig | None = None
    """A tabular Q-learning run's grid and step size (baselines/q_learning.py); None for a DQN run."""


@dataclasses.dataclass
class RunResult:
    """What one run recorded. E episodes, V evaluations, S validation states, T test states."""

    spec: RunSpec
    train_return: np.ndarray
    """(E,) undiscounted return of each training episode."""
    train_discounted_return: np.ndarray
    """(E,) Σ γ^t r_{t+1} of each training episode."""
    loss: np.ndarray
    """(E,) mean TD loss over the episode's updates, NaN before learning starts: a network's float32, a
    table's squared TD error float64 (it updates from the first step)."""
    epsilon: np.ndarray
    """(E,) ε at the episode's first step."""
    eval_episodes: np.ndarray
    """(V,) training episodes after which the greedy policy was evaluated."""
    eval_return: np.ndarray
    """(V, S) undiscounted greedy return from each validation state."""
    eval_discounted_return: np.ndarray
    """(V, S) discounted greedy return from each validation state."""
    eval_greedy_value: np.ndarray
    """(V, S) float64 max_a Q(s, a) at each validation state: the discounted return the learner
    expects of its greedy policy there, to set beside ``eval_discounted_return`` and the optimum's."""
    eval_parameter_norm: np.ndarray
    """(V,) float64 L2 norm of all the learner's parameters at each evaluation (parameter_norms)."""
    parameters: dict[str, np.ndarray]
    """Final parameters: a network's online weights, w (in, out) and b (1, out) float32, or a
    table, ``q`` (n_cells, n_actions) float64 (agent/tabular.py)."""
    best_index: int
    """Index into the V evaluations of the checkpoint chosen on validation: the first with the
    highest mean discounted return over the validation states; -1 if there was no evaluation."""
    best_parameters: dict[str, np.ndarray]
    """The parameters at that checkpoint (the final ones if there was no evaluation)."""
    test_return: np.ndarray
    """(2, T) undiscounted greedy return from each held-out test state: row 0 of the final
    parameters, row 1 of the best-on-validation ones (TEST_ROWS)."""
    test_discounted_return: np.ndarray
    """(2, T) discounted, as ``test_return``."""
    wall_time_s: float
    """Wall time of the whole batch this run was trained in."""
    batch_size_runs: int
    """How many runs shared that batch."""


class Learner(Protocol):
    """What the protocol needs of R runs being trained (an engine, a stack of tables)."""

    def parameters(self) -> dict[str, np.ndarray]:
        """A copy of the R runs' current parameters, name → (R, ...)."""

    def greedy_returns(self, initial_states: np.ndarray, parameters: dict[str, np.ndarray] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Undiscounted and discounted returns (R, N) of greedy episodes from (R, N, 2)."""

    def greedy_values(self, states: np.ndarray) -> np.ndarray:
        """max_a Q(s, a) (R, N) of the current parameters at (R, N, 2) states."""


class EvaluationProtocol:
    """The protocol's bookkeeping over one training of R runs: call :meth:`after_episode` after
    each episode and :meth:`results` at the end."""

    def __init__(self, learner: Learner, config: DQNConfig, pendulum: PendulumConfig, n_runs: int):
        self.learner, self.config, self.n_runs = learner, config, n_runs
        self.eval_states = np.tile(evaluation_states(config.n_eval_states, config.eval_seed, pendulum), (n_runs, 1, 1))
        self.test_states = np.tile(evaluation_states(config.n_test_states, config.test_seed, pendulum), (n_runs, 1, 1))
        self.best_score = np.full(n_runs, -np.inf)
        self.best_index = np.full(n_runs, -1, dtype=np.int64)
        self.best_parameters = learner.parameters()
        self.eval_episodes: list[int] = []
        self.eval_returns: list[np.ndarray] = []
        self.eval_discounted: list[np.ndarray] = []
        self.eval_greedy_values: list[np.ndarray] = []
        self.eval_parameter_norms: list[np.ndarray] = []

    def after_episode(self, episode: int) -> None:
        """Evaluate on the validation states if ``episode`` (1-based, just played) is due, and keep
        each run's parameters where its mean discounted validation return is its best so far."""
        if not evaluation_due(episode, self.config):
            return
        undiscounted, discounted = self.learner.greedy_returns(self.eval_states)
        current = self.learner.parameters()
        better = improved(discounted.mean(-1), self.best_score)
        if better.any():
            for name, value in self.best_parameters.items():
                value[better] = current[name][better]
            self.best_score[better], self.best_index[better] = discounted.mean(-1)[better], len(self.eval_episodes)
        self.eval_episodes.append(episode)
        self.eval_returns.append(undiscounted)
        self.eval_discounted.append(discounted)
        self.eval_greedy_values.append(np.asarray(self.learner.greedy_values(self.eval_states), dtype=np.float64))
        self.eval_parameter_norms.append(parameter_norms(current))

    def results(self, specs: Sequence[RunSpec], *, rewards: np.ndarray, loss: np.ndarray, epsilon: np.ndarray,
                started: float) -> list[RunResult]:
        """One result per spec, in order, after the test states are played.

        Args:
            rewards: (E, R, H) every training step's reward.
            loss: (E, R) mean loss of each episode's updates.
            epsilon: (E,) ε at each episode's first step.
            started: ``time.perf_counter()`` when the batch began, for its wall time.
        """
        n_runs, n_states = self.n_runs, self.config.n_eval_states
        final = self.learner.parameters()
        best = self.best_parameters if self.eval_episodes else final
        test = [self.learner.greedy_returns(self.test_states), self.learner.greedy_returns(self.test_states, best)]
        test_returns = np.stack([undiscounted for undiscounted, _ in test], axis=1)  # (R, 2, T)
        test_discounted = np.stack([discounted for _, discounted in test], axis=1)
        wall_time_s = time.perf_counter() - started
        if self.eval_episodes:
            eval_returns, eval_discounted, eval_values = (np.stack(records, axis=1) for records in (
                self.eval_returns, self.eval_discounted, self.eval_greedy_values))  # (R, V, S) each
            eval_norms = np.stack(self.eval_parameter_norms, axis=1)  # (R, V)
        else:
            eval_returns = eval_discounted = eval_values = np.zeros((n_runs, 0, n_states))
            eval_norms = np.zeros((n_runs, 0))
        returns, discounted = rewards.sum(-1), discounted_sum(rewards, self.config.gamma)  # (E, R) each
        return [RunResult(spec=spec, train_return=returns[:, r], train_discounted_return=discounted[:, r],
                          loss=loss[:, r], epsilon=epsilon.copy(),
                          eval_episodes=np.array(self.eval_episodes, dtype=np.int64),
                          eval_return=eval_returns[r], eval_discounted_return=eval_discounted[r],
                          eval_greedy_value=eval_values[r], eval_parameter_norm=eval_norms[r],
                          parameters={name: value[r].copy() for name, value in final.items()},
                          best_index=int(self.best_index[r]),
                          best_parameters={name: value[r].copy() for name, value in best.items()},
                          test_return=test_returns[r], test_discounted_return=test_discounted[r],
                          wall_time_s=wall_time_s, batch_size_runs=n_runs)
                for r, spec in enumerate(specs)]
