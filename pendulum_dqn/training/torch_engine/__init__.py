"""The torch engine's own pieces: the fused stacked AdamW (``optimizer``) and the allocator
settings it runs with (``allocator``). Its update is ``training.update``'s, by autograd.
"""
