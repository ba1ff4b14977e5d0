"""Two per-run measures that phase 1 lacked: fluctuation that does not count learning, and
collapse that must persist.

Both read a run's validation curve (its greedy policy's mean discounted return on the
validation states, at each evaluation). This file is part of phase 2's plan: its digest covers
it (``analysis.phase2_plan.PLAN_SOURCES``), and the plan fixes the parameters. Phase 1's runs,
the plan's pilot, are measured by the same code.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def running_median(curves: np.ndarray, window: int) -> np.ndarray:
    """Each curve's centred running median over ``window`` (odd) evaluations, the ends padded
    with their nearest value; curves (S, V) → (S, V).

    A monotone curve is its own running median (each window's middle value is its median), so
    a rise, however steep, leaves no residual; an evaluation that dips below both neighbours
    leaves its whole dip.
    """
    curves = np.asarray(curves, dtype=np.float64)
    if curves.ndim != 2:
        raise ValueError(f"curves must have shape (S, V), got {curves.shape}")
    if window < 3 or window % 2 == 0:
        raise ValueError(f"the running median's window must be odd and at least 3, got {window}")
    return ndimage.median_filter(curves, size=(1, window), mode="nearest")


def fluctuation(curves: np.ndarray, window: int, share: float) -> np.ndarray:
    """Per run, the mean absolute residual of its validation curve about its running median
    over ``window`` evaluations, averaged over the first ``share`` of its evaluations (the
    median is taken over the whole curve, so the last ones averaged have both neighbours);
    curves (S, V) → (S,), in the units of the curve (discounted return).

    Learning, a rise of the curve, counts for nothing here; phase 1's instability (the mean
    |change| between successive evaluations, ``analysis.claims.instability``) counted it in full.
    """
    curves = np.asarray(curves, dtype=np.float64)
    if not 0 < share <= 1:
        raise ValueError(f"share must lie in (0, 1], got {share}")
    count = max(1, int(curves.shape[1] * share))
    residuals = np.abs(curves - running_median(curves, window))
    return residuals[:, :count].mean(1)


def persistent_collapse(curves: np.ndarray, last: int, margin: float) -> np.ndarray:
    """Which runs ended below their best for good: the mean of a run's last ``last`` evaluations lies
    more than ``margin`` below the highest mean of any ``last`` successive evaluations of its
    training (a run of fewer evaluations, a smoke build's, compares its mean with itself and never
    collapses); curves (S, V) → bool (S,).

    Phase 1's rule (``analysis.collapse.collapsed``) compared the final weights alone with the
    checkpoint, so a dip at the last evaluation counted as a collapse; a mean on both sides asks
    that the fall last, and does not set the last stretch against one lucky evaluation.
    """
    curves = np.asarray(curves, dtype=np.float64)
    if curves.ndim != 2 or curves.shape[1] < 1 or last < 1:
        raise ValueError(f"need curves (S, V ≥ 1) and last ≥ 1, got shape {curves.shape} and last = {last}")
    windows = np.lib.stride_tricks.sliding_window_view(curves, min(last, curves.shape[1]), axis=1).mean(-1)
    return windows[:, -1] < windows.max(1) - margin
