"""The compiled CPU kernel.

- ``kernel``: builds the C sources on first use, declares what they support, calls them through ctypes
- ``dqn.c``: the episode and its minibatch updates
- ``pendulum.c``, ``pendulum.h``: the environment step, the same bits as ``env.dynamics``
"""
