"""The course report's claims, each declared as a test before the numbers are seen.

The course report ("AE 598 Reinforcement Learning: DQN Homework") says of its single runs
that standard DQN's discounted return "stabilizes to roughly 13 points", without replay
(with the target) "roughly 11", with replay and without the target "roughly 10"; that
standard and no-target achieve "a similar maximum return"; that without the target the
return "initially struggles to a stable value, resulting in a much more erratic training
process"; and that replay is "a critical component" while the target network "does not have
a significant impact". Each claim keeps those words (:attr:`Claim.quote`) beside the score it
is tested on and why (:attr:`Claim.score_reason`).

The plan's family ``course`` (:data:`CLAIMS`) decides six hypotheses on per-seed values with a
rule of ``analysis.verdicts``; the margin δ (``analysis.plan.MARGIN``) is the "roughly" of
the claims. Its scores are the final weights' mean discounted return on the held-out test
states (``storage.study.Study.scores``). Comparisons pair seed k of one variant with seed k
of another: they share their random streams. Holm's procedure adjusts the six together.

Three of the six were measured on a score or a reading other than the course's words ask
for. The family ``course-worded`` (:data:`WORDED_CLAIMS`, a deviation declared after the data)
tests those three as worded, beside the old tests: "similar maximum" on the checkpoint score,
"initially ... more erratic" over the first half of training, and "matters more" as a larger
magnitude of main effect (``analysis.robust.replay_over_target_abs``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from ..storage.study import Study
from .multiplicity import holm
from .plan import ALPHA, MARGIN, ROBUSTNESS_MARGINS, ROBUSTNESS_SCORES, SCORE
from .power import greater_power
from .robust import ROBUST_RESAMPLES, decide_iqm_family, replay_over_target_abs
from .statistics import summarize
from .verdicts import Equivalence, Greater, Rule, adjusted_verdict, decide


def instability(study: Study, variant: str, half: str = "second") -> np.ndarray:
    """Per seed, the mean |change| of the validation score between successive evaluations over
    the ``half`` ('second' or 'first') of training: in the second, how much a run's greedy
    policy moves once it has learned; in the first, how unevenly it learns; (S,)."""
    curve = study.eval_curve(variant, discounted=True)  # (S, V)
    middle = curve.shape[1] // 2
    if half not in ("first", "second"):
        raise ValueError(f"half must be 'first' or 'second', got {half!r}")
    return np.abs(np.diff(curve[:, middle:] if half == "second" else curve[:, :middle + 1], axis=1)).mean(1)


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
    """The claim in this study's words."""
    measure: str
    """What is measured, per seed."""
    rule: Rule
    values: Callable[[Study], np.ndarray]
    """Per-seed values (S,) from the study."""
    variants: tuple[str, ...]
    """The variants it needs."""
    name: str = ""
    """A short name for the report's prose and tables."""
    quote: str = ""
    """The course report's own words, verbatim."""
    score_reason: str = ""
    """Which score (or reading) it is tested on, and why."""

    def decide(self, study: Study) -> dict:
        """The claim's unadjusted verdict entry: id, claim, verdict, measured, ci95, p, target,
        margin, stability, and how it was measured."""
        entry = {"id": self.id, "name": self.name, "claim": self.claim, "course_quote": self.quote,
                 "score": self.score_reason, "measure": self.measure, "test": self.rule.describe(),
                 **decide(self.rule, self.values(study))}
        if isinstance(self.rule, Equivalence):
            entry.update(target=self.rule.target, margin=self.rule.margin)
        return entry


def _more_erratic(study: Study, half: str = "second") -> np.ndarray:
    standard, no_target = instability(study, "standard", half), instability(study, "no-target", half)
    no_replay, neither = instability(study, "no-replay", half), instability(study, "no-replay-no-target", half)
    return ((no_target - standard) + (neither - no_replay)) / 2


def erratic_with_replay(study: Study) -> dict[str, dict]:
    """Exploratory, declared after the data: the increase in instability from removing the target
    network with replay only (no-target − standard, paired by seed), the comparison the course's
    words make ("compared to the DQN with target replay"), in each half; half → a Summary's dict."""
    return {half: summarize(instability(study, "no-target", half) - instability(study, "standard", half)).to_dict()
            for half in ("first", "second")}


