"""The collapse definition and its timing on synthetic curves, and Wilson's interval."""

import numpy as np
import pytest

from pendulum_dqn.analysis.collapse import collapse_index, collapse_summary, collapsed, wilson_interval


def test_collapse_is_a_final_score_more_than_delta_below_the_checkpoint():
    final = np.array([11.0, 10.1, 9.9, 3.0, 12.0])
    checkpoint = np.array([11.5, 11.0, 11.0, 11.0, 11.0])
    np.testing.assert_array_equal(collapsed(final, checkpoint, 1.0), [False, False, True, True, False])
    with pytest.raises(ValueError, match="pair run by run"):
        collapsed(final, checkpoint[:3], 1.0)


def test_collapse_time_on_synthetic_curves():
    learns_and_keeps = np.array([0.0, 5.0, 10.0, 11.0, 10.5, 10.8])
    assert collapse_index(learns_and_keeps, 1.0) is None  # the last evaluation is within Δ of the best
    falls_for_good = np.array([0.0, 5.0, 11.0, 10.5, 8.0, 4.0, 3.0])
    assert collapse_index(falls_for_good, 1.0) == 4  # 10.5 is the last within 1 of 11
    dips_and_recovers_then_falls = np.array([0.0, 11.0, 6.0, 10.2, 5.0, 5.0])
    assert collapse_index(dips_and_recovers_then_falls, 1.0) == 4  # the dip at 2 came back: not the collapse
    falls_at_the_very_end = np.array([0.0, 11.0, 11.0, 2.0])
    assert collapse_index(falls_at_the_very_end, 1.0) == 3


def test_collapse_summary_of_a_group():
    episodes = np.array([10, 20, 30, 40])
    curves = np.array([[0.0, 10.0, 10.0, 10.0], [0.0, 11.0, 4.0, 3.0], [0.0, 11.0, 10.8, 10.9]])
    final, checkpoint = np.array([10.0, 3.0, 6.0]), np.array([10.2, 11.0, 11.0])
    entry = collapse_summary(final, checkpoint, curves, episodes, 1.0)
    assert entry["collapsed"] == [False, True, True] and entry["count"] == 2 and entry["n"] == 3
    assert entry["rate"] == pytest.approx(2 / 3)
    # run 1 left its best after episode 20; run 2's test score fell, its validation curve did not
    assert entry["episodes"] == [30, None]
    assert entry["ci95"] == pytest.approx(list(wilson_interval(2, 3)))


def test_wilson_interval_by_hand():
    """2 of 10, z = 1.96: centre (0.2 + 0.19208)/1.38416 = 0.28333, half-width
    (1.96/1.38416)·√(0.016 + 0.009604) = 0.22658, so 0.0567 to 0.5099."""
    low, high = wilson_interval(2, 10)
    assert (low, high) == pytest.approx((0.0567, 0.5098), abs=1e-4)
    assert wilson_interval(0, 25)[0] == 0.0 and 0 < wilson_interval(0, 25)[1] < 0.15
    with pytest.raises(ValueError, match="at least one trial"):
        wilson_interval(0, 0)


def test_the_late_collapses_are_counted_over_the_groups_shown_only():
    from pendulum_dqn.analysis.narration import late_collapse_sentence

    collapse = {"standard": {"episodes": [1000, 860]}, "no-target": {"episodes": [990, None]},
                "gap": {"episodes": [990, 980]}}
    text = late_collapse_sentence(collapse, 1000, ["standard", "no-target"])
    assert text.startswith("2 of these 3 dated collapses fall in the last 5% of training (episode 950 or later)")
