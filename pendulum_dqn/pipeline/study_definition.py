"""The study a reproduce computes: how many seeds, episodes and states, and which runs on which seeds.

:class:`Budget` is the full study (:data:`FULL`, the analysis plan's seeds and designs) or the
same pipeline at a tiny size for CI (:data:`SMOKE`); it lists every run the study needs: the
ablation's, the factorial's and its confirmation's (:func:`factorial_specs`,
:func:`confirmation_specs`), and the extension's. The numbers themselves are ``analysis.plan``'s.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from ..agent.config import VARIANTS, DQNConfig, variant_config
from ..agent.factors import CONFIRMATION_GROUP, FACTORS, cell_config, cell_group, cell_label
from ..analysis import phase2_plan
from ..analysis.ablation import group_collapse
from ..analysis.gap_study import factorial_runs, gap_design, predicted_best
from ..analysis.plan import (
    ABLATION_SEEDS,
    CONFIRMATION_FIRST_SEED,
    CONFIRMATION_SEEDS,
    CONTINUED_COLLAPSED,
    EXTENSION_FACTOR,
    FACTORIAL_FIRST_SEED,
    FACTORIAL_REPLICATES,
    LONG_RUN_FIRST_SEED,
    LONG_RUN_SEEDS,
)
from ..baselines.results import DEFAULT_RESOLUTIONS
from ..storage.atomic import write_text_atomically
from ..storage.study import Study
from ..training.protocol import RunSpec
from .errors import PipelineError

SMOKE_PHASE2_FIRST_SEED = 3000
"""A smoke phase 2's first seed: no phase-1 study uses it, and it lies below phase 2's (4000)."""
BUDGET_FIELDS = ("episodes", "eval_every_episodes", "n_eval_states", "n_test_states", "test_seed")
"""The config fields a budget sets: its sizes and phase 1's test states, which a smoke phase 2 takes."""


def factorial_specs(standard: DQNConfig, replicates: int) -> list[RunSpec]:
    """Every run of the factorial: run r of cell c has seed FACTORIAL_FIRST_SEED + C·r + c."""
    cells = gap_design().cells
    return [RunSpec(cell_group(levels), FACTORIAL_FIRST_SEED + len(cells) * r + c, cell_config(levels, standard))
            for r in range(replicates) for c, levels in enumerate(cells)]


def confirmation_specs(levels, standard: DQNConfig, seeds: int) -> list[RunSpec]:
    """The confirmation runs of the cell ``levels`` (K,), on seeds CONFIRMATION_FIRST_SEED onwards."""
    config = cell_config(levels, standard)
    return [RunSpec(CONFIRMATION_GROUP, CONFIRMATION_FIRST_SEED + s, config) for s in range(seeds)]


CONFIRMATION_CELL = "confirmation-cell.json"
"""The file, in the factorial's folder, that holds the cell the confirmation trains."""


def choose_confirmation_cell(factorial: Study, folder: Path) -> tuple[int, ...]:
    """The cell the trained ``factorial`` predicts best (``analysis.gap_study.predicted_best``), chosen
    here once and written to ``folder``/confirmation-cell.json, which the confirmation's training,
    the extension and the gap study's notebook read; returns its levels (K,) ±1."""
    levels = tuple(int(v) for v in predicted_best(factorial_runs(factorial)))
    record = {"levels": list(levels), "label": cell_label(levels),
              "chosen_from": f"the main effects of {sum(len(factorial.seeds(g)) for g in factorial.groups)} "
                             "factorial runs on the final score"}
    write_text_atomically(Path(folder) / CONFIRMATION_CELL, json.dumps(record, indent=2) + "\n")
    return levels


def confirmation_cell(folder: Path) -> tuple[int, ...]:
    """The levels (K,) ±1 of the cell :func:`choose_confirmation_cell` wrote to ``folder``."""
    path = Path(folder) / CONFIRMATION_CELL
    try:
        levels = tuple(json.loads(path.read_text())["levels"])
    except (OSError, ValueError, KeyError) as error:
        raise PipelineError(f"no confirmation cell at {path} ({type(error).__name__}): `reproduce` chooses it once "
                            "the factorial is trained") from None
    if len(levels) != len(FACTORS) or set(levels) - {-1, 1}:
        raise PipelineError(f"{path} holds {levels}, not {len(FACTORS)} levels of ±1")
    return levels


