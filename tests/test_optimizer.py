"""The stacked fused AdamW against torch.optim.AdamW: the same numbers, bit for bit."""

import torch

from pendulum_dqn.training.torch_engine.optimizer import StackedAdamW


def test_matches_torch_adamw_bitwise():
    generator = torch.Generator().manual_seed(0)
    shapes = [(3, 2, 8), (3, 1, 8), (3, 8, 5)]
    ours = [torch.randn(s, generator=generator) for s in shapes]
    theirs = [p.clone() for p in ours]
    optimizer = StackedAdamW(ours, lr=1e-3, weight_decay=0.01)
    reference = torch.optim.AdamW(theirs, lr=1e-3, weight_decay=0.01)
    for _ in range(25):
        gradients = [torch.randn(s, generator=generator) for s in shapes]
        optimizer.step(gradients)
        for p, g in zip(theirs, gradients):
            p.grad = g.clone()
        reference.step()
    for a, b in zip(ours, theirs):
        assert torch.equal(a, b)
