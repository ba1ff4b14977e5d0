"""Running, saving and loading the baselines, and their scores in the study's terms.

In the baselines folder: ``q-learning/``, a study folder of tabular runs in the run format
of DQN's (read it with ``storage.study.Study.load``), and ``optimal.npz``, plain arrays with a
JSON meta entry; written atomically and read without unpickling.
"""

from __future__ import annotations

import dataclasses
import json
import time
import zipfile
from pathlib import Path

import numpy as np

from ..agent.config import DQNConfig
from ..agent.streams import evaluation_states
from ..analysis.evaluation import rollouts
from ..analysis.statistics import Summary, summarize
from ..analysis.tables import ROWS
from ..analysis.views import PolicyView
from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_atomically, write_npz
from ..storage.store import load_manifest, remove_run_files, run_filename, save_run, write_manifest
from ..training.protocol import RunResult
from .ceiling import Extrapolation, expected_start_value, richardson
from .model import PeriodicGrid
from .value_iteration import SPEED_LIMIT, ValueIterationResult, value_iteration

FORMAT = 3
"""Of ``optimal.npz``. 2: the test-set scores and the ceiling's quadrature; 3: Q-learning moved to run files."""
DEFAULT_RESOLUTIONS = (51, 101, 201)
"""Value-iteration grids (nodes per axis), each refining the last; the finest is the ceiling."""


@dataclasses.dataclass
class OptimalResult:
    """Value iteration at several resolutions, and the finest one's lookahead policy scored."""

    resolutions: list[int]
    expected_start_value: list[float]
    """E[V*(s₀)] over the reset distribution by quadrature (ceiling.py), per resolution."""
    quadrature_error: list[float]
    """|quadrature with twice the panels - quadrature|, per resolution."""
    lookahead_discounted: list[float]
    """Mean discounted return of each resolution's lookahead policy from the validation states."""
    lookahead_undiscounted: list[float]
    test_lookahead_discounted: list[float]
    """Mean discounted return of each resolution's lookahead policy from the test states."""
    iterations: list[int]
    eval_return: np.ndarray
    """(n_states,) undiscounted return of the finest lookahead policy from each validation state."""
    eval_discounted_return: np.ndarray
    test_return: np.ndarray
    """(T,) undiscounted return of the finest lookahead policy from each test state."""
    test_discounted_return: np.ndarray
    values: np.ndarray
    """V* at the finest grid's nodes."""
    gamma: float
    wall_time_s: float

    def controller(self, pendulum: PendulumConfig = PendulumConfig()) -> ValueIterationResult:
        """The finest grid's value function, ready to act (``.policy``) and be mapped (``.value``)."""
        n = self.resolutions[-1]
        return ValueIterationResult(grid=PeriodicGrid(n, n, SPEED_LIMIT), values=self.values,
                                    iterations=self.iterations[-1], residual=float("nan"), gamma=self.gamma,
                                    pendulum=pendulum)

    def refinement_changes(self) -> list[float]:
        """|Δ E[V*(s₀)]| from each resolution to the next."""
        return [abs(b - a) for a, b in zip(self.expected_start_value, self.expected_start_value[1:])]

    def extrapolated(self) -> Extrapolation | None:
        """Richardson's limit of E[V*(s₀)] over the grids; None with fewer than three."""
        return richardson(self.expected_start_value) if len(self.resolutions) >= 3 else None


def optimal_controller(*, config: DQNConfig = DQNConfig(), resolutions=DEFAULT_RESOLUTIONS,
                       pendulum: PendulumConfig = PendulumConfig(), progress=print) -> OptimalResult:
    started = time.perf_counter()
    starts = evaluation_states(config.n_eval_states, config.eval_seed, pendulum)
    test_starts = evaluation_states(config.n_test_states, config.test_seed, pendulum)
    fields = {name: [] for name in ("expected_start_value", "quadrature_error",
                                    "lookahead_discounted", "lookahead_undiscounted", "test_lookahead_discounted",
                                    "iterations")}
    for n in resolutions:
        solved = value_iteration(n_theta=n, n_thetadot=n, gamma=config.gamma, pendulum=pendulum)
        episodes = rollouts(solved.policy, starts, pendulum)
        test_episodes = rollouts(solved.policy, test_starts, pendulum)
        # as many panels as grid nodes: each under half a θ̇ cell and about one θ cell; doubling
        # them moved E[V*] by under 1e-5 on every grid here (the recorded quadrature_error)
        panels = n
        expected = expected_start_value(solved.value, pendulum, panels=panels)
        fields["expected_start_value"].append(expected)
        fields["quadrature_error"].append(abs(expected_start_value(solved.value, pendulum, panels=2 * panels)
                                              - expected))
        fields["lookahead_discounted"].append(float(episodes.returns(config.gamma).mean()))
        fields["lookahead_undiscounted"].append(float(episodes.returns().mean()))
        fields["test_lookahead_discounted"].append(float(test_episodes.returns(config.gamma).mean()))
        fields["iterations"].append(solved.iterations)
        if progress is not None:
            progress(f"value iteration {n}×{n}: {solved.iterations} sweeps, E[V*(s0)] {expected:.3f}, "
                     f"lookahead return {fields['test_lookahead_discounted'][-1]:.3f} on the test states (discounted)")
    return OptimalResult(resolutions=list(resolutions), **fields, eval_return=episodes.returns(),
                         eval_discounted_return=episodes.returns(config.gamma), test_return=test_episodes.returns(),
                         test_discounted_return=test_episodes.returns(config.gamma), values=solved.values,
                         gamma=config.gamma, wall_time_s=time.perf_counter() - started)


