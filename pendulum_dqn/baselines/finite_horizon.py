"""The optimum of an episode: the 100-step optimal discounted return, by backward induction.

An episode is H = 100 steps, so the best return from a start state s₀ is
V_H(s₀) = max over policies of Σ_{t<H} γ^t r_{t+1}, with V_0 = 0 and
V_k(s) = max_a [r(s') + γ V_{k−1}(s')] (s' the model's next state, r(s') its reward). On a grid
(``baselines.model``: θ periodic, θ̇ clamped to ±SPEED_LIMIT, V bilinear between nodes) the
recursion runs H − 1 times over the nodes; the last step is taken exactly from each start state
onto V_{H−1}. Grids that halve both spacings give Richardson's extrapolation of the mean over
the start states (``baselines.ceiling.richardson``), and the distance from the finest grid to it
as the error bound. The greedy policy of the finest grid, time-dependent (step t looks ahead
onto V_{H−1−t}), played on the simulator from each start state, is a feasible policy: its
return cannot exceed the true optimum, which checks the bound from below.

This is the one optimum phase 2's shares are of (``analysis.phase2_plan``); the infinite-horizon
E[V*] (``baselines.ceiling``) exceeds it by at most γ^H/(1 − γ) and is a check only.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ..env.dynamics import PendulumConfig, discounted_sum, step_states
from ..storage.atomic import write_atomically, write_npz
from .ceiling import richardson
from .model import PeriodicGrid, grid_transitions, model_step
from .value_iteration import SPEED_LIMIT, backup, expectation_matrix


def halving_grids(coarsest: int, count: int) -> tuple[tuple[int, int], ...]:
    """``count`` grids (n_θ, n_θ̇), each halving both spacings of the last: θ periodic over 2π/n_θ,
    θ̇ over 2·SPEED_LIMIT/(n_θ̇ − 1); e.g. (100, 101), (200, 201), (400, 401)."""
    return tuple((coarsest * 2 ** k, coarsest * 2 ** k + 1) for k in range(count))


def backward_induction(grid: PeriodicGrid, gamma: float, steps: int, pendulum: PendulumConfig = PendulumConfig()
                       ) -> np.ndarray:
    """V_0, ..., V_steps at the grid's nodes; (steps + 1, n_nodes), V_0 = 0."""
    successors, weights, rewards = grid_transitions(grid, pendulum)  # (A, N, 4), (A, N, 4), (A, N)
    expectation = expectation_matrix(successors, weights)
    del successors, weights
    values = np.zeros((steps + 1, rewards.shape[1]))
    for k in range(1, steps + 1):
        backup(expectation, rewards, values[k - 1], gamma, out=values[k])
    return values


