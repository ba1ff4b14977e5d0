"""AdamW over the stacked parameters of R runs, one fused kernel per tensor.

AdamW is elementwise, so stacking the runs changes nothing: each run's weights see the
same update as they would alone. This calls the kernel ``torch.optim.AdamW(fused=True)``
calls, without the optimizer's per-step bookkeeping (benchmarks/bench_components.py times
both); tests/test_optimizer.py checks it against ``torch.optim.AdamW`` bit for bit. torch is
pinned (environment.lock), so the private kernel's signature is that of the version tested.
"""

from __future__ import annotations

import torch

BETAS = (0.9, 0.999)
EPS = 1e-8
"""torch.optim.AdamW's defaults, which the study uses; the native kernel takes the same."""


class StackedAdamW:
    def __init__(self, parameters: list[torch.Tensor], *, lr: float, weight_decay: float,
                 betas: tuple[float, float] = BETAS, eps: float = EPS):
        self.parameters = parameters
        self.lr, self.weight_decay, self.betas, self.eps = lr, weight_decay, betas, eps
        self.exp_avgs = [torch.zeros_like(p) for p in parameters]
        self.exp_avg_squares = [torch.zeros_like(p) for p in parameters]
        # as torch.optim keeps them: float32 scalars on the parameters' device
        self.steps = [torch.zeros((), dtype=torch.float32, device=p.device) for p in parameters]

    @torch.no_grad()
    def step(self, gradients: list[torch.Tensor]) -> None:
        """Update the parameters in place from ``gradients`` (same order and shapes)."""
        torch._foreach_add_(self.steps, 1)
        torch._fused_adamw_(self.parameters, gradients, self.exp_avgs, self.exp_avg_squares, [], self.steps,
                            amsgrad=False, lr=self.lr, beta1=self.betas[0], beta2=self.betas[1],
                            weight_decay=self.weight_decay, eps=self.eps, maximize=False, grad_scale=None,
                            found_inf=None)
