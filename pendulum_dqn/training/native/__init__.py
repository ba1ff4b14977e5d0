"""The compiled CPU kernel: C sources (``dqn.c``, the episode and its minibatch updates;
``pendulum.c``, the environment step, the same bits as ``env.dynamics``) and ``kernel``,
which builds them on first use and calls them through ctypes.
"""
