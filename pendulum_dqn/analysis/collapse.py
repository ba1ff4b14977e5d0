"""Late collapse: a run that found a good policy and lost it by the end of training.

A run *collapses* when its final weights score more than Δ below the checkpoint chosen on
validation, both on the held-out test states (Δ: ``analysis.plan.COLLAPSE_MARGIN``). *When*
it collapsed is read off its validation curve: the first evaluation after the last one that
came within Δ of the run's best validation score, so that from there on the score never
came back. A collapsed run whose last evaluation is still within Δ of its best (its test
score fell, its validation score did not) has no such evaluation: its time is None.
"""

from __future__ import annotations

import numpy as np
from scipy import stats


def collapsed(final: np.ndarray, checkpoint: np.ndarray, margin: float) -> np.ndarray:
    """Which runs collapsed: final (S,) more than ``margin`` below checkpoint (S,); bool (S,)."""
    final, checkpoint = np.asarray(final, dtype=np.float64), np.asarray(checkpoint, dtype=np.float64)
    if final.shape != checkpoint.shape:
        raise ValueError(f"final {final.shape} and checkpoint {checkpoint.shape} scores must pair run by run")
    return final < checkpoint - margin


def collapse_index(curve: np.ndarray, margin: float) -> int | None:
    """The index of the evaluation after which a validation curve (V,) never again comes within
    ``margin`` of its best; None when its last evaluation is within ``margin`` of the best."""
    curve = np.asarray(curve, dtype=np.float64)
    near_best = np.flatnonzero(curve >= curve.max() - margin)
    last = int(near_best[-1])
    return None if last == len(curve) - 1 else last + 1


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson's score interval of a proportion (Wilson 1927): it keeps its coverage near 0 and 1,
    where the Wald interval collapses to a point."""
    if n <= 0:
        raise ValueError(f"a proportion needs at least one trial, got n = {n}")
    if not 0 <= successes <= n:
        raise ValueError(f"successes must lie in [0, n = {n}], got {successes}")
    z = float(stats.norm.ppf((1 + confidence) / 2))
    share = successes / n
    centre = (share + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * np.sqrt(share * (1 - share) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exact at the ends, where rounding would not be
    high = 1.0 if successes == n else min(1.0, centre + half)
    return float(low), float(high)


def collapse_summary(final: np.ndarray, checkpoint: np.ndarray, curves: np.ndarray, episodes: np.ndarray,
                     margin: float) -> dict:
    """The collapse rate of a group of runs with its Wilson interval, and when each collapsed.

    Args:
        final, checkpoint: (S,) test scores of the final weights and of the chosen checkpoint.
        curves: (S, V) validation scores of every evaluation.
        episodes: (V,) the training episode of each evaluation.
        margin: Δ.

    Returns:
        {rate, ci95, n, collapsed (S,) bool, episodes: the collapse episode of each collapsed run
        (None where the validation curve does not show it)}.
    """
    flags = collapsed(final, checkpoint, margin)
    when = []
    for flag, curve in zip(flags, np.asarray(curves)):
        index = collapse_index(curve, margin) if flag else None
        when.append(None if index is None else int(episodes[index]))
    count = int(flags.sum())
    return {"rate": count / len(flags), "ci95": list(wilson_interval(count, len(flags))), "n": len(flags),
            "count": count, "collapsed": [bool(f) for f in flags], "episodes": [w for w, f in zip(when, flags) if f]}
