"""The ceiling's quadrature and extrapolation against integrals and limits known by hand."""

import math

import numpy as np
import pytest

from pendulum_dqn.baselines.ceiling import expected_start_value, richardson, truncation_bound
from pendulum_dqn.baselines.value_iteration import value_iteration
from pendulum_dqn.env.dynamics import PendulumConfig


def test_quadrature_of_functions_with_known_means():
    """Over θ ~ U[-π, π), θ̇ ~ U[-5, 5]: E[cos θ] = 0, E[θ̇²] = 25/3, E[θ²] = π²/3,
    E[exp(θ̇/5)] = (e - 1/e)/2, E[|θ|] = π/2 (a kink at 0, on a panel edge)."""
    cases = [(lambda s: np.cos(s[:, 0]) + s[:, 1] ** 2, 25 / 3), (lambda s: s[:, 0] ** 2, math.pi ** 2 / 3),
             (lambda s: np.exp(s[:, 1] / 5), (math.e - 1 / math.e) / 2), (lambda s: np.abs(s[:, 0]), math.pi / 2)]
    for value, mean in cases:
        assert expected_start_value(value, panels=8) == pytest.approx(mean, abs=1e-12)


def test_quadrature_follows_the_reset_box():
    wider = PendulumConfig(reset_speed=2.0)
    assert expected_start_value(lambda s: s[:, 1] ** 2, wider, panels=4) == pytest.approx(4 / 3, abs=1e-12)


def test_quadrature_of_a_constant_value_function_is_that_constant():
    solved = value_iteration(n_theta=11, n_thetadot=11, gamma=0.5)
    flat = solved.values * 0 + 3.0
    assert expected_start_value(lambda s: solved.grid.interpolate(flat, s), panels=11) == pytest.approx(3.0, abs=1e-12)


def test_quadrature_agrees_with_monte_carlo_on_a_real_value_function():
    """The slow twin: a 200,000-state Monte Carlo mean of the same interpolated V* (SE ≈ 0.01)."""
    solved = value_iteration(n_theta=21, n_thetadot=21, gamma=0.9)
    rng = np.random.default_rng(0)
    states = np.stack([rng.uniform(-math.pi, math.pi, 200_000), rng.uniform(-5, 5, 200_000)], -1)
    sample = solved.value(states)
    assert expected_start_value(solved.value, panels=21) == pytest.approx(sample.mean(), abs=4 * sample.std() / 447)


def test_richardson_recovers_the_limit_of_a_power_law():
    """v(h) = 10 + 3·h² on h = 1, 1/2, 1/4: order 2, limit 10 exactly."""
    result = richardson([10 + 3 * h ** 2 for h in (1.0, 0.5, 0.25)])
    assert result.order == pytest.approx(2.0) and result.limit == pytest.approx(10.0)
    assert result.error == pytest.approx(3 / 16)


def test_richardson_without_monotone_convergence_keeps_the_finest_value():
    result = richardson([12.0, 12.5, 12.3])
    assert math.isnan(result.order) and result.limit == 12.3 and result.error == pytest.approx(0.2)
    with pytest.raises(ValueError, match="three grids"):
        richardson([1.0, 2.0])


def test_truncation_bound():
    assert truncation_bound(0.95, 100) == pytest.approx(0.95 ** 100 / 0.05)
    assert truncation_bound(0.95, 100) < 0.12
