"""The ceiling: the expected optimal value over the reset distribution, and how converged it is.

E[V*(s₀)] with s₀ = (θ, θ̇) ~ U[-π, π) × U[-reset_speed, reset_speed] is an integral,
not a sample: it is computed by composite Gauss-Legendre quadrature of the value function
over the reset box, each panel a fraction of a grid cell so that the kinks of the
bilinear interpolant cost less than the grid itself. Value iteration on successively
finer grids converges towards V*; a Richardson extrapolation of the three finest gives
the limit and the finest grid's distance from it.

V* is the infinite-horizon value, while an episode is 100 steps: the 100-step optimum is
E[V*(s₀)] - γ¹⁰⁰·E[V*(s₁₀₀)], smaller by at most γ¹⁰⁰/(1 - γ) (0.118 at γ = 0.95, a
pendulum held upright from step 100 on) — see :func:`truncation_bound`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from ..env.dynamics import PendulumConfig

GAUSS_POINTS = 4
"""Gauss-Legendre nodes per panel and axis."""


def expected_start_value(value: Callable[[np.ndarray], np.ndarray], pendulum: PendulumConfig = PendulumConfig(),
                         *, panels: int = 256) -> float:
    """E[value(s₀)] over the reset distribution, by a tensor product of composite Gauss-Legendre rules.

    ``value`` maps states (N, 2) to (N,); ``panels`` per axis, each with
    :data:`GAUSS_POINTS` nodes (exact for polynomials of degree 7 on each panel).
    """
    if panels < 1:
        raise ValueError(f"panels must be >= 1, got {panels}")
    nodes, weights = np.polynomial.legendre.leggauss(GAUSS_POINTS)

    def composite(low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
        edges = np.linspace(low, high, panels + 1)
        half = np.diff(edges)[:, None] / 2
        points = (edges[:-1, None] + half) + half * nodes[None, :]
        return points.ravel(), (half * weights[None, :]).ravel() / (high - low)  # weights of a mean

    theta, theta_weights = composite(-math.pi, math.pi)
    thetadot, thetadot_weights = composite(-pendulum.reset_speed, pendulum.reset_speed)
    states = np.stack(np.meshgrid(theta, thetadot, indexing="ij"), axis=-1).reshape(-1, 2)
    values = np.asarray(value(states), dtype=np.float64).reshape(len(theta), len(thetadot))
    return float(theta_weights @ values @ thetadot_weights)


@dataclasses.dataclass(frozen=True)
class Extrapolation:
    """The limit of a sequence of grid values, each grid twice as fine as the last."""

    limit: float
    """Richardson's estimate of the value on an infinitely fine grid."""
    order: float
    """Observed convergence order p (error ∝ hᵖ); NaN where the sequence does not converge monotonically."""
    error: float
    """|limit - finest|: how far the finest grid is from the limit."""


def richardson(values: list[float]) -> Extrapolation:
    """Extrapolate the last three of ``values`` (grids refined by a factor 2 each time).

    With d₁ = v₂ - v₁ and d₂ = v₃ - v₂ of one sign and shrinking, p = log₂(d₁/d₂) and the
    limit is v₃ + d₂/(2ᵖ - 1). Otherwise no order can be read off, the finest value stands,
    and its error is taken as |d₂|, the last change.
    """
    if len(values) < 3:
        raise ValueError(f"Richardson extrapolation needs three grids, got {len(values)}")
    v1, v2, v3 = values[-3:]
    d1, d2 = v2 - v1, v3 - v2
    if d1 * d2 > 0 and abs(d2) < abs(d1):
        order = math.log2(d1 / d2)
        limit = v3 + d2 / (2.0 ** order - 1.0)
        return Extrapolation(limit=limit, order=order, error=abs(limit - v3))
    return Extrapolation(limit=v3, order=float("nan"), error=abs(d2))


def truncation_bound(gamma: float, horizon: int, max_reward: float = 1.0) -> float:
    """The most that the infinite-horizon value can exceed a ``horizon``-step return: γᴴ·r_max/(1 - γ)."""
    return gamma ** horizon * max_reward / (1.0 - gamma)
