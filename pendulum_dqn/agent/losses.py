"""The TD losses: named functions of the TD error, and the one place a new loss is added.

A loss maps the TD errors δ = Q(s, a) − y of a minibatch, (R, B), to a loss per
transition, (R, B); the update (``training.update``) averages it over the minibatch and lets
autograd differentiate it. To add a loss, write the function here (or anywhere that is
imported before the config is made) and register its name::

    @register_loss("cauchy")
    def cauchy(errors):
        return torch.log1p(errors.square())

``DQNConfig(loss="cauchy")`` then trains on the torch engine (``engine="auto"`` picks it, as
the compiled kernel knows only :data:`NATIVE_LOSSES`).
"""

from __future__ import annotations

from collections.abc import Callable

import torch

LossFunction = Callable[[torch.Tensor], torch.Tensor]
LOSSES: dict[str, LossFunction] = {}
"""Registered name → loss per transition of the TD errors."""


def register_loss(name: str) -> Callable[[LossFunction], LossFunction]:
    """Register ``function`` under ``name``; a name is registered once."""
    def register(function: LossFunction) -> LossFunction:
        if name in LOSSES and LOSSES[name] is not function:
            raise ValueError(f"a TD loss named {name!r} is already registered")
        LOSSES[name] = function
        return function
    return register


@register_loss("mse")
def mse(errors: torch.Tensor) -> torch.Tensor:
    """The squared TD error (the course report's loss)."""
    return errors.square()


@register_loss("huber")
def huber(errors: torch.Tensor) -> torch.Tensor:
    """Huber's loss with δ = 1: quadratic below 1, linear above (Mnih et al. 2015, Stable-Baselines3);
    torch's smooth_l1_loss with β = 1."""
    return torch.nn.functional.smooth_l1_loss(errors, torch.zeros_like(errors), reduction="none", beta=1.0)


NATIVE_LOSSES = ("mse", "huber")
"""The losses the compiled CPU kernel has in C (``training.native.contract.KERNEL_FIELDS``)."""
