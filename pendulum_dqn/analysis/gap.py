"""The gap study's analysis: each arm's score, its share of the optimum, and two verdicts.

Both verdicts are fixed here before the study is run, with the rules of ``analysis.verdicts``
on per-seed values, every arm on the same seeds (seed k of an arm shares its initial weights
and random streams with seed k of standard, so differences are paired):

- **improves**: the paired difference of final test scores, arm − standard, is above 0
  (:class:`~pendulum_dqn.analysis.verdicts.Greater`): holds when its 95% t-interval lies
  above 0, does not hold when it lies below (the arm is worse), else inconclusive;
- **reaches 95%**: the share of the optimum, score / (the optimal controller's mean
  discounted return on the same test states), exceeds :data:`TARGET_SHARE`: holds when the
  interval of (share − 0.95) lies above 0, does not hold when it lies below, else inconclusive.

Scores are those of the ablation (``storage.study.Study.scores``): the final weights and the
checkpoint chosen on validation, each scored on the held-out test states.
"""

from __future__ import annotations

import numpy as np

from ..agent.gap import ARMS, LABELS, arm_variant
from ..storage.study import Study
from .statistics import bootstrap_ci, probabilities_of_improvement, probability_of_improvement, summarize
from .verdicts import Greater, decide

TARGET_SHARE = 0.95
"""The share of the optimum the best arm is asked to reach."""
SCORES = ("final", "best")


def arm_scores(study: Study, score: str) -> dict[str, np.ndarray]:
    """arm → its per-seed discounted test scores (S,), on one list of seeds for every arm; a
    ValueError naming the arm whose seeds differ."""
    seeds = study.seeds("standard")
    scores = {}
    for arm in ARMS:
        variant = arm_variant(arm)
        if study.seeds(variant) != seeds:
            raise ValueError(f"the gap study compares arms on the same seeds: {arm} has {study.seeds(variant)}, "
                             f"standard {seeds}")
        scores[arm] = study.scores(variant, score)
    return scores


def gap_summary(study: Study, ceiling: float) -> dict:
    """Everything the report says of the gap study, as plain JSON-able numbers.

    Args:
        study: the runs of every arm (``arm_variant`` names them), standard included.
        ceiling: the optimal controller's mean discounted return on the same test states.
    """
    if not ceiling > 0:
        raise ValueError(f"the optimum's return must be > 0 to take shares of it, got {ceiling}")
    seeds = study.seeds("standard")
    by_score = {score: arm_scores(study, score) for score in SCORES}
    arms = {}
    for arm in ARMS:
        entry = {"label": LABELS[arm], "fields": ARMS[arm], "variant": arm_variant(arm)}
        for score in SCORES:
            values = by_score[score][arm]
            entry[score] = summarize(values).to_dict()
            share = summarize(values / ceiling)
            entry[f"{score}_share"] = {"mean": share.mean, "ci95": [share.ci_low, share.ci_high]}
        final, standard = by_score["final"][arm], by_score["final"]["standard"]
        entry["reaches_target"] = decide(Greater(), final / ceiling - TARGET_SHARE)
        if arm != "standard":
            entry["improves"] = decide(Greater(), final - standard)
            entry["probability_of_improvement"] = {
                "value": probability_of_improvement(final, standard),
                "ci95": list(bootstrap_ci(probabilities_of_improvement, final, standard))}
        arms[arm] = entry
    best = max(ARMS, key=lambda arm: arms[arm]["final_share"]["mean"])
    return {"arms": arms, "seeds": seeds, "ceiling": ceiling, "target_share": TARGET_SHARE, "best_arm": best}
