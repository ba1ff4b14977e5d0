"""The torch engine's own pieces; its update is ``training.update``'s, by autograd.

- ``optimizer``: AdamW over the stacked parameters of R runs, one fused kernel per tensor
- ``allocator``: keep freed memory in the process rather than return it to the OS on every free
"""
