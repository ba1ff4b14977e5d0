"""The integrator, rewards and resets against the specification and solve_ivp."""

import math

import numpy as np
import pytest
import torch
from scipy import stats

from pendulum_dqn.env.batched_env import BatchedPendulum
from pendulum_dqn.env.dynamics import (
    PendulumConfig,
    make_rng,
    reward_of_state,
    rk4_step,
    sample_initial_states,
    step_states,
    torque_of_action,
    wrap_angle,
)
from pendulum_dqn.env.solve_ivp_env import exact_step, solve_ivp_step

CONFIG = PendulumConfig()


def test_torque_of_action_spans_minus5_to_5():
    actions = np.arange(31)
    torques = torque_of_action(actions, CONFIG)
    assert torques[0] == -5.0 and torques[15] == 0.0 and torques[30] == 5.0
    np.testing.assert_allclose(np.diff(torques), 1.0 / 3.0)


def test_wrap_angle_into_half_open_interval():
    angles = np.array([-math.pi, math.pi, 3 * math.pi, -3.5 * math.pi, 0.25])
    wrapped = wrap_angle(angles)
    np.testing.assert_allclose(wrapped, [-math.pi, -math.pi, -math.pi, 0.5 * math.pi, 0.25])
    assert np.all((wrapped >= -math.pi) & (wrapped < math.pi))


def test_batched_integrator_matches_exact_solution_for_all_actions():
    """2,000 random states with |θ̇| <= 15 times 31 actions: per-step error < 1e-5."""
    rng = np.random.default_rng(20261213)
    n_states = 2000
    theta = rng.uniform(-math.pi, math.pi, n_states)
    thetadot = rng.uniform(-15.0, 15.0, n_states)
    thetadot[:2] = [-15.0, 15.0]  # the edges of the range are the hardest case
    actions = rng.integers(0, 31, n_states)
    actions[:31] = np.arange(31)  # every action at least once ...
    # ... and every action from the fastest state, where the error is largest
    theta = np.concatenate([theta, np.full(31, 2.0)])
    thetadot = np.concatenate([thetadot, np.full(31, 15.0)])
    actions = np.concatenate([actions, np.arange(31)])

    states = torch.tensor(np.stack([theta, thetadot], -1), dtype=torch.float64)
    fast = step_states(states, torch.tensor(actions), CONFIG)[0].numpy()
    torques = torque_of_action(actions, CONFIG)
    exact = np.array([exact_step(t, w, u, CONFIG) for t, w, u in zip(theta, thetadot, torques)])
    exact[:, 0] = wrap_angle(exact[:, 0])
    error = np.abs(fast - exact)
    error[:, 0] = np.minimum(error[:, 0], 2 * math.pi - error[:, 0])  # across the wrap
    assert error.max() < 1e-5, f"largest per-step error {error.max():.2e}"


def test_course_solve_ivp_is_the_coarser_of_the_two():
    """Documents why RK4 is the default: the course's RK45 is off by more per step."""
    state, torque = (2.0, 15.0), 5.0
    exact = exact_step(*state, torque, CONFIG)
    course = np.array(solve_ivp_step(*state, torque, CONFIG))
    fast = np.array(rk4_step(*state, torque, CONFIG))
    assert np.abs(fast - exact).max() < np.abs(course - exact).max()


@pytest.mark.parametrize("thetadot, expected", [
    (15.0, 1.0), (-15.0, 1.0), (15.0 + 1e-9, -100.0), (-15.0 - 1e-9, -100.0), (40.0, -100.0)])
def test_speed_threshold(thetadot, expected):
    assert reward_of_state(0.0, thetadot, CONFIG) == expected


@pytest.mark.parametrize("theta, expected", [
    (0.0, 1.0), (0.1 * math.pi - 1e-9, 1.0), (-0.1 * math.pi + 1e-9, 1.0),
    (0.1 * math.pi, 0.0), (-0.1 * math.pi, 0.0), (0.1 * math.pi + 1e-9, 0.0), (-math.pi, 0.0)])
def test_upright_threshold(theta, expected):
    assert reward_of_state(theta, 3.0, CONFIG) == expected


def test_speed_penalty_wins_over_upright_bonus():
    assert reward_of_state(0.0, 16.0, CONFIG) == -100.0


def test_reward_keeps_torch_dtype():
    reward = reward_of_state(torch.zeros(3, dtype=torch.float64), torch.tensor([0.0, 20.0, -3.0],
                             dtype=torch.float64), CONFIG)
    assert reward.dtype == torch.float64
    assert reward.tolist() == [1.0, -100.0, 1.0]


def test_reset_distribution_is_uniform():
    states = sample_initial_states(make_rng(7), 5000, CONFIG)
    theta_test = stats.kstest(states[:, 0], stats.uniform(loc=-math.pi, scale=2 * math.pi).cdf)
    speed_test = stats.kstest(states[:, 1], stats.uniform(loc=-5.0, scale=10.0).cdf)
    assert theta_test.pvalue > 0.01 and speed_test.pvalue > 0.01
    # and not something else that is also uniform-looking: the ranges are the specified ones
    assert states[:, 0].min() >= -math.pi and states[:, 0].max() < math.pi
    assert np.abs(states[:, 1]).max() <= 5.0 and np.abs(states[:, 1]).max() > 4.99


def test_batched_horizon_and_truncation():
    env = BatchedPendulum(rngs=[make_rng(s) for s in range(3)])
    env.reset()
    flags = [env.step(torch.full((3,), 15))[2] for _ in range(100)]
    assert flags == [False] * 99 + [True]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(torch.full((3,), 15))


@pytest.mark.parametrize("actions", [torch.tensor([31, 0]), torch.tensor([-1, 0]),
                                     torch.tensor([2.5, 0.0]), torch.tensor([1, 2, 3])])
def test_batched_invalid_actions(actions):
    env = BatchedPendulum(rngs=[make_rng(0), make_rng(1)])
    env.reset()
    with pytest.raises(ValueError, match="actions"):
        env.step(actions)


def test_config_validation_names_the_field():
    with pytest.raises(ValueError, match="dt"):
        PendulumConfig(dt=-0.1)
    with pytest.raises(ValueError, match="integrator_substeps"):
        PendulumConfig(integrator_substeps=0)
    with pytest.raises(ValueError, match="mass"):
        PendulumConfig(mass=float("nan"))


def test_discounted_sum_is_a_function_of_its_row_alone():
    """The same episode gives the same bits alone or inside any batch (no BLAS summation order),
    and agrees with the plain loop Σ γ^t r_t."""
    from pendulum_dqn.env.dynamics import discounted_sum

    rng = np.random.default_rng(3)
    batch = rng.choice([-100.0, 0.0, 1.0], size=(7, 40, 100))
    whole = discounted_sum(batch, 0.95)
    assert whole.shape == (7, 40)
    for index in [(0, 0), (3, 17), (6, 39)]:
        row = batch[index]
        assert discounted_sum(row[None], 0.95)[0] == whole[index]
        assert whole[index] == pytest.approx(sum(0.95 ** t * r for t, r in enumerate(row)), rel=1e-12, abs=1e-12)
