"""The replication study's fast decisions against the slow ones they stand for."""

from __future__ import annotations

import numpy as np
import pytest

from pendulum_dqn.analysis import replication
from pendulum_dqn.analysis.robust import decide_iqm_family, iqm_interval
from pendulum_dqn.analysis.verdicts import Equivalence, Exceeds, Greater, decide

RULES = (Equivalence(0.0, 1.0), Equivalence(13.0, 1.0), Exceeds(above=1.0, below=0.5), Greater())


@pytest.mark.parametrize("rule", RULES, ids=lambda rule: type(rule).__name__)
def test_the_t_decisions_of_many_sets_are_decides(rule):
    sets = np.random.default_rng(3).normal(0.5, 1.5, (40, 7))
    sets[0] = 0.25  # no spread
    for row, fast in zip(sets, replication.t_decisions(rule, sets)):
        slow = decide(rule, row)
        assert fast["verdict_unadjusted"] == slow["verdict"] and fast["direction"] == slow["direction"]
        assert fast["p"] == pytest.approx(slow["p"], rel=1e-12, abs=1e-15)


def test_the_iqm_draws_of_many_sets_are_iqm_intervals_resamples():
    sets = np.random.default_rng(4).normal(0.0, 1.0, (6, 9))
    fast = replication.iqm_draws(sets, 300)
    for row, draws in zip(sets, fast):
        assert np.allclose(draws, iqm_interval(row, resamples=300)["draws"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("rule", RULES, ids=lambda rule: type(rule).__name__)
def test_the_iqm_decisions_are_the_robust_families(rule):
    sets = np.random.default_rng(5).normal(0.8, 1.0, (12, 10))
    fast = replication.iqm_decisions(rule, replication.iqm_draws(sets, 500))
    for row, decided in zip(sets, fast):
        slow = decide_iqm_family([("x", rule, row)], resamples=500)[0]
        assert decided["verdict_unadjusted"] == slow["verdict_unadjusted"]
        assert decided["direction"] == slow["direction"] and decided["p"] == pytest.approx(slow["p"])


def test_a_share_has_its_wilson_interval():
    entry = replication.share(7, 10)
    assert entry["share"] == 0.7 and entry["count"] == 7 and entry["of"] == 10
    assert entry["ci95"][0] < 0.7 < entry["ci95"][1]
