"""The gap study: its arms, its analysis against direct computations, and its LaTeX outputs."""

import dataclasses
import re

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.agent.gap import ALL_FIXES, ARMS, FIXES, LABELS, TUNED, arm_config, arm_variant
from pendulum_dqn.analysis.gap import TARGET_SHARE, gap_summary
from pendulum_dqn.analysis.statistics import probability_of_improvement, t_interval
from pendulum_dqn.analysis.verdicts import VERDICTS
from pendulum_dqn.pipeline import gap_report, reproduce
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.trainer import RunSpec, train

TINY = DQNConfig(episodes=3, eval_every_episodes=1, n_eval_states=4, n_test_states=8)
SEEDS = (4, 5, 6)


@pytest.fixture(scope="module")
def study():
    results = []
    for arm in ARMS:
        results += train([RunSpec(arm_variant(arm), seed, arm_config(arm, TINY)) for seed in SEEDS])
    return Study.from_results(results)


def test_arms_are_the_standard_config_with_their_fields():
    assert arm_config("standard", TINY) == TINY and arm_variant("standard") == "standard"
    for name, fields in FIXES.items():
        config = arm_config(f"+{name}", TINY)
        assert config == dataclasses.replace(TINY, **fields) and config != TINY
    assert arm_config("+all") == DQNConfig(loss="huber", double_q=True, optimizer="adam", max_grad_norm=10.0)
    assert arm_config("+tuned") == dataclasses.replace(DQNConfig(), **ALL_FIXES, **TUNED)
    assert set(LABELS) == set(ARMS) and len({arm_variant(arm) for arm in ARMS}) == len(ARMS)
    with pytest.raises(ValueError, match="unknown gap-study arm '\\+sgd'"):
        arm_config("+sgd")


def test_summary_agrees_with_direct_computation(study):
    ceiling = 12.5
    summary = gap_summary(study, ceiling)
    assert list(summary["arms"]) == list(ARMS) and summary["seeds"] == list(SEEDS)
    standard = study.scores("standard", "final")
    for arm, entry in summary["arms"].items():
        final = study.scores(arm_variant(arm), "final")  # the final weights' mean over the test states
        np.testing.assert_allclose(final, [run.test_discounted_return[0].mean()
                                           for run in study.runs[arm_variant(arm)]])
        assert entry["final"]["mean"] == pytest.approx(final.mean())
        assert entry["final_share"]["mean"] == pytest.approx(final.mean() / ceiling)
        assert entry["final_share"]["ci95"] == pytest.approx([v / ceiling for v in t_interval(final)])
        low, high = t_interval(final / ceiling - TARGET_SHARE)
        expected = "holds" if low > 0 else "does not hold" if high < 0 else "inconclusive"
        assert entry["reaches_target"]["verdict"] == expected
        if arm == "standard":
            assert "improves" not in entry
            continue
        gain = entry["improves"]
        assert gain["measured"] == pytest.approx((final - standard).mean())  # paired, seed by seed
        assert gain["ci95"] == pytest.approx(list(t_interval(final - standard)))
        assert gain["verdict"] in VERDICTS
        assert entry["probability_of_improvement"]["value"] == pytest.approx(
            probability_of_improvement(final, standard))
    best = max(ARMS, key=lambda arm: study.scores(arm_variant(arm), "final").mean())
    assert summary["best_arm"] == best


def test_arms_on_other_seeds_and_a_bad_ceiling_are_refused(study):
    fewer = Study.from_results([run for runs in study.runs.values() for run in runs
                                if not (run.spec.variant == "standard+adam" and run.spec.seed == 6)])
    with pytest.raises(ValueError, match=r"same seeds: \+adam has \[4, 5\], standard \[4, 5, 6\]"):
        gap_summary(fewer, 12.5)
    with pytest.raises(ValueError, match="must be > 0"):
        gap_summary(study, 0.0)


def test_latex_outputs_define_what_the_report_quotes(study):
    summary = gap_summary(study, 12.5)
    macros = gap_report.gap_macros(summary)
    defined = set(re.findall(r"\\newcommand\{\\(\w+)\}", macros))
    quoted = set(re.findall(r"\\(Gap\w+)", (reproduce.REPORT / "main.tex").read_text()))
    assert quoted and quoted <= defined, sorted(quoted - defined)
    table = gap_report.gap_table_latex(summary)
    assert table.count(r"\\") == len(ARMS) + 1  # a header row and one row per arm
    assert all(gap_report.latex_escape(label) in table for label in LABELS.values())


def test_budget_puts_the_gap_study_on_the_ablations_last_seeds():
    budget = reproduce.Budget(seeds=25, gap_seeds=5)
    specs = budget.gap_specs()
    assert {spec.seed for spec in specs} == set(range(20, 25))
    assert {spec.variant for spec in specs} == {arm_variant(arm) for arm in ARMS} - {"standard"}
    assert all(spec.config == arm_config(spec.variant.removeprefix("standard"), budget.config()) for spec in specs)
    with pytest.raises(ValueError, match="gap_seeds must lie in"):
        reproduce.Budget(seeds=3, gap_seeds=4).gap_specs()
