"""Phase 2's decisions: every test of the plan decided on phase 2's runs, Holm within each family.

Part of the plan (``analysis.phase2_plan.PLAN_SOURCES``): written, and its digest recorded, before
any phase-2 run exists, so that the code that turns the runs into verdicts is fixed with the tests.
"""

from __future__ import annotations

import numpy as np

from ..storage.study import Study
from . import phase2_plan as plan
from .multiplicity import holm
from .verdicts import adjusted_verdict, decide

GAP_CLOSED_RESAMPLES = 10_000
GAP_CLOSED_SEED = 1957


def check_planned(study: Study) -> None:
    """A ValueError unless ``study`` holds exactly the plan's runs (every spec of
    ``phase2_plan.specs``, no other) and its manifest gives each a digest recorded for the plan
    (the last, or an earlier one whose change is a recorded deviation): phase 2 is analysed whole,
    under a plan it was trained for."""
    held = {(run.spec.group, run.spec.seed): run.spec for runs in study.runs.values() for run in runs}
    planned = {(spec.group, spec.seed): spec for spec in plan.specs()}
    missing, extra = sorted(planned.keys() - held.keys()), sorted(held.keys() - planned.keys())
    other = sorted(key for key in planned.keys() & held.keys() if held[key] != planned[key])
    if missing or extra or other:
        raise ValueError(f"phase 2 is decided on exactly its planned runs: missing {missing[:5]} ({len(missing)}), "
                         f"not planned {extra[:5]} ({len(extra)}), another config {other[:5]} ({len(other)})")
    digests = set(plan.recorded_digests())
    unrecorded = [(entry["group"], entry["seed"]) for entry in study.manifest.get("runs", [])
                  if entry.get("phase2", {}).get("plan_digest") not in digests]
    if unrecorded or len(study.manifest.get("runs", [])) != len(planned):
        raise ValueError(f"every phase-2 run's manifest entry must record a digest of the plan's "
                         f"({plan.DIGESTS.name}): {len(unrecorded)} do not, e.g. {unrecorded[:5]}")


def decide_phase2(study: Study, *, check: bool = True) -> list[dict]:
    """Every planned test, family by family in the plan's order: its unadjusted entry
    (``analysis.verdicts.decide``: measured, ci95, p, direction, ...), its Holm-adjusted ``p_holm``
    and the ``verdict`` that gives, beside ``verdict_unadjusted``. ``check`` (:func:`check_planned`)
    is off only for a test of the decisions themselves on runs that are not phase 2's."""
    if check:
        check_planned(study)
    entries = []
    for family in plan.FAMILIES:
        tests = plan.family_tests(family)
        decided = [{"id": test.id, "family": family, "claim": test.claim, "measure": test.measure,
                    "test": test.rule.describe(), "course_quote": test.quote,
                    **decide(test.rule, test.values(study), confidence=1 - 2 * plan.ALPHA)}
                   for test in tests]
        for entry, p_holm in zip(decided, holm([entry["p"] for entry in decided])):
            entry.update(verdict_unadjusted=entry["verdict"], p_holm=float(p_holm),
                         verdict=adjusted_verdict(entry, p_holm, plan.ALPHA))
        entries += decided
    return entries


def gap_closed(study: Study, *, resamples: int = GAP_CLOSED_RESAMPLES, seed: int = GAP_CLOSED_SEED) -> dict:
    """The plan's GAP_CLOSED: (confirmed − standard)/(OPTIMUM − standard) of the mean final scores on
    the seeds the two share, with a paired percentile bootstrap over those seeds (95%)."""
    pairs = plan.common(study, ("confirmed", "standard"), "final")  # (S, 2)
    index = np.random.default_rng(seed).integers(0, len(pairs), (resamples, len(pairs)))
    confirmed, standard = pairs[index].mean(1).T  # (B,) each

    def share(c, s):
        return (c - s) / (plan.OPTIMUM - s)

    low, high = np.quantile(share(confirmed, standard), [0.025, 0.975])
    return {"estimate": float(share(*pairs.mean(0))), "ci95": [float(low), float(high)], "seeds": len(pairs)}
