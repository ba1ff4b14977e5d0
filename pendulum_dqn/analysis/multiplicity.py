"""Holm's step-down procedure: family-wise error control for a family of tests.

Holm (1979): sort the m p-values, p_(1) ≤ ... ≤ p_(m); the i-th is compared with
α/(m − i + 1), and testing stops at the first that fails. The adjusted p-values,
p̃_(i) = max_{j ≤ i} min(1, (m − j + 1)·p_(j)), reject exactly those hypotheses: a test is
decided at family-wise level α when p̃ < α. Every family-wise rate is controlled at α
whatever the dependence between the tests.
"""

from __future__ import annotations

import numpy as np


def holm(p_values) -> np.ndarray:
    """Holm-adjusted p-values (m,) of ``p_values`` (m,), in the input's order."""
    p = np.asarray(p_values, dtype=np.float64)
    if p.ndim != 1 or np.any((p < 0) | (p > 1)) or np.any(np.isnan(p)):
        raise ValueError(f"Holm's procedure takes a 1-D array of p-values in [0, 1], got {p_values!r}")
    m = len(p)
    order = np.argsort(p, kind="stable")
    stepped = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(stepped)
    return adjusted
