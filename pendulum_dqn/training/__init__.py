"""Training, and the protocol every learner is scored by. May import ``env`` and ``agent``.

- ``protocol``: the evaluation protocol (validation, checkpoint, test states) and a run's record
- ``trainer``: DQN's episode loop over R runs at once
- ``update``: the DQN update, the one definition the torch engine runs with autograd
- ``engines``: the two engines that play the episodes: the compiled kernel and batched torch tensors
- ``executor``: runs as Dask tasks, on an embedded cluster or on any scheduler
- ``native/``: the compiled CPU kernel's C sources and ``kernel``, which builds and calls them
- ``torch_engine/``: the torch engine's stacked AdamW and allocator settings
"""
