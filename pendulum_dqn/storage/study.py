"""A saved study (a folder of run files and their manifest: ``train``'s, ``sweep``'s, the baselines'
tabular runs), read back as arrays with a seed axis."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..agent.config import VARIANTS
from ..training.protocol import TEST_ROWS, RunResult
from .store import load_manifest, verified_run


@dataclasses.dataclass(frozen=True)
class Study:
    """Every run of a study folder by its group (``RunSpec.group``): the ablation's variants in the
    order of ``VARIANTS``, then any other group (a baseline, factorial cells) by name."""

    folder: Path
    manifest: dict
    runs: dict[str, list[RunResult]]
    """group → its runs, sorted by seed."""

    @classmethod
    def load(cls, folder: str | Path, *, groups: tuple[str, ...] | None = None) -> Study:
        """The study in ``folder`` (only the runs of ``groups`` if given), every run file read
        checked against the manifest's SHA-256."""
        folder = Path(folder)
        manifest = load_manifest(folder)
        entries = [entry for entry in manifest["runs"] if groups is None or entry["group"] in groups]
        return cls.from_results([verified_run(folder, entry) for entry in entries], folder=folder, manifest=manifest)

    @classmethod
    def from_results(cls, results: list[RunResult], *, folder: Path = Path("."), manifest: dict | None = None
                     ) -> Study:
        """A study of runs held in memory, e.g. a short run in a notebook (nothing saved)."""
        grouped: dict[str, list[RunResult]] = {}
        for result in results:
            grouped.setdefault(result.spec.group, []).append(result)
        order = [v for v in VARIANTS if v in grouped] + sorted(set(grouped) - set(VARIANTS))
        return cls(folder=folder, manifest=manifest or {},
                   runs={v: sorted(grouped[v], key=lambda r: r.spec.seed) for v in order})

    @property
    def groups(self) -> list[str]:
        return list(self.runs)

    def seeds(self, group: str) -> list[int]:
        return [run.spec.seed for run in self.runs[group]]

    def stacked(self, group: str, record: str) -> np.ndarray:
        """A record of every seed of ``group`` with a leading seed axis, e.g. (S, E) or (S, V, n_states)."""
        return np.stack([getattr(run, record) for run in self.runs[group]])

    def eval_episodes(self, group: str) -> np.ndarray:
        return self.runs[group][0].eval_episodes

    def eval_curve(self, group: str, *, discounted: bool) -> np.ndarray:
        """Greedy return averaged over the validation states; (S, V)."""
        record = "eval_discounted_return" if discounted else "eval_return"
        return self.stacked(group, record).mean(-1)

    def scores(self, group: str, score: str, *, discounted: bool = True) -> np.ndarray:
        """Per seed, one of :data:`SCORES`; (S,).

        'final' and 'best' are means over the held-out test states (of the final weights and of
        the checkpoint chosen on the validation curve); 'tail' is the mean of the last 10% of
        the validation evaluations, a score that a run which learns and then forgets cannot
        reach by one lucky evaluation.
        """
        return self._per_state(group, score, discounted=discounted).mean(-1)

    def evaluation_se(self, group: str, score: str, *, discounted: bool = True) -> np.ndarray:
        """Per seed, the standard error of :meth:`scores` over its start states: the evaluation
        noise of one run's score, apart from the noise between seeds; (S,)."""
        per_state = self._per_state(group, score, discounted=discounted)
        return per_state.std(-1, ddof=1) / np.sqrt(per_state.shape[-1])

    def _per_state(self, group: str, score: str, *, discounted: bool) -> np.ndarray:
        validation = self.stacked(group, "eval_discounted_return" if discounted else "eval_return")
        test = self.stacked(group, "test_discounted_return" if discounted else "test_return")
        return per_state_scores(validation, test, score)


def per_state_scores(validation: np.ndarray, test: np.ndarray, score: str) -> np.ndarray:
    """One of :data:`SCORES` of each seed from each of its start states; (S, n_states).

    Args:
        validation: (S, V, n_validation) returns of every evaluation during training.
        test: (S, 2, n_test) returns on the test states, rows as ``training.protocol.TEST_ROWS``.
    """
    if score not in SCORES:
        raise ValueError(f"unknown score {score!r}; choose from {', '.join(SCORES)}")
    if score == "tail":
        return validation[:, -tail_length(validation.shape[1]):].mean(1)
    return test[:, TEST_ROWS.index(score)]


SCORES = ("final", "best", "tail")
"""The per-run scores of the evaluation protocol (:meth:`Study.scores`)."""
TAIL_FRACTION = 0.1


def tail_length(n_evaluations: int) -> int:
    """How many of the last evaluations the 'tail' score averages: 10%, at least one."""
    return max(1, math.ceil(TAIL_FRACTION * n_evaluations))
