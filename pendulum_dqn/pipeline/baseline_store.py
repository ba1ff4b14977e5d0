"""The baselines a study is measured against (tabular Q-learning, value iteration and its
ceiling), computed once and cached by a hash of their inputs and code."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..baselines.finite_horizon import FiniteHorizonOptimum, finite_horizon_optimum, save_finite_horizon
from ..baselines.q_learning import GROUP as Q_LEARNING  # the name of the tabular runs' study folder
from ..storage.atomic import write_text_atomically
from ..storage.store import file_sha256
from ..storage.study import Study
from .run_store import code_version, package_imports
from .study_definition import Budget

BASELINE_SOURCES = package_imports("baselines/results.py", "baselines/q_learning.py", "baselines/finite_horizon.py")


PARTS = {"q-learning": (f"{Q_LEARNING}/manifest.json",), "optimum": ("optimal.npz",),
         "finite-horizon": ("finite-horizon.npz",)}
"""Each baseline and the files its index records: the tabular runs (a study folder), value
iteration's controller, and the 100-step optimum of phase 2's test states (the one number its shares
are of), each computed and cached apart, so that reproduce runs them at once."""


def ensure_baseline(folder: Path, budget: Budget, part: str, *, log) -> bool:
    """One baseline of :data:`PARTS`, unless cached with the same key and intact. Returns whether it computed.

    ``folder/q-learning/`` is a study folder of tabular runs, ``folder/optimal.npz`` the optimum;
    ``folder/{part}.json``, written last, holds the part's key and the SHA-256 of its files (the
    Q-learning study's manifest holds each run file's).
    """
    from ..agent.tabular import QLearningConfig
    from ..baselines.q_learning import q_learning
    from ..baselines.results import optimal_controller, save_optimal, save_q_learning

    config = budget.config()
    own_inputs = {"q-learning": {"seeds": budget.seeds, "q": QLearningConfig().to_dict()},
                  "optimum": {"resolutions": list(budget.resolutions)},
                  "finite-horizon": {"grids": [list(grid) for grid in budget.optimum_grids],
                                     "states": budget.optimum_states()}}[part]
    inputs = {"part": part, "config": config.to_dict(), "code": code_version(BASELINE_SOURCES), **own_inputs}
    key = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()
    index, names = folder / f"{part}.json", PARTS[part]
    if index.exists() and intact(folder, names, key, index):
        return False
    folder.mkdir(parents=True, exist_ok=True)
    if part == "q-learning":
        save_q_learning(folder / Q_LEARNING, q_learning(list(range(budget.seeds)), config=config))
    elif part == "finite-horizon":
        save_finite_horizon(folder / "finite-horizon.npz", finite_horizon_of(budget, log=log))
    else:
        save_optimal(folder / "optimal.npz", optimal_controller(config=config, resolutions=budget.resolutions,
                                                                progress=lambda line: log(f"  {line}")))
    write_text_atomically(index, json.dumps({"key": key, "sha256": {n: file_sha256(folder / n) for n in names}},
                                            indent=2) + "\n")
    return True


def finite_horizon_of(budget: Budget, *, log) -> FiniteHorizonOptimum:
    """The 100-step optimum of the states phase 2 is scored on (the budget's), on its grids."""
    from ..agent.streams import evaluation_states
    from ..env.dynamics import PendulumConfig

    pendulum = PendulumConfig()
    seed, count = budget.optimum_states()
    return finite_horizon_optimum(evaluation_states(count, seed, pendulum), budget.optimum_grids,
                                  gamma=budget.config().gamma, horizon=pendulum.horizon, pendulum=pendulum,
                                  progress=log)


def ensure_baselines(folder: Path, budget: Budget, *, log) -> bool:
    """Every baseline of :data:`PARTS` (:func:`ensure_baseline`), in turn; whether any was computed."""
    return any([ensure_baseline(folder, budget, part, log=log) for part in PARTS])


def intact(folder: Path, names: tuple[str, ...], key: str, index: Path) -> bool:
    """Whether the baseline ``index`` records has this key, its files the recorded SHA-256 and (the
    tabular runs) every run file its manifest's; a damaged index is not intact."""
    try:
        recorded = json.loads(index.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError):
        return False
    if not (isinstance(recorded, dict) and isinstance(recorded.get("sha256"), dict)) or recorded.get("key") != key:
        return False
    if not all((folder / n).exists() and file_sha256(folder / n) == recorded["sha256"].get(n) for n in names):
        return False
    if f"{Q_LEARNING}/manifest.json" in names:
        try:
            Study.load(folder / Q_LEARNING)
        except ValueError:
            return False
    return True