QUOTES = {
    "standard": "Initially there is a dip due to the learning process and eventually, the return stabilizes to "
                "roughly 13 points for discounted case.",
    "no-replay": "Initially, there is a slight dip due to the learning process and eventually, the return "
                 "stabilizes to roughly 11 points for discounted case.",
    "no-target": "Initially there is a dip due to the learning process and eventually, the return stabilizes to "
                 "roughly 10 points for discounted case.",
    "similar": "the standard DQN and the DQN without target network have similar performance, with both "
               "algorithms achieving a similar maximum return.",
    "erratic": "the mean return starts fluctuating and initially struggles to a stable value, resulting in a much "
               "more erratic training process compared to the DQN with target replay.",
    "replay": "experience replay is a critical component for achieving good performance in this task; the target "
              "network does not have a significant impact on the performance of the algorithm in this particular "
              "environment.",
}
"""The course report's sentences behind each claim (the last joins two of its sentences)."""
FINAL_REASON = "the final score: \"eventually ... stabilizes\" is where training ends"


def course_claims(margin: float = MARGIN, score: str = SCORE) -> tuple[Claim, ...]:
    """Every claim, in the course report's order, with margin δ = ``margin`` and decided on ``score``
    (other values than the plan's are for the robustness table only)."""
    def about(claim_id: str, variant: str, value: float) -> Claim:
        return Claim(claim_id, f"{variant}: the discounted return stabilizes to roughly {value:g}",
                     f"{score} discounted return of {variant}", Equivalence(value, margin),
                     lambda study: study.scores(variant, score), (variant,), name=f"{variant} about {value:g}",
                     quote=QUOTES[variant], score_reason=FINAL_REASON)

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
              ("standard", "no-target"), name="no-target similar to standard", quote=QUOTES["similar"],
              score_reason="the final score, as declared; \"similar maximum\" asks for the checkpoint score "
                           "(course-worded)"),
        Claim("TargetErratic", "without the target network training is more erratic",
              "paired increase in instability (mean |Δ validation score| between successive evaluations, second "
              "half of training) from removing the target, averaged over with and without replay",
              Greater(), _more_erratic, ("standard", "no-target", "no-replay", "no-replay-no-target"),
              name="more erratic without the target", quote=QUOTES["erratic"],
              score_reason="the second half, as declared; \"initially struggles\" asks for the first "
                           "(course-worded)"),
        Claim("ReplayOverTarget", "experience replay matters more than the target network",
              f"replay's main effect minus the target network's in the 2 × 2 ablation ({score} scores; per seed, "
              "no-target − no-replay)", Greater(), replay_over_target, ("standard", "no-target", "no-replay"),
              name="replay matters more than the target", quote=QUOTES["replay"],
              score_reason="the final score, as replay's effect minus the target's, as declared; the words "
                           "compare sizes, |replay| > |target| (course-worded)"),
    )


CLAIMS = course_claims()
"""Every claim as the plan declares it (``analysis.plan``: family 'course')."""


def decide_claims(study: Study, *, margin: float = MARGIN, score: str = SCORE, detectable: bool = True
                  ) -> list[dict]:
    """Every claim whose variants the study holds, decided as one family under Holm's procedure.

    Each entry has the unadjusted ``p`` and ``verdict_unadjusted``, the adjusted ``p_holm`` and
    the ``verdict`` it gives. With ``detectable``, what the design could have decided, from its
    own spread and seed count (a description after the data, not a power): for an equivalence
    claim the ``smallest_margin`` its interval lies inside (the δ at which it would hold), for a
    one-sided claim the ``mde``, the effect decided with power 0.8 at Bonferroni's level α/m,
    in the claim's own units.
    """
    claims = [claim for claim in course_claims(margin, score) if set(claim.variants) <= set(study.groups)]
    if not claims:
        return []
    entries = [claim.decide(study) for claim in claims]
    level = ALPHA / len(entries)
    for claim, entry, p_holm in zip(claims, entries, holm([entry["p"] for entry in entries])):
        entry.update(verdict_unadjusted=entry["verdict"], p_holm=float(p_holm),
                     verdict=adjusted_verdict(entry, p_holm), family="course")
        if detectable:
            entry.update(detectable_effect(claim, entry, claim.values(study), level))
    return entries


def detectable_effect(claim: Claim, entry: dict, values: np.ndarray, level: float) -> dict:
    """``smallest_margin`` (equivalence) or ``mde`` (one-sided), as :func:`decide_claims` says."""
    if isinstance(claim.rule, Equivalence):
        low, high = entry["ci95"]
        return {"smallest_margin": max(claim.rule.target - low, high - claim.rule.target), "mde": None}
    # the effect whose interval would clear 0 in 80% of resampled designs: a width, in the claim's units
    return {"smallest_margin": None, "mde": greater_power(values, len(values), 0.0, level)[1], "mde_level": level}


