"""The ablation as the 2 × 2 factorial it is: replay (with, without) × target network (with, without).

Every seed k trains all four variants on common random numbers, so each seed gives one
value of each contrast (Box, Hunter & Hunter's effects of a 2² design):

- replay's main effect: ((standard + no-target) − (no-replay + no-replay-no-target)) / 2,
  the mean gain from replay over the two target settings;
- the target network's main effect: ((standard + no-replay) − (no-target + no-replay-no-target)) / 2;
- their interaction: ((standard − no-target) − (no-replay − no-replay-no-target)) / 2, half the
  difference between the target network's gain with replay and without.

Intervals are percentile bootstraps over seeds (whole seeds are resampled, so the pairing
stays): a collapsing seed makes the per-seed values heavy-tailed, where a t-interval's
coverage is least sure. Collapse (``analysis.collapse``) is reported for each variant.
"""

from __future__ import annotations

import numpy as np

from ..storage.study import Study
from .collapse import collapse_summary
from .factorial import EFFECT_RESAMPLES, EFFECT_SEED
from .plan import COLLAPSE_MARGIN, SCORE
from .statistics import bootstrap_ci

VARIANTS_2X2 = ("standard", "no-target", "no-replay", "no-replay-no-target")
"""(replay, target) = (+, +), (+, −), (−, +), (−, −)."""


def per_seed_effects(study: Study, score: str = SCORE) -> dict[str, np.ndarray]:
    """Each seed's replay, target and interaction contrast; (S,) each."""
    seeds = [study.seeds(v) for v in VARIANTS_2X2]
    if any(s != seeds[0] for s in seeds):
        raise ValueError(f"the 2 × 2 effects pair seeds across {', '.join(VARIANTS_2X2)}, got {seeds}")
    both, no_target, no_replay, neither = (study.scores(v, score) for v in VARIANTS_2X2)
    return {"replay": ((both + no_target) - (no_replay + neither)) / 2,
            "target": ((both + no_replay) - (no_target + neither)) / 2,
            "interaction": ((both - no_target) - (no_replay - neither)) / 2}


def ablation_effects(study: Study, score: str = SCORE) -> dict[str, dict]:
    """``summary.json``'s ``ablation.effects``: {replay, target, interaction: {estimate, ci95, sd, n}}."""
    effects = {}
    for name, values in per_seed_effects(study, score).items():
        low, high = bootstrap_ci(lambda draws: draws.mean(-1), values, resamples=EFFECT_RESAMPLES, seed=EFFECT_SEED)
        effects[name] = {"estimate": float(values.mean()), "ci95": [low, high], "sd": float(values.std(ddof=1)),
                         "n": len(values), "values": values.tolist()}
    return effects


def effect_decomposition(study: Study) -> dict[str, dict]:
    """Exploratory: each 2 × 2 effect on the final score split into its effect on the checkpoint
    score (the best policy a run found) and on final − checkpoint (what it kept of it since), per
    seed, so final = checkpoint + kept exactly. {effect: {checkpoint, kept: {estimate, ci95}}}."""
    final, best = per_seed_effects(study, "final"), per_seed_effects(study, "best")
    parts = {}
    for name in final:
        parts[name] = {}
        for part, values in (("checkpoint", best[name]), ("kept", final[name] - best[name])):
            low, high = bootstrap_ci(lambda draws: draws.mean(-1), values, resamples=EFFECT_RESAMPLES,
                                     seed=EFFECT_SEED)
            parts[name][part] = {"estimate": float(values.mean()), "ci95": [low, high]}
    return parts


def group_collapse(study: Study, group: str, margin: float = COLLAPSE_MARGIN) -> dict:
    """The collapse summary (``analysis.collapse.collapse_summary``) of one group's runs (``RunSpec.group``)."""
    return collapse_summary(study.scores(group, "final"), study.scores(group, "best"),
                            study.eval_curve(group, discounted=True), study.eval_episodes(group), margin)