def _save(path: Path, arrays: dict, meta: dict) -> None:
    """Plain arrays and a JSON meta entry; no timing, so the same inputs give the same bytes."""
    arrays = dict(arrays, meta_json=np.array(json.dumps({"format": FORMAT, **meta}, sort_keys=True)))
    write_atomically(path, lambda handle: write_npz(handle, arrays))


def _load(path: Path) -> tuple[dict, dict]:
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
        meta = json.loads(str(arrays.pop("meta_json")))
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as error:
        raise ValueError(f"{path} is not a readable baseline file: {error}") from error
    if meta.get("format") != FORMAT:
        raise ValueError(f"{path} has format {meta.get('format')}, this code reads {FORMAT}")
    return arrays, meta


def save_q_learning(folder: Path, results: list[RunResult]) -> None:
    """The tabular runs as a study folder, as ``train`` writes DQN's: a run file each, the manifest
    last, then the files an earlier manifest of the folder listed and this one does not removed."""
    folder.mkdir(parents=True, exist_ok=True)
    try:
        earlier = [entry["path"] for entry in load_manifest(folder)["runs"]]
    except (FileNotFoundError, ValueError):
        earlier = []
    paths = [run_filename(result.spec) for result in results]
    for result, path in zip(results, paths):
        save_run(folder / path, result)
    write_manifest(folder, results, paths=paths, extra={"learner": "tabular Q-learning (baselines/q_learning.py)"})
    remove_run_files(folder, set(earlier) - set(paths))


def save_optimal(path: Path, result: OptimalResult) -> None:
    arrays = {name: getattr(result, name) for name in ("eval_return", "eval_discounted_return", "test_return",
                                                       "test_discounted_return", "values")}
    meta = {name: getattr(result, name) for name in ("resolutions", "expected_start_value",
                                                     "quadrature_error", "lookahead_discounted",
                                                     "lookahead_undiscounted", "test_lookahead_discounted",
                                                     "iterations", "gamma")}
    _save(path, arrays, meta)


def load_optimal(path: Path) -> OptimalResult:
    arrays, meta = _load(path)
    meta.pop("format")
    return OptimalResult(**arrays, **meta, wall_time_s=float("nan"))


def _returns(result: OptimalResult, name: str, discounted: bool) -> np.ndarray:
    """The optimum's per-state returns behind a row: the test states for 'final' and 'best', the
    validation states for 'tail'."""
    if name == "tail":
        return result.eval_discounted_return if discounted else result.eval_return
    return result.test_discounted_return if discounted else result.test_return


def optimal_columns(result: OptimalResult) -> dict[str, Summary]:
    """The optimum's rows: one deterministic controller, so one value and no spread over seeds."""
    return {label: summarize([float(_returns(result, name, discounted).mean())]) for name, discounted, label in ROWS}


def optimal_standard_errors(result: OptimalResult) -> dict[str, float]:
    """Row label → the standard error of the optimum's score over its start states (it has no seeds)."""
    errors = {}
    for name, discounted, label in ROWS:
        returns = _returns(result, name, discounted)
        errors[label] = float(returns.std(ddof=1) / np.sqrt(len(returns)))
    return errors


def optimal_view(result: OptimalResult, pendulum: PendulumConfig = PendulumConfig()) -> PolicyView:
    controller = result.controller(pendulum)
    n = result.resolutions[-1]
    return PolicyView(name=f"optimal (value iteration, {n}×{n})", policy=controller.policy, value=controller.value)
