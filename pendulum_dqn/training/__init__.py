"""Training: the episode loop and its records (``trainer``), the two engines that run it
(``engines``: the compiled CPU kernel in ``native/`` and batched torch tensors, whose
pieces live in ``torch_engine/``), and the Dask executor that shares runs out over worker
processes or a cluster (``executor``).
May import ``env`` and ``agent``.
"""
