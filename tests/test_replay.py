"""The batched ring buffer by hand: wrap-around, per-run capacities, sampling."""

import torch

from pendulum_dqn.agent.replay import BatchedReplay


def fill(buffer, steps):
    for step in range(steps):
        # run 0 stores rewards 0, 1, 2, ...; run 1 stores 10, 11, 12, ...
        buffer.add(torch.tensor([[step, -step], [step + 0.5, 0.0]]), torch.tensor([step % 31, 30 - step % 31]),
                   torch.tensor([float(step), 10.0 + step]), torch.tensor([[step + 1.0, 0.0], [step + 1.5, 0.0]]))


def test_ring_wraps_per_run():
    """Capacity 4 and 6; after 6 stores run 0 holds steps 4, 5, 2, 3 (slots 0-3), run 1 all six."""
    buffer = BatchedReplay([4, 6], device=torch.device("cpu"))
    fill(buffer, 6)
    assert buffer.sizes().tolist() == [4, 6]
    observations, actions, rewards, next_observations = buffer.transitions(0)
    assert rewards.tolist() == [4.0, 5.0, 2.0, 3.0]
    assert actions.tolist() == [4, 5, 2, 3] and actions.dtype == torch.int64
    assert observations[:, 1].tolist() == [-4.0, -5.0, -2.0, -3.0]
    assert next_observations[:, 0].tolist() == [5.0, 6.0, 3.0, 4.0]
    assert buffer.transitions(1)[2].tolist() == [10.0, 11.0, 12.0, 13.0, 14.0, 15.0]
    assert buffer.transitions(1)[1].tolist() == [30, 29, 28, 27, 26, 25]


def test_sample_maps_uniforms_to_slots():
    """u in [0, 1) picks slot floor(u · size): with size 4, u = 0, 0.3, 0.5, 0.999… give 0, 1, 2, 3."""
    buffer = BatchedReplay([4, 6], device=torch.device("cpu"))
    fill(buffer, 6)
    uniforms = torch.tensor([[0.0, 0.3, 0.5, 1 - 1e-16], [0.0, 0.2, 0.5, 1 - 1e-16]], dtype=torch.float64)
    observations, actions, rewards, next_observations = buffer.sample(uniforms)
    assert rewards.tolist() == [[4.0, 5.0, 2.0, 3.0], [10.0, 11.0, 13.0, 15.0]]
    assert observations.shape == next_observations.shape == (2, 4, 2) and actions.shape == (2, 4)
    assert actions[1].tolist() == [30, 29, 27, 25]


def test_partially_filled_buffer_samples_only_what_it_holds():
    buffer = BatchedReplay([8, 8], device=torch.device("cpu"))
    fill(buffer, 3)
    rewards = buffer.sample(torch.linspace(0, 0.999, 50, dtype=torch.float64).expand(2, -1))[2]
    assert set(rewards[0].tolist()) == {0.0, 1.0, 2.0}
