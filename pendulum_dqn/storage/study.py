"""A saved study (a folder written by ``train``), read back as arrays with a seed axis."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..agent.config import VARIANTS
from ..training.trainer import RunResult
from .store import load_manifest, verified_run


@dataclasses.dataclass(frozen=True)
class Study:
    """Every run of a study folder, grouped by variant in the order of ``VARIANTS``."""

    folder: Path
    manifest: dict
    runs: dict[str, list[RunResult]]
    """variant → its runs, sorted by seed."""

    @classmethod
    def load(cls, folder: str | Path) -> Study:
        """The study in ``folder``, every run file checked against the manifest's SHA-256."""
        folder = Path(folder)
        manifest = load_manifest(folder)
        return cls.from_results([verified_run(folder, entry) for entry in manifest["runs"]], folder=folder,
                                manifest=manifest)

    @classmethod
    def from_results(cls, results: list[RunResult], *, folder: Path = Path("."), manifest: dict | None = None
                     ) -> Study:
        """A study of runs held in memory, e.g. a short run in a notebook (nothing saved)."""
        grouped: dict[str, list[RunResult]] = {}
        for result in results:
            grouped.setdefault(result.spec.variant, []).append(result)
        order = [v for v in VARIANTS if v in grouped] + sorted(set(grouped) - set(VARIANTS))
        return cls(folder=folder, manifest=manifest or {},
                   runs={v: sorted(grouped[v], key=lambda r: r.spec.seed) for v in order})

    @property
    def variants(self) -> list[str]:
        return list(self.runs)

    def seeds(self, variant: str) -> list[int]:
        return [run.spec.seed for run in self.runs[variant]]

    def stacked(self, variant: str, record: str) -> np.ndarray:
        """A record of every seed of ``variant`` with a leading seed axis, e.g. (S, E) or (S, V, n_states)."""
        return np.stack([getattr(run, record) for run in self.runs[variant]])

    def eval_episodes(self, variant: str) -> np.ndarray:
        return self.runs[variant][0].eval_episodes

    def eval_curve(self, variant: str, *, discounted: bool) -> np.ndarray:
        """Greedy return averaged over the evaluation states; (S, V)."""
        record = "eval_discounted_return" if discounted else "eval_return"
        return self.stacked(variant, record).mean(-1)

    def final_scores(self, variant: str, *, discounted: bool) -> np.ndarray:
        """Per seed, the last greedy evaluation's mean return; (S,)."""
        return self.eval_curve(variant, discounted=discounted)[:, -1]

    def best_scores(self, variant: str, *, discounted: bool) -> np.ndarray:
        """Per seed, the best greedy evaluation's mean return over training; (S,)."""
        return self.eval_curve(variant, discounted=discounted).max(-1)
