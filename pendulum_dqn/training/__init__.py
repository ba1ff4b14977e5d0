"""Training: the episode loop and its records (``trainer``), the two engines that run it
(``engines``: the compiled CPU kernel in ``native/`` and batched torch tensors, whose
pieces live in ``torch_engine/``), and worker processes (``parallel``).
May import ``env`` and ``agent``.
"""