def worded_claims(margin: float = MARGIN) -> tuple[Claim, ...]:
    """The family ``course-worded``: the two claims whose declared score the course's words do
    not ask for, measured as worded (the third, "matters more" as a magnitude, is a bootstrap of
    ``analysis.robust``; :func:`decide_worded_claims`)."""
    return (
        Claim("NoTargetSimilarMaximum", "no-target reaches a maximum similar to standard's",
              "paired difference of checkpoint scores, no-target − standard", Equivalence(0.0, margin),
              lambda study: np.subtract(*paired(study, "no-target", "standard", score="best")),
              ("standard", "no-target"), name="no-target's maximum similar to standard's", quote=QUOTES["similar"],
              score_reason="the checkpoint score: the best validation evaluation's policy on the test states is the "
                           "nearest this protocol has to a run's \"maximum return\""),
        Claim("TargetErraticEarly", "without the target network early training is more erratic",
              "paired increase in instability over the first half of training from removing the target, averaged "
              "over with and without replay", Greater(), lambda study: _more_erratic(study, "first"),
              ("standard", "no-target", "no-replay", "no-replay-no-target"),
              name="more erratic early without the target", quote=QUOTES["erratic"],
              score_reason="the first half of the validation curve: \"initially struggles\"; its changes include "
                           "learning itself, so a faster learner can score as more erratic"),
    )


def decide_worded_claims(study: Study, *, margin: float = MARGIN) -> list[dict]:
    """The family ``course-worded`` under Holm's procedure: :func:`worded_claims` by their t-rules,
    and "replay matters more" as |replay's main effect| − |the target's| > 0 by a paired
    bootstrap over seeds (``analysis.robust.replay_over_target_abs``), on the final score."""
    variants = ("standard", "no-target", "no-replay", "no-replay-no-target")
    if not set(variants) <= set(study.groups):
        return []
    claims = worded_claims(margin)
    entries = [claim.decide(study) for claim in claims]
    magnitude = replay_over_target_abs(*paired(study, *variants))
    p_greater, p_less = magnitude["p_greater"], magnitude["p_less"]
    low, high = magnitude["ci95"]
    entries.append({
        "id": "ReplayOverTargetMagnitude", "name": "replay's effect larger than the target's",
        "claim": "replay's main effect is larger in size than the target network's", "course_quote": QUOTES["replay"],
        "score": "the final score; the words compare the sizes of the two effects, |replay| > |target|",
        "measure": "|mean replay effect| − |mean target effect| over seeds (final scores)",
        "test": "95% paired percentile-bootstrap CI above 0", "measured": magnitude["statistic"], "ci95": [low, high],
        "seeds": magnitude["seeds"], "p": min(p_greater, p_less), "p_holds": p_greater, "p_does_not_hold": p_less,
        "direction": "holds" if p_greater <= p_less else "does not hold",
        "verdict": Greater().verdict(low, high), "replay": magnitude["replay"], "target": magnitude["target"]})
    level = ALPHA / len(entries)
    for index, (entry, p_holm) in enumerate(zip(entries, holm([entry["p"] for entry in entries]))):
        entry.update(verdict_unadjusted=entry["verdict"], p_holm=float(p_holm),
                     verdict=adjusted_verdict(entry, p_holm), family="course-worded")
        if index < len(claims):
            entry.update(detectable_effect(claims[index], entry, claims[index].values(study), level))
    return entries


def decide_claims_iqm(study: Study, *, margin: float = MARGIN, score: str = SCORE,
                      resamples: int = ROBUST_RESAMPLES) -> list[dict]:
    """The six course claims on the interquartile mean of the seeds with a percentile bootstrap
    (``analysis.robust.decide_iqm_family``), in the order and with the rules of :func:`decide_claims`:
    a robustness check to the heavy tail that collapsing runs make."""
    claims = [c for c in course_claims(margin, score) if set(c.variants) <= set(study.groups)]
    return decide_iqm_family([(c.id, c.rule, c.values(study)) for c in claims], resamples=resamples)


def verdict_robustness(study: Study) -> list[dict]:
    """How each claim's Holm-adjusted verdict moves with δ (on the plan's score) and with the
    score (at the plan's δ): [{id, margins: {δ: verdict}, scores: {score: verdict}}]."""
    by_margin = {m: decide_claims(study, margin=m, detectable=False) for m in ROBUSTNESS_MARGINS}
    by_score = {s: decide_claims(study, score=s, detectable=False) for s in ROBUSTNESS_SCORES}
    rows = []
    for index, claim in enumerate(by_margin[MARGIN]):
        rows.append({"id": claim["id"], "margins": {f"{m:g}": by_margin[m][index]["verdict"] for m in by_margin},
                     "scores": {s: by_score[s][index]["verdict"] for s in by_score}})
    return rows
