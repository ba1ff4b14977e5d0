"""The seed report's claims, each declared as a test before the numbers are seen.

The course report ("AE 598 Reinforcement Learning: DQN Homework") says of its single runs:
standard DQN's discounted return "stabilizes to roughly 13"; without replay (with the
target) it is about 11; with replay and without the target about 10, and "similar" to
standard; without the target network training is "more erratic"; and experience replay
matters more than the target network. Each becomes a hypothesis on per-seed values with a
rule of ``analysis.verdicts``; the margin δ = 1 (a twentieth of the largest possible
return, 1/(1 − γ) = 20, and about twice the spread of standard DQN between seeds) is the
"roughly" of the claims. Scores are the final weights' mean discounted return on the
held-out test states (``storage.study.Study.scores``). Comparisons pair seed k of one
variant with seed k of another: they share their random streams.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..storage.study import Study
from .verdicts import Equivalence, Greater, Rule, decide

MARGIN = 1.0
"""δ of every equivalence claim, in units of discounted return."""
SCORE = "final"
"""The score the claims are decided on (storage.study.SCORES)."""


def instability(study: Study, variant: str) -> np.ndarray:
    """Per seed, the mean |change| of the validation score between successive evaluations over
    the second half of training: how much a run's greedy policy moves once it has learned; (S,)."""
    curve = study.eval_curve(variant, discounted=True)  # (S, V)
    return np.abs(np.diff(curve[:, curve.shape[1] // 2:], axis=1)).mean(1)


def paired(study: Study, *variants: str) -> list[np.ndarray]:
    """The final test scores of ``variants``, seed-aligned; a ValueError if their seeds differ."""
    seeds = [study.seeds(v) for v in variants]
    if any(s != seeds[0] for s in seeds):
        raise ValueError(f"paired claims need the same seeds in {', '.join(variants)}, got {seeds}")
    return [study.scores(v, SCORE) for v in variants]


@dataclasses.dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    """The seed's words."""
    measure: str
    """What is measured, per seed."""
    rule: Rule
    values: Callable[[Study], np.ndarray]
    """Per-seed values (S,) from the study."""
    variants: tuple[str, ...]
    """The variants it needs."""

    def decide(self, study: Study) -> dict:
        """The claim's verdict entry for summary.json: id, claim, verdict, measured, ci95, target,
        margin, power, stability, and how it was measured."""
        entry = {"id": self.id, "claim": self.claim, "measure": self.measure, "test": self.rule.describe(),
                 **decide(self.rule, self.values(study))}
        if isinstance(self.rule, Equivalence):
            entry.update(target=self.rule.target, margin=self.rule.margin)
        return entry


def _about(claim_id: str, variant: str, value: float) -> Claim:
    return Claim(claim_id, f"{variant}: the discounted return stabilizes to roughly {value:g}",
                 f"final discounted return of {variant} on the test states", Equivalence(value, MARGIN),
                 lambda study: study.scores(variant, SCORE), (variant,))


def _more_erratic(study: Study) -> np.ndarray:
    standard, no_target = instability(study, "standard"), instability(study, "no-target")
    no_replay, neither = instability(study, "no-replay"), instability(study, "no-replay-no-target")
    return ((no_target - standard) + (neither - no_replay)) / 2


def _replay_over_target(study: Study) -> np.ndarray:
    standard, no_target, no_replay = paired(study, "standard", "no-target", "no-replay")
    return (standard - no_replay) - (standard - no_target)


CLAIMS = (
    _about("StandardThirteen", "standard", 13.0),
    _about("NoReplayEleven", "no-replay", 11.0),
    _about("NoTargetTen", "no-target", 10.0),
    Claim("NoTargetSimilar", "no-target is similar to standard",
          "paired difference of final test scores, no-target − standard", Equivalence(0.0, MARGIN),
          lambda study: np.subtract(*paired(study, "no-target", "standard")), ("standard", "no-target")),
    Claim("TargetErratic", "without the target network training is more erratic",
          "paired increase in instability (mean |Δ validation score| between successive evaluations, second "
          "half of training) from removing the target, averaged over with and without replay",
          Greater(), _more_erratic, ("standard", "no-target", "no-replay", "no-replay-no-target")),
    Claim("ReplayOverTarget", "experience replay matters more than the target network",
          "paired (loss from removing replay) − (loss from removing the target), final test scores",
          Greater(), _replay_over_target, ("standard", "no-target", "no-replay")),
)
"""Every claim, in the seed's order; fixed in code before the study is run."""


def decide_claims(study: Study) -> list[dict]:
    """The verdict of every claim whose variants the study holds."""
    return [claim.decide(study) for claim in CLAIMS if set(claim.variants) <= set(study.variants)]
