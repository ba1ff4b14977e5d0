"""The DQN agent's pieces: its hyperparameters and the four ablation variants (``config``),
the stacked Q-networks (``network``), the replay ring buffers (``replay``), the ε and
target-copy schedules (``schedules``) and each run's random streams (``streams``).
May import ``env`` only.
"""
