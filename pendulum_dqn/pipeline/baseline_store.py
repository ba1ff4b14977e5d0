"""The baselines a study is measured against (tabular Q-learning, value iteration and its
ceiling), computed once and cached by a hash of their inputs and code."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

from ..storage.atomic import write_text_atomically
from ..storage.store import file_sha256
from .run_store import code_version, package_imports
from .study_definition import Budget

BASELINE_SOURCES = package_imports("baselines/results.py")


def ensure_baselines(folder: Path, budget: Budget, *, log) -> bool:
    """Q-learning and value iteration, unless cached with the same key. Returns whether it computed."""
    from ..baselines.q_learning import QLearningConfig, q_learning
    from ..baselines.results import optimal_controller, save_optimal, save_q_learning

    config = budget.config()
    inputs = {"config": config.to_dict(), "seeds": budget.seeds, "resolutions": list(budget.resolutions),
              "q": dataclasses.asdict(QLearningConfig()), "code": code_version(BASELINE_SOURCES)}
    key = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()
    index = folder / "manifest.json"
    names = ("q-learning.npz", "optimal.npz")
    if index.exists():
        recorded = json.loads(index.read_text())
        if recorded.get("key") == key and all(
                (folder / n).exists() and file_sha256(folder / n) == recorded["sha256"].get(n) for n in names):
            return False
    tabular = q_learning(list(range(budget.seeds)), config=config)
    save_q_learning(folder / "q-learning.npz", tabular, QLearningConfig())
    save_optimal(folder / "optimal.npz", optimal_controller(config=config, resolutions=budget.resolutions,
                                                            progress=lambda line: log(f"  {line}")))
    write_text_atomically(index, json.dumps({"key": key, "sha256": {n: file_sha256(folder / n) for n in names}},
                                            indent=2) + "\n")
    return True
