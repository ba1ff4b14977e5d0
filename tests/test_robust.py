"""The robustness checks: each against a slow obvious twin (loops, lstsq), known cases, bad input."""

import numpy as np
import pytest
from scipy import stats

from pendulum_dqn.analysis.claims import decide_claims_iqm
from pendulum_dqn.analysis.gap_study import gap_design
from pendulum_dqn.analysis.multiplicity import holm
from pendulum_dqn.analysis.robust import (
    bootstrap_p_values,
    decide_iqm_family,
    iqm_interval,
    pooled_t_effects,
    pooled_t_verdicts,
    replay_over_target_abs,
)
from pendulum_dqn.analysis.statistics import BOOTSTRAP_SEED
from pendulum_dqn.analysis.verdicts import DOES_NOT_HOLD, HOLDS, INCONCLUSIVE, Equivalence, Exceeds, Greater


def slow_iqm(row) -> float:
    row = np.sort(row)
    cut = int(0.25 * len(row))  # scipy's trim_mean cuts int(0.25·S) from each end
    return float(np.mean(row[cut:len(row) - cut]))


def slow_draws(values, resamples, seed=BOOTSTRAP_SEED, statistic=slow_iqm):
    rng = np.random.default_rng(seed)
    index = rng.integers(0, len(values), (resamples, len(values)))
    return np.array([statistic(np.asarray(values)[index[b]]) for b in range(resamples)])


def slow_p(draws, null) -> tuple[float, float]:
    """(1 + #draws on the wrong side, ties included)/(B + 1), counted one by one."""
    at_or_below = sum(1 for d in draws if d <= null)
    at_or_above = sum(1 for d in draws if d >= null)
    return (1 + at_or_below) / (len(draws) + 1), (1 + at_or_above) / (len(draws) + 1)


def test_iqm_of_a_symmetric_sample_is_its_centre_and_ignores_the_tails():
    values = np.array([-1000.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1000.0])  # trims 2 each end: mean of 2..5
    assert iqm_interval(values, resamples=200)["iqm"] == pytest.approx(3.5)
    assert iqm_interval(np.arange(1.0, 21.0), resamples=200)["iqm"] == pytest.approx(10.5)


def test_iqm_interval_equals_its_slow_twin():
    values = np.random.default_rng(3).normal(12.0, 2.0, 25)
    result = iqm_interval(values, null=11.5, resamples=2000)
    draws = slow_draws(values, 2000)
    np.testing.assert_allclose(result["draws"], draws, rtol=0, atol=1e-12)
    assert result["ci95"] == pytest.approx(list(np.quantile(draws, [0.025, 0.975])), abs=1e-12)
    assert (result["p_above"], result["p_below"]) == pytest.approx(slow_p(draws, 11.5), abs=1e-15)
    assert result["iqm"] == pytest.approx(slow_iqm(values), abs=1e-12)


def test_iqm_interval_covers_the_centre_of_a_large_normal_sample():
    result = iqm_interval(np.random.default_rng(5).normal(3.0, 1.0, 400), null=2.0)
    assert result["ci95"][0] < 3.0 < result["ci95"][1] and result["ci95"][1] - result["ci95"][0] < 0.4
    assert result["p_above"] == pytest.approx(1 / 10_001) and result["p_below"] == 1.0  # every draw above 2


def test_iqm_family_verdicts_p_values_and_holm():
    rng = np.random.default_rng(11)
    tests = [("inside", Equivalence(13.0, 1.0), rng.normal(13.0, 0.5, 25)),
             ("outside", Equivalence(10.0, 1.0), rng.normal(13.0, 0.5, 25)),
             ("wide", Equivalence(10.0, 1.0), rng.normal(10.0, 8.0, 25)),
             ("greater", Greater(), rng.normal(2.0, 1.0, 25)),
             ("less", Greater(), rng.normal(-2.0, 1.0, 25))]
    entries = decide_iqm_family(tests, resamples=2000)
    assert [e["verdict"] for e in entries] == [HOLDS, DOES_NOT_HOLD, INCONCLUSIVE, HOLDS, DOES_NOT_HOLD]
    assert [e["verdict_unadjusted"] for e in entries] == [e["verdict"] for e in entries]
    np.testing.assert_allclose([e["p_holm"] for e in entries], holm([e["p"] for e in entries]))
    for (_, rule, values), entry in zip(tests, entries):
        draws = slow_draws(values, 2000)
        if isinstance(rule, Equivalence):  # TOST: both inner tests for 'holds', either outer one for 'does not'
            lower, upper = slow_p(draws, rule.target - rule.margin), slow_p(draws, rule.target + rule.margin)
            expected = max(lower[0], upper[1]), min(lower[1], upper[0])
        else:
            expected = slow_p(draws, 0.0)
        assert (entry["p_holds"], entry["p_does_not_hold"]) == pytest.approx(expected, abs=1e-15)
        assert entry["p"] == min(expected) and entry["seeds"] == 25
        assert entry["verdict_unadjusted"] == rule.verdict(*entry["ci95"])


