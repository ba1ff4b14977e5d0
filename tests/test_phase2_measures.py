"""Phase 2's two new measures against their plain definitions."""

import numpy as np
import pytest

from pendulum_dqn.analysis.phase2_measures import fluctuation, persistent_collapse, running_median


def plain_running_median(curve, window):
    """Each point's median over the window centred on it, the ends padded with their nearest value."""
    half = window // 2
    padded = np.concatenate([np.full(half, curve[0]), curve, np.full(half, curve[-1])])
    return np.array([np.median(padded[i:i + window]) for i in range(len(curve))])


def test_the_running_median_is_the_plain_one():
    curves = np.random.default_rng(3).normal(size=(4, 37)).cumsum(1)
    expected = np.stack([plain_running_median(curve, 5) for curve in curves])
    assert np.array_equal(running_median(curves, 5), expected)
    with pytest.raises(ValueError, match="odd"):
        running_median(curves, 4)


def test_learning_is_not_fluctuation_and_a_dip_is():
    rise = np.concatenate([np.linspace(-20.0, 11.0, 20), np.full(80, 11.0)])[None]  # a steep, monotone rise
    assert fluctuation(rise, 5, 0.5)[0] == 0.0
    dipped = rise.copy()
    dipped[0, 30] = 8.0  # one evaluation 3 below its neighbours, in the first half
    assert fluctuation(dipped, 5, 0.5)[0] == pytest.approx(3.0 / 50)
    late = rise.copy()
    late[0, 80] = 8.0  # in the second half: not counted
    assert fluctuation(late, 5, 0.5)[0] == 0.0


def plain_persistent_collapse(curve, last, margin):
    """The last stretch's mean against the best mean of any stretch of ``last`` evaluations, by loops."""
    means = [np.mean(curve[start:start + last]) for start in range(len(curve) - last + 1)]
    return means[-1] < max(means) - margin


def test_a_last_dip_is_no_persistent_collapse_and_a_lasting_fall_is():
    curve = np.full((1, 100), 11.0)
    last_dip = curve.copy()
    last_dip[0, -1] = 5.0  # 6 below for one evaluation of ten: the mean falls 0.6
    assert not persistent_collapse(last_dip, 10, 1.0)[0]
    fell = curve.copy()
    fell[0, -10:] = 9.5  # 1.5 below for the whole last tenth
    assert persistent_collapse(fell, 10, 1.0)[0]
    assert not persistent_collapse(curve, 10, 1.0)[0]
    lucky = curve.copy()
    lucky[0, 40] = 14.0  # one evaluation 3 above the rest is no level that was lost
    assert not persistent_collapse(lucky, 10, 1.0)[0]
    assert not persistent_collapse(fell[:, -5:], 10, 1.0)[0]  # five evaluations: one stretch, no collapse
    with pytest.raises(ValueError, match="last ≥ 1"):
        persistent_collapse(curve, 0, 1.0)


def test_persistent_collapse_is_the_plain_one():
    curves = np.random.default_rng(7).normal(0.0, 1.0, (200, 40)).cumsum(1)
    expected = [plain_persistent_collapse(curve, 10, 1.0) for curve in curves]
    assert persistent_collapse(curves, 10, 1.0).tolist() == expected and 0 < sum(expected) < 200
