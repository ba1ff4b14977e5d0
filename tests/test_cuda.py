"""The --device cuda path, where a GPU exists (skipped otherwise)."""

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.env.batched_env import BatchedPendulum
from pendulum_dqn.env.dynamics import make_rng
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device on this machine")


def test_simulator_on_cuda_matches_cpu():
    actions = torch.randint(0, 31, (100, 8), generator=torch.Generator().manual_seed(0))
    on_cpu = BatchedPendulum(rngs=[make_rng(s) for s in range(8)])
    on_gpu = BatchedPendulum(rngs=[make_rng(s) for s in range(8)], device="cuda")
    on_cpu.reset(), on_gpu.reset()
    for t in range(100):
        cpu_states, cpu_rewards, _ = on_cpu.step(actions[t])
        gpu_states, gpu_rewards, _ = on_gpu.step(actions[t].cuda())
        torch.testing.assert_close(gpu_states.cpu(), cpu_states, rtol=0, atol=1e-9)


def test_training_on_cuda_agrees_with_cpu_at_the_start():
    """Same seeds on both devices: the first updates' losses agree to float32 matmul rounding."""
    config = DQNConfig(episodes=2, eval_every_episodes=2, n_eval_states=10)
    specs = [RunSpec("standard", seed, config) for seed in range(4)]
    on_cpu = train(specs)
    on_gpu = train([RunSpec(s.group, s.seed, DQNConfig(**{**config.to_dict(), "device": "cuda"})) for s in specs])
    for a, b in zip(on_cpu, on_gpu):
        np.testing.assert_array_equal(a.train_return[0], b.train_return[0])  # before learning starts
        np.testing.assert_allclose(a.loss[1:], b.loss[1:], rtol=1e-3)