def lookahead(grid: PeriodicGrid, values: np.ndarray, states: np.ndarray, gamma: float,
              pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
    """r(s') + γ V(s') of every action from exact states (N, 2), V the node values (n_nodes,); (N, A)."""
    next_states, rewards = model_step(np.asarray(states, dtype=np.float64), pendulum)
    return rewards + gamma * grid.interpolate(values, next_states)


def greedy_returns(grid: PeriodicGrid, values: np.ndarray, states: np.ndarray, gamma: float,
                   pendulum: PendulumConfig = PendulumConfig()) -> np.ndarray:
    """Discounted returns (N,) of the time-dependent greedy policy of ``values`` (V_0..V_{H−1},
    (H, n_nodes)) over H steps from ``states`` (N, 2), on the simulator (``env.dynamics``)."""
    horizon = len(values)
    current = np.asarray(states, dtype=np.float64)
    rewards = np.empty((len(current), horizon))
    for t in range(horizon):
        actions = lookahead(grid, values[horizon - 1 - t], current, gamma, pendulum).argmax(-1)
        current, rewards[:, t] = step_states(current, actions, pendulum)
    return discounted_sum(rewards, gamma)


@dataclasses.dataclass(frozen=True)
class FiniteHorizonOptimum:
    """The optimum of a set of start states, and how well the grids pin it down."""

    grids: tuple[tuple[int, int], ...]
    means: tuple[float, ...]
    """Mean of V_H over the start states on each grid, coarse to fine."""
    optimum: float
    """Richardson's limit of ``means``: the one number shares are of."""
    order: float
    """The observed order of convergence (NaN where the means do not converge monotonically)."""
    error_bound: float
    """|optimum − the finest grid's mean|."""
    per_state: np.ndarray
    """(N,) V_H of each start state on the finest grid."""
    greedy_return: float
    """Mean discounted return of the finest grid's greedy policy on the simulator: a feasible
    policy's, so at most the true optimum."""


def finite_horizon_optimum(states: np.ndarray, grids, *, gamma: float, horizon: int,
                           pendulum: PendulumConfig = PendulumConfig(), progress=None) -> FiniteHorizonOptimum:
    """The H-step optimum of start states (N, 2) on each of ``grids`` ((n_θ, n_θ̇), each halving the
    last's spacings; at least three), extrapolated."""
    grids = tuple(tuple(int(n) for n in grid) for grid in grids)
    if len(grids) < 3:
        raise ValueError(f"the optimum's extrapolation needs at least three grids, got {len(grids)}")
    if not 0 < gamma < 1 or horizon < 1:
        raise ValueError(f"need 0 < gamma < 1 and horizon >= 1, got {gamma} and {horizon}")
    states = np.asarray(states, dtype=np.float64)
    means, per_state, greedy = [], None, float("nan")
    for index, (n_theta, n_thetadot) in enumerate(grids):
        grid = PeriodicGrid(n_theta, n_thetadot, SPEED_LIMIT)
        values = backward_induction(grid, gamma, horizon - 1, pendulum)  # V_0 .. V_{H−1}
        per_state = lookahead(grid, values[-1], states, gamma, pendulum).max(-1)  # V_H, its last step exact
        means.append(float(per_state.mean()))
        if index == len(grids) - 1:
            greedy = float(greedy_returns(grid, values, states, gamma, pendulum).mean())
        if progress is not None:
            progress(f"  {horizon}-step optimum on {n_theta}×{n_thetadot}: mean {means[-1]:.4f} over {len(states)} "
                     "start states")
    extrapolation = richardson(means)
    return FiniteHorizonOptimum(grids=grids, means=tuple(means), optimum=extrapolation.limit,
                                order=extrapolation.order, error_bound=extrapolation.error, per_state=per_state,
                                greedy_return=greedy)


def save_finite_horizon(path: Path, result: FiniteHorizonOptimum) -> None:
    """``result`` as an .npz (per-state values, and the rest as JSON), written atomically."""
    meta = {"grids": [list(grid) for grid in result.grids], "means": list(result.means), "optimum": result.optimum,
            "order": result.order, "error_bound": result.error_bound, "greedy_return": result.greedy_return}
    write_atomically(path, lambda handle: write_npz(handle, {"per_state": result.per_state,
                                                             "meta_json": np.array(json.dumps(meta))}))


def load_finite_horizon(path: Path) -> FiniteHorizonOptimum:
    with np.load(path, allow_pickle=False) as saved:
        meta = json.loads(str(saved["meta_json"]))
        return FiniteHorizonOptimum(grids=tuple(tuple(grid) for grid in meta["grids"]), means=tuple(meta["means"]),
                                    optimum=meta["optimum"], order=meta["order"], error_bound=meta["error_bound"],
                                    per_state=saved["per_state"].copy(), greedy_return=meta["greedy_return"])


def finite_horizon_summary(result: FiniteHorizonOptimum) -> dict:
    """summary.json's ``optimum``: every grid's mean, the extrapolated optimum, its error bound and
    order, the feasible greedy policy's return, and each start state's value on the finest grid."""
    return {"optimum": result.optimum, "error_bound": result.error_bound, "order": result.order,
            "grids": [list(grid) for grid in result.grids], "means": list(result.means),
            "feasible_return": result.greedy_return, "states": len(result.per_state),
            "per_state": [float(value) for value in result.per_state]}