@dataclasses.dataclass(frozen=True)
class Budget:
    """How much of the study a reproduce computes."""

    seeds: int = ABLATION_SEEDS
    """Per variant of the ablation (analysis.plan)."""
    factorial_replicates: int = FACTORIAL_REPLICATES
    """Runs per cell of the gap study's factorial (analysis.plan: 3, so 24 runs at each level)."""
    confirmation_seeds: int = CONFIRMATION_SEEDS
    """Confirmation runs of the configuration the factorial predicts best (analysis.plan: 8)."""
    episodes: int = 1000
    eval_every_episodes: int = 10
    n_eval_states: int = 100
    n_test_states: int = 1000
    resolutions: tuple[int, ...] = DEFAULT_RESOLUTIONS
    grid_resolution: int = 101
    visitation_episodes: int = 1000
    phase2_seeds: int = 0
    """0: phase 2 as its plan fixes it (analysis.phase2_plan: its arms, seeds, config and test
    states). More: the plan's arms on that many seeds from SMOKE_PHASE2_FIRST_SEED, at this budget's
    size, on phase 1's test states: the same pipeline and decisions for CI, on runs that are not
    phase 2's."""
    replication_sizes: tuple[int, ...] = phase2_plan.REPLICATION_SIZES
    replication_draws: int = phase2_plan.REPLICATION_DRAWS
    """The replication study's seeds per draw and pairs of draws (analysis.replication)."""
    optimum_grids: tuple[tuple[int, int], ...] = phase2_plan.OPTIMUM_GRIDS
    """The grids of the 100-step optimum (baselines.finite_horizon), each halving the last's spacings."""
    try_episodes: int = 300
    """The length of the try-it cells' runs (02, 04): past the end of ε's fall (episode 100), and short
    enough to run again by hand."""
    agent_notebook: dict = dataclasses.field(default_factory=lambda: {"episodes": 30, "seeds": 2})
    environment_notebook: dict = dataclasses.field(default_factory=lambda: {"n_check_states": 200})

    def config(self) -> DQNConfig:
        return DQNConfig(episodes=self.episodes, eval_every_episodes=self.eval_every_episodes,
                         n_eval_states=self.n_eval_states, n_test_states=self.n_test_states)

    def ablation_specs(self) -> list[RunSpec]:
        """Every variant of the ablation, seeds 0 to ``seeds`` − 1."""
        return [RunSpec(v, s, variant_config(v, self.config())) for v in VARIANTS for s in range(self.seeds)]

    def gap_specs(self) -> list[RunSpec]:
        """Every run of the gap study's factorial, on its fresh seeds (:func:`factorial_specs`)."""
        if self.factorial_replicates < 2:
            raise ValueError(f"the factorial's intervals need at least 2 runs per cell, got "
                             f"{self.factorial_replicates}")
        return factorial_specs(self.config(), self.factorial_replicates)

    def extension_specs(self, ablation: Study, confirmed: tuple[int, ...]) -> list[RunSpec]:
        """The extension's runs (``analysis.plan``: exploratory), each at EXTENSION_FACTOR × the
        episodes: the continued seeds of each variant of CONTINUED_COLLAPSED (its collapsed seeds
        and as many that were not, the lowest first), then the course's cell and the cell the
        factorial predicts best (``confirmed``, :func:`confirmation_cell`) on seeds LONG_RUN_FIRST_SEED
        onwards (variants 'long-course' and 'long-confirmed')."""
        longer = dataclasses.replace(self.config(), episodes=EXTENSION_FACTOR * self.episodes)
        specs = []
        for variant, limit in CONTINUED_COLLAPSED.items():
            seeds, flags = ablation.seeds(variant), group_collapse(ablation, variant)["collapsed"]
            fell = [seed for seed, flag in zip(seeds, flags) if flag][:limit]
            kept = [seed for seed, flag in zip(seeds, flags) if not flag][:len(fell)]
            specs += [RunSpec(variant, seed, variant_config(variant, longer)) for seed in sorted(fell + kept)]
        cells = {"long-course": [-1] * len(FACTORS), "long-confirmed": list(confirmed)}
        specs += [RunSpec(name, LONG_RUN_FIRST_SEED + s, cell_config(levels, longer))
                  for name, levels in cells.items() for s in range(LONG_RUN_SEEDS)]
        return specs

    def phase2_specs(self) -> list[RunSpec]:
        """Phase 2's runs: the plan's (``phase2_plan.specs``), or at a smoke size its arms on
        ``phase2_seeds`` seeds of their own, none of them a phase-2 run (``phase2_plan.is_phase2``)."""
        if not self.phase2_seeds:
            return phase2_plan.specs()
        config = self.config()
        specs = [RunSpec(arm.name, SMOKE_PHASE2_FIRST_SEED + seed, dataclasses.replace(
            arm.config, **{name: getattr(config, name) for name in BUDGET_FIELDS})) for arm in phase2_plan.ARMS
            for seed in range(self.phase2_seeds)]
        if any(map(phase2_plan.is_phase2, specs)):
            raise ValueError(f"a smoke phase 2 must not hold phase-2 runs: its seeds lie below "
                             f"{phase2_plan.FIRST_SEED}, and its test states are phase 1's")
        return specs

    def optimum_states(self) -> tuple[int, int]:
        """(seed, count) of the states phase 2 is scored on: the plan's test states, or phase 1's at a
        smoke size."""
        if not self.phase2_seeds:
            return phase2_plan.TEST_SEED, phase2_plan.N_TEST_STATES
        return self.config().test_seed, self.n_test_states

    def confirmation_specs(self, confirmed: tuple[int, ...]) -> list[RunSpec]:
        """The confirmation runs of the cell the factorial predicts best (``confirmed``,
        :func:`choose_confirmation_cell`)."""
        return confirmation_specs(confirmed, self.config(), self.confirmation_seeds)


FULL = Budget()
SMOKE = Budget(seeds=3, factorial_replicates=2, confirmation_seeds=2, episodes=6, eval_every_episodes=2,
               n_eval_states=10, n_test_states=20, resolutions=(11, 21, 41), grid_resolution=21, visitation_episodes=20,
               phase2_seeds=3, replication_sizes=(2, 3), replication_draws=20,
               optimum_grids=((10, 11), (20, 21), (40, 41)),
               try_episodes=3, agent_notebook={"episodes": 3, "seeds": 1}, environment_notebook={"n_check_states": 10})
