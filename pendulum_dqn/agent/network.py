"""R Q-networks 2 → H → H → 31 (tanh, tanh, linear) as stacked weight tensors.

Run r's network is ``{name: params[name][r]}``; a batched matmul applies all R at once.
Weights are stored (in, out), so ``x @ W`` is the layer, the transpose of ``nn.Linear``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

PARAMETER_NAMES = ("w1", "b1", "w2", "b2", "w3", "b3")


def layer_sizes(hidden_size: int, n_actions: int, n_inputs: int = 2) -> list[tuple[int, int]]:
    """(fan_in, fan_out) of the three layers."""
    return [(n_inputs, hidden_size), (hidden_size, hidden_size), (hidden_size, n_actions)]


def initial_parameters(rng: np.random.Generator, *, hidden_size: int, n_actions: int) -> dict[str, np.ndarray]:
    """One network's weights as PyTorch's ``nn.Linear`` draws them, from ``rng``.

    ``nn.Linear`` samples weight and bias from U(-1/√fan_in, 1/√fan_in); drawing them
    from the run's own generator makes them independent of every other run.
    Shapes: w (fan_in, fan_out), b (1, fan_out), float32.
    """
    parameters = {}
    for index, (fan_in, fan_out) in enumerate(layer_sizes(hidden_size, n_actions), start=1):
        bound = 1.0 / math.sqrt(fan_in)
        parameters[f"w{index}"] = rng.uniform(-bound, bound, (fan_in, fan_out)).astype(np.float32)
        parameters[f"b{index}"] = rng.uniform(-bound, bound, (1, fan_out)).astype(np.float32)
    return parameters


def stack_parameters(per_run: Sequence[dict[str, np.ndarray]], device: torch.device) -> dict[str, torch.Tensor]:
    """R networks' parameters as tensors with a leading run axis: w (R, in, out), b (R, 1, out)."""
    return {name: torch.as_tensor(np.stack([p[name] for p in per_run]), device=device)
            for name in PARAMETER_NAMES}


def forward(parameters: dict[str, torch.Tensor], observations: torch.Tensor
            ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """R networks on R batches of states, keeping the activations the backward pass needs.

    Args:
        parameters: stacked weights, w (R, in, out), b (R, 1, out).
        observations: (R, B, 2) float32.
    Returns:
        hidden1 (R, B, H), hidden2 (R, B, H) and Q(s, ·) (R, B, n_actions), float32.
    """
    hidden1 = torch.tanh(torch.baddbmm(parameters["b1"], observations, parameters["w1"]))
    hidden2 = torch.tanh(torch.baddbmm(parameters["b2"], hidden1, parameters["w2"]))
    return hidden1, hidden2, torch.baddbmm(parameters["b3"], hidden2, parameters["w3"])


def q_values(parameters: dict[str, torch.Tensor], observations: torch.Tensor) -> torch.Tensor:
    """Q(s, ·) of R networks on R batches of states: observations (R, B, 2) → (R, B, n_actions)."""
    return forward(parameters, observations)[2]


def single_q_values(parameters: dict[str, np.ndarray | torch.Tensor], observations: torch.Tensor) -> torch.Tensor:
    """Q(s, ·) of one network (unstacked weights) on states (N, 2); returns (N, n_actions)."""
    stacked = {name: torch.as_tensor(value, dtype=torch.float32)[None] for name, value in parameters.items()}
    return q_values(stacked, observations[None].to(torch.float32))[0]
