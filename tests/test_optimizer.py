"""The stacked fused AdamW against torch.optim.AdamW, and without decay against torch.optim.Adam: bit for bit."""

import pytest
import torch

from pendulum_dqn.training.torch_engine.optimizer import StackedAdamW


@pytest.mark.parametrize("reference_class, weight_decay", [(torch.optim.AdamW, 0.01), (torch.optim.Adam, 0.0)])
def test_matches_torch_bitwise(reference_class, weight_decay):
    """AdamW with its decay; Adam (the config's optimizer='adam') as AdamW with none."""
    generator = torch.Generator().manual_seed(0)
    shapes = [(3, 2, 8), (3, 1, 8), (3, 8, 5)]
    ours = [torch.randn(s, generator=generator) for s in shapes]
    theirs = [p.clone() for p in ours]
    optimizer = StackedAdamW(ours, lr=1e-3, weight_decay=weight_decay)
    reference = reference_class(theirs, lr=1e-3, **({"weight_decay": weight_decay} if weight_decay else {}))
    for _ in range(25):
        gradients = [torch.randn(s, generator=generator) for s in shapes]
        optimizer.step(gradients)
        for p, g in zip(theirs, gradients):
            p.grad = g.clone()
        reference.step()
    for a, b in zip(ours, theirs):
        assert torch.equal(a, b)
