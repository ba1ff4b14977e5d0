"""The torch engine's own pieces: the hand-written TD-loss gradient (``gradients``), the
fused stacked AdamW (``optimizer``) and the allocator settings it runs with (``allocator``).
"""
