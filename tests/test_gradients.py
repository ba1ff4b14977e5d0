"""The hand-written TD gradient against autograd on the same loss, and the per-run gradient clip."""

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.network import initial_parameters, q_values, stack_parameters
from pendulum_dqn.training.torch_engine.gradients import clip_by_global_norm, next_state_values, td_loss_and_gradients
from pendulum_dqn.training.trainer import td_loss


def random_problem(n_runs, batch_size):
    rng = np.random.default_rng(n_runs)
    device = torch.device("cpu")
    online = stack_parameters([initial_parameters(rng, hidden_size=64, n_actions=31) for _ in range(n_runs)], device)
    target = stack_parameters([initial_parameters(rng, hidden_size=64, n_actions=31) for _ in range(n_runs)], device)
    batch = (torch.tensor(rng.uniform(-3, 3, (n_runs, batch_size, 2)), dtype=torch.float32),
             torch.tensor(rng.integers(0, 31, (n_runs, batch_size))),
             torch.tensor(rng.choice([0.0, 1.0, -100.0], (n_runs, batch_size)), dtype=torch.float32),
             torch.tensor(rng.uniform(-3, 3, (n_runs, batch_size, 2)), dtype=torch.float32))
    return online, target, batch


@pytest.mark.parametrize("loss, double_q", [("mse", False), ("huber", False), ("mse", True), ("huber", True)])
@pytest.mark.parametrize("n_runs, batch_size", [(1, 1), (3, 16), (5, 128)])
def test_hand_written_gradient_matches_autograd(n_runs, batch_size, loss, double_q):
    online, target, batch = random_problem(n_runs, batch_size)
    losses, gradients = td_loss_and_gradients(online, target, batch, 0.95, loss=loss, double_q=double_q)

    leaves = {name: value.clone().requires_grad_(True) for name, value in online.items()}
    reference = td_loss(leaves, target, batch, 0.95, loss=loss, double_q=double_q)
    reference.sum().backward()
    torch.testing.assert_close(losses, reference.detach(), rtol=1e-6, atol=1e-6)
    for name, leaf in leaves.items():
        # float32 sums in another order: agreement to ~1e-6 relative of the gradient's scale
        torch.testing.assert_close(gradients[name], leaf.grad, rtol=1e-5, atol=1e-5 * leaf.grad.abs().max().item())


def test_double_q_values_the_online_argmax_with_the_target():
    """By hand for one transition: the target network's value at the online network's choice."""
    online, target, batch = random_problem(1, 1)
    next_observation = batch[3]
    chosen = q_values(online, next_observation).argmax(-1)
    target_q = q_values(target, next_observation)[0, 0]
    assert not torch.equal(target_q.argmax(), chosen[0, 0])  # the two rules disagree on this draw
    torch.testing.assert_close(next_state_values(online, target, next_observation, True)[0, 0],
                               target_q[chosen[0, 0]])
    torch.testing.assert_close(next_state_values(online, target, next_observation, False)[0, 0], target_q.max())


@pytest.mark.parametrize("max_norm", [1e-3, 1.0, 1e6])
def test_clip_by_global_norm_matches_clip_grad_norm_per_run(max_norm):
    """Each of 3 stacked runs clipped as torch.nn.utils.clip_grad_norm_ clips it alone."""
    online, target, batch = random_problem(3, 16)
    _, gradients = td_loss_and_gradients(online, target, batch, 0.95)
    expected = []
    for r in range(3):
        alone = [torch.nn.Parameter(value[r].clone()) for value in online.values()]
        for parameter, name in zip(alone, online):
            parameter.grad = gradients[name][r].clone()
        torch.nn.utils.clip_grad_norm_(alone, max_norm)
        expected.append([parameter.grad for parameter in alone])
    clip_by_global_norm(gradients, max_norm)
    for r in range(3):
        for name, reference in zip(online, expected[r]):
            torch.testing.assert_close(gradients[name][r], reference, rtol=1e-6, atol=0)
