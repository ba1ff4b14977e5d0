"""The DQN update for R stacked networks: the one readable definition the torch engine runs.

One gradient step of every run at once: the TD target (max, or double Q), the loss (a
registered function of the TD error, ``agent.losses``), its gradient by autograd, the
per-run clip to a global norm, and the optimizer's step. The runs never mix: each run's
loss depends on its own weights only, so the gradient of their sum is each run's own.
The compiled CPU kernel (``native/dqn.c``) implements the same update in C for the losses
and options it declares (``native.contract.KERNEL_FIELDS``); the tests hold both, and the
reference implementation ``agent.reference`` (one run, the course's Algorithm 1), to each other.
"""

from __future__ import annotations

import torch

from ..agent.config import DQNConfig
from ..agent.losses import LOSSES
from ..agent.network import q_values


def next_state_values(online: dict[str, torch.Tensor], target: dict[str, torch.Tensor],
                      next_observations: torch.Tensor, double_q: bool) -> torch.Tensor:
    """The bootstrap values (R, B) at s' (R, B, 2): max_a Q_target(s', a), or with ``double_q``
    Q_target(s', argmax_a Q_online(s', a)) (the first of equal maxima, as torch.argmax)."""
    target_q = q_values(target, next_observations)  # (R, B, A)
    if not double_q:
        return target_q.amax(-1)
    chosen = q_values(online, next_observations).argmax(-1, keepdim=True)
    return target_q.gather(-1, chosen)[..., 0]


def td_loss(online: dict[str, torch.Tensor], target: dict[str, torch.Tensor], batch: tuple[torch.Tensor, ...],
            gamma: float, *, loss: str = "mse", double_q: bool = False) -> torch.Tensor:
    """TD loss per run; (R,), differentiable with respect to ``online`` by autograd.

    y = r + γ·max_a Q_target(s', a) on every transition, the last of an episode
    included: the time limit is a truncation, so there is no (1 - done) factor. With
    ``double_q``, y = r + γ·Q_target(s', argmax_a Q_online(s', a)). The loss is the mean over
    the minibatch of ``LOSSES[loss]`` of the TD errors Q(s, a) − y.

    Args:
        online, target: stacked weights, w (R, in, out), b (R, 1, out).
        batch: observations (R, B, 2), actions (R, B) int64, rewards (R, B), next (R, B, 2).
    """
    observations, actions, rewards, next_observations = batch
    with torch.no_grad():
        targets = rewards + gamma * next_state_values(online, target, next_observations, double_q)  # (R, B)
    predicted = q_values(online, observations).gather(-1, actions[..., None])[..., 0]  # (R, B)
    return LOSSES[loss](predicted - targets).mean(-1)


@torch.no_grad()
def clip_by_global_norm(gradients: list[torch.Tensor], max_norm: float) -> None:
    """Scale each run's gradient (its slice of every stacked tensor, leading axis R) in place to
    an L2 norm of at most ``max_norm``, as torch.nn.utils.clip_grad_norm_ does for one network:
    by max_norm / (norm + 1e-6) where that is below 1."""
    squares = sum(g.square().sum(tuple(range(1, g.dim()))) for g in gradients)  # (R,)
    coefficients = (max_norm / (squares.sqrt() + 1e-6)).clamp(max=1.0)
    for g in gradients:
        g.mul_(coefficients.view(-1, *([1] * (g.dim() - 1))))


def dqn_update(online: dict[str, torch.Tensor], target: dict[str, torch.Tensor], batch: tuple[torch.Tensor, ...],
               config: DQNConfig, optimizer_step) -> torch.Tensor:
    """One gradient step of every run: the loss, its gradient, the clip (``config.max_grad_norm``,
    0 for none) and ``optimizer_step(gradients)`` (in the order of ``online``). Returns the
    losses before the step; (R,). ``online``'s tensors must require grad."""
    with torch.enable_grad():
        losses = td_loss(online, target, batch, config.gamma, loss=config.loss, double_q=config.double_q)
        gradients = list(torch.autograd.grad(losses.sum(), list(online.values())))
    if config.max_grad_norm > 0:
        clip_by_global_norm(gradients, config.max_grad_norm)
    optimizer_step(gradients)
    return losses.detach()
