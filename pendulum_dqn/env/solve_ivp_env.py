"""The course's own numerics: each control period integrated by ``solve_ivp``.

Slow (about a millisecond a step) and only as accurate as RK45's default tolerances
(~5e-5 per step), it is the twin the fast integrator is tested against, and the choice
for users who want the original behaviour (``integrator="solve_ivp"``).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .dynamics import PendulumConfig, angular_acceleration


def solve_ivp_step(theta: float, thetadot: float, torque: float, config: PendulumConfig,
                   **solver_options) -> tuple[float, float]:
    """(θ, θ̇) after one period dt under constant torque; θ not wrapped.

    ``solver_options`` go to ``solve_ivp`` (method, rtol, atol); none gives the
    course's RK45 at default tolerances.
    """
    def vector_field(_t, y):
        return [y[1], angular_acceleration(y[0], y[1], torque, config)]

    solution = solve_ivp(vector_field, (0.0, config.dt), [theta, thetadot], **solver_options)
    if not solution.success:
        raise RuntimeError(f"solve_ivp failed: {solution.message}")
    end = solution.y[:, -1]
    return float(end[0]), float(end[1])


def exact_step(theta: float, thetadot: float, torque: float, config: PendulumConfig) -> np.ndarray:
    """The ODE's solution to near machine precision (DOP853, rtol = atol = 1e-12); shape (2,)."""
    return np.array(solve_ivp_step(theta, thetadot, torque, config,
                                   method="DOP853", rtol=1e-12, atol=1e-12))


def integrator_errors(n_states: int = 200, seed: int = 0, config: PendulumConfig = PendulumConfig()) -> dict:
    """Largest one-step error against the exact solution, over random states with |θ̇| <= 15
    and random actions, of the batched RK4 and of the course's RK45 at default tolerances."""
    from .dynamics import rk4_step, torque_of_action

    rng = np.random.default_rng(seed)
    theta = rng.uniform(-np.pi, np.pi, n_states)
    thetadot = rng.uniform(-15.0, 15.0, n_states)
    torques = torque_of_action(rng.integers(0, config.n_actions, n_states), config)
    exact = np.array([exact_step(t, w, u, config) for t, w, u in zip(theta, thetadot, torques)])
    course = np.array([solve_ivp_step(t, w, u, config) for t, w, u in zip(theta, thetadot, torques)])
    fast = np.stack(rk4_step(theta, thetadot, torques, config), axis=-1)
    return {"states": n_states, "rk4_max_error": float(np.abs(fast - exact).max()),
            "solve_ivp_rk45_max_error": float(np.abs(course - exact).max()),
            "rk4_substeps": config.integrator_substeps}