class StubStudy:
    """Just what the course claims read from a study: scores, seeds, validation curves."""

    groups = ("standard", "no-target", "no-replay", "no-replay-no-target")

    def __init__(self, seed=0):
        rng = np.random.default_rng(seed)
        centres = {"standard": 13.0, "no-target": 12.8, "no-replay": 11.0, "no-replay-no-target": 9.0}
        self._scores = {v: rng.normal(c, 0.3, 25) for v, c in centres.items()}
        self._curves = {v: rng.normal(c, 1.0, (25, 20)) for v, c in centres.items()}

    def scores(self, variant, score):
        return self._scores[variant]

    def seeds(self, variant):
        return list(range(25))

    def eval_curve(self, variant, discounted=True):
        return self._curves[variant]


def test_decide_claims_iqm_decides_the_six_course_claims_in_order():
    entries = decide_claims_iqm(StubStudy(), resamples=1000)
    assert [e["id"] for e in entries] == ["StandardThirteen", "NoReplayEleven", "NoTargetTen", "NoTargetSimilar",
                                          "TargetErratic", "ReplayOverTarget"]
    verdicts = {e["id"]: e["verdict"] for e in entries}
    assert verdicts["StandardThirteen"] == HOLDS and verdicts["NoTargetTen"] == DOES_NOT_HOLD
    assert verdicts["ReplayOverTarget"] == HOLDS  # no-target − no-replay ≈ 1.8


def factorial(effects, noise=1.0, seed=0, replicates=3):
    cells = gap_design().cells.astype(np.float64)
    cell = np.repeat(np.arange(len(cells)), replicates)
    levels = cells[cell]
    rng = np.random.default_rng(seed)
    y = 10.0 + levels @ (np.asarray(effects) / 2) + 0.7 * levels[:, 0] * levels[:, 1] + rng.normal(0, noise, len(cell))
    return levels, cell, y


def test_pooled_t_effects_equal_ols_with_the_pure_error_variance():
    levels, cell, y = factorial([1.0, -0.5, 0.0, 0.2, 0.0, 2.0])
    effects = pooled_t_effects(levels, cell, y)
    # the slow twin: OLS on [1, levels], its coefficients' variance from the within-cell s²
    x = np.column_stack([np.ones(len(y)), levels])
    beta = np.linalg.lstsq(x, y, rcond=None)[0]
    pure = sum(np.sum((y[cell == c] - y[cell == c].mean()) ** 2) for c in np.unique(cell)) / (48 - 16)
    se = 2 * np.sqrt(np.diag(pure * np.linalg.inv(x.T @ x)))[1:]
    t = stats.t.ppf(0.975, 32)
    for k, entry in enumerate(effects):
        assert entry["df"] == 32
        assert entry["estimate"] == pytest.approx(2 * beta[k + 1], abs=1e-12)
        assert entry["se"] == pytest.approx(se[k], abs=1e-12)
        assert entry["ci95"] == pytest.approx([2 * beta[k + 1] - t * se[k], 2 * beta[k + 1] + t * se[k]], abs=1e-12)
        assert entry["p_helps"] == pytest.approx(stats.t.sf(2 * beta[k + 1] / se[k], 32), abs=1e-12)
        assert entry["p_helps"] + entry["p_hurts"] == pytest.approx(1.0)
        assert entry["p"] == min(entry["p_helps"], entry["p_hurts"])


def test_pooled_t_verdicts_are_holm_adjusted_in_the_direction_of_the_smaller_p():
    levels, cell, y = factorial([3.0, -3.0, 0.0, 0.0, 0.0, 0.0], noise=0.5, seed=1)
    entries = pooled_t_verdicts(pooled_t_effects(levels, cell, y))
    assert [e["verdict"] for e in entries][:2] == ["helps", "hurts"]
    assert all(e["verdict"] in ("inconclusive", "helps", "hurts") for e in entries)
    np.testing.assert_allclose([e["p_holm"] for e in entries], holm([e["p"] for e in entries]))
    for e in entries:
        assert (e["verdict"] != "inconclusive") == (e["p_holm"] < 0.025)
        assert (e["verdict_unadjusted"] != "inconclusive") == (e["p"] < 0.025)


def test_pooled_t_effects_refuses_bad_input():
    levels, cell, y = factorial([1.0] * 6)
    with pytest.raises(ValueError, match="must agree"):
        pooled_t_effects(levels, cell, y[:-1])
    with pytest.raises(ValueError, match="-1 or \\+1"):
        pooled_t_effects(np.where(levels > 0, 1.0, 0.0), cell, y)
    one_each = gap_design().cells.astype(np.float64)
    with pytest.raises(ValueError, match="at least 2 runs"):
        pooled_t_effects(one_each, np.arange(16), y[:16])
    with pytest.raises(ValueError, match="balanced orthogonal"):
        pooled_t_effects(levels[:-3], cell[:-3], y[:-3])
    with pytest.raises(ValueError, match="share its levels"):
        pooled_t_effects(levels, np.roll(cell, 1), y)


