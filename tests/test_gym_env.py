"""The Gymnasium contract, and the Gymnasium and batched forms agreeing."""

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import pendulum_dqn
from pendulum_dqn.env.batched_env import BatchedPendulum
from pendulum_dqn.env.dynamics import make_rng
from pendulum_dqn.env.solve_ivp_env import exact_step


def make_env(**kwargs):
    return gym.make(pendulum_dqn.ENV_ID, **kwargs)


def test_registered_and_passes_check_env():
    env = make_env()
    check_env(env.unwrapped)
    check_env(make_env(render_mode="rgb_array").unwrapped)
    assert env.action_space == gym.spaces.Discrete(31)
    assert env.observation_space.shape == (2,)


def test_spec_has_the_time_limit_and_one_wrapper():
    env = make_env()
    assert env.spec.max_episode_steps == 100
    wrappers = []
    while isinstance(env, gym.Wrapper):
        wrappers.append(type(env).__name__)
        env = env.env
    assert wrappers.count("TimeLimit") == 1


def test_rgb_array_frames_show_the_pendulum():
    env = make_env(render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] == 10
    env.reset(options={"state": (0.0, 0.0)})
    upright = env.render()
    env.reset(options={"state": (math.pi - 1e-9, 0.0)})
    hanging = env.render()
    assert upright.shape == hanging.shape == (256, 256, 3) and upright.dtype == np.uint8
    coloured = lambda frame: np.argwhere((frame != 255).any(-1) & (frame != 34).any(-1))  # noqa: E731
    assert coloured(upright)[:, 0].mean() < 128 < coloured(hanging)[:, 0].mean()  # the bob above, then below
    silent = make_env()
    silent.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert silent.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        pendulum_dqn.DiscreteActionPendulumEnv(render_mode="ansi")


def test_common_wrappers_work():
    env = gym.wrappers.RecordEpisodeStatistics(make_env())
    env.reset(seed=1)
    for _ in range(100):
        *_, truncated, info = env.step(15)
    assert truncated and info["episode"]["l"] == 100


def test_truncated_exactly_at_step_100_never_terminated():
    env = make_env()
    env.reset(seed=3)
    outcomes = [env.step(env.action_space.sample())[2:4] for _ in range(100)]
    assert all(terminated is False for terminated, _ in outcomes)
    assert [truncated for _, truncated in outcomes] == [False] * 99 + [True]


def test_reset_from_given_state():
    env = make_env()
    observation, _ = env.reset(options={"state": (0.5, -2.0)})
    np.testing.assert_array_equal(observation, [0.5, -2.0])
    observation, _ = env.reset(options={"state": (3 * math.pi, 0.0)})
    assert observation[0] == pytest.approx(-math.pi)


@pytest.mark.parametrize("state", [(0.0,), (0.0, float("nan")), (0.0, 1e6)])
def test_reset_rejects_bad_state(state):
    with pytest.raises(ValueError, match="state"):
        make_env().reset(options={"state": state})


@pytest.mark.parametrize("action, error", [
    (31, ValueError), (-1, ValueError), (2.5, TypeError), ("3", TypeError), (True, TypeError),
    (np.float64(3.0), TypeError), (None, TypeError)])
def test_invalid_actions_raise_and_leave_state_alone(action, error):
    env = make_env()
    before, _ = env.reset(seed=0)
    with pytest.raises(error, match="action must be an integer in \\[0, 30\\]"):
        env.step(action)
    # the failed step changed nothing: a valid step from here equals one from `before`
    after = env.step(15)[0]
    reference = make_env()
    reference.reset(options={"state": before})
    np.testing.assert_array_equal(after, reference.step(15)[0])


def test_numpy_integer_actions_accepted():
    """A NumPy integer or 0-d array action steps exactly as the same Python int does."""
    env, reference = make_env(), make_env()
    env.reset(seed=0)
    reference.reset(seed=0)
    for action, same in ((np.int64(30), 30), (np.array(0), 0)):
        stepped, expected = env.step(action), reference.step(same)
        np.testing.assert_array_equal(stepped[0], expected[0])
        assert stepped[1:4] == expected[1:4]


