"""The gap study: its factors and cells, its analysis against direct computations, and its LaTeX outputs."""

import dataclasses
import re

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.agent.factors import CONFIRMATION_GROUP, FACTORS, cell_config, cell_group, cell_label
from pendulum_dqn.analysis import plan
from pendulum_dqn.analysis.gap_study import (
    factorial_runs,
    gap_design,
    gap_summary,
    newcombe_interval,
    predicted_best,
)
from pendulum_dqn.analysis.multiplicity import holm
from pendulum_dqn.pipeline import gap_study_report, pdf, study_definition
from pendulum_dqn.pipeline.study_definition import confirmation_specs, factorial_specs
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.executor import batches
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

TINY = DQNConfig(episodes=3, eval_every_episodes=1, n_eval_states=4, n_test_states=8)


def trained(specs):
    """The runs of ``specs``, one ``train`` call per shared config (as the executor batches them)."""
    return [result for chunk in batches(specs, 1) for result in train(chunk)]


@pytest.fixture(scope="module")
def studies():
    factorial = Study.from_results(trained(factorial_specs(TINY, 2)))
    best = predicted_best(factorial_runs(factorial))
    confirmation = Study.from_results(train(confirmation_specs(best, TINY, 3)))
    pilot = Study.from_results(train([RunSpec("standard", seed, TINY) for seed in range(3)]))
    return factorial, confirmation, pilot, best


def test_cells_set_the_factors_fields():
    assert cell_config([-1] * 6, TINY) == TINY and cell_group([-1] * 6) == "gap"
    assert cell_label([-1] * 6) == "course"
    everything = cell_config([1] * 6, TINY)
    assert everything == dataclasses.replace(TINY, loss="huber", double_q=True, optimizer="adam", max_grad_norm=10.0,
                                             learning_rate=3e-4, replay_capacity=100_000)
    assert cell_group([1, -1, 1, -1, -1, -1]) == "gap+huber+adam"
    with pytest.raises(ValueError, match="to -1 or \\+1"):
        cell_config([1, 0, 1, 1, 1, 1])
    with pytest.raises(ValueError, match="not the factor lr's '-' level"):
        cell_config([1] * 6, dataclasses.replace(TINY, learning_rate=1e-3))


def test_factorial_runs_on_fresh_seeds_that_the_plan_fixes():
    specs = factorial_specs(TINY, plan.FACTORIAL_REPLICATES)
    seeds = [spec.seed for spec in specs]
    assert len(specs) == 48 and len(set(seeds)) == 48 and set(seeds) == set(range(100, 148))
    assert not set(seeds) & set(range(plan.ABLATION_SEEDS))  # no ablation, pilot or sweep seed
    levels = {spec.group: spec for spec in specs}
    assert set(levels) == {cell_group(row) for row in gap_design().cells}
    confirm = confirmation_specs(np.ones(6), TINY, plan.CONFIRMATION_SEEDS)
    assert [spec.seed for spec in confirm] == list(range(200, 208))
    assert {spec.group for spec in confirm} == {CONFIRMATION_GROUP}
    budget = study_definition.Budget()
    assert (budget.factorial_replicates, budget.confirmation_seeds) == (3, 8)
    with pytest.raises(ValueError, match="at least 2 runs per cell"):
        study_definition.Budget(factorial_replicates=1).gap_specs()


def test_effects_agree_with_direct_computation(studies):
    factorial, confirmation, pilot, best = studies
    summary = gap_summary(factorial, confirmation, pilot, 12.5, best)
    runs = factorial_runs(factorial)
    by_response = {response: [e for e in summary["effects"] if e["score"] == response]
                   for response in plan.GAP_RESPONSES}
    for response, entries in by_response.items():
        assert [e["factor"] for e in entries] == [f.name for f in FACTORS]
        y = runs.response(response)
        for k, entry in enumerate(entries):  # each factor's effect: mean at + minus mean at −
            assert entry["estimate"] == pytest.approx(y[runs.levels[:, k] > 0].mean() - y[runs.levels[:, k] < 0].mean())
            low, high = entry["ci95"]
            assert low <= entry["estimate"] <= high or response == "collapse"
        np.testing.assert_allclose([e["p_holm"] for e in entries], holm([e["p"] for e in entries]))
        for entry in entries:
            assert entry["verdict"] in ("helps", "hurts", "inconclusive")
            assert entry["verdict"] == "inconclusive" or entry["p_holm"] < plan.ALPHA
    # the runs in each cell are of that cell's config, and the manifest's seeds are the plan's
    for c, cell in enumerate(summary["design"]["cells"]):
        assert cell["group"] == cell_group(gap_design().cells[c]) and len(cell["seeds"]) == 2
    best = summary["predicted_best"]["levels"]
    finals = {e["factor"]: e["estimate"] for e in by_response["final"]}
    assert best == [1 if finals[f.name] > 0 else -1 for f in FACTORS]
    confirmed = summary["confirmation"]
    shares = confirmation.scores(CONFIRMATION_GROUP, "final") / 12.5
    assert confirmed["share"] == pytest.approx(shares.mean()) and confirmed["seeds"] == [200, 201, 202]
    assert confirmed["verdict"] in ("holds", "does not hold", "inconclusive")


def test_confirmation_of_another_configuration_is_refused(studies):
    factorial, _, pilot, best = studies
    other = Study.from_results(train(confirmation_specs(-best, TINY, 2)))
    with pytest.raises(ValueError, match="not of the configuration the factorial predicts best"):
        gap_summary(factorial, other, pilot, 12.5, best)
    with pytest.raises(ValueError, match="must be > 0"):
        gap_summary(factorial, other, pilot, 0.0, best)


def test_unbalanced_factorial_is_refused(studies):
    factorial = studies[0]
    fewer = Study.from_results([run for runs in factorial.runs.values() for run in runs
                                if not (run.spec.group == "gap" and run.spec.seed == 100)])
    with pytest.raises(ValueError, match="same number of runs"):
        factorial_runs(fewer)


def test_newcombe_interval_by_hand():
    """Newcombe (1998), Table II example (a): 56/70 − 48/80 = 0.2, hybrid score interval
    0.0524 to 0.3339."""
    assert newcombe_interval(56, 70, 48, 80) == pytest.approx((0.0524, 0.3339), abs=1e-4)


def test_latex_outputs_define_what_the_report_quotes(studies):
    factorial, confirmation, pilot, best = studies
    per_state = np.full(len(confirmation.runs["gap-confirmation"][0].test_return[0]), 12.5)
    summary = gap_summary(factorial, confirmation, pilot, 12.5, best, per_state)
    macros = gap_study_report.gap_macros(summary)
    defined = set(re.findall(r"\\newcommand\{\\(\w+)\}", macros))
    quoted = set(re.findall(r"\\(Gap\w+)", (pdf.REPORT / "main.tex").read_text()))
    assert quoted and quoted <= defined, sorted(quoted - defined)
    table = gap_study_report.gap_effects_table_latex(summary)
    assert table.count(r"\\") == len(FACTORS) + 2  # two header rows and one row per factor