def test_replay_over_target_abs_differs_from_the_plans_difference_when_t_is_negative():
    rng = np.random.default_rng(2)
    noise = rng.normal(0.0, 0.2, (4, 25))
    standard, no_target, no_replay, neither = np.array([[10.0], [12.0], [6.0], [7.0]]) + noise
    result = replay_over_target_abs(standard, no_target, no_replay, neither, resamples=2000)
    # R = ((10 + 12) − (6 + 7))/2 = 4.5, T = ((10 + 6) − (12 + 7))/2 = −1.5: R − T = 6, |R| − |T| = 3
    assert result["replay"] == pytest.approx(4.5, abs=0.2) and result["target"] == pytest.approx(-1.5, abs=0.2)
    assert result["difference"] == pytest.approx(np.mean(no_target - no_replay), abs=1e-12)  # the plan's nt − nr
    assert result["statistic"] == pytest.approx(abs(result["replay"]) - abs(result["target"]), abs=1e-12)
    assert result["statistic"] == pytest.approx(3.0, abs=0.2) and result["seeds"] == 25

    def statistic(rows):  # the slow twin: every resample's four arms re-averaged by hand
        s, nt, nr, nn = rows.T
        return abs(np.mean(((s + nt) - (nr + nn)) / 2)) - abs(np.mean(((s + nr) - (nt + nn)) / 2))
    draws = slow_draws(np.stack([standard, no_target, no_replay, neither], 1), 2000, statistic=statistic)
    assert result["ci95"] == pytest.approx(list(np.quantile(draws, [0.025, 0.975])), abs=1e-12)
    assert (result["p_greater"], result["p_less"]) == pytest.approx(slow_p(draws, 0.0), abs=1e-15)
    assert result["ci95"][0] > 0


def test_replay_over_target_abs_refuses_unaligned_arms():
    with pytest.raises(ValueError, match="seed-aligned"):
        replay_over_target_abs(np.ones(5), np.ones(5), np.ones(4), np.ones(5))
    with pytest.raises(ValueError, match="at least 2"):
        replay_over_target_abs(np.ones(1), np.ones(1), np.ones(1), np.ones(1))


def test_joint_share_interval_against_a_loop_over_draws():
    """The matrix form against one draw at a time: the same generator calls, the same states for
    the runs and the optimum in each draw."""
    from pendulum_dqn.analysis.robust import joint_share_interval

    rng = np.random.default_rng(3)
    runs, optimum = rng.normal(10.0, 1.0, (4, 30)), rng.normal(12.0, 1.0, 30)
    fast = joint_share_interval(runs, optimum, target=0.8, resamples=200, seed=5)
    draws_rng = np.random.default_rng(5)
    weights = draws_rng.multinomial(30, np.full(30, 1 / 30), size=200) / 30
    seeds = draws_rng.integers(0, 4, size=(200, 4))
    slow = np.array([np.mean([runs[s] @ w for s in picked]) / (optimum @ w) for w, picked in zip(weights, seeds)])
    assert fast["share"] == pytest.approx(runs.mean() / optimum.mean())
    assert fast["ci95"] == pytest.approx(list(np.quantile(slow, [0.025, 0.975])))
    assert fast["p_above"] == pytest.approx((np.sum(slow <= 0.8) + 1) / 201)
    with pytest.raises(ValueError, match="per_state must be"):
        joint_share_interval(runs[:1], optimum, target=0.8)



def test_erratic_with_replay_is_the_paired_mean_of_no_target_minus_standard_by_loops():
    from pendulum_dqn.analysis.claims import erratic_with_replay

    study = StubStudy(3)
    entry = erratic_with_replay(study)
    for half, columns in (("first", slice(0, 11)), ("second", slice(10, 20))):
        differences = []
        for seed in range(25):
            def jumps(curve):
                return sum(abs(b - a) for a, b in zip(curve[:-1], curve[1:])) / (len(curve) - 1)

            differences.append(jumps(study.eval_curve("no-target")[seed][columns])
                               - jumps(study.eval_curve("standard")[seed][columns]))
        assert entry[half]["mean"] == pytest.approx(np.mean(differences), abs=1e-12)
        assert entry[half]["ci95"][0] < entry[half]["mean"] < entry[half]["ci95"][1]


def test_thebootstrap_p_values_of_exceeds_are_greaters_at_each_boundary():
    draws = np.random.default_rng(9).normal(0.8, 0.4, 5000)
    holds, not_holds = bootstrap_p_values(Exceeds(above=1.0, below=0.5), draws)
    assert holds == bootstrap_p_values(Greater(), draws - 1.0)[0]
    assert not_holds == bootstrap_p_values(Greater(), draws - 0.5)[1]
