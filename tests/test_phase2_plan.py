"""Phase 2's plan: recorded before its data, on fresh seeds and test states, within its budget."""

import numpy as np
import pytest

from pendulum_dqn.agent.config import VARIANTS, DQNConfig, variant_config
from pendulum_dqn.analysis import phase2_plan, plan, verdicts
from pendulum_dqn.analysis.gap_study import gap_design
from pendulum_dqn.baselines.finite_horizon import halving_grids
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.pipeline import study_definition
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train


def phase1_specs() -> list[RunSpec]:
    """Every run phase 1's full study lists: the ablation, the factorial, the confirmation (of the
    cell the plan names), the extension's long runs and continued seeds (all ablation seeds)."""
    full = study_definition.FULL
    longer = [RunSpec("long", plan.LONG_RUN_FIRST_SEED + s, full.config()) for s in range(plan.LONG_RUN_SEEDS)]
    return [*full.ablation_specs(), *full.gap_specs(), *longer, *study_definition.confirmation_specs(
        phase2_plan.CONFIRMED_LEVELS, full.config(), full.confirmation_seeds)]


def test_the_plan_is_the_recorded_one_and_every_later_version_has_its_deviation():
    """Editing the plan (its docstrings too) without a new digest and a deviation fails here."""
    recorded = phase2_plan.recorded_digests()
    assert recorded and recorded[-1] == phase2_plan.digest(), (
        "the phase-2 plan changed: add its new digest to phase2_plan.sha256 and a deviation to DEVIATIONS")
    assert len(recorded) - 1 == len(phase2_plan.DEVIATIONS)
    assert len(set(recorded)) == len(recorded)


def test_seeds_and_test_states_are_fresh():
    phase1 = phase1_specs()
    assert not any(phase2_plan.is_phase2(spec) for spec in phase1)
    assert max(spec.seed for spec in phase1) < phase2_plan.FIRST_SEED
    assert study_definition.FULL.seeds < phase2_plan.FIRST_SEED  # sweeps, pilots, Q-learning: seeds below
    assert all(phase2_plan.is_phase2(spec) for spec in phase2_plan.specs())
    assert phase2_plan.TEST_SEED not in {DQNConfig().test_seed, DQNConfig().eval_seed}
    assert all(spec.config.test_seed == phase2_plan.TEST_SEED and spec.config.n_test_states == 1000
               and spec.config.eval_seed == DQNConfig().eval_seed for spec in phase2_plan.specs())


def test_every_arm_trains_seeds_from_the_first_so_that_pairs_are_pairs():
    for arm in phase2_plan.ARMS:
        assert [spec.seed for spec in arm.specs()] == list(range(phase2_plan.FIRST_SEED,
                                                                 phase2_plan.FIRST_SEED + arm.seeds))
    assert {arm.name for arm in phase2_plan.ARMS} == {*VARIANTS, "confirmed"}
    assert len({(spec.group, spec.seed) for spec in phase2_plan.specs()}) == len(phase2_plan.specs())


def test_the_confirmed_cell_is_one_of_phase_1s_cells():
    cells = {tuple(int(level) for level in cell) for cell in gap_design().cells}
    assert phase2_plan.CONFIRMED_LEVELS in cells


def test_every_test_names_its_family_arms_and_its_points_of_power():
    arms = {arm.name for arm in phase2_plan.ARMS}
    for test in phase2_plan.TESTS:
        assert test.family in phase2_plan.FAMILIES and set(test.arms) <= arms and test.powers
        assert all(verdict in verdicts.VERDICTS for _, verdict in test.powers)
        if isinstance(test.rule, verdicts.Equivalence):  # "holds" inside the margin, "does not hold" 2δ away
            (holds_at, holds), (not_at, not_holds) = test.powers
            assert (holds, not_holds) == (verdicts.HOLDS, verdicts.DOES_NOT_HOLD)
            assert abs(holds_at - test.rule.target) < test.rule.margin
            assert abs(not_at - test.rule.target) == 2 * test.rule.margin
    assert set(phase2_plan.POWERED) <= {test.id for test in phase2_plan.TESTS}
    assert len({test.id for test in phase2_plan.TESTS}) == len(phase2_plan.TESTS)
    assert all(phase2_plan.family_tests(name) for name in phase2_plan.FAMILIES)


def test_the_optimums_grids_halve_both_spacings():
    assert phase2_plan.OPTIMUM_GRIDS == halving_grids(100, 4)
    assert phase2_plan.OPTIMUM_HORIZON == PendulumConfig().horizon


def test_the_plan_decides_at_the_levels_the_rules_use():
    assert phase2_plan.ALPHA == plan.ALPHA and verdicts.CONFIDENCE == 1 - 2 * phase2_plan.ALPHA


def test_the_measures_of_several_arms_pair_them_by_seed():
    """On short trained runs (not phase 2's seeds), each measure of several arms is the plain sum of
    its arms' per-seed values on the seeds they share; arms whose seeds differ refuse to pair."""
    config = DQNConfig(episodes=12, eval_every_episodes=1, n_eval_states=5, n_test_states=4)
    runs = train([RunSpec(v, seed, variant_config(v, config)) for v in VARIANTS for seed in (1, 2, 3)],
                 engine="native")
    study = Study.from_results(runs)
    s, nt, nr, nn = (study.scores(v, "final") for v in VARIANTS)
    assert np.array_equal(phase2_plan.paired(study, "no-target", "standard", "checkpoint"),
                          study.scores("no-target", "best") - study.scores("standard", "best"))
    assert list(VARIANTS) == ["standard", "no-target", "no-replay", "no-replay-no-target"]
    assert np.allclose(phase2_plan.main_effect(study, "replay"), ((s + nt) - (nr + nn)) / 2)
    assert np.allclose(phase2_plan.main_effect(study, "target"), ((s + nr) - (nt + nn)) / 2)
    collapsed = {v: phase2_plan.arm_collapsed(study, v) for v in VARIANTS}
    assert np.array_equal(phase2_plan.collapses_without_replay(study),
                          collapsed["no-replay"] + collapsed["no-replay-no-target"] - collapsed["standard"]
                          - collapsed["no-target"])
    assert phase2_plan.paired(study, "no-target", "standard", "fluctuation").shape == (3,)
    fewer = Study.from_results([run for run in runs if run.spec.group != "standard" or run.spec.seed < 3])
    assert phase2_plan.paired(fewer, "no-target", "standard", "final").shape == (2,)  # the seeds both hold
    shifted = Study.from_results([run for run in runs if run.spec.group != "standard" or run.spec.seed > 1])
    with pytest.raises(ValueError, match="seed-aligned"):
        phase2_plan.paired(shifted, "no-target", "standard", "final")
