"""The TD loss and its gradient for R stacked networks, written out by hand (the torch engine's).

Autograd records and replays a graph on every update; written out, the backward pass of
a two-layer tanh MLP is five matrix products and two elementwise factors, with no graph
and no leaf tensors. Measured once here (R = 40, one thread): 6.2 ms for this gradient
against 6.9 ms for autograd's plus the optimizer, a modest gain; most of the time is the
matrix products themselves. The tests check
it against autograd on :func:`pendulum_dqn.training.trainer.td_loss` (tests/test_gradients.py).
"""

from __future__ import annotations

import torch

from ...agent.network import PARAMETER_NAMES, forward, q_values


def td_loss_and_gradients(online: dict[str, torch.Tensor], target: dict[str, torch.Tensor],
                          batch: tuple[torch.Tensor, ...], gamma: float, *, loss: str = "mse",
                          double_q: bool = False) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Per-run TD loss (R,) and its gradient with respect to ``online``.

    Args:
        online, target: stacked weights, w (R, in, out), b (R, 1, out).
        batch: observations (R, B, 2), actions (R, B) int64, rewards (R, B), next (R, B, 2).
        loss: 'mse' (the mean squared TD error) or 'huber' (δ = 1, torch's smooth_l1_loss).
        double_q: value the online network's argmax at s' with the target network.
    Returns:
        losses (R,), and gradients shaped like ``online``. Each run's gradient is that of
        its own loss only: the runs never mix.
    """
    observations, actions, rewards, next_observations = batch
    batch_size = observations.shape[1]
    with torch.no_grad():
        next_values = next_state_values(online, target, next_observations, double_q)  # (R, B)
        targets = torch.addcmul(rewards, next_values, next_values.new_tensor(gamma))  # r + γ Q'
        hidden1, hidden2, q = forward(online, observations)  # (R, B, H), (R, B, H), (R, B, A)
        index = actions[..., None]
        errors = q.gather(-1, index)[..., 0] - targets  # (R, B)
        if loss == "huber":
            small = errors.abs() < 1.0
            losses = torch.where(small, 0.5 * errors.square(), errors.abs() - 0.5).mean(-1)
            grad_errors = errors.clamp(-1.0, 1.0) * (1.0 / batch_size)  # dL/dq: e inside δ, sign(e) outside
        else:
            losses = errors.square().mean(-1)
            grad_errors = errors * (2.0 / batch_size)

        # dL/dq is grad_errors at the taken action and zero elsewhere
        grad_q = torch.zeros_like(q).scatter_(-1, index, grad_errors[..., None])
        grad_w3 = torch.bmm(hidden2.transpose(1, 2), grad_q)
        grad_b3 = grad_q.sum(1, keepdim=True)
        # tanh' = 1 - tanh²: grad_z = grad_h - (grad_h·h)·h, two passes over memory instead of three
        grad_h2 = torch.bmm(grad_q, online["w3"].transpose(1, 2))
        grad_z2 = torch.addcmul(grad_h2, grad_h2 * hidden2, hidden2, value=-1.0)
        grad_w2 = torch.bmm(hidden1.transpose(1, 2), grad_z2)
        grad_b2 = grad_z2.sum(1, keepdim=True)
        grad_h1 = torch.bmm(grad_z2, online["w2"].transpose(1, 2))
        grad_z1 = torch.addcmul(grad_h1, grad_h1 * hidden1, hidden1, value=-1.0)
        grad_w1 = torch.bmm(observations.transpose(1, 2), grad_z1)
        grad_b1 = grad_z1.sum(1, keepdim=True)
    gradients = dict(zip(PARAMETER_NAMES, (grad_w1, grad_b1, grad_w2, grad_b2, grad_w3, grad_b3)))
    return losses, gradients


def next_state_values(online: dict[str, torch.Tensor], target: dict[str, torch.Tensor],
                      next_observations: torch.Tensor, double_q: bool) -> torch.Tensor:
    """The bootstrap values (R, B) at s' (R, B, 2): max_a Q_target(s', a), or with ``double_q``
    Q_target(s', argmax_a Q_online(s', a)) (the first of equal maxima, as torch.argmax)."""
    target_q = q_values(target, next_observations)  # (R, B, A)
    if not double_q:
        return target_q.amax(-1)
    chosen = q_values(online, next_observations).argmax(-1, keepdim=True)
    return target_q.gather(-1, chosen)[..., 0]


@torch.no_grad()
def clip_by_global_norm(gradients: dict[str, torch.Tensor], max_norm: float) -> None:
    """Scale each run's gradient (its slice of every stacked tensor, leading axis R) in place to
    an L2 norm of at most ``max_norm``, as torch.nn.utils.clip_grad_norm_ does for one network:
    by max_norm / (norm + 1e-6) where that is below 1."""
    squares = sum(g.square().sum(tuple(range(1, g.dim()))) for g in gradients.values())  # (R,)
    coefficients = (max_norm / (squares.sqrt() + 1e-6)).clamp(max=1.0)
    for g in gradients.values():
        g.mul_(coefficients.view(-1, *([1] * (g.dim() - 1))))
