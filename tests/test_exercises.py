"""The ablation notebook's TD-loss reading and its exercises' answers, on a tiny trained study and on
values set by hand."""

import re

import numpy as np
import pytest
from scipy import stats

from pendulum_dqn.analysis import exercises, figures, narration, numbers, readouts
from pendulum_dqn.pipeline.cli import main
from pendulum_dqn.storage.study import Study


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("runs")
    assert main(["train", "--variants", "standard,no-replay", "--seeds", "5", "--episodes", "4",
                 "--eval-every-episodes", "1", "--n-eval-states", "5", "--out", str(folder), "--quiet",
                 "--workers", "1"]) == 0
    return Study.load(folder)


def test_the_late_loss_is_the_mean_over_the_last_tenth_of_episodes(study):
    loss = study.stacked("no-replay", "loss")  # (S, E)
    expected = [np.mean(seed[len(seed) - max(1, len(seed) // 10):]) for seed in loss]  # the slow twin
    np.testing.assert_allclose(readouts.late_loss(study, "no-replay"), expected)


def test_the_loss_reading_names_both_variants_and_the_rank_correlation_it_is_given(study):
    late = {name: readouts.late_loss(study, name) for name in ("no-replay", "standard")}
    text = narration.loss_sentence("no-replay", late, -0.61)
    assert "no-replay's median TD loss" in text and "for standard" in text
    assert "rank correlation of −0.61" in text and "tend to score higher" in text
    assert "loosely" in narration.loss_sentence("no-replay", late, -0.3)
    assert "rank correlation" not in narration.loss_sentence("no-replay", late, None)  # too few seeds


def test_the_loss_figure_draws_the_variant_and_names_each_other_one_by_its_dash(study):
    figure = figures.loss_curves(study, "standard")
    lines = {line.get_label(): line for line in figure.axes[0].get_lines()}
    others = [f"{group}, median" for group in study.groups if group != "standard"]
    assert "standard" in lines and all(name in lines for name in others)
    assert len({str(lines[name].get_linestyle()) for name in others}) == len(others)
    assert figure.axes[0].get_yscale() == "log"


def test_the_loss_answer_reads_the_peak_of_the_median_loss(study):
    loss = study.stacked("standard", "loss")
    learning = ~np.isnan(loss).all(0)
    peak = int(np.flatnonzero(learning)[np.argmax(np.nanmedian(loss[:, learning], 0))]) + 1
    assert f"peaks at episode {peak}" in exercises.loss_rise_answer(study, "standard")


def test_the_seeds_answer_is_the_fewest_seeds_that_halve_the_interval():
    scores = np.random.default_rng(3).normal(10, 2, 25)
    text = exercises.seeds_answer(scores)
    needed = int(re.search(r"four times the seeds: (\d+) here", text).group(1))
    sigma = scores.std(ddof=1)

    def half(n):
        return stats.t.ppf(0.975, n - 1) * sigma / np.sqrt(n)

    assert half(needed) <= half(25) / 2 < half(needed - 1) and needed < 100


def test_the_overestimation_answer_names_the_state_farthest_above_v_star():
    optimum = {"down": np.zeros(31), "upright": np.full(31, 19.0)}
    above = {"down": np.full(31, 2.0), "upright": np.full(31, 19.5)}
    assert exercises.overestimation_answer(above, optimum, "net").startswith("down: net values it at 2.00 above")
    below = {"down": np.full(31, -1.0), "upright": np.full(31, 18.0)}
    assert "none of the three states" in exercises.overestimation_answer(below, optimum, "net")


def test_the_bang_bang_answer_counts_the_limit_overall_and_where_it_balances():
    from pendulum_dqn.analysis.evaluation import StateGrid

    grid = StateGrid.regular(21)
    torques = np.full((21, 21), 5.0)
    near = (np.abs(grid.theta)[None, :] < 0.3) & (np.abs(grid.thetadot)[:, None] < 1.0)
    torques[near] = 0.0
    text = exercises.bang_bang_answer(torques, grid, 0.3)
    assert f"in {round(100 * (1 - near.mean()))}% of the map's states" in text
    assert "uses the limit in 0% of those states" in text


def test_the_words_table_has_two_cells_a_row_in_every_group_and_refuses_another():
    from pendulum_dqn.pipeline import notebook_tables

    for group in notebook_tables.WORD_GROUPS:
        rows = notebook_tables.words_table(group).splitlines()
        assert len(rows) >= 5 and all(row.count("|") == 3 for row in rows), group
    with pytest.raises(ValueError, match="unknown group"):
        notebook_tables.words_table("everything")


def test_holms_changes_are_named_with_their_family_and_none_is_said_so():
    tests = [{"claim": "a", "family": "course", "verdict_unadjusted": "does not hold", "verdict": "inconclusive",
              "p_holm": 0.041},
             {"claim": "b", "family": "course", "verdict_unadjusted": "holds", "verdict": "holds", "p_holm": 0.001},
             {"claim": "c", "family": "gap", "verdict_unadjusted": "holds", "verdict": "holds", "p_holm": 0.001}]
    text = narration.adjusted_verdicts_sentence(tests, 0.025)
    assert text.startswith("Holm's adjustment changed 1 of 3 verdicts") and "the course family holds 2 tests" in text
    assert "changed none" in narration.adjusted_verdicts_sentence(tests[1:], 0.025)


def test_the_readout_answer_reads_the_shortest_window_or_says_there_is_none():
    text = narration.readout_answer({"100": {"median": 12.0}, "10": {"median": 14.31}}, 12.67)
    assert text.startswith("Its median best 10-episode average is 14.31 against an optimum of 12.67.")
    assert narration.readout_answer({}, 12.67).startswith("This build's runs are too short")


def test_the_answers_are_numbered_as_the_exercises():
    assert exercises.numbered(["a", "b"]) == "1. a\n2. b"
    assert exercises.numbered(["e"], start=5) == "5. e"


def test_the_ring_answer_names_the_steps_that_overwrote_the_oldest():
    text = exercises.ring_answer([3, 4, 2])
    assert text.startswith("Slots 0, 1, 2 hold steps 3, 4, 2") and "steps 3 and 4 overwrote steps 0 and 1" in text


def test_the_holding_answer_says_whether_full_torque_reaches_upright():
    from pendulum_dqn.env.dynamics import PendulumConfig

    pendulum = PendulumConfig()
    held = np.arcsin(pendulum.max_torque / (pendulum.mass * pendulum.gravity * pendulum.length))
    assert "pump energy in" in exercises.holding_answer(pendulum, held, 5 * np.pi, 2.0)
    assert "inside the upright zone" in exercises.holding_answer(pendulum, held, 5 * np.pi, 0.1)
    assert "less than the 19.6 J" in exercises.holding_answer(pendulum, held, 5 * np.pi, 2.0)


def test_the_targets_answer_writes_each_target_out():
    text = exercises.targets_answer(6.491, np.array([1.0, 0.0]), np.array([3.0, 3.0]), 0.99)
    assert "1 + 0.99 · 3 = 3.97 and 0 + 0.99 · 3 = 2.97" in text


def test_the_holm_answer_names_the_effects_that_pass_alpha_alone():
    assert "overrules none" in exercises.holm_answer(6, 0.025, [])
    text = exercises.holm_answer(6, 0.025, ["Huber loss"])
    assert text.startswith("α/6 = 0.004") and "Huber loss has p below α = 0.025" in text


def test_the_collapse_rate_answer_says_whether_ten_seeds_would_see_one():
    assert "could not reliably tell it from 0" in exercises.collapse_rate_answer(2, 25, (0.01, 0.26))
    assert "would almost always show one" in exercises.collapse_rate_answer(12, 25, (0.28, 0.69))


def test_the_family_answer_is_the_chance_of_any_false_verdict():
    assert exercises.family_answer(0.025, 6).startswith("1 − (1 − 0.025)^6 = 0.141")


def test_the_free_fall_answer_says_whether_the_fall_earns_the_penalty():
    from pendulum_dqn.env.dynamics import PendulumConfig

    pendulum = PendulumConfig()
    slow = exercises.free_fall_answer(pendulum, 6.26, 6.03)
    assert "friction having taken a little" in slow and "Both are below 15" in slow
    assert "a free fall earns the penalty" in exercises.free_fall_answer(pendulum, 16.0, 15.5)


def test_the_best_return_answer_gives_both_sums():
    text = exercises.best_return_answer(100, 0.95, (1 - 0.95 ** 100) / 0.05)
    assert "= 19.88 over 100 steps" in text and "1/(1 − γ) = 20.00 forever" in text


def test_the_euler_answer_sets_the_larger_error_against_rk4_s():
    text = exercises.euler_answer((1.571, 1.48), (1.645, 1.472), 1.5e-6, 100)
    assert "0.074 rad in θ and 0.008 rad/s in θ̇" in text
    assert f"up to {0.074 / 1.5e-6:.1e} times RK4's largest one-step error (1.5e-06)" in text


def test_the_terminal_and_exploration_answers_word_their_numbers():
    text = exercises.terminal_answer(7.12, np.array([0.5, -2.0]), np.array([0.5, 0.7]))
    assert text.startswith("7.120") and "error is 2.00 instead of 0.70" in text
    text = exercises.exploration_answer({5_000: 0.47, 20_000: 0.05}, 10_000, 100, 10_000, 4_750.4)
    assert "0.47 after 5,000 steps and 0.05 after 20,000 steps" in text and "about 4,750" in text


def test_the_double_q_answer_names_the_chosen_action_and_both_losses():
    text = exercises.double_q_answer(2, -1.0, np.array([0.1, -0.9]), 4.285, 5.365)
    assert "picks action 2" in text and "targets are 0.10, −0.90" in text
    assert "4.285, against 5.365 with the max" in text


def test_the_effect_and_alias_answers_compute_what_they_state():
    text = exercises.effect_by_hand_answer(np.array([12.0, 11.5]), np.array([11.0, 11.5]), 0.5)
    assert text.startswith("11.75 − 11.25 = +0.50 over 2 and 2 runs")
    text = exercises.aliases_answer("A", ["BCE", "DEF"], ["ABCE", "ADEF", "BCDF"], ("AB", "CE"), ["AB", "CE"], 16)
    assert text.startswith("A = BCE = DEF: the defining relation I = ABCE = ADEF = BCDF") and \
        "(AB = CE): in all 16 cells" in text


def test_the_moved_verdict_and_profile_answers():
    assert "No verdict here was moved" in exercises.holm_moved_answer(None, 0.025)
    text = exercises.holm_moved_answer({"claim": "roughly 11", "p_holm": 0.127}, 0.025)
    assert "\"roughly 11\"" in text and "at most α = 0.025" in text
    assert exercises.profile_answer({"standard": 0.92, "no-replay": 0.4}, 10) == \
        "standard 92%; no-replay 40%: the profile's height at τ = 10."


class ScoresSetByHand:
    """A stand-in for a Study that only gives final scores, set by hand."""

    def __init__(self, **scores):
        self.final = {group.replace("_", "-"): np.array(values) for group, values in scores.items()}

    def scores(self, group, kind):
        return self.final[group]


def test_the_trial_reading_sets_the_shift_of_the_mean_against_the_seeds_spread(study):
    before, after = study.scores("standard", "final"), study.scores("no-replay", "final")
    shift, spread = after.mean() - before.mean(), max(np.ptp(before), np.ptp(after))  # the slow twin
    text = narration.trial_sentence(study, "standard", "no-replay")
    assert f"by {numbers.signed(shift)}" in text and f"up to {numbers.plain(spread)} apart" in text
    assert "seed by seed, " + narration.listed([numbers.signed(d) for d in after - before]) in text
    assert ("cannot be told from the seed" in text) == (abs(shift) <= spread)
    far = ScoresSetByHand(standard=[1.0, 1.2], no_replay=[5.0, 5.1])
    assert "beyond that spread" in narration.trial_sentence(far, "standard", "no-replay")
    near = ScoresSetByHand(standard=[1.0, 1.2], no_replay=[1.1, 1.3])
    assert "cannot be told from the seed" in narration.trial_sentence(near, "standard", "no-replay")


def test_the_torque_reading_names_a_policy_at_the_limit_less_often_and_its_near_optimal_score():
    gentler = narration.full_torque_sentence(0.10, 0.73, 0.9)
    assert "in 10% of the map's states, the optimal controller in 73%" in gentler
    assert "the learned policy uses an intermediate torque" in gentler and "reach 90%" in gentler
    assert "Yet" not in narration.full_torque_sentence(0.10, 0.73, 0.5)
    assert "about as often" in narration.full_torque_sentence(0.70, 0.73, 0.9)
    assert "more often" in narration.full_torque_sentence(0.99, 0.6, 0.9)


def test_the_overestimate_is_named_only_where_its_interval_clears_the_truncation():
    expected, earned = np.array([12.0, 12.5, 13.0]), np.array([11.0, 11.2, 11.3])
    over = narration.overestimate_sentence("standard", expected, earned, (0.9, 1.8), truncation=0.12)
    assert "expects 12.50 and its greedy policy earns 11.17 (means over seeds;" in over  # 12.50 − 11.17 = 1.33
    assert "overestimates its own policy by 1.33 [0.90, 1.80]" in over and "0.12" in over
    assert "agree" in narration.overestimate_sentence("standard", expected, earned, (0.05, 1.8), 0.12)
    assert "underestimates" in narration.overestimate_sentence("standard", earned, expected, (-1.8, -0.9), 0.12)


def test_the_reading_against_standard_names_the_side_of_zero_and_both_collapse_counts():
    collapsed = {"no-replay": {"count": 3, "n": 5}, "standard": {"count": 1, "n": 5}}
    scores, standard = np.array([8.0, 9.0, 7.5, 9.5, 8.0]), np.array([11.0, 11.5, 10.5, 11.0, 11.2])
    text = narration.against_standard_sentence("no-replay", scores, standard, (-3.6, -2.2), collapsed)
    assert f"differs by {numbers.signed(np.mean(scores - standard))} [−3.60, −2.20], an interval below 0" in text
    assert f"σ = {numbers.plain(np.std(scores, ddof=1))}" in text
    assert "3 of 5 collapse (standard's 1 of 5)" in text
    assert "on both sides of 0" in narration.against_standard_sentence("no-replay", scores, standard, (-1, 1),
                                                                       collapsed)
    assert narration.against_standard_sentence("standard", standard, standard, (0, 0), collapsed).startswith(
        "This is standard itself: 1 of 5 seeds collapse")


def test_the_no_choice_reading_measures_the_lean_to_positive_speeds():
    from pendulum_dqn.analysis.evaluation import StateGrid

    grid = StateGrid.regular(11)
    upper = np.zeros(grid.shape, dtype=bool)
    upper[grid.thetadot > 6] = True  # the fast positive swings only
    text = narration.no_choice_sides_sentence(upper, grid)
    assert "100% lie at positive speeds" in text and "likely the default's" in text and "−5.00 N·m" in text
    assert "against the default's push" in narration.no_choice_sides_sentence(upper[::-1], grid)
    both = upper | upper[::-1]
    assert "50% lie at positive speeds" in narration.no_choice_sides_sentence(both, grid)
    assert narration.no_choice_sides_sentence(np.zeros(grid.shape, dtype=bool), grid).startswith("Every state")


def _horizon(optimum, greedy_return):
    """A stand-in for baselines.finite_horizon's FiniteHorizonOptimum: the fields the sentence reads."""
    from types import SimpleNamespace

    return SimpleNamespace(optimum=optimum, order=1.41, error_bound=0.0197, greedy_return=greedy_return)


def test_the_optimum_sentence_sets_the_build_against_the_plan_only_on_a_full_build():
    from pendulum_dqn.analysis import phase2_plan

    matching = narration.optimum_sentence(_horizon(phase2_plan.OPTIMUM, 12.66), 12.60, planned=True)
    assert "matches it" in matching and "reads a little lower" in matching
    assert f"{numbers.percent(12.60 / phase2_plan.PILOT_OPTIMUM, 1)}%" in matching
    drifted = narration.optimum_sentence(_horizon(phase2_plan.OPTIMUM + 0.01, 12.66), 12.60, planned=True)
    assert "differs from it by 0.010" in drifted
    above = narration.optimum_sentence(_horizon(phase2_plan.OPTIMUM, 12.66), phase2_plan.PILOT_OPTIMUM + 0.001,
                                       planned=True)
    assert "reads a little lower" not in above  # only a controller below the optimum makes shares lower
    smoke = narration.optimum_sentence(_horizon(11.0, 10.9), 10.0, planned=False)
    assert "A smoke build" in smoke and "The plan fixed" not in smoke


def test_the_robustness_sentence_sorts_claims_by_whether_any_column_moves_their_verdict():
    rows = [{"id": "a", "margins": {"0.5": "holds", "1": "holds"}, "scores": {"final": "holds"}},
            {"id": "b", "margins": {"0.5": "holds", "1": "inconclusive"}, "scores": {"final": "holds"}}]
    sentence = narration.robustness_sentence(rows, {"a": "claim A", "b": "claim B"})
    assert sentence == ("The same decided verdict in every column: claim A. A verdict that changes with the margin "
                        "or the score: claim B.")
    assert "every column: no claim." in narration.robustness_sentence(rows[1:], {"b": "claim B"})
    undecided = [{"id": "c", "margins": {"0.5": "inconclusive"}, "scores": {"final": "inconclusive"}}]
    sentence = narration.robustness_sentence(rows + undecided, {"a": "claim A", "b": "claim B", "c": "claim C"})
    assert "decided verdict in every column: claim A." in sentence  # not claim C, undecided everywhere
    assert "Inconclusive in every column, so undecided whatever the choice: claim C." in sentence


def test_the_training_trend_compares_the_first_and_last_episodes_and_reads_only_a_fall():
    rising = np.array([[0.0, 1.0, 2.0, 3.0], [2.0, 1.0, 4.0, 5.0]])  # (S, E)
    sentence = narration.training_trend_sentence(rising, window=2)
    assert sentence.startswith("The ε-greedy training return averages 1.00 over the first 2 episodes and 3.50 over the "
                               "last 2") and "It fell" not in sentence
    assert "It fell. A possible reading" in narration.training_trend_sentence(rising[:, ::-1], window=2)


def test_the_truncation_sentence_names_a_second_cause_only_beyond_the_bound():
    beyond = narration.truncation_sentence(12.76, 12.60, 0.12)
    assert "lies 0.16 below E[V*(s₀)], more than truncation alone can explain. The two also average" in beyond
    assert narration.truncation_sentence(12.66, 12.60, 0.12).endswith("lies 0.060 below E[V*(s₀)], within what "
                                                                       "truncation explains.")
    assert "above E[V*(s₀)]" in narration.truncation_sentence(12.5, 12.6, 0.12)


def test_the_stricter_share_sentence_reads_the_interval_against_the_target_share():
    from pendulum_dqn.analysis import phase2_plan

    target = phase2_plan.TARGET_SHARE
    shares = np.array([0.96, 0.955, 0.95])
    assert "an interval that still lies above" in narration.stricter_share_sentence(shares, (target + 0.001, 0.97))
    assert "an interval that lies below" in narration.stricter_share_sentence(shares, (0.90, target - 0.001))
    across = narration.stricter_share_sentence(shares, (target - 0.01, target + 0.01))
    assert "reaches across" in across and f"reach {numbers.percent(shares.mean(), 1)}%" in across


def test_the_double_q_gap_is_read_as_lowered_only_where_its_interval_lies_below_zero():
    with_double, without = np.array([1.0, 1.2]), np.array([1.4, 1.5])
    lowered = narration.double_q_gap_sentence(with_double, without, (-0.6, -0.1))
    assert "by 1.10 on average over 2 runs, without it by 1.45 over 2" in lowered
    assert "The difference, −0.35 [−0.60, −0.10], lies below 0: in these runs double Q lowered" in lowered
    assert "cannot tell" in narration.double_q_gap_sentence(with_double, without, (-0.9, 0.2))
    assert "larger with double Q" in narration.double_q_gap_sentence(without, with_double, (0.1, 0.6))


def test_the_table_ties_sentence_counts_the_states_of_the_mask_it_is_given():
    no_choice = np.array([[True, False], [False, False]])  # (n_thetadot, n_theta)
    sentence = narration.table_ties_sentence(no_choice, "Q-learning")
    assert sentence.startswith("25% of the map's states fall in cells of Q-learning's table whose 31 values are "
                               "all equal")
    assert "the first action, −5.00 N·m, by default" in sentence


def test_lists_and_sides_of_zero_are_worded_once_for_every_sentence():
    assert [narration.listed(items) for items in (["a"], ["a", "b"], ["a", "b", "c"])] == ["a", "a and b",
                                                                                             "a, b and c"]
    assert [narration.side_of_zero(interval) for interval in ((0.1, 2), (-2, -0.1), (-1, 1))] == [1, -1, 0]


def test_a_copy_s_findings_read_its_own_numbers():
    from pendulum_dqn.analysis import narration

    collapsed = {"standard": {"count": 2, "n": 25}, "no-replay": {"count": 10, "n": 25}}
    lasting = np.array([1] * 9 + [0] * 16)  # (25,) phase 2's rule: 9 collapse
    predicted = [{"reading": reading} for reading in ("as predicted", "undecided", "as predicted")]
    text = narration.variant_findings("no-replay", 0.75, (-1.83, (-2.5, -1.1)), collapsed, lasting, predicted,
                                      [30, None, 41])
    assert text.startswith("no-replay's final weights earn 75% of the optimal controller's return on average.")
    assert "differ from standard's by −1.83 [−2.50, −1.10], an interval below 0." in text
    assert "10 of 25 seeds collapse by phase 1's rule and 9 by phase 2's" in text and "(standard: 2" in text
    assert "2 of 3 final policies swing the pendulum up from rest." in text
    assert text.endswith("2 came out as predicted, 0 the opposite way and 1 undecided.")
    alone = narration.variant_findings("standard", 0.89, None, collapsed, lasting[:2], [], [10])
    assert "differ from standard" not in alone and "predictions" not in alone
    unclear = narration.variant_findings("no-replay", 0.75, (-0.2, (-0.9, 0.5)), collapsed, lasting, [], [None])
    assert "an interval containing 0: not told apart from standard by these seeds" in unclear
