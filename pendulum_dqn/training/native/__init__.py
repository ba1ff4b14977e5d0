"""The compiled CPU kernel: one C source for every CPU it builds for, the same bits on each.

- ``kernel``: builds the C sources on first use for a target (this CPU, or ``$PENDULUM_DQN_CPU``), declares
  which config values they implement, calls them through ctypes
- ``dqn.c``: the episode and its minibatch updates, in vectors of the target's width
- ``simd.h``: the target's vectors and the six operations on them, one block per target
- ``pendulum.c``, ``pendulum.h``: the environment step, the same bits as ``env.dynamics``
- ``golden``: the bits every build must give, by which the run cache keys the kernel
- ``throughput``: the machine's bound on training (its FMA rate) and a time's share of it
"""
