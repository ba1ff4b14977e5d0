"""The hand-written TD gradient against autograd on the same loss."""

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.network import initial_parameters, stack_parameters
from pendulum_dqn.training.torch_engine.gradients import td_loss_and_gradients
from pendulum_dqn.training.trainer import td_loss


@pytest.mark.parametrize("n_runs, batch_size", [(1, 1), (3, 16), (5, 128)])
def test_hand_written_gradient_matches_autograd(n_runs, batch_size):
    rng = np.random.default_rng(n_runs)
    device = torch.device("cpu")
    online = stack_parameters([initial_parameters(rng, hidden_size=64, n_actions=31) for _ in range(n_runs)], device)
    target = stack_parameters([initial_parameters(rng, hidden_size=64, n_actions=31) for _ in range(n_runs)], device)
    batch = (torch.tensor(rng.uniform(-3, 3, (n_runs, batch_size, 2)), dtype=torch.float32),
             torch.tensor(rng.integers(0, 31, (n_runs, batch_size))),
             torch.tensor(rng.choice([0.0, 1.0, -100.0], (n_runs, batch_size)), dtype=torch.float32),
             torch.tensor(rng.uniform(-3, 3, (n_runs, batch_size, 2)), dtype=torch.float32))
    losses, gradients = td_loss_and_gradients(online, target, batch, 0.95)

    leaves = {name: value.clone().requires_grad_(True) for name, value in online.items()}
    reference = td_loss(leaves, target, batch, 0.95)
    reference.sum().backward()
    torch.testing.assert_close(losses, reference.detach(), rtol=1e-6, atol=1e-6)
    for name, leaf in leaves.items():
        # float32 sums in another order: agreement to ~1e-6 relative of the gradient's scale
        torch.testing.assert_close(gradients[name], leaf.grad, rtol=1e-5, atol=1e-5 * leaf.grad.abs().max().item())
