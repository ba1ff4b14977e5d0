"""The analysis plan: its families name the tests the code runs, its seeds are fresh, its record is complete."""

import dataclasses

from pendulum_dqn.agent.factors import FACTOR_NAMES
from pendulum_dqn.analysis import plan
from pendulum_dqn.analysis.claims import CLAIMS, course_claims, worded_claims
from pendulum_dqn.analysis.verdicts import ALPHA, CONFIDENCE, Equivalence


def test_families_name_exactly_the_tests_that_are_run():
    assert plan.family("course").tests == tuple(claim.id for claim in CLAIMS)
    for response, name in plan.FAMILY_OF_RESPONSE.items():
        assert response in plan.GAP_RESPONSES and plan.family(name).tests == FACTOR_NAMES
    assert plan.family("course-worded").tests == (*(claim.id for claim in worded_claims()), "ReplayOverTargetMagnitude")
    # the course families report what they could detect, not a power at a named effect
    assert set(plan.MINIMAL_EFFECTS) == {family.name for family in plan.FAMILIES} - {"course", "course-worded"}
    assert ALPHA == plan.ALPHA and CONFIDENCE == 0.95


def test_margins_and_scores_of_the_claims_come_from_the_plan():
    margins = {claim.rule.margin for claim in CLAIMS if isinstance(claim.rule, Equivalence)}
    assert margins == {plan.MARGIN} and plan.MARGIN in plan.ROBUSTNESS_MARGINS
    assert plan.SCORE in plan.ROBUSTNESS_SCORES
    wider = course_claims(margin=1.5)
    assert {claim.rule.margin for claim in wider if isinstance(claim.rule, Equivalence)} == {1.5}


def test_the_gap_studys_seeds_are_fresh_and_do_not_overlap():
    replicates, cells = plan.FACTORIAL_REPLICATES, 16
    factorial = set(range(plan.FACTORIAL_FIRST_SEED, plan.FACTORIAL_FIRST_SEED + cells * replicates))
    confirmation = set(range(plan.CONFIRMATION_FIRST_SEED, plan.CONFIRMATION_FIRST_SEED + plan.CONFIRMATION_SEEDS))
    used_before = set(range(plan.ABLATION_SEEDS))  # the ablation; the pilots (0-5, 21-24) and sweeps (0-4) within
    assert not factorial & used_before and not confirmation & (used_before | factorial)
    assert cells * replicates // 2 >= 24  # at least 24 runs at each level of each factor
    assert plan.CONFIRMATION_SEEDS >= 8


def test_the_plans_record_for_summary_json():
    summary = plan.plan_summary()
    assert {"commit", "families", "alpha"} <= set(summary) and summary["alpha"] == plan.ALPHA
    assert summary["commit"] is None or len(summary["commit"]) == 40
    deviations = plan.deviations()
    assert len(deviations) == len(plan.DEVIATIONS) >= 5
    assert all(set(d) == {"what", "when", "why"} and all(d.values()) for d in deviations)
    assert [dataclasses.asdict(d) for d in plan.DEVIATIONS] == deviations
