"""The course report's claims, each declared as a test before the numbers are seen.

The course report ("AE 598 Reinforcement Learning: DQN Homework") says of its single runs:
standard DQN's discounted return "stabilizes to roughly 13"; without replay (with the
target) it is about 11; with replay and without the target about 10, and "similar" to
standard; without the target network training is "more erratic"; and experience replay
matters more than the target network. Each becomes a hypothesis on per-seed values with a
rule of ``analysis.verdicts``; the margin δ (``analysis.plan.MARGIN``) is the "roughly" of
the claims. Scores are the final weights' mean discounted return on the held-out test
states (``storage.study.Study.scores``). Comparisons pair seed k of one variant with seed k
of another: they share their random streams. The six claims are one family of the plan
(``analysis.plan.FAMILIES``): their p-values are adjusted together by Holm's procedure, and
each claim's design power is computed at the effect the plan names.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..storage.study import Study
from .multiplicity import holm
from .plan import ALPHA, MARGIN, MINIMAL_EFFECTS, SCORE, SENSITIVITY_MARGINS, SENSITIVITY_SCORES
from .power import equivalence_power, greater_power
from .verdicts import Equivalence, Greater, Rule, adjusted_verdict, decide


def instability(study: Study, variant: str) -> np.ndarray:
    """Per seed, the mean |change| of the validation score between successive evaluations over
    the second half of training: how much a run's greedy policy moves once it has learned; (S,)."""
    curve = study.eval_curve(variant, discounted=True)  # (S, V)
    return np.abs(np.diff(curve[:, curve.shape[1] // 2:], axis=1)).mean(1)


def paired(study: Study, *variants: str, score: str = SCORE) -> list[np.ndarray]:
    """The ``score`` of ``variants``, seed-aligned; a ValueError if their seeds differ."""
    seeds = [study.seeds(v) for v in variants]
    if any(s != seeds[0] for s in seeds):
        raise ValueError(f"paired claims need the same seeds in {', '.join(variants)}, got {seeds}")
    return [study.scores(v, score) for v in variants]


@dataclasses.dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    """The course report's words."""
    measure: str
    """What is measured, per seed."""
    rule: Rule
    values: Callable[[Study], np.ndarray]
    """Per-seed values (S,) from the study."""
    variants: tuple[str, ...]
    """The variants it needs."""

    def decide(self, study: Study) -> dict:
        """The claim's unadjusted verdict entry: id, claim, verdict, measured, ci95, p, target,
        margin, stability, and how it was measured."""
        entry = {"id": self.id, "claim": self.claim, "measure": self.measure, "test": self.rule.describe(),
                 **decide(self.rule, self.values(study))}
        if isinstance(self.rule, Equivalence):
            entry.update(target=self.rule.target, margin=self.rule.margin)
        return entry


def _more_erratic(study: Study) -> np.ndarray:
    standard, no_target = instability(study, "standard"), instability(study, "no-target")
    no_replay, neither = instability(study, "no-replay"), instability(study, "no-replay-no-target")
    return ((no_target - standard) + (neither - no_replay)) / 2


def course_claims(margin: float = MARGIN, score: str = SCORE) -> tuple[Claim, ...]:
    """Every claim, in the course report's order, with margin δ = ``margin`` and decided on ``score``
    (other values than the plan's are for the sensitivity table only)."""
    def about(claim_id: str, variant: str, value: float) -> Claim:
        return Claim(claim_id, f"{variant}: the discounted return stabilizes to roughly {value:g}",
                     f"{score} discounted return of {variant}", Equivalence(value, margin),
                     lambda study: study.scores(variant, score), (variant,))

    def replay_over_target(study: Study) -> np.ndarray:
        # the 2 × 2's main effect of replay minus that of the target network, per seed:
        # ((s + nt) − (nr + nn))/2 − ((s + nr) − (nt + nn))/2 = nt − nr
        no_target, no_replay = paired(study, "no-target", "no-replay", score=score)
        return no_target - no_replay

    return (
        about("StandardThirteen", "standard", 13.0),
        about("NoReplayEleven", "no-replay", 11.0),
        about("NoTargetTen", "no-target", 10.0),
        Claim("NoTargetSimilar", "no-target is similar to standard",
              f"paired difference of {score} scores, no-target − standard", Equivalence(0.0, margin),
              lambda study: np.subtract(*paired(study, "no-target", "standard", score=score)),
              ("standard", "no-target")),
        Claim("TargetErratic", "without the target network training is more erratic",
              "paired increase in instability (mean |Δ validation score| between successive evaluations, second "
              "half of training) from removing the target, averaged over with and without replay",
              Greater(), _more_erratic, ("standard", "no-target", "no-replay", "no-replay-no-target")),
        Claim("ReplayOverTarget", "experience replay matters more than the target network",
              f"replay's main effect minus the target network's in the 2 × 2 ablation ({score} scores; per seed, "
              "no-target − no-replay)", Greater(), replay_over_target, ("standard", "no-target", "no-replay")),
    )


CLAIMS = course_claims()
"""Every claim as the plan declares it (``analysis.plan``: family 'course')."""


def decide_claims(study: Study, *, margin: float = MARGIN, score: str = SCORE, design_power: bool = True
                  ) -> list[dict]:
    """Every claim whose variants the study holds, decided as one family under Holm's procedure.

    Each entry has the unadjusted ``p`` and ``verdict_unadjusted``, the adjusted ``p_holm`` and
    the ``verdict`` it gives, and (with ``design_power``) the ``design_power`` at the plan's
    effect and the ``mde`` (for an equivalence claim: the smallest margin that the design
    holds with power 0.8 when the truth is the target), both at Bonferroni's level α/m.
    """
    claims = [claim for claim in course_claims(margin, score) if set(claim.variants) <= set(study.variants)]
    if not claims:
        return []
    entries = [claim.decide(study) for claim in claims]
    level = ALPHA / len(entries)
    for claim, entry, p_holm in zip(claims, entries, holm([entry["p"] for entry in entries])):
        entry.update(verdict_unadjusted=entry["verdict"], p_holm=float(p_holm),
                     verdict=adjusted_verdict(entry, p_holm), family="course")
        if design_power:
            values = claim.values(study)
            if isinstance(claim.rule, Equivalence):
                power, mde = equivalence_power(values, len(values), claim.rule.margin, level)
            else:
                power, mde = greater_power(values, len(values), MINIMAL_EFFECTS["course"], level)
            entry.update(design_power=power, mde=mde, design_level=level)
    return entries


def verdict_sensitivity(study: Study) -> list[dict]:
    """How each claim's Holm-adjusted verdict moves with δ (on the plan's score) and with the
    score (at the plan's δ): [{id, margins: {δ: verdict}, scores: {score: verdict}}]."""
    by_margin = {m: decide_claims(study, margin=m, design_power=False) for m in SENSITIVITY_MARGINS}
    by_score = {s: decide_claims(study, score=s, design_power=False) for s in SENSITIVITY_SCORES}
    rows = []
    for index, claim in enumerate(by_margin[MARGIN]):
        rows.append({"id": claim["id"], "margins": {f"{m:g}": by_margin[m][index]["verdict"] for m in by_margin},
                     "scores": {s: by_score[s][index]["verdict"] for s in by_score}})
    return rows
