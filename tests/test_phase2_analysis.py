"""Phase 2's decisions and the design's collapse null, on short runs of its arms' configs.

The runs are seeds 1-3 at a tiny budget and the default test states: not phase 2's runs."""

import dataclasses

import numpy as np
import pytest

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis import phase2_analysis, phase2_design, phase2_plan
from pendulum_dqn.analysis.multiplicity import holm
from pendulum_dqn.analysis.verdicts import VERDICTS, decide
from pendulum_dqn.storage.study import Study
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

TINY = dict(episodes=12, eval_every_episodes=1, n_eval_states=5, n_test_states=4)


@pytest.fixture(scope="module")
def study():
    base = DQNConfig(**TINY)
    runs = []
    for arm in phase2_plan.ARMS:  # one batch per arm: a batch shares its config
        specs = [RunSpec(arm.name, seed, dataclasses.replace(arm.config, test_seed=base.test_seed, **TINY))
                 for seed in (1, 2, 3)]
        assert not any(phase2_plan.is_phase2(spec) for spec in specs)
        runs += train(specs, engine="native")
    return Study.from_results(runs)


def test_every_planned_test_is_decided_with_holm_within_its_family(study):
    with pytest.raises(ValueError, match="exactly its planned runs"):
        phase2_analysis.decide_phase2(study)  # short runs of seeds 1-3 are not phase 2
    entries = phase2_analysis.decide_phase2(study, check=False)
    assert [entry["id"] for entry in entries] == [test.id for test in phase2_plan.TESTS]
    for family in phase2_plan.FAMILIES:
        chosen = [entry for entry in entries if entry["family"] == family]
        assert [entry["p_holm"] for entry in chosen] == pytest.approx(holm([entry["p"] for entry in chosen]).tolist())
    for entry, test in zip(entries, phase2_plan.TESTS):
        assert entry["verdict"] in VERDICTS and entry["p_holm"] >= entry["p"]
        assert entry["p"] == decide(test.rule, test.values(study), confidence=1 - 2 * phase2_plan.ALPHA)["p"]


def test_the_gap_closed_is_the_ratio_of_mean_differences(study):
    entry = phase2_analysis.gap_closed(study, resamples=500)
    confirmed, standard = study.scores("confirmed", "final").mean(), study.scores("standard", "final").mean()
    assert entry["estimate"] == pytest.approx((confirmed - standard) / (phase2_plan.OPTIMUM - standard))
    assert entry["ci95"][0] <= entry["ci95"][1] and entry["seeds"] == 3


def test_the_collapse_null_is_a_rate_per_variant_and_their_difference(study):
    noise = phase2_design.collapse_noise(study, window=5, permutations=5)
    rates = noise["rates"]
    assert all(0.0 <= rate <= 1.0 for rate in rates.values())
    assert noise["difference"] == pytest.approx(rates["no-replay"] + rates["no-replay-no-target"]
                                                - rates["standard"] - rates["no-target"])
    assert np.isfinite(noise["difference"])


def test_only_the_planned_runs_each_under_the_recorded_digest_are_decided(study):
    """check_planned against a study whose runs carry the plan's own specs (their records are the short
    runs', relabelled: nothing of phase 2 is trained) and a manifest naming the digest."""
    template = {group: runs[0] for group, runs in study.runs.items()}
    results = [dataclasses.replace(template[spec.group], spec=spec) for spec in phase2_plan.specs()]
    digest = phase2_plan.recorded_digests()[-1]
    entries = [{"group": r.spec.group, "seed": r.spec.seed, "phase2": {"plan_digest": digest}} for r in results]
    phase2_analysis.check_planned(Study.from_results(results, manifest={"runs": entries}))
    with pytest.raises(ValueError, match="missing"):
        phase2_analysis.check_planned(Study.from_results(results[1:], manifest={"runs": entries[1:]}))
    entries[0]["phase2"]["plan_digest"] = "0" * 64
    with pytest.raises(ValueError, match="must record a digest of the plan's"):
        phase2_analysis.check_planned(Study.from_results(results, manifest={"runs": entries}))
