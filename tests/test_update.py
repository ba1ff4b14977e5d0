"""The update's pieces against torch's own: double-Q targets by hand, the per-run clip against
clip_grad_norm_, and autograd on the stacked loss against each run alone."""

import numpy as np
import pytest
import torch

from pendulum_dqn.agent.losses import LOSSES, huber, mse, register_loss
from pendulum_dqn.agent.network import initial_parameters, q_values, stack_parameters
from pendulum_dqn.training.update import clip_by_global_norm, next_state_values, td_loss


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


def gradients_of(online, target, batch, **options):
    leaves = {name: value.clone().requires_grad_(True) for name, value in online.items()}
    losses = td_loss(leaves, target, batch, 0.95, **options)
    return losses, list(torch.autograd.grad(losses.sum(), list(leaves.values())))


@pytest.mark.parametrize("loss, double_q", [("mse", False), ("huber", False), ("mse", True), ("huber", True)])
def test_the_stacked_gradient_is_each_runs_own(loss, double_q):
    """Runs never mix: the gradient of the summed losses, run r's slice, equals run r's alone."""
    online, target, batch = random_problem(3, 16)
    _, stacked = gradients_of(online, target, batch, loss=loss, double_q=double_q)
    for r in range(3):
        alone = ({k: v[r:r + 1] for k, v in online.items()}, {k: v[r:r + 1] for k, v in target.items()},
                 tuple(b[r:r + 1] for b in batch))
        _, single = gradients_of(*alone, loss=loss, double_q=double_q)
        for big, small in zip(stacked, single):
            torch.testing.assert_close(big[r:r + 1], small, rtol=1e-5, atol=1e-7)


def test_losses_are_the_textbook_functions():
    errors = torch.tensor([-3.0, -0.5, 0.0, 0.25, 2.0])
    torch.testing.assert_close(mse(errors), torch.nn.functional.mse_loss(errors, torch.zeros(5), reduction="none"))
    torch.testing.assert_close(huber(errors), torch.tensor([2.5, 0.125, 0.0, 0.03125, 1.5]))
    assert set(LOSSES) >= {"mse", "huber"}
    with pytest.raises(ValueError, match="already registered"):
        register_loss("mse")(lambda errors: errors.abs())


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
    _, gradients = gradients_of(online, target, batch)
    expected = []
    for r in range(3):
        alone = [torch.nn.Parameter(value[r].clone()) for value in online.values()]
        for parameter, gradient in zip(alone, gradients):
            parameter.grad = gradient[r].clone()
        torch.nn.utils.clip_grad_norm_(alone, max_norm)
        expected.append([parameter.grad for parameter in alone])
    clip_by_global_norm(gradients, max_norm)
    for r in range(3):
        for gradient, reference in zip(gradients, expected[r]):
            torch.testing.assert_close(gradient[r], reference, rtol=1e-6, atol=0)
