"""Phase 2's design: what its plan costs against phase 1, counted layer by layer."""

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis import phase2_design, phase2_plan, plan
from pendulum_dqn.pipeline import study_definition


def test_multiply_adds_of_an_update_count_each_layer():
    """2 → 64 → 64 → 31: online forward at one action 2·64 + 64·64 + 64, target forward 2·64 + 64·64 +
    64·31, backward 8,448; double Q another full forward."""
    assert phase2_design.update_multiply_adds(DQNConfig()) == 128 * (4288 + 6208 + 8448)
    assert phase2_design.update_multiply_adds(DQNConfig(double_q=True)) == 128 * (4288 + 6208 + 8448 + 6208)


def test_phase_2_costs_no_more_multiply_adds_than_phase_1():
    """Phase 1's study: the ablation, the factorial and the confirmation of the cell phase 2 confirms."""
    full = study_definition.FULL
    phase1 = [*full.ablation_specs(), *full.gap_specs(), *study_definition.confirmation_specs(
        phase2_plan.CONFIRMED_LEVELS, full.config(), plan.CONFIRMATION_SEEDS)]
    cost = phase2_design.plan_cost()
    assert cost["runs"] == len(phase2_plan.specs())
    assert cost["multiply_adds"] <= sum(phase2_design.run_multiply_adds(spec) for spec in phase1)
