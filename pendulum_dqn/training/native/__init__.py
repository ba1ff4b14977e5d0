"""The compiled CPU kernel: one C source for every CPU it builds for, the same bits on each.

- ``build``: the toolchain and build cache: the C sources compiled on first use for a target (this CPU, or
  ``$PENDULUM_DQN_CPU``)
- ``bindings``: the compiled functions called through ctypes, their structs checked against the C code's
- ``contract``: which config values the kernel implements (``KERNEL_FIELDS``)
- ``dqn.c``: the episode and its minibatch updates, in vectors of the target's width
- ``simd.h``: the target's vectors and the six operations on them, one block per target
- ``pendulum.c``, ``pendulum.h``: the environment step, the same bits as ``env.dynamics``
- ``golden``: the bits every build must give, by which the run cache keys the kernel
- ``throughput``: the machine's bound on training (its FMA rate) and a time's share of it
"""
