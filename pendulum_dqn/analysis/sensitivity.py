"""A sweep's runs grouped by grid cell and variant, with the score of each over seeds.

The score is the study's: the final weights' mean discounted return on the held-out test
states (storage.study.Study.scores 'final'), summarised over seeds with its 95% t-interval,
in the manner of Patterson et al. 2023 ("Empirical design in reinforcement learning"):
one sensitivity curve per variant against each swept value.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..storage.store import load_manifest, verified_run
from . import numbers
from .statistics import Summary, summarize


@dataclasses.dataclass(frozen=True)
class Cell:
    """One variant at one grid cell: its overrides and the per-seed scores (S,)."""

    variant: str
    overrides: tuple[tuple[str, object], ...]
    seeds: tuple[int, ...]
    scores: np.ndarray

    @property
    def summary(self) -> Summary:
        return summarize(self.scores)


def sweep_cells(folder: str | Path) -> tuple[list[str], list[Cell]]:
    """The swept fields and every (variant, cell) of the sweep in ``folder``, in manifest order;
    each run file is checked against the manifest's SHA-256."""
    folder = Path(folder)
    manifest = load_manifest(folder)
    if "sweep" not in manifest:
        raise ValueError(f"{folder} holds no sweep (its manifest has no 'sweep' entry): run `python -m pendulum_dqn "
                         "sweep --out` into it")
    grouped: dict[tuple, list[tuple[int, float]]] = {}
    for entry in manifest["runs"]:
        run = verified_run(folder, entry)
        key = (entry["group"], tuple(sorted(entry["overrides"].items())))
        grouped.setdefault(key, []).append((entry["seed"], float(run.test_discounted_return[0].mean())))
    cells = [Cell(variant, overrides, tuple(s for s, _ in sorted(runs)), np.array([v for _, v in sorted(runs)]))
             for (variant, overrides), runs in grouped.items()]
    return manifest["sweep"]["fields"], cells


def sensitivity_table_markdown(fields: list[str], cells: list[Cell]) -> str:
    """Every cell: its values, variant, seeds and the score's mean ± σ [95% CI]."""
    lines = ["| " + " | ".join(fields) + " | variant | seeds | final discounted return (test) |",
             "|" + "---|" * (len(fields) + 3)]
    for cell in cells:
        values = dict(cell.overrides)
        s = cell.summary
        lines.append("| " + " | ".join(numbers.setting(values[f]) if isinstance(values[f], float) else str(values[f])
                                       for f in fields)
                     + f" | {cell.variant} | {len(cell.seeds)} | {numbers.plain(s.mean)} ± {numbers.plain(s.std)} "
                       f"{numbers.interval((s.ci_low, s.ci_high))} |")
    return "\n".join(lines) + "\n"