def test_same_seed_same_resets_in_both_forms():
    seeds = [0, 1, 2026]
    gym_env = make_env()
    gym_resets = []
    for seed in seeds:
        gym_resets.append([gym_env.reset(seed=seed)[0]] + [gym_env.reset()[0] for _ in range(4)])
    batched = BatchedPendulum(rngs=[make_rng(seed) for seed in seeds])
    batched_resets = [batched.reset().numpy().copy() for _ in range(5)]
    np.testing.assert_array_equal(np.array(gym_resets), np.array(batched_resets).transpose(1, 0, 2))


def test_batched_and_gym_agree_step_for_step():
    """Ten episodes of random actions; both forms use the same RK4 in float64."""
    action_rng = np.random.default_rng(11)
    gym_env = make_env()
    batched = BatchedPendulum(rngs=[make_rng(5)])
    gym_env.reset(seed=5)
    batched.reset()
    for episode in range(10):
        if episode:
            gym_env.reset()
            batched.reset()
        for _ in range(100):
            action = int(action_rng.integers(31))
            observation, reward, _, truncated, _ = gym_env.step(action)
            states, rewards, batched_truncated = batched.step(torch.tensor([action]))
            np.testing.assert_allclose(states[0].numpy(), observation, rtol=0, atol=1e-9)
            assert rewards[0].item() == reward and batched_truncated == truncated


def test_solve_ivp_integrator_option_is_close_to_exact():
    env = make_env(integrator="solve_ivp")
    env.reset(options={"state": (1.0, 2.0)})
    observation = env.step(20)[0]
    exact = exact_step(1.0, 2.0, env.unwrapped.config.max_torque * (20 / 15 - 1), env.unwrapped.config)
    np.testing.assert_allclose(observation, exact, atol=1e-3)


def test_unknown_integrator_refused():
    with pytest.raises(ValueError, match="integrator"):
        make_env(integrator="euler")


def test_make_vec_gives_the_batched_vector_env():
    from pendulum_dqn.env.vector_env import DiscreteActionPendulumVectorEnv

    env = gym.make_vec(pendulum_dqn.ENV_ID, num_envs=4096, vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, DiscreteActionPendulumVectorEnv) and env.num_envs == 4096
    observations, _ = env.reset(seed=0)
    assert observations.shape == (4096, 2) and env.unwrapped.horizon == 100


def test_vector_env_equals_sync_vector_env_step_for_step():
    """Three pendulums over 2.5 episodes of random actions, through the autoreset steps."""
    vector = gym.make_vec(pendulum_dqn.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    sync = gym.make_vec(pendulum_dqn.ENV_ID, num_envs=3, vectorization_mode="sync")
    assert vector.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"]
    np.testing.assert_array_equal(vector.reset(seed=7)[0], sync.reset(seed=7)[0])
    rng = np.random.default_rng(0)
    truncations = 0
    for _ in range(252):
        actions = rng.integers(0, 31, 3)
        got, expected = vector.step(actions), sync.step(actions)
        np.testing.assert_allclose(got[0], expected[0], rtol=0, atol=1e-12)
        for a, b in zip(got[1:4], expected[1:4]):
            np.testing.assert_array_equal(a, b)
        stepped = expected[4].get("_torque", np.zeros(3, dtype=bool))  # absent when every copy autoreset
        np.testing.assert_array_equal(got[4]["_torque"], stepped)
        if stepped.any():
            np.testing.assert_array_equal(got[4]["torque"][stepped], expected[4]["torque"][stepped])
        truncations += int(got[3].sum())
    assert truncations == 6  # each pendulum truncated once per episode, at steps 100 and 201


def test_vector_env_refuses_bad_actions():
    env = gym.make_vec(pendulum_dqn.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([1, 2]))
    env.reset(seed=0)
    for bad in (np.array([1, 31]), np.array([1.0, 2.0]), np.array([1])):
        with pytest.raises(ValueError, match="actions"):
            env.step(bad)
